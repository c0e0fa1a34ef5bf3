//! Whether a parameter set describes a car and a driver that can exist: its static
//! equilibrium, its body modes and its seat, against physical bounds. A rate in kN/m read as
//! N/m, or a mass in tonnes read as kg, integrates without complaint and gives plausible-looking
//! comfort figures; these bounds catch it before anything runs. The table of bounds is
//! `docs/methods.md` ("Plausibility").

use super::assembly::{LinearModel, PITCH, ROLL, SPRUNG_Z};
use super::modal::{analyze, ModalAnalysis};
use super::params::Params;
use super::statics::StaticEquilibrium;

/// Static compression of a suspension, over which the design is refused (m): a car's static
/// sag is 0.05–0.25 m.
pub(crate) const MAX_STATIC_SAG_M: f64 = 0.5;
/// Static compression of a tyre over its radius, over which the design is refused: a tyre
/// deflects by 3–8 % of its radius.
pub(crate) const MAX_TYRE_COMPRESSION_OF_RADIUS: f64 = 1.0 / 3.0;
/// Static compression of the driver's cushion (the pelvis–seat link), over which the design is
/// refused (m): a seat cushion sags by 0.01–0.06 m.
pub(crate) const MAX_SEAT_COMPRESSION_M: f64 = 0.15;
/// The body's bounce, pitch and roll modes' natural frequencies (Hz): cars ride at 1–2 Hz.
pub(crate) const BODY_MODE_HZ: [f64; 2] = [0.3, 5.0];
/// The body's bounce, pitch and roll modes' damping ratios: cars damp them by 0.15–0.5, a
/// study of soft springs and hard dampers overdamps pitch (ζ ≈ 1.1 in scenarios/holding.toml).
pub(crate) const BODY_DAMPING_RATIO: [f64; 2] = [0.02, 5.0];

/// What makes a parameter set implausible: the figure that failed and the likely cause.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Implausible {
    pub(crate) figure: String,
    pub(crate) hint: &'static str,
}

impl std::fmt::Display for Implausible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}; {}", self.figure, self.hint)
    }
}

const RATE_HINT: &str = "spring rates are in N/m (kN/m × 1000)";
const DAMPER_HINT: &str = "damper rates are in N·s/m (kN·s/m × 1000)";
const MODE_HINT: &str = "masses are in kg, inertias in kg·m², rates in N/m";

/// The first bound `params` breaks, if any, with its static equilibrium `statics`.
pub(crate) fn check(params: &Params, statics: &StaticEquilibrium) -> Result<(), Implausible> {
    for (w, wheel) in ["front-right", "front-left", "rear-right", "rear-left"].iter().enumerate() {
        let sag = statics.suspension_compression_m[w];
        if beyond(sag, MAX_STATIC_SAG_M) {
            return Err(Implausible {
                figure: format!("static sag of the {wheel} suspension {} m (at most {MAX_STATIC_SAG_M} m)", short(sag)),
                hint: RATE_HINT,
            });
        }
        let tyre = statics.tyre_compression_m[w];
        let most = MAX_TYRE_COMPRESSION_OF_RADIUS * params.tyre.radius;
        if beyond(tyre, most) {
            return Err(Implausible {
                figure: format!(
                    "static compression of the {wheel} tyre {} m, more than a third of tyre.radius = {} m",
                    short(tyre),
                    params.tyre.radius
                ),
                hint: "vehicle.tyre_stiffness is in N/m (kN/m × 1000)",
            });
        }
    }
    let cushion = statics.seat_compression_m;
    if beyond(cushion, MAX_SEAT_COMPRESSION_M) {
        return Err(Implausible {
            figure: format!(
                "static compression of the seat cushion (the driver's link to the seat) {} m (at most \
                 {MAX_SEAT_COMPRESSION_M} m)",
                short(cushion)
            ),
            hint: RATE_HINT,
        });
    }
    if params.seat.feet_z >= 0.0 {
        return Err(Implausible {
            figure: format!(
                "seat.feet_z = {} m puts the floor at or above the seat pan (the seat below the floor)",
                params.seat.feet_z
            ),
            hint: "seat.feet_z is the floor's height from the seat pan, negative (below it)",
        });
    }
    check_body_modes(&analyze(&LinearModel::full(params)))
}

