//! Expansion of a scenario file into scenarios: the product of its lists, design points of
//! the factors (full factorial or Latin hypercube), each with a stable id; and shards.

use std::sync::Arc;

use serde::Serialize;

use super::doe::SobolRole;
use super::factor::Factor;
use super::file::{Scenarios, MAX_SCENARIOS};
use super::profile::SpeedProfile;
use super::shard::Shard;
use super::sweep_design::{sweep_design, with_sweep_seat};
use crate::error::{Error, Result};
use crate::model::modal::check_time_step;
use crate::model::nonlinear::{with_seat_stops_engaged, with_stops_engaged};
use crate::model::params::{matching_leaves, merged_table, read_toml, set_path};
use crate::model::plausibility;
use crate::model::statics::StaticEquilibrium;
use crate::model::{Nonlinearity, Params};
use crate::road::events::RoadEvents;
use crate::road::spectrum::validate_waviness;
use crate::road::Roughness;

/// How long a ride lasts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) enum Ride {
    /// A riding time (s).
    Duration(f64),
    /// A distance (m), ridden at the scenario's speed.
    Distance(f64),
}

impl Ride {
    pub(crate) fn kind(self) -> &'static str {
        match self {
            Ride::Duration(_) => "duration",
            Ride::Distance(_) => "distance",
        }
    }
}

/// One scenario: a ride of one road (class and seed, a measured profile, or a flat road) with
/// its discrete events, speed, length and design point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// Position in the expansion: stable for a given file.
    pub id: u32,
    pub roughness: Roughness,
    /// The constant speed, or a speed profile's mean (km/h).
    pub speed_kmh: f64,
    /// The speed profile driven, if any (a flat one drives as its constant speed).
    #[serde(serialize_with = "profile_name")]
    pub profile: Option<Arc<SpeedProfile>>,
    pub(crate) ride: Ride,
    pub seed: u64,
    /// Index into [`Expansion::design_points`].
    pub design_point: usize,
    /// Discrete events on the road, if any.
    #[serde(serialize_with = "events_label")]
    pub events: Option<Arc<RoadEvents>>,
}

/// `x` rounded to six decimals (1 µs, 1 µm): a derived length or time written as the decimal
/// the user's inputs give.
fn to_micro(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// Events are written by their label.
fn events_label<S: serde::Serializer>(e: &Option<Arc<RoadEvents>>, s: S) -> std::result::Result<S::Ok, S::Error> {
    match e {
        Some(e) => s.serialize_some(&e.label),
        None => s.serialize_none(),
    }
}

/// A profile is written by its name.
fn profile_name<S: serde::Serializer>(p: &Option<Arc<SpeedProfile>>, s: S) -> std::result::Result<S::Ok, S::Error> {
    match p {
        Some(p) => s.serialize_some(&p.name),
        None => s.serialize_none(),
    }
}

impl Scenario {
    /// The constant speed, or a speed profile's mean (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.speed_kmh / 3.6
    }

    /// The highest speed of the ride (m/s): its constant speed, or its profile's top.
    pub(crate) fn top_speed_m_s(&self) -> f64 {
        match self.varying_profile() {
            None => self.speed_m_s(),
            Some(p) => p.speed_kmh.iter().copied().fold(0.0, f64::max) / 3.6,
        }
    }

    /// The profile whose speed changes, if the scenario drives one.
    pub(crate) fn varying_profile(&self) -> Option<&SpeedProfile> {
        self.profile.as_deref().filter(|p| !p.is_flat())
    }

    /// Riding time (s): a duration ride's as written; a distance ride's derived from km/h
    /// (m·3.6/v, so 4 000 m at 120 km/h is 120 s, not 119.999…) and rounded to 1 µs.
    pub(crate) fn duration_s(&self) -> f64 {
        match (self.ride, self.varying_profile()) {
            (Ride::Duration(s), _) => s,
            (Ride::Distance(m), None) => to_micro(m * 3.6 / self.speed_kmh),
            (Ride::Distance(m), Some(p)) => to_micro(p.time_to_cover_s(m)),
        }
    }

    /// Distance ridden (m): a distance ride's as written; a duration ride's derived from km/h
    /// (t·v/3.6) and rounded to 1 µm.
    pub(crate) fn distance_m(&self) -> f64 {
        match (self.ride, self.varying_profile()) {
            (Ride::Duration(s), None) => to_micro(s * self.speed_kmh / 3.6),
            (Ride::Duration(s), Some(p)) => to_micro(p.distance_m(s)),
            (Ride::Distance(m), _) => m,
        }
    }

    /// The ride's mean speed (km/h).
    pub(crate) fn mean_speed_kmh(&self) -> f64 {
        match self.varying_profile() {
            None => self.speed_kmh,
            Some(_) => self.distance_m() / self.duration_s() * 3.6,
        }
    }

    /// A readable key that names the scenario's inputs.
    pub fn key(&self) -> String {
        let events = self.events.as_ref().map_or(String::new(), |e| format!(" events={}", e.label));
        format!("{} point={}{events}", self.ride_text(), self.design_point)
    }

    /// The key's road, speed, length and seed: the ride whatever its design point and events.
    pub(crate) fn ride_text(&self) -> String {
        let ride = match self.ride {
            Ride::Duration(s) => format!("duration_s={s}"),
            Ride::Distance(m) => format!("distance_m={m}"),
        };
        let speed = match &self.profile {
            Some(p) => format!("profile={}", p.name),
            None => format!("speed_kmh={}", self.speed_kmh),
        };
        format!("class={} {speed} {ride} seed={}", self.roughness, self.seed)
    }
}

