//! Assembly of M, C, K and the road-input matrices from a list of links.
//!
//! Every spring–damper of the model is a [`Link`] between two points, each point a linear
//! combination of coordinates (DOFs or prescribed inputs). A link with elongation
//! e = dᵀ_z z + dᵀ_q q contributes k·d_z d_zᵀ to K and −k·d_z d_qᵀ to the input matrix, so
//! K and C are symmetric by construction and a rigid shift of bodies and road stretches no link.

use nalgebra::{DMatrix, DVector};

use super::params::{HumanLink, LinkEnd, Params, Segment, VehicleParams, HUMAN_LINKS, SEAT, SEGMENTS};

/// Number of DOFs of the full driver–vehicle model on a rigid seat (the source's model).
pub const N_DOF: usize = 18;
/// The seat frame's DOF, after the driver's: present only on a suspension seat.
pub const SEAT_FRAME: usize = N_DOF;
/// DOFs of the model on a suspension seat: the rigid seat's and the frame.
pub const N_DOF_SEATED: usize = SEAT_FRAME + 1;
/// The seat frame's DOF name.
pub(crate) const SEAT_FRAME_NAME: &str = "seat_frame";
/// Number of wheels (road inputs).
pub const N_WHEEL: usize = 4;

/// DOF names in model order (docs/methods.md, "The model"): sprung mass bounce, pitch, roll, the four
/// unsprung masses (front right, front left, rear right, rear left), then the 11 segments.
pub const DOF_NAMES: [&str; N_DOF] = [
    "sprung_z",
    "pitch",
    "roll",
    "wheel_fr",
    "wheel_fl",
    "wheel_rr",
    "wheel_rl",
    SEGMENTS[0],
    SEGMENTS[1],
    SEGMENTS[2],
    SEGMENTS[3],
    SEGMENTS[4],
    SEGMENTS[5],
    SEGMENTS[6],
    SEGMENTS[7],
    SEGMENTS[8],
    SEGMENTS[9],
    SEGMENTS[10],
];

/// Wheel names in input order.
pub const WHEELS: [&str; N_WHEEL] = ["fr", "fl", "rr", "rl"];

pub(crate) const SPRUNG_Z: usize = 0;
pub(crate) const PITCH: usize = 1;
pub(crate) const ROLL: usize = 2;
pub(crate) const FIRST_WHEEL: usize = 3;
pub(crate) const FIRST_SEGMENT: usize = 7;

/// Number of DOFs of the full model of `params`: the rigid seat's, and one more for a
/// suspension seat's frame.
pub(crate) fn n_dof(params: &Params) -> usize {
    N_DOF + usize::from(params.seat.suspension().is_some())
}

/// The name of DOF `d` of a full model.
pub(crate) fn dof_name(d: usize) -> &'static str {
    DOF_NAMES.get(d).copied().unwrap_or(SEAT_FRAME_NAME)
}

/// The vertical motion of the body's seat mount at (g, h): z_r + g·α − h·β.
pub(crate) fn seat_mount(params: &Params) -> Point {
    vec![(Coord::Dof(SPRUNG_Z), 1.0), (Coord::Dof(PITCH), params.seat.g), (Coord::Dof(ROLL), -params.seat.h)]
}

/// Index of a segment's DOF in the full model.
pub(crate) fn segment_dof(segment: Segment) -> usize {
    FIRST_SEGMENT + segment.index()
}

/// A coordinate a link end can depend on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Coord {
    /// A DOF of the full model (index into [`DOF_NAMES`]).
    Dof(usize),
    /// The road under wheel i (index into [`WHEELS`]).
    Road(usize),
    /// A prescribed seat motion (only in the driver-on-a-rigid-seat model).
    Seat,
}

/// A point of the model: Σ coefficient · coordinate.
pub(crate) type Point = Vec<(Coord, f64)>;

