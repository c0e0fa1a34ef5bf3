//! The printed summary of an analysis: the findings first, then the factor ranking and the
//! partial correlations.

use std::fmt::Write as _;

use super::analyze::*;
use super::stats::PartialCorrelation;
use crate::metrics::sickness::ANNEX_D_EXPOSURE_S;
use crate::output::columns as column;
use crate::output::schema::factor_column;
use crate::output::text::{maybe, number, table as text_table};

/// Hours as printed: minutes below one hour; beyond a day, never within one.
fn hours_text(h: f64) -> String {
    match h {
        h if !h.is_finite() => "-".to_string(),
        h if h < 1.0 => format!("{:.0} min", h * 60.0),
        h if h <= 24.0 => format!("{h:.1} h"),
        _ => "never in a day".to_string(),
    }
}

/// Riding times beyond this are printed as "> 7 d": a √t law extrapolated past a week says
/// only that the level is out of reach (s).
pub(crate) const LONGEST_PRINTED_RIDE_S: f64 = 7.0 * 86_400.0;

/// A riding time as printed: minutes below two hours, hours below two days, then days up to
/// a week and "> 7 d" beyond; a star marks an extrapolation beyond `max_s`, a dagger a time
/// outside the exposures ISO 2631-1 Annex D's K_m rests on.
pub(crate) fn riding_time_text(t_s: Option<f64>, max_s: f64) -> String {
    let Some(t) = t_s else { return "never".into() };
    let mut text = match t / 3600.0 {
        h if h < 2.0 => format!("{:.0} min", t / 60.0),
        h if h < 48.0 => format!("{} h", number(h, 3)),
        _ if t > LONGEST_PRINTED_RIDE_S => "> 7 d".to_string(),
        h => format!("{} d", number(h / 24.0, 3)),
    };
    if t > max_s * (1.0 + 1e-9) {
        text.push('*');
    }
    let (shortest, longest) = ANNEX_D_EXPOSURE_S;
    if !(shortest..=longest).contains(&t) {
        text.push('†');
    }
    text
}

/// The mark of [`riding_time_text`]'s dagger, as the tables explain it.
pub(crate) const ANNEX_D_MARK: &str = "† outside the 20 min to 6 h of exposures ISO 2631-1 Annex D's K_m rests on, \
                                 an extrapolation of the relation itself";

/// A p-value as printed: below the smallest positive double it is shown as a bound, never as 0.
fn p_text(p: f64) -> String {
    if p < f64::MIN_POSITIVE {
        format!("< {:.1e}", f64::MIN_POSITIVE)
    } else {
        number(p, 3)
    }
}

impl Analysis {
    /// The printed summary: the findings first (critical speeds, MSI against riding time,
    /// exposure, road holding), the factor ranking and the partial correlations after.
    pub(crate) fn summary(&self) -> String {
        let mut s = String::new();
        writeln!(s, "{} scenarios ({} method)\n", self.rows, self.method).ok();
        writeln!(s, "Comfort critical speeds (mean OVTV over the class's rides reaches the threshold):").ok();
        let rows: Vec<Vec<String>> = self
            .critical_speeds
            .iter()
            .map(|c| {
                vec![
                    c.roughness_class.clone(),
                    c.level.replace('_', " "),
                    number(c.threshold_m_s2, 3),
                    maybe(c.speed_kmh, 4),
                    c.note.clone(),
                ]
            })
            .collect();
        s += &text_table(&["class", "level from", "threshold (m/s²)", "speed (km/h)", "note"], &rows, 2);
        self.msi_summary(&mut s);
        if let Some(h) = &self.road_holding {
            h.summary(&mut s);
        }
        if let Some(e) = &self.linear_model_effect {
            e.summary(&mut s);
        }
        if !self.daily_exposure.is_empty() {
            writeln!(
                s,
                "\nDaily exposure (Directive 2002/44/EC, seated: the highest of 1.4·a_wx, 1.4·a_wy, a_wz; a legal \
                 criterion, not a safe limit): hours of these rides a day that reach the action value EAV \
                 (A(8) = 0.5 m/s²), the limit value ELV (1.15 m/s²) and the VDV action and limit values (9.1 and \
                 21 m/s^1.75):"
            )
            .ok();
            let rows: Vec<Vec<String>> = self
                .daily_exposure
                .iter()
                .map(|d| {
                    let e = &d.exposure;
                    vec![
                        d.roughness_class.clone(),
                        number(d.speed_kmh, 4),
                        number(e.a8_m_s2, 3),
                        hours_text(e.hours_to_eav_h),
                        hours_text(e.hours_to_elv_h),
                        hours_text(e.hours_to_vdv_eav_h),
                        hours_text(e.hours_to_vdv_elv_h),
                    ]
                })
                .collect();
            s += &text_table(
                &["class", "speed (km/h)", "A(8) (m/s²)", "EAV after", "ELV after", "VDV EAV after", "VDV ELV after"],
                &rows,
                2,
            );
        }
        if !self.wavelengths.is_empty() {
            writeln!(
                s,
                "\nRoad wavelengths (spectral): the band of spatial frequency carrying most of each metric's mean \
                 square, and the share below the generated band:"
            )
            .ok();
            for w in &self.wavelengths {
                writeln!(
                    s,
                    "  class {} at {} km/h, {:<10}: {:.4}–{:.4} cycles/m ({:.0}–{:.0} m) {:>5.1} %; below the band {:.2} %",
                    w.roughness_class,
                    w.speed_kmh,
                    w.metric,
                    w.top_band_cpm[0],
                    w.top_band_cpm[1],
                    1.0 / w.top_band_cpm[1],
                    1.0 / w.top_band_cpm[0],
                    100.0 * w.top_share,
                    100.0 * w.below_band_share
                )
                .ok();
            }
        }
        self.population.summary(&mut s, &[column::OVTV, self.msi.column()]);
        self.correlation_summary(&mut s);
        s
    }

