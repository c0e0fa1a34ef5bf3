//! The 7-DOF full car's parameters: one list of fields, from which the struct the model reads
//! (front and rear values as an [`AxlePair`]), the parameter file's flat keys (`NAME_front`,
//! `NAME_rear`) and the checks of every key are all made, so a new parameter is named once.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Whether wheel `w` (fr, fl, rr, rl: the model's wheel order) is on the front axle.
pub(crate) const fn is_front_wheel(w: usize) -> bool {
    w < 2
}

/// One parameter of each axle: `front` for both front wheels, `rear` for both rear ones (in the
/// parameter file, the keys `NAME_front` and `NAME_rear`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxlePair<T> {
    pub front: T,
    pub rear: T,
}

impl<T: Copy> AxlePair<T> {
    /// The value of wheel `w` (fr, fl, rr, rl).
    pub(crate) fn of_wheel(&self, w: usize) -> T {
        if is_front_wheel(w) {
            self.front
        } else {
            self.rear
        }
    }
}

/// What a parameter's value must be (finite, and the rule's own bound).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Rule {
    Positive,
    NonNegative,
    /// (c_rebound − c_compression)/(c_rebound + c_compression): strictly between −1 and 1.
    Asymmetry,
}

impl Rule {
    /// Refuses `value` outside the rule, naming `key`.
    pub(super) fn check(self, key: &str, value: f64) -> Result<()> {
        let (holds, expected) = match self {
            Rule::Positive => (value > 0.0, "a positive finite number"),
            Rule::NonNegative => (value >= 0.0, "a finite number >= 0"),
            Rule::Asymmetry => {
                (value.abs() < 1.0, "-1 < asymmetry < 1 ((c_rebound - c_compression) / (c_rebound + c_compression))")
            }
        };
        if value.is_finite() && holds {
            Ok(())
        } else {
            Err(Error::input(format!("{key} = {value}: expected {expected}")))
        }
    }
}