/// A spring k and a damper c in parallel between two points.
#[derive(Debug, Clone)]
pub(crate) struct Link {
    pub(crate) name: String,
    pub(crate) stiffness: f64,
    pub(crate) damping: f64,
    pub(crate) upper: Point,
    pub(crate) lower: Point,
}

/// How the pelvis–seat link is anchored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SeatMount {
    /// On the sprung mass at (g, h): z_r + g·α − h·β (the full model).
    SprungMass,
    /// On a prescribed rigid seat motion (the driver alone).
    Prescribed,
    /// The seat, rigid or suspended, on a prescribed floor motion (a seat on its test
    /// platform): a suspension seat's spring and damper stand on the floor.
    Platform,
}

/// The body point above each wheel as (pitch lever, roll lever) (m): it moves as
/// z_r + lever·α + track·β (α > 0 lifts the front, β > 0 lifts the right side).
pub(crate) fn body_corners(v: &VehicleParams) -> [(f64, f64); N_WHEEL] {
    [(v.a, v.c), (v.a, -v.c), (-v.b, v.d), (-v.b, -v.d)]
}

/// The suspension seat's spring and damper, mount to frame.
pub(crate) const SEAT_SUSPENSION_LINK: &str = "seat_suspension";

/// All links of the model: four suspensions, four tyres, the seat's suspension where it has
/// one, and the twelve driver links.
pub(crate) fn links(params: &Params, mount: SeatMount) -> Vec<Link> {
    let v = &params.vehicle;
    let dof = |i| (Coord::Dof(i), 1.0);
    let mut out = Vec::new();
    for (i, (lever, track)) in body_corners(v).into_iter().enumerate() {
        let (k, c) = (v.suspension_stiffness.of_wheel(i), v.suspension_damping.of_wheel(i));
        out.push(Link {
            name: format!("suspension_{}", WHEELS[i]),
            stiffness: k,
            damping: c,
            upper: vec![dof(SPRUNG_Z), (Coord::Dof(PITCH), lever), (Coord::Dof(ROLL), track)],
            lower: vec![dof(FIRST_WHEEL + i)],
        });
        out.push(Link {
            name: format!("tyre_{}", WHEELS[i]),
            stiffness: v.tyre_stiffness,
            damping: v.tyre_damping,
            upper: vec![dof(FIRST_WHEEL + i)],
            lower: vec![(Coord::Road(i), 1.0)],
        });
    }
    // The cushion's lower end: the body's mount, the suspension seat's frame on it, or the
    // prescribed seat motion of the driver alone.
    let floor = match mount {
        SeatMount::SprungMass => seat_mount(params),
        SeatMount::Prescribed | SeatMount::Platform => vec![(Coord::Seat, 1.0)],
    };
    let cushion: Point = match (mount, params.seat.suspension()) {
        (SeatMount::Prescribed, _) | (_, None) => floor,
        (_, Some(seat)) => {
            out.push(Link {
                name: SEAT_SUSPENSION_LINK.to_string(),
                stiffness: seat.stiffness,
                damping: seat.damping,
                upper: vec![dof(SEAT_FRAME)],
                lower: floor,
            });
            vec![dof(SEAT_FRAME)]
        }
    };
    for HumanLink { name, upper, lower } in HUMAN_LINKS {
        let lower_point = match lower {
            LinkEnd::Seat => cushion.clone(),
            LinkEnd::Segment(segment) => vec![dof(segment_dof(segment))],
        };
        out.push(Link {
            name: name.to_string(),
            stiffness: params.human.link_stiffness(name),
            damping: params.human.link_damping(name),
            upper: vec![dof(segment_dof(upper))],
            lower: lower_point,
        });
    }
    out
}

