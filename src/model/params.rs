//! Physical parameters of the driver–vehicle model, loaded from TOML.
//!
//! The defaults ship as `data/params.toml` (provenance in docs/methods.md). A user file may
//! override any subset of keys: it is merged key by key over the defaults, so unknown keys
//! and wrongly typed values are caught with their full path before anything runs.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use wildmatch::WildMatch;

use super::seat::{SeatKind, SuspensionSeat};
use super::vehicle::Rule;
pub(crate) use super::vehicle::{is_front_wheel, VehicleParams};
use crate::error::{Error, Result};

/// The shipped default parameter file.
pub(crate) const DEFAULT_PARAMS_TOML: &str = include_str!("../../data/params.toml");

/// The 11 driver segments, in DOF order (DOFs 7..18 of the full model).
pub const SEGMENTS: [&str; 11] = [
    "head",
    "neck",
    "lower_arm",
    "upper_arm",
    "torso",
    "thoracic_spine",
    "thorax",
    "diaphragm",
    "lumbar_spine",
    "abdomen",
    "pelvis",
];

/// A driver segment, named once: its place in [`SEGMENTS`] (its DOF is the first segment's
/// plus that). Read from data files by name, written by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Segment(usize);

impl Segment {
    pub(crate) const PELVIS: Segment = Segment::of("pelvis");
    #[cfg(test)]
    pub(crate) const ABDOMEN: Segment = Segment::of("abdomen");
    pub(crate) const THORACIC_SPINE: Segment = Segment::of("thoracic_spine");

    /// The segment named `name` (at compile time: an unknown name does not build).
    const fn of(name: &str) -> Segment {
        let mut i = 0;
        while i < SEGMENTS.len() {
            if same_bytes(SEGMENTS[i].as_bytes(), name.as_bytes()) {
                return Segment(i);
            }
            i += 1;
        }
        panic!("not a segment of SEGMENTS")
    }

    /// The segment named `name`, if the model has it.
    pub(crate) fn named(name: &str) -> Option<Segment> {
        SEGMENTS.iter().position(|s| *s == name).map(Segment)
    }

    /// Its place in [`SEGMENTS`] (and in every per-segment array).
    pub(crate) fn index(self) -> usize {
        self.0
    }

    /// The segment's name in [`SEGMENTS`] and the data files.
    pub fn name(self) -> &'static str {
        SEGMENTS[self.0]
    }
}

const fn same_bytes(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

impl std::fmt::Display for Segment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Segment {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Segment {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Segment::named(&name).ok_or_else(|| {
            serde::de::Error::custom(format!("segment `{name}` unknown (expected one of {})", SEGMENTS.join(", ")))
        })
    }
}

/// The name the pelvis–seat link uses for the seat end; the seat is rigid on the sprung mass.
pub(crate) const SEAT: &str = "seat";

/// What a driver link's lower end holds on to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LinkEnd {
    Segment(Segment),
    /// The seat ([`SEAT`]): rigid on the sprung mass, or a prescribed motion.
    Seat,
}

/// One driver link: a spring and a damper in parallel from a segment down to another or the seat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct HumanLink {
    /// Its key in `human.stiffness` and `human.damping`.
    pub(crate) name: &'static str,
    pub(crate) upper: Segment,
    pub(crate) lower: LinkEnd,
}

const fn link(name: &'static str, upper: &str, lower: &str) -> HumanLink {
    HumanLink { name, upper: Segment::of(upper), lower: LinkEnd::Segment(Segment::of(lower)) }
}

/// The link the driver sits on (the cushion): pelvis to seat.
pub(crate) const SEAT_LINK: HumanLink = HumanLink { name: "pelvis_seat", upper: Segment::PELVIS, lower: LinkEnd::Seat };

/// The 12 driver links. Paper Eqs (1)–(11).
pub(crate) const HUMAN_LINKS: [HumanLink; 12] = [
    link("head_neck", "head", "neck"),
    link("neck_thoracic_spine", "neck", "thoracic_spine"),
    link("lower_arm_upper_arm", "lower_arm", "upper_arm"),
    link("upper_arm_torso", "upper_arm", "torso"),
    link("torso_thorax", "torso", "thorax"),
    link("torso_thoracic_spine", "torso", "thoracic_spine"),
    link("thoracic_spine_lumbar_spine", "thoracic_spine", "lumbar_spine"),
    link("thorax_diaphragm", "thorax", "diaphragm"),
    link("diaphragm_abdomen", "diaphragm", "abdomen"),
    link("lumbar_spine_pelvis", "lumbar_spine", "pelvis"),
    link("abdomen_pelvis", "abdomen", "pelvis"),
    SEAT_LINK,
];

