//! Exposure over riding time. Daily exposure under Directive 2002/44/EC (Annex, Part B,
//! seated): the `scenarios` columns follow from the dataset's own seat axes by the Directive's
//! relations, and `analyze` spreads a working day over each class and speed's rides. Motion
//! sickness: ISO's MSI is MSDV_z/3, and `analyze` fits MSI against riding time by the law of a
//! dose, c·√t, with the source paper's straight line beside it.

mod common;

use std::path::Path;

use common::{ridesweep, run_text, stderr, stdout, table, write_file};
use ridesweep::analysis::analyze::{analyze, MsiKind, MSI_LEVELS_PCT};
use ridesweep::evaluate::spectral::predicted_spread;
use ridesweep::output::columns as column;
use ridesweep::output::table::{column_f64, column_str, read_parquet};
use ridesweep::scenario::Scenarios;
use ridesweep::solve::plan::Plan;

fn close(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-12
}

#[test]
fn daily_exposure_follows_the_directives_relations_on_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_text(
        dir.path(),
        "day",
        r#"[sweep]
classes = ["B", "C"]
speeds_kmh = [50, 90]
durations_s = [40]
seeds = [1, 2]
[solver]
settle_s = 5
[output]
psd_resolution_hz = 0.5
"#,
    );
    let sc = table(&out, "scenarios");
    let col = |name: &str| column_f64(&sc, name).unwrap();
    let (ax, ay, az) = (col("aw_seat_x_m_s2"), col("aw_seat_y_m_s2"), col("aw_seat_z_m_s2"));
    let (vx, vy, vz) = (col("vdv_seat_x_m_s175"), col("vdv_seat_y_m_s175"), col("vdv_seat_z_m_s175"));
    let (a8, eav, elv) = (col("a8_m_s2"), col("hours_to_eav_h"), col("hours_to_elv_h"));
    let (vdv_8h, vdv_eav, t) = (col("vdv_8h_m_s175"), col("hours_to_vdv_eav_h"), col("duration_s"));
    let vdv_elv = col("hours_to_vdv_elv_h");
    for i in 0..a8.len() {
        let basis = (1.4 * ax[i]).max(1.4 * ay[i]).max(az[i]);
        assert!(close(a8[i], basis), "row {i}: A(8) {} against the basis {basis}", a8[i]);
        // A(8) = a·(T/8 h)^½ equals 0.5 and 1.15 m/s² at those hours.
        assert!(close(a8[i] * (eav[i] / 8.0).sqrt(), 0.5), "row {i}: {} h to the EAV", eav[i]);
        assert!(close(a8[i] * (elv[i] / 8.0).sqrt(), 1.15), "row {i}: {} h to the ELV", elv[i]);
        let vdv_basis = (1.4 * vx[i]).max(1.4 * vy[i]).max(vz[i]);
        assert!(close(vdv_8h[i], vdv_basis * (28_800.0 / t[i]).powf(0.25)), "row {i}: VDV(8 h) {}", vdv_8h[i]);
        assert!(close(vdv_basis * (vdv_eav[i] * 3600.0 / t[i]).powf(0.25), 9.1), "row {i}: {} h", vdv_eav[i]);
        assert!(close(vdv_basis * (vdv_elv[i] * 3600.0 / t[i]).powf(0.25), 21.0), "row {i}: {} h", vdv_elv[i]);
        // At constant speed the seat pan's horizontal axes (the body's pitch and roll there,
        // gravity along the tilted seat) stay below the vertical: z sets both bases.
        assert_eq!((basis, vdv_basis), (az[i], vz[i]), "row {i}");
    }
    let o = ridesweep(&["analyze", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("Daily exposure (Directive 2002/44/EC"), "{}", stdout(&o));
    assert!(stdout(&o).contains("not a safe limit"), "{}", stdout(&o));
    // One working day spread over the two seeds of each class and speed: A(8)² and VDV⁴ add.
    let days = read_parquet(&out.join("analysis/daily_exposure.parquet")).unwrap().1;
    let (class, speed) = (column_str(&sc, column::ROUGHNESS_CLASS).unwrap(), col("speed_kmh"));
    let (day_class, day_speed) =
        (column_str(&days, column::ROUGHNESS_CLASS).unwrap(), column_f64(&days, column::SPEED_KMH).unwrap());
    let day = |name: &str| column_f64(&days, name).unwrap();
    let (day_a8, day_eav, day_elv, day_vdv_eav) =
        (day("a8_m_s2"), day("hours_to_eav_h"), day("hours_to_elv_h"), day("hours_to_vdv_eav_h"));
    assert_eq!(day_class.len(), 4, "two classes × two speeds");
    for d in 0..day_class.len() {
        let rows: Vec<usize> =
            (0..a8.len()).filter(|&i| class[i] == day_class[d] && speed[i] == day_speed[d]).collect();
        assert_eq!(rows.len(), 2);
        let a8_day = (rows.iter().map(|&i| a8[i] * a8[i]).sum::<f64>() / 2.0).sqrt();
        let vdv_day = (rows.iter().map(|&i| vdv_8h[i].powi(4)).sum::<f64>() / 2.0).powf(0.25);
        assert!(close(day_a8[d], a8_day), "{} {}: {} vs {a8_day}", day_class[d], day_speed[d], day_a8[d]);
        assert!(close(day_eav[d], 8.0 * (0.5 / a8_day).powi(2)), "{}", day_eav[d]);
        assert!(close(day_elv[d], 8.0 * (1.15 / a8_day).powi(2)), "{}", day_elv[d]);
        assert!(close(day_vdv_eav[d], 8.0 * (9.1 / vdv_day).powi(4)), "{}", day_vdv_eav[d]);
    }
}