/// Inertia of every DOF of the full model, in DOF order (kg or kg·m²): a suspension seat's
/// frame takes its mass out of the sprung mass.
pub(crate) fn full_inertia(params: &Params) -> Vec<f64> {
    let v = &params.vehicle;
    let frame = params.seat.suspension().map(|s| s.mass);
    let mut m = vec![0.0; n_dof(params)];
    m[SPRUNG_Z] = v.sprung_mass - frame.unwrap_or(0.0);
    m[PITCH] = v.pitch_inertia;
    m[ROLL] = v.roll_inertia;
    for i in 0..N_WHEEL {
        m[FIRST_WHEEL + i] = v.unsprung_mass.of_wheel(i);
    }
    for (j, s) in SEGMENTS.iter().enumerate() {
        m[FIRST_SEGMENT + j] = params.human.segment_mass(s);
    }
    if let Some(mass) = frame {
        m[SEAT_FRAME] = mass;
    }
    m
}

/// A linear model M z̈ + C ż + K z = Kq q + Cq q̇ over a subset of the DOFs.
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// Names of the model's DOFs, in order.
    pub(crate) dof_names: Vec<&'static str>,
    /// Names of the prescribed inputs, in order.
    pub(crate) input_names: Vec<String>,
    /// Diagonal of M (kg or kg·m²).
    pub mass: DVector<f64>,
    /// K (N/m, N·m/rad).
    pub stiffness: DMatrix<f64>,
    /// C (N·s/m, N·m·s/rad).
    pub damping: DMatrix<f64>,
    /// Kq: generalized force per unit input displacement (N/m).
    pub input_stiffness: DMatrix<f64>,
    /// Cq: generalized force per unit input velocity (N·s/m).
    pub input_damping: DMatrix<f64>,
}

impl LinearModel {
    /// The driver–vehicle model driven by the four wheel inputs: 18 DOFs on a rigid seat,
    /// 19 on a suspension seat.
    pub fn full(params: &Params) -> Self {
        let dofs: Vec<usize> = (0..n_dof(params)).collect();
        let inputs: Vec<Coord> = (0..N_WHEEL).map(Coord::Road).collect();
        Self::assemble(params, SeatMount::SprungMass, &dofs, &inputs)
    }

    /// The 7-DOF car alone (the driver removed).
    #[cfg(test)]
    pub(crate) fn vehicle_only(params: &Params) -> Self {
        let dofs: Vec<usize> = (0..FIRST_SEGMENT).collect();
        let inputs: Vec<Coord> = (0..N_WHEEL).map(Coord::Road).collect();
        Self::assemble(params, SeatMount::SprungMass, &dofs, &inputs)
    }

    /// The 11-DOF driver on a rigid seat with prescribed vertical motion.
    pub(crate) fn driver_on_rigid_seat(params: &Params) -> Self {
        let dofs: Vec<usize> = (FIRST_SEGMENT..N_DOF).collect();
        Self::assemble(params, SeatMount::Prescribed, &dofs, &[Coord::Seat])
    }

    /// The seat and the driver on a platform with prescribed vertical motion (ISO 10326-1's
    /// test): the 11 segments and, on a suspension seat, its frame.
    pub(crate) fn seat_on_platform(params: &Params) -> Self {
        let dofs: Vec<usize> = (FIRST_SEGMENT..n_dof(params)).collect();
        Self::assemble(params, SeatMount::Platform, &dofs, &[Coord::Seat])
    }

    /// Keep the links whose coordinates are all among `dofs` and `inputs`.
    fn assemble(params: &Params, mount: SeatMount, dofs: &[usize], inputs: &[Coord]) -> Self {
        let n = dofs.len();
        let ni = inputs.len();
        let inertia = full_inertia(params);
        let mut model = LinearModel {
            dof_names: dofs.iter().map(|&d| dof_name(d)).collect(),
            input_names: inputs.iter().map(coord_name).collect(),
            mass: DVector::from_iterator(n, dofs.iter().map(|&d| inertia[d])),
            stiffness: DMatrix::zeros(n, n),
            damping: DMatrix::zeros(n, n),
            input_stiffness: DMatrix::zeros(n, ni),
            input_damping: DMatrix::zeros(n, ni),
        };
        for link in links(params, mount) {
            let Some((dz, dq)) = elongation(&link, dofs, inputs) else { continue };
            for (target, value) in [(&mut model.stiffness, link.stiffness), (&mut model.damping, link.damping)] {
                *target += &dz * dz.transpose() * value;
            }
            for (target, value) in
                [(&mut model.input_stiffness, link.stiffness), (&mut model.input_damping, link.damping)]
            {
                *target -= &dz * dq.transpose() * value;
            }
        }
        model
    }