/// One combination of design-factor values and the parameters it gives.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPoint {
    /// Factor values in [`Expansion::factor_paths`] order (a scale factor's value is the
    /// scale).
    pub(crate) values: Vec<f64>,
    /// Its place in a `sobol` design.
    pub(crate) sobol: Option<SobolRole>,
    pub params: Params,
    /// ISO 8608 waviness of the point's roads: the factor [`WAVINESS_FACTOR`], or `[road]`'s.
    pub waviness: f64,
    /// The forces beyond the linear model its time paths include (its sweep's).
    pub(crate) nonlinearity: Nonlinearity,
    /// Its static equilibrium (checked plausible).
    pub(crate) statics: StaticEquilibrium,
}

/// The design factor that varies the roads' waviness instead of a parameter.
pub(crate) const WAVINESS_FACTOR: &str = "road.waviness";

/// All scenarios of a file.
#[derive(Debug, Clone)]
pub struct Expansion {
    pub scenarios: Vec<Scenario>,
    pub design_points: Vec<DesignPoint>,
    pub(crate) factor_paths: Vec<String>,
    /// The merged base parameter table (before factors).
    pub(crate) base_params: toml::Table,
}

impl Expansion {
    /// Expand `file`. `params_override` (the `--params` flag) replaces the file's `params`.
    pub(crate) fn new(file: &Scenarios, params_override: Option<&std::path::Path>) -> Result<Self> {
        let path = params_override.map(|p| p.to_path_buf()).or_else(|| file.params_path.clone());
        let overrides = match &path {
            Some(p) => Some((read_toml(p)?, p.display().to_string())),
            None => None,
        };
        Self::over(file, overrides.as_ref().map(|(t, origin)| (t, origin.as_str())))
    }

    /// Expand `file` over the defaults with `overrides` (a parameter table and what messages
    /// call it), checked as a parameter file is.
    pub(crate) fn over(file: &Scenarios, overrides: Option<(&toml::Table, &str)>) -> Result<Self> {
        let base = merged_table(overrides)?;
        let source = overrides.map(|(_, origin)| format!("the parameters of {origin}"));
        Self::from_base(file, base, source.as_deref())
    }

    /// Expand `file` over the merged parameter table `base` (checked by the caller);
    /// `source` names where `base` came from in errors ("the parameters of FILE").
    pub(crate) fn from_base(file: &Scenarios, base: toml::Table, source: Option<&str>) -> Result<Self> {
        let factor_paths: Vec<String> = file.factors.iter().map(|f| f.name.clone()).collect();
        let at_source = source.map_or(String::new(), |s| format!(" with {s}"));
        let keys = factor_keys(file, &base, &at_source)?;
        let mut design_points: Vec<DesignPoint> = Vec::new();
        let mut sweep_of_point = Vec::new();
        let mut scenarios = Vec::new();
        for (sweep_index, sweep) in file.sweeps.iter().enumerate() {
            let first_point = design_points.len();
            let at_sweep = format!("{}: sweep {}", file.origin, sweep_index + 1);
            let sweep_base = with_sweep_seat(&base, sweep, &at_sweep)?;
            let rigid = Params::from_table(sweep_base.clone(), &at_sweep)?.seat.suspension().is_none();
            let applies: Vec<bool> = keys.iter().map(|k| !(rigid && k.seat_only())).collect();
            for (values, sobol) in sweep_design(&file.factors, &applies, sweep, &at_sweep)? {
                let design =
                    PointDesign { file, base: &sweep_base, keys: &keys, paths: &factor_paths, at_source: &at_source };
                let index = design_points.len();
                design_points.push(design.point(index, values, sobol, sweep.nonlinearity(&file.file.solver))?);
                sweep_of_point.push(sweep_index);
            }
            let dimensions = SweepDimensions::of(file, sweep_index)?;
            let count = dimensions.count() * (design_points.len() - first_point);
            if scenarios.len() + count > MAX_SCENARIOS {
                return Err(Error::input(format!(
                    "{}: the sweep expands to {} scenarios, more than {MAX_SCENARIOS}",
                    file.origin,
                    scenarios.len() + count
                )));
            }
            dimensions.push_product(first_point..design_points.len(), &file.road_events[sweep_index], &mut scenarios);
        }
        if file.sweeps.len() > 1 {
            refuse_repeated_rides(file, &scenarios, &design_points, &sweep_of_point)?;
        }
        Ok(Expansion { scenarios, design_points, factor_paths, base_params: base })
    }

