//! Design factors: each response against each factor, and their ranking.

use super::data::Data;
use super::figure::{Axis, BarPlot, Figure, Mark, Plot, Series, XyPlot};
use super::html::Section;
use crate::error::Result;
use crate::model::params::parameter_unit;
use crate::output::columns as column;
use crate::output::table::column_f64;

pub(super) fn design_factors(data: &Data) -> Result<Section> {
    let section = Section::new("factors", "Design factors");
    let paths = &data.manifest.factor_paths;
    if paths.is_empty() {
        return Ok(section.absent_line("the sweep has no [factors]: no design-factor figures"));
    }
    let columns: Vec<String> = paths.iter().map(|p| crate::output::schema::factor_column(p)).collect();
    let responses = [column::OVTV, data.analysis.msi.column(), column::AW_SEAT_Z];
    let values: Vec<Vec<f64>> = columns
        .iter()
        .map(|c| {
            responses
                .iter()
                .map(|r| {
                    data.analysis
                        .partial_correlations
                        .iter()
                        .find(|p| p.response == *r && p.factor == *c)
                        .map_or(f64::NAN, |p| p.r)
                })
                .collect()
        })
        .collect();
    // A tornado: the factor that moves OVTV most on top (rows are drawn bottom up).
    let mut order: Vec<usize> = (0..paths.len()).collect();
    order.sort_by(|&a, &b| values[a][0].abs().total_cmp(&values[b][0].abs()));
    let mut section = section
        .text("How each design factor moves comfort and sickness, controlling for roughness, speed and time.")
        .figure(Figure {
            name: "factors_tornado".into(),
            title: "Design factors: partial correlations".into(),
            caption: format!(
                "analyze: partial r of ovtv_m_s2, {} and aw_seat_z_m_s2 with each design factor, the factor with the \
                 largest |r| on OVTV on top.",
                data.analysis.msi.column()
            ),
            plot: Plot::Bars(BarPlot {
                value: Axis::linear("partial correlation r").over(-1.0, 1.0),
                categories: order.iter().map(|&i| paths[i].clone()).collect(),
                groups: responses.iter().map(|r| r.to_string()).collect(),
                values: order.iter().map(|&i| values[i].clone()).collect(),
                errors: vec![],
            }),
        });
    let ovtv = column_f64(&data.scenarios, column::OVTV)?;
    for (k, (path, column)) in paths.iter().zip(&columns).enumerate() {
        let x = column_f64(&data.scenarios, column)?;
        section = section.figure(Figure {
            name: format!("factor_{k}"),
            title: format!("OVTV against {path}"),
            caption: format!("scenarios: ovtv_m_s2 of every ride against {column}."),
            plot: Plot::Xy(XyPlot {
                x: Axis::linear(factor_axis_label(path)),
                y: Axis::linear("OVTV (m/s²)"),
                series: vec![Series {
                    name: "one ride".into(),
                    colour: k,
                    mark: Mark::Points,
                    points: x.iter().copied().zip(ovtv.iter().copied()).collect(),
                }],
                bands: vec![],
                markers: vec![],
            }),
        });
    }
    Ok(section)
}

/// A design factor's axis: its path with its unit (a scale factor's is a plain multiple; the
/// waviness has none).
pub(crate) fn factor_axis_label(path: &str) -> String {
    match parameter_unit(path) {
        Some(unit) => format!("{path} ({unit})"),
        None if path.contains('*') => format!("{path} (scale)"),
        None => path.to_string(),
    }
}