/// The complete parameter set. The defaults, with their sources, are `data/params.toml`
/// ([`Params::default`]); `--params FILE` overrides any subset of its keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The 7-DOF car: masses, inertias, geometry, suspensions and their stops.
    pub vehicle: VehicleParams,
    /// The seat cushion and backrest between the car and the driver.
    pub seat: SeatParams,
    /// The tyres and their footprint.
    pub tyre: TyreParams,
    /// The seated driver's 11 segments and their links.
    pub human: HumanParams,
}

/// Where the (rigid) seat sits on the sprung mass (`[seat]` of `data/params.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeatParams {
    /// Longitudinal offset of the seat from the centre of mass, positive forward (m).
    pub g: f64,
    /// Lateral offset of the seat from the centre of mass, positive to the left (m).
    pub h: f64,
    /// Height of the seat pan above the centre of mass (m).
    pub(crate) h_s: f64,
    /// The backrest's measuring point forward (+) of the seat pan's (m).
    pub(crate) backrest_x: f64,
    /// The backrest's measuring point above (+) the seat pan's (m).
    pub(crate) backrest_z: f64,
    /// The floor under the feet forward (+) of the seat pan (m).
    pub(crate) feet_x: f64,
    /// The floor under the feet above the seat pan (m; below is −).
    pub(crate) feet_z: f64,
    /// Rigid on the body, or on a suspension.
    pub kind: SeatKind,
    /// The suspension seat's parameters (used when `kind` is [`SeatKind::Suspension`]).
    pub suspension: SuspensionSeat,
}

impl SeatParams {
    /// The suspension, when the seat has one.
    pub(crate) fn suspension(&self) -> Option<&SuspensionSeat> {
        (self.kind == SeatKind::Suspension).then_some(&self.suspension)
    }

    /// The suspension, when the seat has one with friction (whose linearisation depends on
    /// the road's amplitude).
    pub(crate) fn friction_suspension(&self) -> Option<&SuspensionSeat> {
        self.suspension().filter(|s| s.friction > 0.0)
    }
}

/// The tyre's contact with the road (the 3D footprint of paper Eqs (19)–(20); `[tyre]` of
/// `data/params.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreParams {
    /// Unloaded radius r0 (m); drops out of the dynamics (static offset only).
    pub(crate) radius: f64,
    /// Contact patch length 2m along the track (m).
    pub patch_length: f64,
    /// Contact patch width 2n across the track (m).
    pub(crate) patch_width: f64,
}

/// The seated driver: masses per segment, stiffness and damping per link (`[human.*]` of
/// `data/params.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HumanParams {
    /// Segment masses (kg), keyed by [`SEGMENTS`].
    pub(crate) mass: BTreeMap<String, f64>,
    /// Link stiffness (N/m), keyed by the names of [`HUMAN_LINKS`].
    pub(crate) stiffness: BTreeMap<String, f64>,
    /// Link damping (N·s/m), keyed by the names of [`HUMAN_LINKS`].
    pub(crate) damping: BTreeMap<String, f64>,
}

impl HumanParams {
    /// The mass of the segment named `segment` (kg).
    pub fn segment_mass(&self, segment: &str) -> f64 {
        self.mass[segment]
    }

    /// The stiffness of the link named `link` (N/m).
    pub fn link_stiffness(&self, link: &str) -> f64 {
        self.stiffness[link]
    }

    /// The damping of the link named `link` (N·s/m).
    pub fn link_damping(&self, link: &str) -> f64 {
        self.damping[link]
    }

    /// The driver's mass on the seat (kg).
    pub(crate) fn total_mass(&self) -> f64 {
        self.mass.values().sum()
    }
}

impl Default for Params {
    fn default() -> Self {
        Params::from_table(default_table(), "built-in parameters").expect("the shipped data/params.toml is valid")
    }
}

/// The units the shipped defaults' comments write, as they write them.
const PARAMETER_UNITS: [&str; 9] = ["m", "kg", "kg*m^2", "N/m", "N*s/m", "N", "s", "Hz", "m/s"];