    /// The scenarios of shard `shard`.
    pub(crate) fn shard(&self, shard: Shard) -> Vec<&Scenario> {
        self.scenarios.iter().filter(|s| shard.contains(s.id)).collect()
    }
}

/// Each factor's keys, resolved on `base`, its reach checked, and no key set by two factors.
fn factor_keys(file: &Scenarios, base: &toml::Table, at_source: &str) -> Result<Vec<FactorKeys>> {
    let at_factor = |f: &Factor| format!("{}: factors.\"{}\"", file.origin, f.name);
    let keys = file.factors.iter().map(|f| FactorKeys::resolve(f, base, &at_factor(f))).collect::<Result<Vec<_>>>()?;
    for (factor, keys) in file.factors.iter().zip(&keys) {
        check_reach(factor, keys, base, &at_factor(factor), at_source)?;
    }
    let mut setter: Vec<(&str, &str)> = Vec::new();
    for (factor, keys) in file.factors.iter().zip(&keys) {
        for path in keys.path.iter().chain(keys.scaled.iter().map(|(p, _)| p)) {
            if let Some((_, first)) = setter.iter().find(|(p, _)| p == path) {
                return Err(Error::input(format!(
                    "{}: factors.\"{first}\" and factors.\"{}\" both set `{path}`: the second would overwrite the \
                     first at every design point (keep one, or narrow a pattern)",
                    file.origin, factor.name
                )));
            }
            setter.push((path, &factor.name));
        }
    }
    Ok(keys)
}

/// What turns a design point's factor values into its parameters, each refusal naming the point.
struct PointDesign<'a> {
    file: &'a Scenarios,
    base: &'a toml::Table,
    keys: &'a [FactorKeys],
    paths: &'a [String],
    at_source: &'a str,
}

impl PointDesign<'_> {
    fn point(
        &self,
        index: usize,
        values: Vec<f64>,
        sobol: Option<SobolRole>,
        nonlinearity: Nonlinearity,
    ) -> Result<DesignPoint> {
        let (file, at_source) = (self.file, self.at_source);
        let params = design_params(self.base, self.keys, &values, &file.origin, self.paths)?;
        let statics = StaticEquilibrium::of(&params);
        plausibility::check(&params, &statics).map_err(|why| {
            Error::input(format!(
                "{}: design point {index} ({}{at_source}) is not a car that can exist: {why}",
                file.origin,
                describe(self.paths, &values)
            ))
        })?;
        let engaged = nonlinearity.bump_stops.then(|| with_stops_engaged(&params));
        let seat_engaged = with_seat_stops_engaged(&params);
        let checks = [
            Some((&params, "")),
            engaged.as_ref().map(|p| (p, " with the bump stops engaged")),
            seat_engaged.as_ref().map(|p| (p, " with the seat's end stops engaged")),
        ];
        for (checked, what) in checks.into_iter().flatten() {
            check_time_step(&crate::model::LinearModel::full(checked), file.file.solver.dt_s).map_err(|e| {
                Error::input(format!(
                    "{}: solver.{}{what} (design point {}{at_source})",
                    file.origin,
                    e.message,
                    describe(self.paths, &values)
                ))
            })?;
        }
        let waviness = match self.paths.iter().position(|p| p == WAVINESS_FACTOR) {
            Some(i) => {
                validate_waviness(values[i], &format!("{}: factors.\"{WAVINESS_FACTOR}\"", file.origin))?;
                values[i]
            }
            None => file.file.road.waviness,
        };
        Ok(DesignPoint { values, sobol, params, waviness, nonlinearity, statics })
    }
}

/// The lists of one sweep whose product, with its design points, are its scenarios.
struct SweepDimensions {
    roads: Vec<Roughness>,
    /// One speed dimension: the constant speeds, then the profiles.
    speeds: Vec<(f64, Option<Arc<SpeedProfile>>)>,
    rides: Vec<Ride>,
    seeds: Vec<u64>,
}