/// The lowest damped mode of each of the body's bounce, pitch and roll within
/// [`BODY_MODE_HZ`] and [`BODY_DAMPING_RATIO`].
fn check_body_modes(modal: &ModalAnalysis) -> Result<(), Implausible> {
    for (dof, name) in [(SPRUNG_Z, "bounce"), (PITCH, "pitch"), (ROLL, "roll")] {
        let dof_name = super::DOF_NAMES[dof];
        let Some(mode) = modal.modes.iter().find(|m| m.dominant_dof == dof_name) else { continue };
        let [lo, hi] = BODY_MODE_HZ;
        if !(lo..=hi).contains(&mode.natural_hz) {
            return Err(Implausible {
                figure: format!("the body's {name} mode at {} Hz (expected {lo}–{hi} Hz)", short(mode.natural_hz)),
                hint: MODE_HINT,
            });
        }
        let [lo, hi] = BODY_DAMPING_RATIO;
        if !(lo..=hi).contains(&mode.damping_ratio) {
            return Err(Implausible {
                figure: format!(
                    "the body's {name} mode damped by ζ = {} (expected {lo}–{hi})",
                    short(mode.damping_ratio)
                ),
                hint: DAMPER_HINT,
            });
        }
    }
    Ok(())
}

/// Whether |x| exceeds `most`, or is no number at all.
fn beyond(x: f64, most: f64) -> bool {
    x.is_nan() || x.abs() > most
}

/// Three significant figures.
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::{default_table, merge_overrides, parse_toml};

    fn with(text: &str) -> Params {
        let mut table = default_table();
        merge_overrides(&mut table, &parse_toml(text, "test").unwrap(), "", "test").unwrap();
        Params::from_table(table, "test").unwrap()
    }

    fn verdict(text: &str) -> Result<(), Implausible> {
        let p = with(text);
        check(&p, &StaticEquilibrium::of(&p))
    }

    #[test]
    fn the_default_car_and_driver_are_plausible() {
        assert_eq!(verdict(""), Ok(()));
    }

    /// Each wrong unit is caught by the figure it distorts, named with its hint. The sag of a
    /// 25 N/m spring under a quarter car of ~330 kg is mg/k ≈ 130 m.
    #[test]
    fn wrong_units_are_refused_by_the_figure_they_distort() {
        let cases = [
            ("[vehicle]\nsuspension_stiffness_front = 25.0\n", "front-right suspension", RATE_HINT),
            ("[vehicle]\ntyre_stiffness = 200.0\n", "front-right tyre", "vehicle.tyre_stiffness"),
            (
                "[vehicle]\nsuspension_damping_front = 1.4\nsuspension_damping_rear = 1.4\n",
                "bounce mode damped",
                DAMPER_HINT,
            ),
            ("[vehicle]\nsprung_mass = 1.2\n", "mode at", MODE_HINT),
            ("[human.stiffness]\npelvis_seat = 90.0\n", "seat cushion", RATE_HINT),
            ("[seat]\nfeet_z = 0.2\n", "below the floor", "seat.feet_z"),
        ];
        for (text, figure, hint) in cases {
            let e = verdict(text).expect_err(text);
            assert!(e.figure.contains(figure) && e.to_string().contains(hint), "{text}: {e}");
        }
        let sag = verdict("[vehicle]\nsuspension_stiffness_front = 25.0\n").unwrap_err();
        let metres: f64 = sag.figure.split_whitespace().nth(6).unwrap().parse().unwrap();
        assert!((100.0..160.0).contains(&metres), "{sag}");
    }

    /// The cushion carries the whole driver: its compression is the driver's weight over its
    /// rate (56.4 kg on 90 kN/m: 6.1 mm), from the stiffness solve of the whole model.
    #[test]
    fn the_cushion_carries_the_driver() {
        let p = Params::default();
        let weight: f64 = crate::model::params::SEGMENTS.iter().map(|s| p.human.segment_mass(s)).sum::<f64>()
            * crate::model::statics::STANDARD_GRAVITY_M_S2;
        let want = weight / p.human.link_stiffness("pelvis_seat");
        let got = StaticEquilibrium::of(&p).seat_compression_m;
        assert!((got / want - 1.0).abs() < 1e-9, "{got} vs {want}");
    }

    #[test]
    fn figures_are_short() {
        assert_eq!(short(131.234), "131");
        assert_eq!(short(0.012345), "0.0123");
        assert_eq!(short(2.5), "2.50");
    }
}