    pub(crate) fn n_dof(&self) -> usize {
        self.mass.len()
    }

    /// Index of a DOF by name.
    pub(crate) fn dof(&self, name: &str) -> Option<usize> {
        self.dof_names.iter().position(|d| *d == name)
    }

    /// The static gain K⁻¹Kq (n × inputs): the displacement under constant unit inputs.
    pub(crate) fn static_gain(&self) -> DMatrix<f64> {
        self.stiffness.clone().lu().solve(&self.input_stiffness).expect("K is regular: every body is restrained")
    }
}

fn coord_name(c: &Coord) -> String {
    match c {
        Coord::Dof(d) => dof_name(*d).to_string(),
        Coord::Road(i) => format!("road_{}", WHEELS[*i]),
        Coord::Seat => SEAT.to_string(),
    }
}

/// The link's elongation as (DOF part, input part), or `None` when the link reaches outside
/// the model.
fn elongation(link: &Link, dofs: &[usize], inputs: &[Coord]) -> Option<(DVector<f64>, DVector<f64>)> {
    let mut dz = DVector::zeros(dofs.len());
    let mut dq = DVector::zeros(inputs.len());
    let ends = [(&link.upper, 1.0), (&link.lower, -1.0)];
    for (point, sign) in ends {
        for &(coord, coef) in point {
            let as_dof = match coord {
                Coord::Dof(d) => dofs.iter().position(|&x| x == d),
                _ => None,
            };
            if let Some(i) = as_dof {
                dz[i] += sign * coef;
            } else if let Some(i) = inputs.iter().position(|&x| x == coord) {
                dq[i] += sign * coef;
            } else if coef != 0.0 {
                return None;
            }
        }
    }
    Some((dz, dq))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_asymmetry(m: &DMatrix<f64>) -> f64 {
        (m - m.transpose()).abs().max()
    }

    #[test]
    fn stiffness_and_damping_are_symmetric() {
        let model = LinearModel::full(&Params::default());
        assert_eq!(max_asymmetry(&model.stiffness), 0.0);
        assert_eq!(max_asymmetry(&model.damping), 0.0);
    }

    #[test]
    fn rigid_translation_produces_no_force() {
        let model = LinearModel::full(&Params::default());
        let mut z = DVector::zeros(N_DOF);
        for (i, name) in DOF_NAMES.iter().enumerate() {
            if *name != "pitch" && *name != "roll" {
                z[i] = 1.0;
            }
        }
        let q = DVector::from_element(N_WHEEL, 1.0);
        let spring = &model.stiffness * &z - &model.input_stiffness * &q;
        let damper = &model.damping * &z - &model.input_damping * &q;
        let scale = model.stiffness.abs().max();
        assert!(spring.abs().max() <= 1e-12 * scale, "spring force {spring}");
        assert!(damper.abs().max() <= 1e-12 * scale, "damper force {damper}");
    }

    #[test]
    fn every_link_appears_once_in_the_full_model() {
        let params = Params::default();
        let all = links(&params, SeatMount::SprungMass);
        assert_eq!(all.len(), 8 + HUMAN_LINKS.len());
        let full = LinearModel::full(&params);
        // Total vertical stiffness to ground is the four tyres in series with the rest: the
        // trace of Kq equals 4·k_t.
        let trace: f64 = (0..N_WHEEL).map(|i| full.input_stiffness[(FIRST_WHEEL + i, i)]).sum();
        assert_eq!(trace, 4.0 * params.vehicle.tyre_stiffness);
    }
}