impl SweepDimensions {
    fn of(file: &Scenarios, sweep_index: usize) -> Result<Self> {
        let sweep = &file.sweeps[sweep_index];
        // A measured profile or a flat road is the sweep's one road; its rides have seed 0.
        let (roads, seeds): (Vec<Roughness>, Vec<u64>) = match &file.profile_path {
            Some(path) => {
                let stem = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into());
                (vec![Roughness::Measured(stem)], vec![0])
            }
            None if file.file.road.flat => (vec![Roughness::Flat], vec![0]),
            None => (
                sweep.classes.iter().map(|c| c.parse().map(Roughness::Class)).collect::<Result<_>>()?,
                sweep.seeds.clone(),
            ),
        };
        let mut speeds: Vec<(f64, Option<Arc<SpeedProfile>>)> = match &sweep.speeds_kmh {
            Some(levels) => levels.values("speeds_kmh")?.into_iter().map(|v| (v, None)).collect(),
            None => Vec::new(),
        };
        for p in &file.speed_profiles[sweep_index] {
            let speed = if p.is_flat() { p.speed_kmh[0] } else { p.mean_speed_kmh() };
            speeds.push((speed, Some(p.clone())));
        }
        let mut rides = Vec::new();
        if let Some(d) = &sweep.durations_s {
            rides.extend(d.values("durations_s")?.into_iter().map(Ride::Duration));
        }
        if let Some(d) = &sweep.distances_m {
            rides.extend(d.values("distances_m")?.into_iter().map(Ride::Distance));
        }
        Ok(SweepDimensions { roads, speeds, rides, seeds })
    }

    /// Scenarios per design point.
    fn count(&self) -> usize {
        self.roads.len() * self.speeds.len() * self.rides.len() * self.seeds.len()
    }

    fn push_product(&self, points: std::ops::Range<usize>, events: &Option<Arc<RoadEvents>>, out: &mut Vec<Scenario>) {
        for roughness in &self.roads {
            for (speed_kmh, profile) in &self.speeds {
                for &ride in &self.rides {
                    for design_point in points.clone() {
                        for &seed in &self.seeds {
                            out.push(Scenario {
                                id: out.len() as u32,
                                roughness: roughness.clone(),
                                speed_kmh: *speed_kmh,
                                profile: profile.clone(),
                                ride,
                                seed,
                                design_point,
                                events: events.clone(),
                            });
                        }
                    }
                }
            }
        }
    }
}

/// Refuse two sweeps that both hold a ride with the same inputs (road, speed, length, seed,
/// factor values, nonlinearity, seat kind): the dataset would hold it twice and weight every statistic by it.
fn refuse_repeated_rides(
    file: &Scenarios,
    scenarios: &[Scenario],
    points: &[DesignPoint],
    sweep_of_point: &[usize],
) -> Result<()> {
    use std::collections::hash_map::{DefaultHasher, Entry, HashMap};
    use std::hash::{Hash, Hasher};
    let inputs = |s: &Scenario| {
        let point = &points[s.design_point];
        let values: Vec<u64> = point.values.iter().map(|v| v.to_bits()).collect();
        let ride = s.ride_text();
        let events = s.events.as_ref().map_or(String::new(), |e| e.label.clone());
        (ride, events, values, point.nonlinearity, point.params.seat.kind)
    };
    let mut first: HashMap<u64, usize> = HashMap::with_capacity(scenarios.len());
    for (k, s) in scenarios.iter().enumerate() {
        let key = inputs(s);
        let mut hasher = DefaultHasher::new();
        key.hash(&mut hasher);
        match first.entry(hasher.finish()) {
            Entry::Vacant(e) => {
                e.insert(k);
            }
            Entry::Occupied(e) => {
                let earlier = &scenarios[*e.get()];
                if inputs(earlier) == key && sweep_of_point[earlier.design_point] != sweep_of_point[s.design_point] {
                    let paths: Vec<String> = file.factors.iter().map(|f| f.name.clone()).collect();
                    let point = describe(&paths, &points[s.design_point].values);
                    return Err(Error::input(format!(
                        "{}: sweep[{}] repeats the ride {} ({point}) of sweep[{}]: leave it out of one of them (the \
                         dataset would hold it twice and weight every statistic by it)",
                        file.origin, sweep_of_point[s.design_point], key.0, sweep_of_point[earlier.design_point]
                    )));
                }
            }
        }
    }
    Ok(())
}

fn describe(paths: &[String], values: &[f64]) -> String {
    let set: Vec<String> =
        paths.iter().zip(values).filter(|(_, v)| !v.is_nan()).map(|(p, v)| format!("{p} = {v}")).collect();
    match set.is_empty() {
        true => "base parameters".into(),
        false => set.join(", "),
    }
}