/// The unit of the parameter at the dotted `path` as the shipped defaults' comments give it
/// (`N/m`, `kg*m^2` written `kg·m²`), the key's own or its section's; None for a unitless
/// parameter or an unknown path.
pub(crate) fn parameter_unit(path: &str) -> Option<String> {
    let (section, key) = path.rsplit_once('.')?;
    let mut in_section = false;
    let mut section_unit = None;
    let unit_of = |comment: &str| -> Option<String> {
        let word = comment.trim().split([',', ' ']).next()?.trim();
        PARAMETER_UNITS.contains(&word).then(|| word.replace("*m^2", "·m²").replace('*', "·"))
    };
    for line in DEFAULT_PARAMS_TOML.lines() {
        let line = line.trim();
        if let Some(header) = line.strip_prefix('[') {
            let (name, comment) = header.split_once(']').unwrap_or((header, ""));
            in_section = name == section;
            section_unit = comment.trim().strip_prefix('#').and_then(unit_of);
            continue;
        }
        if !in_section {
            continue;
        }
        let Some((name, rest)) = line.split_once('=') else { continue };
        if name.trim() == key {
            return rest.split_once('#').and_then(|(_, comment)| unit_of(comment)).or(section_unit);
        }
    }
    None
}

/// The default parameters as a TOML table (file order preserved).
pub fn default_table() -> toml::Table {
    DEFAULT_PARAMS_TOML.parse().expect("the shipped data/params.toml parses")
}

/// The defaults with `overrides` (a parameter table and what messages call it) merged in,
/// checked as a parameter file is.
pub(crate) fn merged_table(overrides: Option<(&toml::Table, &str)>) -> Result<toml::Table> {
    let mut base = default_table();
    if let Some((table, origin)) = overrides {
        merge_overrides(&mut base, table, "", origin)?;
        Params::from_table(base.clone(), origin)?;
    }
    Ok(base)
}

/// Parse a TOML document, naming the file and the line on error.
pub(crate) fn parse_toml(text: &str, origin: &str) -> Result<toml::Table> {
    text.parse::<toml::Table>().map_err(|e| Error::input(format!("{origin}: invalid TOML: {e}")))
}

/// Read and parse a TOML file.
pub(crate) fn read_toml(path: &Path) -> Result<toml::Table> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, "read", e))?;
    parse_toml(&text, &path.display().to_string())
}

impl Params {
    /// The defaults with `file`'s keys merged over them (or the defaults alone).
    pub(crate) fn load(file: Option<&Path>) -> Result<Params> {
        Ok(Self::load_table(file)?.0)
    }

    /// Like [`Params::load`], also returning the merged table (what `params --dump` prints).
    pub(crate) fn load_table(file: Option<&Path>) -> Result<(Params, toml::Table)> {
        let mut table = default_table();
        let origin = match file {
            Some(path) => {
                let overrides = read_toml(path)?;
                let origin = path.display().to_string();
                merge_overrides(&mut table, &overrides, "", &origin)?;
                origin
            }
            None => "built-in parameters".to_string(),
        };
        let params = Params::from_table(table.clone(), &origin)?;
        Ok((params, table))
    }

