//! The fast spectral path (pole–residue responses, tabulated road inputs and weightings)
//! against the values of the direct path it replaced: every metric and every predicted
//! spread of tests/data/spectral_regression.toml, as written by commit 67756bd (one dense
//! linear solve of the 18-DOF model and the coherence sums per frequency).
//!
//! Those values carry the trapezoid rule's error on their 4 000-point log grid, which the
//! Simpson panels on 1 001 points no longer have: against a 16 001-point grid, on a 96-ride
//! design of five factors, the old rule was off by up to 1.4·10⁻⁶ on the MSDV and MSI, the new
//! one by 1.4·10⁻¹⁰; here the two paths part by up to 1.8·10⁻⁶ on values and 3.9·10⁻⁶ on the
//! spreads (their integrand |S|² is peakier). So values are held to [`VALUE_TOLERANCE`] and
//! spreads to [`SPREAD_TOLERANCE`], bounds on the reference's own quadrature error. The organ
//! band powers' spreads integrated only the grid points inside each band and so lost a part
//! of a step at each edge; they now integrate to the edges: they must have grown, by no more
//! than [`ORGAN_EDGE_TOLERANCE`]. (The fore-aft MSDV came later, `tests/convergence.rs` holds it to the time path; so did the
//! VDV of seat x and y, which the spectral path leaves null, the road-holding metrics, and
//! ISO's MSI, a third of the seat's vertical MSDV held here, and ISO 2631-5's R and P.)

use std::collections::BTreeMap;
use std::path::Path;

use ridesweep::evaluate::spectral::{predicted_spread, SpectralEvaluator};
use ridesweep::evaluate::Evaluator;
use ridesweep::metrics::holding::RoadHolding;
use ridesweep::metrics::seat::SeatRide;
use ridesweep::progress::Progress;
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;

const VALUE_TOLERANCE: f64 = 3e-6;
const SPREAD_TOLERANCE: f64 = 6e-6;
const ORGAN_EDGE_TOLERANCE: f64 = 3e-2;

#[test]
fn spectral_values_match_the_direct_solve_of_the_previous_path() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let plan = Plan::new(Scenarios::load(&dir.join("spectral_regression.toml")).unwrap(), None, None).unwrap();
    let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
    let results = SpectralEvaluator.evaluate(&plan, &scenarios, &Progress::hidden()).unwrap();
    let spread = predicted_spread(&plan, &scenarios);
    // (scenario, kind, metric) → values in order (dose points repeat a name).
    let mut got: BTreeMap<(u32, String, String), Vec<f64>> = BTreeMap::new();
    for (r, sp) in results.iter().zip(spread) {
        for (name, v) in r.metrics.named_values() {
            got.entry((r.scenario.id, "value".into(), name)).or_default().push(v);
        }
        for (name, v) in sp {
            got.entry((r.scenario.id, "spread".into(), name)).or_default().push(v);
        }
    }
    let text = std::fs::read_to_string(dir.join("spectral_regression.csv")).unwrap();
    let mut want: BTreeMap<(u32, String, String), Vec<f64>> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        want.entry((f[0].parse().unwrap(), f[1].into(), f[2].into())).or_default().push(f[3].parse().unwrap());
    }
    // Metrics added after that commit have no direct-path values; every other one must be there.
    let mut since: Vec<String> =
        ["msdv_x_m_s15", "vdv_seat_x_m_s175", "vdv_seat_y_m_s175", "dz_m_s2", "dzd_8h_m_s2", "sd_mpa", "msi_iso_pct"]
            .into_iter()
            .chain(["spine_r_factor", "spine_injury_probability"])
            .map(String::from)
            .collect();
    since.extend(RoadHolding::names());
    since.extend(SeatRide::names());
    let kept: Vec<_> = got.keys().filter(|k| !since.contains(&k.2)).collect();
    assert_eq!(kept, want.keys().collect::<Vec<_>>(), "the same metrics");
    let mut worst = (0.0f64, String::new());
    let mut compared = 0;
    let mut organ_edges = (0, f64::INFINITY, 0.0f64);
    for (key, w) in &want {
        let g = &got[key];
        assert_eq!(g.len(), w.len(), "{key:?}");
        for (a, b) in g.iter().zip(w) {
            if b.is_nan() {
                assert!(a.is_nan(), "{key:?}: {a} where the direct path gave NaN");
                continue;
            }
            let rel = if *b == 0.0 { a.abs() } else { (a - b).abs() / b.abs() };
            compared += 1;
            if key.1 == "spread" && key.2.ends_with("band_power_m2_s4") {
                let growth = (a - b) / b;
                assert!((0.0..=ORGAN_EDGE_TOLERANCE).contains(&growth), "{key:?}: {a} vs {b}");
                organ_edges = (organ_edges.0 + 1, organ_edges.1.min(growth), organ_edges.2.max(growth));
                continue;
            }
            let tolerance = if key.1 == "spread" { SPREAD_TOLERANCE } else { VALUE_TOLERANCE };
            let rel = rel / tolerance;
            if rel > worst.0 {
                worst = (rel, format!("scenario {} {} {}: {a} vs {b}", key.0, key.1, key.2));
            }
        }
    }
    eprintln!("{compared} values; worst relative difference {:.2} of its tolerance ({})", worst.0, worst.1);
    eprintln!("{} organ band spreads grew by {:.1e} to {:.1e}", organ_edges.0, organ_edges.1, organ_edges.2);
    assert!(compared > 7000 && organ_edges.0 > 600);
    assert!(worst.0 <= 1.0, "worst {:.3} of its tolerance: {}", worst.0, worst.1);
}