/// The parameter keys a factor sets: its path, or under `scale` every key its pattern matches
/// with its base value; none for [`WAVINESS_FACTOR`].
struct FactorKeys {
    path: Option<String>,
    scaled: Vec<(String, f64)>,
}

impl FactorKeys {
    fn resolve(factor: &Factor, base: &toml::Table, at: &str) -> Result<Self> {
        if factor.name == WAVINESS_FACTOR {
            if factor.scale {
                return Err(Error::input(format!("{at}: the waviness takes values, not a scale")));
            }
            return Ok(FactorKeys { path: None, scaled: Vec::new() });
        }
        if !factor.scale {
            if matching_leaves(base, &factor.name).is_empty() {
                // The parameters' own refusal lists the keys that exist.
                let mut table = base.clone();
                let why = set_path(&mut table, &factor.name, 1.0, at)
                    .and_then(|_| Params::from_table(table, at).map(|_| ()))
                    .err()
                    .map_or_else(String::new, |e| format!(" ({})", e.message.trim_start_matches(&format!("{at}: "))));
                return Err(Error::input(format!("{at}: unknown parameter `{}`{why}", factor.name)));
            }
            return Ok(FactorKeys { path: Some(factor.name.clone()), scaled: Vec::new() });
        }
        let scaled = matching_leaves(base, &factor.name);
        if scaled.is_empty() {
            return Err(Error::input(format!(
                "{at}: no parameter has this path (see `ridesweep params --dump`; `*` matches any part of a key)"
            )));
        }
        Ok(FactorKeys { path: None, scaled })
    }

    /// Whether the factor sets only a suspension seat's keys (which a rigid seat leaves unused).
    fn seat_only(&self) -> bool {
        let mut keys = self.path.iter().chain(self.scaled.iter().map(|(p, _)| p)).peekable();
        keys.peek().is_some() && keys.all(|p| p.starts_with("seat.suspension."))
    }

    /// Set the factor's keys in `table` for the factor value `value`.
    fn apply(&self, table: &mut toml::Table, value: f64, at: &str) -> Result<()> {
        if let Some(path) = &self.path {
            set_path(table, path, value, at)?;
        }
        for (path, base) in &self.scaled {
            set_path(table, path, base * value, at)?;
        }
        Ok(())
    }
}

/// Parameters of one design point, checked like a parameter file.
fn design_params(
    base: &toml::Table,
    keys: &[FactorKeys],
    values: &[f64],
    origin: &str,
    paths: &[String],
) -> Result<Params> {
    let mut table = base.clone();
    let at = format!("{origin}: factors");
    for (k, value) in keys.iter().zip(values).filter(|(_, v)| !v.is_nan()) {
        k.apply(&mut table, *value, &at)?;
    }
    Params::from_table(table, &format!("{origin}: design point {}", describe(paths, values)))
}

