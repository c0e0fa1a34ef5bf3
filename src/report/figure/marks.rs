//! The labelled marks of an x–y plot: crosses at points and lines at levels, their labels
//! kept inside the plot and off each other.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{colour, draw_error, text_width_px, Drawn, Marker, Ticked, TEXT_PX};
use crate::error::Result;

/// Draw `markers` (their drawn places in `drawn`) on `chart`, whose drawn x range is `x` and
/// lowest drawn y `y0`.
pub(super) fn draw_markers<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<Ticked, Ticked>>,
    markers: &[Marker],
    drawn: &Drawn,
    ((x0, x1), y0): ((f64, f64), f64),
) -> Result<()> {
    // A marker the axes cannot show (a log axis at ≤ 0) is left out. A label that would run
    // past the plot's right edge goes on the marker's left; one that would overlap a label
    // already drawn is left out (its cross stays; the figure's table or caption names it).
    let right_edge_px = chart.backend_coord(&(x1, y0)).0;
    let mut taken: Vec<[i32; 4]> = Vec::new();
    for (m, p) in markers.iter().zip(&drawn.markers).filter_map(|(m, p)| Some((m, (*p)?))) {
        let c = colour(m.colour);
        chart
            .draw_series(std::iter::once(EmptyElement::at(p) + Cross::new((0, 0), 7, c.stroke_width(2))))
            .map_err(draw_error)?;
        let (px, py) = chart.backend_coord(&p);
        let width = text_width_px(m.label.chars().count()).ceil() as i32;
        let right = px + 8 + width > right_edge_px;
        let left_px = if right { px - 8 - width } else { px + 8 };
        let rect = [left_px, py - TEXT_PX as i32, left_px + width, py];
        if taken.iter().any(|t| rect[0] < t[2] && t[0] < rect[2] && rect[1] < t[3] && t[1] < rect[3]) {
            continue;
        }
        taken.push(rect);
        let (h, dx) = if right { (HPos::Right, -0.01) } else { (HPos::Left, 0.01) };
        let style = ("sans-serif", TEXT_PX).into_font().color(&c).pos(Pos::new(h, VPos::Bottom));
        chart
            .draw_series(std::iter::once(Text::new(m.label.clone(), (p.0 + dx * (x1 - x0), p.1), style)))
            .map_err(draw_error)?;
    }
    for (m, level) in markers.iter().zip(&drawn.levels).filter_map(|(m, l)| Some((m, (*l)?))) {
        let c = colour(m.colour);
        let line = DashedLineSeries::new([(x0, level), (x1, level)], 6, 4, c.stroke_width(1));
        chart.draw_series(line).map_err(draw_error)?;
        let style = ("sans-serif", TEXT_PX).into_font().color(&c).pos(Pos::new(HPos::Right, VPos::Bottom));
        chart
            .draw_series(std::iter::once(Text::new(m.label.clone(), (x1 - 0.01 * (x1 - x0), level), style)))
            .map_err(draw_error)?;
    }
    Ok(())
}