    /// Deserialize and validate a complete table.
    pub(crate) fn from_table(table: toml::Table, origin: &str) -> Result<Params> {
        let kind = table.get("seat").and_then(|s| s.get("kind"));
        if let Some(kind) = kind.filter(|k| !SeatKind::ALL.iter().any(|s| k.as_str() == Some(s.name()))) {
            return Err(Error::input(format!("{origin}: seat.kind = {kind}: expected \"rigid\" or \"suspension\"")));
        }
        let params: Params = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| Error::input(format!("{origin}: {}", e.message())))?;
        params.validate().map_err(|e| e.context(origin))?;
        Ok(params)
    }

    /// Refuse values that make the model meaningless, naming the key.
    pub(crate) fn validate(&self) -> Result<()> {
        let v = &self.vehicle;
        v.validate()?;
        for (key, value) in [
            ("tyre.radius", self.tyre.radius),
            ("tyre.patch_length", self.tyre.patch_length),
            ("tyre.patch_width", self.tyre.patch_width),
        ] {
            Rule::Positive.check(key, value)?;
        }
        let seat = &self.seat;
        for (key, value) in [
            ("seat.g", seat.g),
            ("seat.h", seat.h),
            ("seat.h_s", seat.h_s),
            ("seat.backrest_x", seat.backrest_x),
            ("seat.backrest_z", seat.backrest_z),
            ("seat.feet_x", seat.feet_x),
            ("seat.feet_z", seat.feet_z),
        ] {
            if !value.is_finite() {
                return Err(Error::input(format!("{key} = {value}: expected a finite number (m)")));
            }
        }
        seat.suspension.validate()?;
        if seat.kind == SeatKind::Suspension && seat.suspension.mass >= v.sprung_mass {
            return Err(Error::input(format!(
                "seat.suspension.mass = {}: the seat frame is part of vehicle.sprung_mass = {} and must be lighter",
                seat.suspension.mass, v.sprung_mass
            )));
        }
        if self.tyre.patch_width >= 2.0 * v.c.min(v.d) {
            return Err(Error::input(format!(
                "tyre.patch_width = {}: the two footprints of an axle overlap (half tracks c = {}, d = {})",
                self.tyre.patch_width, v.c, v.d
            )));
        }
        let h = &self.human;
        let link_names: Vec<&str> = HUMAN_LINKS.iter().map(|l| l.name).collect();
        check_names("human.mass", &h.mass, &SEGMENTS)?;
        check_names("human.stiffness", &h.stiffness, &link_names)?;
        check_names("human.damping", &h.damping, &link_names)?;
        for (name, &m) in &h.mass {
            Rule::Positive.check(&format!("human.mass.{name}"), m)?;
        }
        for (name, &k) in &h.stiffness {
            Rule::Positive.check(&format!("human.stiffness.{name}"), k)?;
        }
        for (name, &c) in &h.damping {
            Rule::NonNegative.check(&format!("human.damping.{name}"), c)?;
        }
        Ok(())
    }
}

fn check_names(section: &str, map: &BTreeMap<String, f64>, expected: &[&str]) -> Result<()> {
    if let Some(unknown) = map.keys().find(|k| !expected.contains(&k.as_str())) {
        return Err(Error::input(format!(
            "{section}.{unknown}: unknown key (expected one of {})",
            expected.join(", ")
        )));
    }
    if let Some(missing) = expected.iter().find(|k| !map.contains_key(**k)) {
        return Err(Error::input(format!("{section}.{missing}: missing required key")));
    }
    Ok(())
}

/// Merge `overrides` into `base` key by key. Every key must exist in `base` with the same
/// shape (table or value); integers are accepted where `base` holds a float.
pub fn merge_overrides(base: &mut toml::Table, overrides: &toml::Table, prefix: &str, origin: &str) -> Result<()> {
    for (key, value) in overrides {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        let Some(slot) = base.get_mut(key) else {
            let known: Vec<&str> = base.keys().map(String::as_str).collect();
            return Err(Error::input(format!(
                "{origin}: unknown key `{path}` (expected one of: {})",
                known.join(", ")
            )));
        };
        match (slot, value) {
            (toml::Value::Table(inner), toml::Value::Table(over)) => merge_overrides(inner, over, &path, origin)?,
            (toml::Value::Table(_), other) => {
                return Err(Error::input(format!("{origin}: `{path}` must be a table, found {}", other.type_str())))
            }
            (slot, new) => *slot = coerce_like(slot, new, &path, origin)?,
        }
    }
    Ok(())
}

/// Set one key by its dotted path (as a design factor does), with the same checks as a file.
pub(crate) fn set_path(base: &mut toml::Table, path: &str, value: f64, origin: &str) -> Result<()> {
    merge_overrides(base, &single_key_table(path, value), "", origin)
}

/// Every numeric leaf of `table` by dotted path, in file order, whose path `pattern` matches
/// (`*` any part of a key, `?` one character).
pub(crate) fn matching_leaves(table: &toml::Table, pattern: &str) -> Vec<(String, f64)> {
    fn walk(table: &toml::Table, prefix: &str, pattern: &WildMatch, out: &mut Vec<(String, f64)>) {
        for (key, value) in table {
            let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
            let number = match value {
                toml::Value::Table(inner) => {
                    walk(inner, &path, pattern, out);
                    continue;
                }
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                _ => continue,
            };
            if pattern.matches(&path) {
                out.push((path, number));
            }
        }
    }
    let mut out = Vec::new();
    walk(table, "", &WildMatch::new(pattern), &mut out);
    out
}

/// A table that holds `value` at the dotted `path` and nothing else.
pub(crate) fn single_key_table(path: &str, value: f64) -> toml::Table {
    let mut table = toml::Table::new();
    let mut parts: Vec<&str> = path.split('.').collect();
    let leaf = parts.pop().unwrap_or_default();
    let mut cursor = &mut table;
    for part in parts {
        cursor = cursor
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("just inserted a table");
    }
    cursor.insert(leaf.to_string(), toml::Value::Float(value));
    table
}