/// Refuse a factor whose distribution reaches values its parameter refuses (the others at
/// their base values): a bounded one at its ends; an unbounded one where more than
/// [`NEGLIGIBLE_TAIL`](super::factor::NEGLIGIBLE_TAIL) of it lies beyond, naming the probability of the refused part.
fn check_reach(factor: &Factor, keys: &FactorKeys, base: &toml::Table, at: &str, source: &str) -> Result<()> {
    let refusal = |value: f64| -> Option<String> {
        let result = match factor.name.as_str() {
            WAVINESS_FACTOR => validate_waviness(value, at).map(|_| ()),
            _ => {
                let mut table = base.clone();
                keys.apply(&mut table, value, at).and_then(|_| Params::from_table(table, at).map(|_| ()))
            }
        };
        result.err().map(|e| e.message.strip_prefix(&format!("{at}: ")).unwrap_or(&e.message).to_string())
    };
    let dist = factor.distribution;
    let (lo, hi) = dist.reach();
    let median = dist.quantile(0.5);
    for end in [lo, hi] {
        let Some(why) = refusal(end) else { continue };
        if dist.is_bounded() || refusal(median).is_some() {
            return Err(Error::input(format!(
                "{at}: its {} reaches {end}, which the parameter refuses{source} ({why})",
                dist.describe()
            )));
        }
        // The valid values form an interval around the median: bisect for its edge.
        let (mut bad, mut good) = (end, median);
        for _ in 0..100 {
            let mid = 0.5 * (bad + good);
            match refusal(mid) {
                Some(_) => bad = mid,
                None => good = mid,
            }
        }
        let probability = if end < median { dist.cdf(bad) } else { 1.0 - dist.cdf(bad) };
        // The edge to a millionth of the distribution's reach.
        let digits = (-((hi - lo) * 1e-6).log10().floor()).max(0.0) as usize;
        let edge = format!("{good:.digits$}");
        let edge = if edge.contains('.') { edge.trim_end_matches('0').trim_end_matches('.') } else { &edge };
        return Err(Error::input(format!(
            "{at}: a {} goes {} {edge}, which the parameter refuses, with probability {probability:.2e}{source}: \
             truncate it (dist = \"truncnormal\" with min and max) or narrow it ({why})",
            dist.describe(),
            if end < median { "below" } else { "above" },
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn parse(text: &str) -> Result<Scenarios> {
        Scenarios::parse(text, "test.toml", Path::new("."))
    }

    const BASE: &str = "[sweep]\nclasses = [\"A\", \"C\"]\nspeeds_kmh = { from = 40, to = 120, step = 40 }\n\
                        durations_s = [60]\ndistances_m = [1000]\nseeds = [1, 2]\n";

    #[test]
    fn the_product_of_the_lists_gets_stable_ids() {
        let e = Expansion::new(&parse(BASE).unwrap(), None).unwrap();
        assert_eq!(e.scenarios.len(), 2 * 3 * 2 * 2);
        assert!(e.scenarios.iter().enumerate().all(|(i, s)| s.id as usize == i));
        let again = Expansion::new(&parse(BASE).unwrap(), None).unwrap();
        assert_eq!(e.scenarios, again.scenarios);
        assert_eq!(e.scenarios[0].speed_kmh, 40.0);
        assert_eq!(e.scenarios.last().unwrap().speed_kmh, 120.0);
    }

    #[test]
    fn shards_partition_the_scenarios() {
        let e = Expansion::new(&parse(BASE).unwrap(), None).unwrap();
        let mut seen: Vec<u32> = (0..3).flat_map(|i| e.shard(Shard { index: i, count: 3 })).map(|s| s.id).collect();
        seen.sort();
        assert_eq!(seen, (0..e.scenarios.len() as u32).collect::<Vec<_>>());
        assert!("3/3".parse::<Shard>().is_err());
        assert!("1/0".parse::<Shard>().is_err());
        assert_eq!("1/4".parse::<Shard>().unwrap(), Shard { index: 1, count: 4 });
    }

    #[test]
    fn bad_files_name_the_key() {
        for (text, key) in [
            ("[sweep]\nclasses = [\"Q\"]\nspeeds_kmh = [40]\ndurations_s = [60]\nseeds = [1]\n", "classes[0]"),
            ("[sweep]\nclasses = [\"A\"]\nspeeds_kmh = [-4]\ndurations_s = [60]\nseeds = [1]\n", "speeds_kmh[0]"),
            ("[sweep]\nclasses = [\"A\"]\nspeeds_kmh = []\ndurations_s = [60]\nseeds = [1]\n", "speeds_kmh"),
            ("[sweep]\nclasses = [\"A\"]\nspeeds_kmh = [40]\nseeds = [1]\n", "durations_s"),
            ("[sweep]\nclasses = [\"A\"]\nspeeds_kmh = [40]\ndurations_s = [60]\nseeds = [1]\nspeed = 3\n", "speed"),
            (&format!("{BASE}[solver]\ndt_s = 0.01\n"), "solver.dt_s"),
            (&format!("{BASE}[solver]\ncontact = \"wheel\"\n"), "contact"),
            (&format!("{BASE}[solver]\ntyre_contact = \"sticky\"\n"), "tyre_contact"),
            (&format!("{BASE}[output]\ncheckpoint_s = nan\n"), "checkpoint_s"),
        ] {
            let err = parse(text).unwrap_err();
            assert_eq!(err.kind, crate::error::ErrorKind::Input);
            assert!(err.message.contains(key), "{key}: {}", err.message);
            assert!(err.message.contains("test.toml"), "{}", err.message);
        }
    }

    /// A stop so stiff that Δt = 1 ms is unstable once the wheel is in it: refused with the
    /// stops on, accepted with them off (the linear model alone is stable).
    #[test]
    fn a_time_step_too_coarse_for_the_stops_is_refused() {
        let stiff = format!("{BASE}[factors]\n\"vehicle.jounce_stop_rate_rear\" = [2e8]\n");
        let err = Expansion::new(&parse(&stiff).unwrap(), None).unwrap_err();
        assert!(err.message.contains("with the bump stops engaged"), "{}", err.message);
        assert!(err.message.contains("dt_s must be below"), "{}", err.message);
        let off = format!("{stiff}[solver]\nbump_stops = false\n");
        let e = Expansion::new(&parse(&off).unwrap(), None).unwrap();
        assert!(!e.design_points[0].nonlinearity.bump_stops);
    }

    #[test]
    fn factors_expand_full_and_lhs_and_refuse_bad_points() {
        let full = format!(
            "{BASE}[factors]\n\"vehicle.suspension_stiffness_front\" = [25000, 35000]\n\"seat.g\" = [-0.2, 0.0, 0.2]\n"
        );
        let e = Expansion::new(&parse(&full).unwrap(), None).unwrap();
        assert_eq!(e.design_points.len(), 6);
        assert_eq!(e.scenarios.len(), 24 * 6);
        assert_eq!(e.design_points[5].params.seat.g, 0.2);

        let lhs = "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [80]\ndurations_s = [60]\nseeds = [1]\ndesign = \"lhs\"\n\
                   samples = 50\ndesign_seed = 3\n[factors]\n\"vehicle.tyre_stiffness\" = [150000, 210000]\n\
                   \"human.stiffness.pelvis_seat\" = { from = 60000, to = 120000, step = 60000 }\n";
        let e = Expansion::new(&parse(lhs).unwrap(), None).unwrap();
        assert_eq!(e.scenarios.len(), 50);
        // One point per stratum in every factor.
        let mut strata: Vec<usize> =
            e.design_points.iter().map(|p| ((p.values[0] - 150000.0) / 60000.0 * 50.0) as usize).collect();
        strata.sort();
        assert_eq!(strata, (0..50).collect::<Vec<_>>());

        let unknown = format!("{BASE}[factors]\n\"vehicle.wings\" = [1, 2]\n");
        let err = Expansion::new(&parse(&unknown).unwrap(), None).unwrap_err();
        assert!(err.message.contains("vehicle.wings"), "{}", err.message);
        let negative = format!("{BASE}[factors]\n\"vehicle.tyre_stiffness\" = [-1, 2]\n");
        let err = Expansion::new(&parse(&negative).unwrap(), None).unwrap_err();
        assert!(err.message.contains("vehicle.tyre_stiffness"), "{}", err.message);
        let unstable = format!("{BASE}[factors]\n\"human.mass.neck\" = [0.01]\n");
        let err = Expansion::new(&parse(&unstable).unwrap(), None).unwrap_err();
        assert!(err.message.contains("highest natural frequency"), "{}", err.message);
    }
}

#[cfg(test)]
mod design_tests {
    use super::*;
    use crate::model::params::default_table;
    use crate::scenario::doe::{saltelli, SobolMatrix};
    use std::path::Path;

    fn expand(text: &str) -> Result<Expansion> {
        Expansion::new(&Scenarios::parse(text, "test.toml", Path::new("."))?, None)
    }

    const SWEEP: &str = "[sweep]\nclasses = [\"C\"]\nspeeds_kmh = [80]\ndurations_s = [60]\nseeds = [1]\n";

    /// The first 2^m rows of every dimension put one point in each of 2^m strata (the
    /// balance that makes N a power of two), and the seed changes the points.
    #[test]
    fn the_scrambled_sequence_is_balanced() {
        for seed in [0, 7] {
            let rows = saltelli(3, 1024, seed, false);
            let a: Vec<&Vec<f64>> = rows.iter().filter(|(_, r)| r.matrix == SobolMatrix::A).map(|(u, _)| u).collect();
            let b: Vec<&Vec<f64>> = rows.iter().filter(|(_, r)| r.matrix == SobolMatrix::B).map(|(u, _)| u).collect();
            for d in 0..3 {
                for points in [&a, &b] {
                    let mut strata: Vec<usize> = points.iter().map(|u| (u[d] * 1024.0) as usize).collect();
                    strata.sort();
                    assert_eq!(strata, (0..1024).collect::<Vec<_>>(), "seed {seed}, dimension {d}");
                }
            }
        }
        assert_ne!(saltelli(2, 4, 0, false), saltelli(2, 4, 1, false));
    }

    #[test]
    fn a_sobol_design_has_the_saltelli_rows() {
        let text = format!(
            "{SWEEP}design = \"sobol\"\nsamples = 8\ndesign_seed = 3\n[factors]\n\
             \"vehicle.tyre_stiffness\" = [150000, 210000]\n\"seat.g\" = {{ dist = \"normal\", mean = -0.2, sd = 0.05 }}\n\
             \"human.mass.*\" = {{ scale = {{ dist = \"normal\", mean = 1, sd = 0.1 }} }}\n"
        );
        let e = expand(&text).unwrap();
        assert_eq!(e.design_points.len(), 8 * (3 + 2));
        let p = &e.design_points;
        // Row 0 is A_0, rows 1..=3 are A_B^i, row 4 is B_0: A_B^i takes B's column i.
        assert_eq!(p[0].sobol, Some(SobolRole { sample: 0, matrix: SobolMatrix::A }));
        assert_eq!(p[4].sobol, Some(SobolRole { sample: 0, matrix: SobolMatrix::B }));
        for i in 0..3 {
            for (k, v) in p[1 + i].values.iter().enumerate() {
                assert_eq!(*v, if k == i { p[4].values[k] } else { p[0].values[k] });
            }
        }
        // The scale multiplies every mass of the driver.
        let base = Params::from_table(default_table(), "defaults").unwrap();
        let scale = p[0].values[2];
        assert!((p[0].params.human.mass["head"] - scale * base.human.mass["head"]).abs() < 1e-9);
        assert!((p[0].params.human.mass["torso"] - scale * base.human.mass["torso"]).abs() < 1e-9);
        let second = text.replace("design_seed = 3", "design_seed = 3\nsecond_order = true");
        assert_eq!(expand(&second).unwrap().design_points.len(), 8 * (2 * 3 + 2));
    }

    /// A normal factor's points carry its mean and sd; a truncated one stays in its range.
    #[test]
    fn sampled_distributions_have_their_moments() {
        let text = format!(
            "{SWEEP}design = \"lhs\"\nsamples = 4000\ndesign_seed = 1\n[factors]\n\
             \"vehicle.tyre_stiffness\" = {{ dist = \"normal\", mean = 180000, sd = 12000 }}\n\
             \"seat.g\" = {{ dist = \"truncnormal\", mean = 0.0, sd = 0.3, min = -0.3, max = 0.1 }}\n\
             \"vehicle.tyre_damping\" = {{ dist = \"lognormal\", median = 150, gsd = 1.3 }}\n"
        );
        let e = expand(&text).unwrap();
        let column = |i: usize| e.design_points.iter().map(|p| p.values[i]).collect::<Vec<f64>>();
        let (k, g, c) = (column(0), column(1), column(2));
        let mean = k.iter().sum::<f64>() / k.len() as f64;
        let sd = (k.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k.len() - 1) as f64).sqrt();
        // Stratified: far inside the iid spread (sd/√n = 190 N/m).
        assert!((mean - 180000.0).abs() < 60.0, "{mean}");
        assert!((sd / 12000.0 - 1.0).abs() < 0.01, "{sd}");
        assert!(g.iter().all(|v| (-0.3..=0.1).contains(v)));
        assert!(g.iter().any(|v| *v < -0.29) && g.iter().any(|v| *v > 0.09));
        let mut logs: Vec<f64> = c.iter().map(|v| v.ln()).collect();
        logs.sort_by(f64::total_cmp);
        assert!((logs[2000].exp() / 150.0 - 1.0).abs() < 0.005, "median {}", logs[2000].exp());
        let full = text.replace("design = \"lhs\"\nsamples = 4000\ndesign_seed = 1\n", "");
        let err = expand(&full).unwrap_err();
        assert!(err.message.contains("a distribution needs design"), "{}", err.message);
    }

    #[test]
    fn bad_designs_are_refused_with_the_key() {
        let factor = "[factors]\n\"vehicle.tyre_stiffness\" = [150000, 210000]\n";
        for (design, key) in [
            ("design = \"sobol\"\nsamples = 1000\n", "512 or 1024"),
            ("design = \"sobol\"\nsamples = 3\n", "2 or 4"),
            ("design = \"sobol\"\n", "samples = absent"),
            ("design = \"lhs\"\nsamples = 10\nsecond_order = true\n", "second_order"),
            ("second_order = true\n", "second_order"),
        ] {
            let err = expand(&format!("{SWEEP}{design}{factor}")).unwrap_err();
            assert!(err.message.contains(key), "{design}: {}", err.message);
            assert!(err.message.contains("test.toml"), "{}", err.message);
        }
        // A stiffness that a normal takes below zero with probability Φ(−3) = 1.35e-3.
        let negative = format!(
            "{SWEEP}design = \"lhs\"\nsamples = 4\n[factors]\n\"vehicle.tyre_stiffness\" = {{ dist = \"normal\", mean = 210000, sd = 70000 }}\n"
        );
        let err = expand(&negative).unwrap_err();
        eprintln!("{}", err.message);
        assert!(err.message.contains("factors.\"vehicle.tyre_stiffness\""), "{}", err.message);
        assert!(err.message.contains("probability 1.35e-3"), "{}", err.message);
        assert!(err.message.contains("truncnormal"), "{}", err.message);
        // Truncated, it runs.
        let truncated = negative
            .replace("\"normal\"", "\"truncnormal\"")
            .replace("sd = 70000 }", "sd = 70000, min = 150000, max = 300000 }");
        expand(&truncated).unwrap();
        // A scale pattern that matches no key.
        let nothing =
            format!("{SWEEP}design = \"lhs\"\nsamples = 4\n[factors]\n\"human.wings.*\" = {{ scale = [0.9, 1.1] }}\n");
        assert!(expand(&nothing).unwrap_err().message.contains("no parameter has this path"));
    }
}