/// Rides of two minutes with checkpoints every 30 s, four seeds, where the linear model holds.
const DOSE_RIDES: &str = r#"[sweep]
classes = ["B", "C"]
speeds_kmh = [40, 80]
durations_s = [120]
seeds = [1, 2, 3, 4]
[output]
checkpoint_s = 30
psd_resolution_hz = 0.5
"#;

/// `DOSE_RIDES` by `method` into `dir`/`method`.
fn dose_rides(dir: &Path, method: &str) -> std::path::PathBuf {
    let file = write_file(dir, "dose.toml", DOSE_RIDES);
    let out = dir.join(method);
    let o = ridesweep(&["run", &file, "--out", out.to_str().unwrap(), "--method", method, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

/// Least squares y = a + b·x and its R², written out here (not the library's).
fn straight_line(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (sx, sy) = (x.iter().sum::<f64>(), y.iter().sum::<f64>());
    let sxx: f64 = x.iter().map(|v| v * v).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
    let b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let a = (sy - b * sx) / n;
    let (my, ss_res): (f64, f64) = (sy / n, x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum());
    let ss_tot: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    (a, b, 1.0 - ss_res / ss_tot)
}

/// On exact spectral rides MSI is c·√t at every checkpoint: the law fits with R² = 1, c is the
/// ride's MSI over √T, and the riding time to a level L is (L/c)². ISO's MSI is MSDV_z/3 in
/// both tables. The paper's straight line is the least-squares line of the checkpoints.
#[test]
fn msi_grows_as_the_root_of_riding_time_on_exact_rides() {
    let dir = tempfile::tempdir().unwrap();
    let out = dose_rides(dir.path(), "spectral");
    let sc = table(&out, "scenarios");
    let col = |name: &str| column_f64(&sc, name).unwrap();
    let (iso, msdv_z, t_end) = (col("msi_iso_pct"), col("msdv_seat_z_m_s15"), col("duration_s"));
    for i in 0..iso.len() {
        assert!((iso[i] - msdv_z[i] / 3.0).abs() <= 1e-15 * iso[i], "scenario row {i}");
    }
    let dose = table(&out, "dose");
    let (d_iso, d_z) = (column_f64(&dose, column::MSI_ISO).unwrap(), column_f64(&dose, "msdv_seat_z_m_s15").unwrap());
    assert!(d_iso.iter().zip(&d_z).all(|(m, z)| (m - z / 3.0).abs() <= 1e-15 * m));
    let analysis = analyze(&out, MsiKind::Iso).unwrap();
    assert_eq!(analysis.msi_time.len(), 4, "two classes at two speeds");
    let (class, speed) = (column_str(&sc, column::ROUGHNESS_CLASS).unwrap(), col("speed_kmh"));
    for fit in &analysis.msi_time {
        let i = (0..iso.len()).find(|&i| class[i] == fit.roughness_class && speed[i] == fit.speed_kmh).unwrap();
        let c = iso[i] / t_end[i].sqrt();
        assert!((fit.coefficient_pct_per_sqrt_s / c - 1.0).abs() < 1e-12, "{fit:?} against c = {c}");
        assert!((fit.r2 - 1.0).abs() < 1e-12, "{fit:?}");
        assert!(fit.stationary);
        for (level, t) in &fit.time_to_msi_s {
            let want = (level / c).powi(2);
            assert!((t.unwrap() / want - 1.0).abs() < 1e-12, "{level} %: {t:?} against {want}");
        }
    }
    // The paper's straight line on the paper's MSI is the least-squares line of the checkpoints.
    let paper = analyze(&out, MsiKind::Paper).unwrap();
    let ids = column_f64(&dose, column::SCENARIO_ID).unwrap();
    let (t, msi) = (column_f64(&dose, column::T_S).unwrap(), column_f64(&dose, column::MSI).unwrap());
    let scenario_ids = col("scenario_id");
    for fit in &paper.msi_time {
        let rows: Vec<usize> = (0..ids.len())
            .filter(|&k| {
                let r = scenario_ids.iter().position(|&id| id == ids[k]).unwrap();
                class[r] == fit.roughness_class && speed[r] == fit.speed_kmh
            })
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = rows.iter().map(|&k| (t[k], msi[k])).unzip();
        let (a, b, r2) = straight_line(&x, &y);
        assert!((fit.linear_intercept_pct / a - 1.0).abs() < 1e-9, "{fit:?}: a = {a}");
        assert!((fit.linear_slope_pct_per_s / b - 1.0).abs() < 1e-9, "{fit:?}: b = {b}");
        assert!((fit.linear_r2 - r2).abs() < 1e-9, "{fit:?}: R² = {r2}");
        for (level, time) in &fit.linear_time_to_msi_s {
            assert!((time.unwrap() / ((level - a) / b) - 1.0).abs() < 1e-9, "{level} %");
        }
    }
    assert_eq!(MSI_LEVELS_PCT, [1.0, 10.0, 20.0, 30.0]);
}

/// On time-path rides the √t law's c agrees with the exact one within the spread the
/// spectral path predicts: c is a weighted mean of MSI(t_k)/√t_k with weights t_k/Σt, each
/// with the relative spread of the dose after t_k (the end's times √(T/t_k)); bounded at 3σ
/// of the mean over the seeds, taking the checkpoints as fully correlated (the wider bound).
#[test]
fn time_path_msi_law_agrees_with_the_exact_one_within_its_spread() {
    let dir = tempfile::tempdir().unwrap();
    let (time, spectral) = (dose_rides(dir.path(), "time"), dose_rides(dir.path(), "spectral"));
    let (fits, exact) = (analyze(&time, MsiKind::Iso).unwrap(), analyze(&spectral, MsiKind::Iso).unwrap());
    let plan = Plan::new(Scenarios::parse(DOSE_RIDES, "dose.toml", Path::new(".")).unwrap(), None, None).unwrap();
    let scenarios: Vec<_> = plan.expansion.scenarios.iter().collect();
    let spread = predicted_spread(&plan, &scenarios);
    let sc = table(&spectral, "scenarios");
    let (class, speed, iso) = (
        column_str(&sc, column::ROUGHNESS_CLASS).unwrap(),
        column_f64(&sc, column::SPEED_KMH).unwrap(),
        column_f64(&sc, column::MSI_ISO).unwrap(),
    );
    let checkpoints = [30.0, 60.0, 90.0, 120.0];
    let weights_sum: f64 = checkpoints.iter().sum();
    for fit in &fits.msi_time {
        let want =
            exact.msi_time.iter().find(|e| e.roughness_class == fit.roughness_class && e.speed_kmh == fit.speed_kmh);
        let want = want.unwrap().coefficient_pct_per_sqrt_s;
        let i = (0..iso.len()).find(|&i| class[i] == fit.roughness_class && speed[i] == fit.speed_kmh).unwrap();
        let sd_end = spread[i].iter().find(|(m, _)| m == "msi_iso_pct").unwrap().1 / iso[i];
        let sd_c: f64 = checkpoints.iter().map(|tk| tk / weights_sum * sd_end * (120.0 / tk).sqrt()).sum();
        let bound = 3.0 * sd_c / (4f64).sqrt();
        let off = fit.coefficient_pct_per_sqrt_s / want - 1.0;
        eprintln!(
            "class {} {} km/h: c {:.5} against {:.5} ({off:+.4}, bound {bound:.4})",
            fit.roughness_class, fit.speed_kmh, fit.coefficient_pct_per_sqrt_s, want
        );
        assert!(
            off.abs() <= bound,
            "class {} at {} km/h: {off:+.4} beyond {bound:.4}",
            fit.roughness_class,
            fit.speed_kmh
        );
    }
}