fn coerce_like(old: &toml::Value, new: &toml::Value, path: &str, origin: &str) -> Result<toml::Value> {
    match (old, new) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => Ok(toml::Value::Float(*i as f64)),
        (toml::Value::Float(_), toml::Value::Float(_)) => Ok(new.clone()),
        (old, new) if old.type_str() == new.type_str() => Ok(new.clone()),
        (old, new) => Err(Error::input(format!(
            "{origin}: `{path}` must be a {}, found {} ({new})",
            old.type_str(),
            new.type_str()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_override(text: &str) -> Result<Params> {
        let mut table = default_table();
        merge_overrides(&mut table, &parse_toml(text, "test.toml")?, "", "test.toml")?;
        Params::from_table(table, "test.toml")
    }

    /// Units read off the defaults' comments: a key's own, its section's, or none.
    #[test]
    fn parameters_have_the_units_of_their_comments() {
        assert_eq!(parameter_unit("vehicle.suspension_stiffness_front").as_deref(), Some("N/m"));
        assert_eq!(parameter_unit("vehicle.suspension_damping_rear").as_deref(), Some("N·s/m"));
        assert_eq!(parameter_unit("vehicle.pitch_inertia").as_deref(), Some("kg·m²"));
        assert_eq!(parameter_unit("seat.g").as_deref(), Some("m"));
        assert_eq!(parameter_unit("tyre.patch_length").as_deref(), Some("m"));
        assert_eq!(parameter_unit("human.stiffness.pelvis_seat").as_deref(), Some("N/m"));
        assert_eq!(parameter_unit("human.mass.head").as_deref(), Some("kg"));
        assert_eq!(parameter_unit("vehicle.damper_asymmetry_front"), None);
        assert_eq!(parameter_unit("vehicle.wings"), None);
    }

    #[test]
    fn defaults_load_and_validate() {
        let p = Params::default();
        assert_eq!(p.vehicle.sprung_mass, 1150.0);
        assert!((p.human.total_mass() - 56.4).abs() < 1e-9);
    }

    #[test]
    fn partial_override_changes_only_that_key() {
        let p = with_override("[vehicle]\nsprung_mass = 1200\n").unwrap();
        assert_eq!(p.vehicle.sprung_mass, 1200.0);
        assert_eq!(p.vehicle.pitch_inertia, Params::default().vehicle.pitch_inertia);
    }

    #[test]
    fn unknown_key_is_refused_with_its_path() {
        let err = with_override("[vehicle]\nsprung_mas = 1200\n").unwrap_err();
        assert!(err.message.contains("vehicle.sprung_mas"), "{}", err.message);
        let err = with_override("[human.mass]\nhand = 1\n").unwrap_err();
        assert!(err.message.contains("human.mass.hand"), "{}", err.message);
    }

    #[test]
    fn bad_values_are_refused_with_their_path() {
        for (text, key) in [
            ("[human.mass]\npelvis = -1\n", "human.mass.pelvis"),
            ("[human.stiffness]\npelvis_seat = 0\n", "human.stiffness.pelvis_seat"),
            ("[vehicle]\ntyre_stiffness = nan\n", "vehicle.tyre_stiffness"),
            ("[vehicle]\nsprung_mass = inf\n", "vehicle.sprung_mass"),
            ("[seat]\ng = \"forward\"\n", "seat.g"),
            ("vehicle = 3\n", "vehicle"),
        ] {
            let err = with_override(text).unwrap_err();
            assert_eq!(err.kind, crate::error::ErrorKind::Input);
            assert!(err.message.contains(key), "{text}: {}", err.message);
        }
    }

    #[test]
    fn set_path_reaches_nested_keys_and_refuses_unknown_ones() {
        let mut table = default_table();
        set_path(&mut table, "human.stiffness.pelvis_seat", 80000.0, "factor").unwrap();
        let p = Params::from_table(table.clone(), "t").unwrap();
        assert_eq!(p.human.link_stiffness("pelvis_seat"), 80000.0);
        let err = set_path(&mut table, "human.stiffness.pelvis_chair", 1.0, "factor").unwrap_err();
        assert!(err.message.contains("human.stiffness.pelvis_chair"));
    }
}