macro_rules! vehicle_params {
    (
        shared { $( $(#[$sm:meta])* $s:ident: $srule:ident, )* }
        axles { $( $(#[$am:meta])* $a:ident ($af:ident, $ar:ident): $arule:ident, )* }
    ) => {
        /// The 7-DOF full car (`[vehicle]` of `data/params.toml`, the front and rear values of a
        /// pair as `KEY_front` and `KEY_rear`).
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(from = "VehicleFile", into = "VehicleFile")]
        pub struct VehicleParams {
            $( $(#[$sm])* pub $s: f64, )*
            $( $(#[$am])* pub $a: AxlePair<f64>, )*
        }

        /// [`VehicleParams`] as the parameter file spells it: a key per axle.
        #[derive(Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct VehicleFile {
            $( $s: f64, )*
            $( $af: f64, $ar: f64, )*
        }

        impl From<VehicleFile> for VehicleParams {
            fn from(f: VehicleFile) -> Self {
                VehicleParams { $( $s: f.$s, )* $( $a: AxlePair { front: f.$af, rear: f.$ar }, )* }
            }
        }

        impl From<VehicleParams> for VehicleFile {
            fn from(v: VehicleParams) -> Self {
                VehicleFile { $( $s: v.$s, )* $( $af: v.$a.front, $ar: v.$a.rear, )* }
            }
        }

        impl VehicleParams {
            /// Every parameter with its key in the file and the rule it must keep.
            fn keyed(&self) -> Vec<(&'static str, f64, Rule)> {
                vec![
                    $( (stringify!($s), self.$s, Rule::$srule), )*
                    $( (stringify!($af), self.$a.front, Rule::$arule), (stringify!($ar), self.$a.rear, Rule::$arule), )*
                ]
            }
        }
    };
}

vehicle_params! {
    shared {
        /// Sprung mass including the seat, m_r (kg).
        sprung_mass: Positive,
        /// Pitch moment of inertia about the centre of mass, J (kg·m²).
        pitch_inertia: Positive,
        /// Roll moment of inertia about the centre of mass, I (kg·m²).
        roll_inertia: Positive,
        /// Tyre radial stiffness, every wheel (N/m).
        tyre_stiffness: Positive,
        /// Tyre radial damping, every wheel (N·s/m); may be zero.
        tyre_damping: NonNegative,
        /// Centre of mass to front axle (m).
        a: Positive,
        /// Centre of mass to rear axle (m).
        b: Positive,
        /// Half front track (m); the right wheel is at +c.
        c: Positive,
        /// Half rear track (m); the right wheel is at +d.
        d: Positive,
        /// Height of the sprung mass's centre above the road (m): the lever of the inertial load
        /// m·dv/dt about the axles' contact line (speed profiles).
        cg_height: NonNegative,
    }
    axles {
        /// Mass of each wheel (kg).
        unsprung_mass (unsprung_mass_front, unsprung_mass_rear): Positive,
        /// Suspension spring rate per wheel (N/m).
        suspension_stiffness (suspension_stiffness_front, suspension_stiffness_rear): Positive,
        /// Suspension damping per wheel (N·s/m).
        suspension_damping (suspension_damping_front, suspension_damping_rear): NonNegative,
        /// Suspension travel from the static position to the jounce stop, each wheel (m).
        jounce_travel (jounce_travel_front, jounce_travel_rear): Positive,
        /// Suspension travel from the static position to the rebound stop, each wheel (m).
        rebound_travel (rebound_travel_front, rebound_travel_rear): Positive,
        /// Jounce stop's deep-stop rate k (N/m) of F = k·δ²/(δ + δ0), δ the depth past the
        /// stop ([`StopLaw`]); 0 turns the stop off.
        jounce_stop_rate (jounce_stop_rate_front, jounce_stop_rate_rear): NonNegative,
        /// Jounce stop's progression δ0 (m).
        jounce_stop_progression (jounce_stop_progression_front, jounce_stop_progression_rear): Positive,
        /// Rebound stop's deep-stop rate k (N/m).
        rebound_stop_rate (rebound_stop_rate_front, rebound_stop_rate_rear): NonNegative,
        /// Rebound stop's progression δ0 (m).
        rebound_stop_progression (rebound_stop_progression_front, rebound_stop_progression_rear): Positive,
        /// (c_rebound − c_compression)/(c_rebound + c_compression) of each damper: it gives
        /// c·(1 ± asymmetry), c = `suspension_damping`.
        damper_asymmetry (damper_asymmetry_front, damper_asymmetry_rear): Asymmetry,
    }
}

/// A bump stop's progressive law: F = rate·δ²/(δ + progression) at depth δ ≥ 0 past the
/// stop. Its stiffness rises from 0 at first touch to `rate` deep in the stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StopLaw {
    /// The stiffness deep in the stop (N/m).
    pub(crate) rate: f64,
    /// The depth over which it stiffens (m).
    pub(crate) progression: f64,
}

/// The stops of one wheel: where they sit (travel from static, m) and their laws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WheelStops {
    pub(crate) jounce_travel_m: f64,
    pub(crate) rebound_travel_m: f64,
    pub(crate) jounce: StopLaw,
    pub(crate) rebound: StopLaw,
}

impl VehicleParams {
    /// Axle-to-axle distance a + b (m): the rear wheels see the front's road this much later.
    pub fn wheelbase(&self) -> f64 {
        self.a + self.b
    }

    /// (jounce, rebound) travel to the stops of wheel `w` (m), front wheels first.
    pub(crate) fn travel_limits_m(&self, w: usize) -> (f64, f64) {
        (self.jounce_travel.of_wheel(w), self.rebound_travel.of_wheel(w))
    }

    /// The bump stops of wheel `w`, front wheels first.
    pub(crate) fn stops(&self, w: usize) -> WheelStops {
        WheelStops {
            jounce_travel_m: self.jounce_travel.of_wheel(w),
            rebound_travel_m: self.rebound_travel.of_wheel(w),
            jounce: StopLaw {
                rate: self.jounce_stop_rate.of_wheel(w),
                progression: self.jounce_stop_progression.of_wheel(w),
            },
            rebound: StopLaw {
                rate: self.rebound_stop_rate.of_wheel(w),
                progression: self.rebound_stop_progression.of_wheel(w),
            },
        }
    }

    /// (damping c, asymmetry) of wheel `w`'s damper, front wheels first.
    pub(crate) fn damper(&self, w: usize) -> (f64, f64) {
        (self.suspension_damping.of_wheel(w), self.damper_asymmetry.of_wheel(w))
    }

    /// Refuses a value outside its rule, naming its key (`vehicle.…`).
    pub(crate) fn validate(&self) -> Result<()> {
        for (key, value, rule) in self.keyed() {
            rule.check(&format!("vehicle.{key}"), value)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every key of the shipped `[vehicle]` table is a parameter and every parameter a key of it.
    #[test]
    fn the_file_keys_are_the_fields() {
        let table: toml::Table = crate::model::params::DEFAULT_PARAMS_TOML.parse().unwrap();
        let shipped: Vec<&str> = table["vehicle"].as_table().unwrap().keys().map(String::as_str).collect();
        let v: VehicleParams = table["vehicle"].clone().try_into().unwrap();
        let mut fields: Vec<&str> = v.keyed().into_iter().map(|k| k.0).collect();
        let mut shipped_sorted = shipped.clone();
        fields.sort_unstable();
        shipped_sorted.sort_unstable();
        assert_eq!(fields, shipped_sorted);
        assert_eq!(v.suspension_stiffness.front, table["vehicle"]["suspension_stiffness_front"].as_float().unwrap());
        assert_eq!(v.damper_asymmetry.of_wheel(3), table["vehicle"]["damper_asymmetry_rear"].as_float().unwrap());
    }
}