    fn msi_summary(&self, s: &mut String) {
        if self.msi_time.is_empty() {
            return;
        }
        writeln!(
            s,
            "\nMSI against riding time ({}), the law of a dose MSI = c·√t fitted to the checkpoints of the \
             duration rides (t in s); * beyond the longest ride, an extrapolation; {ANNEX_D_MARK}:",
            self.msi.description()
        )
        .ok();
        *s += &self.msi_table(&["c (%/√s)", "R²"], |m| vec![m.coefficient_pct_per_sqrt_s, m.r2], |m| &m.time_to_msi_s);
        if self.msi_time.iter().any(|m| !m.stationary) {
            writeln!(
                s,
                "  A series with a speed profile or road events is not stationary: its c is the √t law closest to \
                 its checkpoints, and a time beyond the ride assumes the ride repeats as it was."
            )
            .ok();
        }
        writeln!(
            s,
            "\nThe source paper's method beside it (its Table 4): a straight line MSI = a + b·t (t in s), which \
             overstates the growth beyond the rides:"
        )
        .ok();
        *s += &self.msi_table(
            &["a (%)", "b (%/s)", "R²"],
            |m| vec![m.linear_intercept_pct, m.linear_slope_pct_per_s, m.linear_r2],
            |m| &m.linear_time_to_msi_s,
        );
    }

    /// One row per MSI fit: class, speed, the law's `columns` (of `values`), then the riding
    /// time to each level by `times`.
    fn msi_table(
        &self,
        columns: &[&str],
        values: impl Fn(&MsiTimeFit) -> Vec<f64>,
        times: impl Fn(&MsiTimeFit) -> &[(f64, Option<f64>)],
    ) -> String {
        let mut header: Vec<String> = ["class", "speed (km/h)"].iter().chain(columns).map(|c| c.to_string()).collect();
        header.extend(MSI_LEVELS_PCT.iter().map(|l| format!("{l} % after")));
        let rows: Vec<Vec<String>> = self
            .msi_time
            .iter()
            .map(|m| {
                let mut row = vec![m.roughness_class.clone(), number(m.speed_kmh, 4)];
                row.extend(values(m).into_iter().map(|v| number(v, 4)));
                row.extend(times(m).iter().map(|(_, t)| riding_time_text(*t, m.max_time_s)));
                row
            })
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        text_table(&header, &rows, 2)
    }

    /// A factor as the text names it: a design factor by its parameter path (as the Sobol'
    /// block does), the others by their column.
    fn factor_label(&self, name: &str) -> String {
        let path = self.population.factors.iter().find(|p| factor_column(p) == name);
        path.map_or_else(|| name.to_string(), |p| p.clone())
    }

    fn correlation_summary(&self, s: &mut String) {
        writeln!(s, "\nFactor ranking by |partial r| (strongest first):").ok();
        let holding_ranked = HOLDING_RESPONSES[..2].iter().copied().filter(|_| self.road_holding.is_some());
        for response in [column::OVTV, self.msi.column(), column::AW_SEAT_Z].into_iter().chain(holding_ranked) {
            let mut ranked: Vec<&PartialCorrelation> =
                self.partial_correlations.iter().filter(|p| p.response == response && p.r.is_finite()).collect();
            ranked.sort_by(|a, b| b.r.abs().total_cmp(&a.r.abs()));
            let list: Vec<String> =
                ranked.iter().map(|p| format!("{} ({:+.3})", self.factor_label(&p.factor), p.r)).collect();
            writeln!(s, "  {response}: {}", list.join(" > ")).ok();
        }
        let p_header = if self.sampled_design { "p" } else { "p (descriptive)" };
        let table = |pc: &[PartialCorrelation]| -> String {
            let rows: Vec<Vec<String>> = pc
                .iter()
                .map(|p| {
                    let cells = [format!("{:.3}", p.r), number(p.slope, 4), p.n.to_string(), p_text(p.p_value)];
                    [p.response.clone(), self.factor_label(&p.factor)].into_iter().chain(cells).collect()
                })
                .collect();
            text_table(&["response", "factor", "r", "slope", "n", p_header], &rows, 2)
        };
        writeln!(
            s,
            "\nPartial correlations (response × factor, controlling for the other factors; slope: the \
                     multiple regression's coefficient):"
        )
        .ok();
        *s += &table(&self.partial_correlations);
        if !self.log_partial_correlations.is_empty() {
            writeln!(
                s,
                "\nThe same of the logs (ln response against ln speed, ln riding time, the class index ∝ ln G_d and the \
                 other factors): responses that multiply their factors' effects are linear here, and a slope against \
                 a logarithm is an elasticity:"
            )
            .ok();
            *s += &table(&self.log_partial_correlations);
        }
        for (a, b, r) in &self.confounded {
            let (a, b) = (self.factor_label(a), self.factor_label(b));
            writeln!(
                s,
                "warning: {a} and {b} move together in this design (r = {r:+.3}): their partial correlations do \
                         not separate their effects"
            )
            .ok();
        }
        if !self.sampled_design {
            writeln!(
                s,
                "p-values are descriptive: the factors are set by a grid, not drawn from a population, so p \
                         measures r against the scatter of the road seeds and tests no hypothesis about one."
            )
            .ok();
        }
    }
}
