//! One figure description drawn by plotters onto SVG (inline in the page) and PNG: lines,
//! points, shaded bands and labelled markers on x–y axes (a logarithmic axis is drawn as
//! log10 of the data with decimal tick labels), or horizontal bars by category.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use crate::error::{Error, Result};

mod marks;

/// The page's figure size (px).
pub(crate) const SIZE: (u32, u32) = (900, 520);
/// Font sizes (px): at 16 px the rasterised PNG text keeps its thin strokes (at 14 px an `l`
/// all but vanishes).
const TITLE_PX: u32 = 21;
const TEXT_PX: u32 = 16;

/// DejaVu Sans (Bitstream Vera licence, data/fonts/): PNG text without any system font lookup.
static FONT: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");

/// A colour per series index: Tableau 10's eight darker hues, each far from the others on
/// white; series 8–15 take them again as dashed lines, so 14 organs stay apart.
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// A shaded band's fill, by its place in the figure's list (the comfort levels, the organ
/// bands): green to violet, as the comfort levels run.
const BAND_SHADES: [RGBColor; 6] = [
    RGBColor(230, 245, 230),
    RGBColor(250, 250, 215),
    RGBColor(253, 235, 210),
    RGBColor(250, 220, 215),
    RGBColor(240, 210, 225),
    RGBColor(225, 215, 235),
];

/// The fill of a band past a limit (an action value, a guideline, a stop): a warning's
/// orange-red, never the green of "comfortable".
pub(crate) const WARNING_SHADE: RGBColor = RGBColor(253, 222, 206);

pub(crate) fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// Series `i` is dashed when its colour has been used once already.
fn dashed(i: usize) -> bool {
    (i / COLOURS.len()) % 2 == 1
}

/// One axis of a plot.
#[derive(Debug, Clone)]
pub struct Axis {
    /// With its unit, e.g. "speed (km/h)".
    pub label: String,
    /// Whether it is logarithmic.
    pub log: bool,
    /// The drawn range (data units) where the data's own would mislead, e.g. −1 to 1 for
    /// correlations; None: the data's extent, padded.
    pub bounds: Option<(f64, f64)>,
}

impl Axis {
    pub(crate) fn linear(label: impl Into<String>) -> Self {
        Axis { label: label.into(), log: false, bounds: None }
    }
    pub(crate) fn log(label: impl Into<String>) -> Self {
        Axis { label: label.into(), log: true, bounds: None }
    }
    /// The axis drawn over `lo..hi` whatever the data.
    pub(crate) fn over(mut self, lo: f64, hi: f64) -> Self {
        self.bounds = Some((lo, hi));
        self
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Mark {
    Line,
    Points,
    /// A dashed line (a method shown for comparison).
    Dashed,
    /// A shaded area whose points run along its upper edge and back along its lower one (a
    /// percentile band).
    Area,
}

/// One named series of points, drawn as lines, points, a dashed line or an area.
#[derive(Debug, Clone)]
pub struct Series {
    /// Its name in the legend.
    pub name: String,
    pub(crate) colour: usize,
    pub(crate) mark: Mark,
    /// Its (x, y) points in data units.
    pub points: Vec<(f64, f64)>,
}

/// A shaded range of y (horizontal) or of x (vertical), with its name.
#[derive(Debug, Clone)]
pub(crate) struct Band {
    pub(crate) label: String,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) vertical: bool,
    /// Past a limit: shaded in [`WARNING_SHADE`].
    pub(crate) warning: bool,
}

/// A labelled point (a cross), or with `level` a labelled horizontal line across the plot
/// at `y` (a threshold: no data point, its `x` unused).
#[derive(Debug, Clone)]
pub struct Marker {
    /// The marker's text.
    pub label: String,
    /// Its x (data units).
    pub x: f64,
    /// Its y (data units).
    pub y: f64,
    pub(crate) colour: usize,
    pub(crate) level: bool,
}

impl Marker {
    /// A threshold at `y`, drawn as a labelled line.
    pub(crate) fn level(label: impl Into<String>, y: f64, colour: usize) -> Self {
        Marker { label: label.into(), x: f64::NAN, y, colour, level: true }
    }
}

/// What a figure draws.
#[derive(Debug, Clone)]
pub enum Plot {
    /// Lines and points over two axes.
    Xy(XyPlot),
    /// Horizontal bars: one row per category, one bar per group within it.
    Bars(BarPlot),
}

/// Lines and points over two axes, with shaded bands and labelled markers.
#[derive(Debug, Clone)]
pub struct XyPlot {
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// The series drawn, in order.
    pub series: Vec<Series>,
    pub(crate) bands: Vec<Band>,
    /// Labelled points and threshold lines.
    pub markers: Vec<Marker>,
}

/// Horizontal bars along one value axis.
#[derive(Debug, Clone)]
pub struct BarPlot {
    pub(crate) value: Axis,
    /// The rows' labels.
    pub categories: Vec<String>,
    /// The groups' labels (the legend).
    pub groups: Vec<String>,
    /// One row per category, one value per group.
    pub values: Vec<Vec<f64>>,
    /// Half-widths of an interval around each value, drawn as a whisker (empty: none).
    pub errors: Vec<Vec<f64>>,
}

/// One figure of the report: a plot, its title and its caption.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File stem of its SVG and PNG.
    pub name: String,
    /// The title above the plot.
    pub title: String,
    /// Which rows of which table it draws.
    pub caption: String,
    /// What it draws.
    pub plot: Plot,
}

/// Opacity of a shaded area over the plot's white.
const AREA_OPACITY: f64 = 0.25;

/// Register the bundled font once (plotters keeps a global table).
fn ensure_font() -> Result<()> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = ONCE.get_or_init(|| register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if *ok {
        Ok(())
    } else {
        Err(Error::failed("the bundled font data/fonts/DejaVuSans.ttf could not be loaded"))
    }
}

impl Figure {
    /// The figure as it can be drawn, or why it cannot: its series without a point left out
    /// (a legend entry without data misleads), and nothing drawn where no point is left or
    /// every point lies at one x (one speed gives no speed axis).
    pub(crate) fn drawable(mut self) -> std::result::Result<Figure, String> {
        match &mut self.plot {
            Plot::Xy(XyPlot { x, y, series, markers, .. }) => {
                let drawn = Drawn::of(x, y, series, markers);
                let mut has_points = drawn.series.iter().map(|points| !points.is_empty());
                series.retain(|_| has_points.next().unwrap_or(false));
                let mut xs: Vec<f64> =
                    drawn.series.iter().flatten().chain(drawn.markers.iter().flatten()).map(|p| p.0).collect();
                xs.sort_by(f64::total_cmp);
                xs.dedup();
                match xs.as_slice() {
                    [] => Err("no data to draw".into()),
                    [only] => {
                        let only = if x.log { 10f64.powf(*only) } else { *only };
                        Err(format!(
                            "one {} only, {only}: nothing to draw along it; the values are in the tables",
                            x.label
                        ))
                    }
                    _ => Ok(self),
                }
            }
            Plot::Bars(BarPlot { values, .. }) => match values.iter().flatten().any(|v| v.is_finite()) {
                true => Ok(self),
                false => Err("no data to draw".into()),
            },
        }
    }

    /// The figure as an SVG document.
    pub(crate) fn svg(&self) -> Result<String> {
        ensure_font()?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(draw_error)?;
        }
        Ok(text)
    }

    /// Write the figure as a PNG file.
    pub(crate) fn png(&self, path: &std::path::Path) -> Result<()> {
        ensure_font()?;
        let root = BitMapBackend::new(path, SIZE).into_drawing_area();
        self.draw(&root)?;
        root.present().map_err(draw_error)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(draw_error)?;
        match &self.plot {
            Plot::Xy(plot) => draw_xy(root, &self.title, plot),
            Plot::Bars(plot) => draw_bars(root, &self.title, plot),
        }
    }
}

fn draw_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::failed(format!("drawing a figure: {e:?}"))
}

/// Map a data value onto the drawn axis.
fn to_axis(axis: &Axis, v: f64) -> Option<f64> {
    if axis.log {
        (v > 0.0).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

/// The drawn range covering `values`, padded by 4 %.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.04 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
    (lo - pad, hi + pad)
}

/// The drawn range of `axis` (drawn units): its bounds, or the extent of `values` padded; a
/// linear axis of values that are none of them negative does not go below 0.
fn drawn_range(axis: &Axis, values: impl Iterator<Item = f64>) -> (f64, f64) {
    match axis.bounds.and_then(|(lo, hi)| Some((to_axis(axis, lo)?, to_axis(axis, hi)?))) {
        Some(bounds) => bounds,
        None => {
            let values: Vec<f64> = values.filter(|v| v.is_finite()).collect();
            let (lo, hi) = range(values.iter().copied());
            let non_negative = !axis.log && !values.is_empty() && values.iter().all(|&v| v >= 0.0);
            (if non_negative { lo.max(0.0) } else { lo }, hi)
        }
    }
}

/// How an axis's tick labels are written: one style per axis, never a mix.
#[derive(Debug, Clone, Copy, PartialEq)]
enum TickStyle {
    /// Plain with this many decimals (linear axes).
    Fixed(usize),
    /// Plain decimals, as many as each value needs (log axes from 10⁻³ to 10⁵).
    Plain,
    /// Mantissa and exponent ("2e-4", "1.5e6").
    Scientific,
}

/// The tick marks of an axis drawn over `lo..hi` (drawn units): the labelled ones, the light
/// grid lines between them, and how the labels are written. A linear axis steps by 1, 2 or 5
/// times a power of ten; a log axis marks its decades (1, 2 and 5 of each decade where it spans
/// fewer than three, every digit where even those give fewer than three marks).
#[derive(Debug, Clone, PartialEq)]
struct Ticks {
    bold: Vec<f64>,
    light: Vec<f64>,
    style: TickStyle,
}

/// A drawn range with [`Ticks`] of its own: plotters draws its bold marks with labels and its
/// light ones as the fine grid.
struct Ticked {
    range: RangedCoordf64,
    ticks: Ticks,
}

impl Ticked {
    fn new(lo: f64, hi: f64, ticks: Ticks) -> Self {
        Ticked { range: (lo..hi).into(), ticks }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.range.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match hint.weight().allow_light_points() {
            true => self.ticks.light.clone(),
            false => self.ticks.bold.clone(),
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.range()
    }
}

fn ticks(axis: &Axis, lo: f64, hi: f64) -> Ticks {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return Ticks { bold: vec![lo], light: vec![], style: TickStyle::Scientific };
    }
    if axis.log {
        let decades = || lo.floor() as i32..=hi.ceil() as i32;
        let at = |mantissas: &[f64]| -> Vec<f64> {
            decades()
                .flat_map(|k| mantissas.iter().map(move |m| m.log10() + k as f64))
                .filter(|t| (lo - 1e-9..=hi + 1e-9).contains(t))
                .collect()
        };
        let whole = at(&[1.0]);
        let mut bold = match whole.len() {
            n if n >= 3 => whole.iter().copied().step_by(n.div_ceil(8)).collect(),
            _ => at(&[1.0, 2.0, 5.0]),
        };
        if bold.len() < 3 {
            bold = at(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        }
        let light = at(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        let plain = bold.iter().all(|t| (-3.0 - 1e-9..5.0).contains(t));
        return Ticks { bold, light, style: if plain { TickStyle::Plain } else { TickStyle::Scientific } };
    }
    let raw = (hi - lo) / 6.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * magnitude).find(|s| *s >= raw * 0.999).unwrap_or(raw);
    let multiples = |step: f64| -> Vec<f64> {
        let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
        (first..=last).map(|k| k as f64 * step).collect()
    };
    let bold = multiples(step);
    let largest = bold.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let style = match largest >= 1e5 || step < 1e-3 {
        true => TickStyle::Scientific,
        false => TickStyle::Fixed((-step.log10().floor()).max(0.0) as usize),
    };
    Ticks { bold, light: multiples(step / 5.0), style }
}

/// The label of tick `t` (drawn units) of an axis.
fn tick_label(axis: &Axis, style: TickStyle, t: f64) -> String {
    let value = if axis.log { 10f64.powf(t) } else { t };
    match style {
        _ if !axis.log && value.abs() < 1e-12 => "0".into(),
        TickStyle::Fixed(decimals) => format!("{value:.decimals$}"),
        TickStyle::Plain => {
            let decimals = (-(value.log10() + 1e-9).floor()).max(0.0) as usize;
            format!("{value:.decimals$}")
        }
        TickStyle::Scientific if axis.log => {
            let exponent = (t + 1e-9).floor();
            format!("{}e{}", (value / 10f64.powf(exponent)).round(), exponent)
        }
        TickStyle::Scientific => format!("{value:.1e}"),
    }
}

/// What a legend entry shows beside its name.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Swatch {
    Line,
    Dashed,
    Point,
    Bar,
    Area,
}

/// One entry of a legend.
#[derive(Debug, Clone)]
struct Entry {
    name: String,
    colour: RGBColor,
    swatch: Swatch,
}

/// The legend's width (px) for `entries`: the longest name at the label font (about 0.55 em a
/// character), its swatch and padding, at most 40 % of the figure.
fn legend_width(entries: &[Entry], figure_px: u32) -> u32 {
    let longest = entries.iter().map(|e| e.name.chars().count()).max().unwrap_or(0);
    ((52.0 + text_width_px(longest)) as u32).min(figure_px * 2 / 5)
}

/// The width of `chars` characters at the text font (px): DejaVu Sans averages 0.55 em.
fn text_width_px(chars: usize) -> f64 {
    0.55 * TEXT_PX as f64 * chars as f64
}

/// The legend, on the right of the plot and outside it, so that it covers no data or label.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[Entry]) -> Result<()> {
    let line_px = TEXT_PX as i32 + 8;
    let top = 48;
    for (i, e) in entries.iter().enumerate() {
        let y = top + i as i32 * line_px;
        let c = e.colour;
        match e.swatch {
            Swatch::Line => area.draw(&PathElement::new(vec![(4, y), (30, y)], c.stroke_width(2))),
            Swatch::Dashed => [(4, 11), (16, 23), (28, 30)]
                .iter()
                .try_for_each(|&(a, b)| area.draw(&PathElement::new(vec![(a, y), (b, y)], c.stroke_width(2)))),
            Swatch::Point => area.draw(&Circle::new((17, y), 4, c.mix(0.8).filled())),
            Swatch::Bar => area.draw(&Rectangle::new([(10, y - 5), (24, y + 5)], c.filled())),
            Swatch::Area => area.draw(&Rectangle::new([(6, y - 6), (28, y + 6)], c.mix(AREA_OPACITY).filled())),
        }
        .map_err(draw_error)?;
        let style = ("sans-serif", TEXT_PX).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        area.draw(&Text::new(e.name.clone(), (38, y), style)).map_err(draw_error)?;
    }
    Ok(())
}

/// The plot's area and the legend's, side by side (no legend area without entries).
fn split_for_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> (DrawingArea<DB, Shift>, Option<DrawingArea<DB, Shift>>) {
    if entries.is_empty() {
        return (root.clone(), None);
    }
    let width = root.dim_in_pixel().0;
    let (plot, legend) = root.split_horizontally(width - legend_width(entries, width));
    (plot, Some(legend))
}

/// How a series of `points` is drawn: a line of one point draws nothing, so it is a point.
fn drawn_mark(mark: Mark, points: &[(f64, f64)]) -> Mark {
    match mark {
        Mark::Line | Mark::Dashed if points.len() < 2 => Mark::Points,
        other => other,
    }
}

/// An x–y plot's data on its drawn axes: each series' points and each marker, where the
/// axes can show them (a log axis drops values ≤ 0).
struct Drawn {
    series: Vec<Vec<(f64, f64)>>,
    markers: Vec<Option<(f64, f64)>>,
    /// The drawn y of each level marker (None for a point marker or one the axis cannot show).
    levels: Vec<Option<f64>>,
}

impl Drawn {
    fn of(x: &Axis, y: &Axis, series: &[Series], markers: &[Marker]) -> Self {
        let point = |a: f64, b: f64| Some((to_axis(x, a)?, to_axis(y, b)?));
        Drawn {
            series: series.iter().map(|s| s.points.iter().filter_map(|&(a, b)| point(a, b)).collect()).collect(),
            markers: markers.iter().map(|m| if m.level { None } else { point(m.x, m.y) }).collect(),
            levels: markers.iter().map(|m| if m.level { to_axis(y, m.y) } else { None }).collect(),
        }
    }

    /// The drawn ranges in drawn units (a level spans y only).
    fn ranges(&self, x: &Axis, y: &Axis) -> ((f64, f64), (f64, f64)) {
        let points = || self.series.iter().flatten().chain(self.markers.iter().flatten());
        let ys = points().map(|p| p.1).chain(self.levels.iter().flatten().copied());
        (drawn_range(x, points().map(|p| p.0)), drawn_range(y, ys))
    }

    /// The legend: every named series with a point to draw.
    fn entries(&self, series: &[Series]) -> Vec<Entry> {
        series
            .iter()
            .zip(&self.series)
            .filter(|(s, points)| !s.name.is_empty() && !points.is_empty())
            .map(|(s, points)| Entry {
                name: s.name.clone(),
                colour: colour(s.colour),
                swatch: match drawn_mark(s.mark, points) {
                    Mark::Line if dashed(s.colour) => Swatch::Dashed,
                    Mark::Line => Swatch::Line,
                    Mark::Dashed => Swatch::Dashed,
                    Mark::Points => Swatch::Point,
                    Mark::Area => Swatch::Area,
                },
            })
            .collect()
    }
}

/// The drawn ranges of an x–y plot (data units): what the axes span.
pub fn xy_ranges(x: &Axis, y: &Axis, series: &[Series], markers: &[Marker]) -> ((f64, f64), (f64, f64)) {
    let ((x0, x1), (y0, y1)) = Drawn::of(x, y, series, markers).ranges(x, y);
    let back = |axis: &Axis, v: f64| if axis.log { 10f64.powf(v) } else { v };
    ((back(x, x0), back(x, x1)), (back(y, y0), back(y, y1)))
}

impl Plot {
    /// Each series' colour and whether the legend names it (an x–y plot's series, a bar
    /// chart's groups).
    pub(crate) fn drawn_series(&self) -> Vec<(RGBColor, bool)> {
        match self {
            Plot::Xy(XyPlot { series, .. }) => series.iter().map(|s| (colour(s.colour), !s.name.is_empty())).collect(),
            Plot::Bars(BarPlot { groups, values, .. }) => {
                bar_entries(groups, values).into_iter().map(|e| (e.colour, true)).collect()
            }
        }
    }

    fn legend_entries(&self) -> Vec<Entry> {
        match self {
            Plot::Xy(XyPlot { x, y, series, markers, .. }) => Drawn::of(x, y, series, markers).entries(series),
            Plot::Bars(BarPlot { groups, values, .. }) => bar_entries(groups, values),
        }
    }

    /// The names its legend shows, in order.
    pub fn legend(&self) -> Vec<String> {
        self.legend_entries().into_iter().map(|e| e.name).collect()
    }

    /// Where the plot ends and the legend begins (px from the figure's left edge).
    pub(crate) fn legend_left_px(&self) -> u32 {
        let entries = self.legend_entries();
        if entries.is_empty() {
            SIZE.0
        } else {
            SIZE.0 - legend_width(&entries, SIZE.0)
        }
    }
}

fn draw_xy<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, plot: &XyPlot) -> Result<()> {
    let XyPlot { x, y, series, bands, markers } = plot;
    let drawn = Drawn::of(x, y, series, markers);
    let ((x0, x1), (y0, y1)) = drawn.ranges(x, y);
    let (xt, yt) = (ticks(x, x0, x1), ticks(y, y0, y1));
    let entries = drawn.entries(series);
    let root = root.titled(title, ("sans-serif", TITLE_PX)).map_err(draw_error)?;
    let (plot, legend) = split_for_legend(&root, &entries);
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(Ticked::new(x0, x1, xt.clone()), Ticked::new(y0, y1, yt.clone()))
        .map_err(draw_error)?;
    // Bands first, clipped to the drawn range, so the mesh and lines lie over them; their names
    // after the mesh, so no grid line crosses them.
    let mut band_names = Vec::new();
    for (i, band) in bands.iter().enumerate() {
        let axis = if band.vertical { x } else { y };
        // An open band (an infinite edge) runs to the edge of the drawn range.
        let edge = |v: f64| if v.is_infinite() { Some(v) } else { to_axis(axis, v) };
        let (Some(lo), Some(hi)) = (edge(band.lo), edge(band.hi)) else { continue };
        let fill = if band.warning { WARNING_SHADE } else { BAND_SHADES[i % BAND_SHADES.len()] };
        let (corner_a, corner_b, label_at) = if band.vertical {
            let (lo, hi) = (lo.max(x0), hi.min(x1));
            ((lo, y0), (hi, y1), (lo, y0 + 0.06 * (y1 - y0)))
        } else {
            let (lo, hi) = (lo.max(y0), hi.min(y1));
            ((x0, lo), (x1, hi), (x0 + 0.01 * (x1 - x0), hi - 0.005 * (y1 - y0)))
        };
        if (band.vertical && corner_a.0 >= corner_b.0) || (!band.vertical && corner_a.1 >= corner_b.1) {
            continue;
        }
        chart.draw_series(std::iter::once(Rectangle::new([corner_a, corner_b], fill.filled()))).map_err(draw_error)?;
        // A band too narrow for its name is shaded but not labelled.
        let room =
            if band.vertical { (corner_b.0 - corner_a.0) / (x1 - x0) } else { (corner_b.1 - corner_a.1) / (y1 - y0) };
        if room < if band.vertical { 0.02 } else { 0.05 } {
            continue;
        }
        band_names.push((band.label.clone(), label_at));
    }
    chart
        .configure_mesh()
        .x_desc(x.label.as_str())
        .y_desc(y.label.as_str())
        .x_label_formatter(&|v| tick_label(x, xt.style, *v))
        .y_label_formatter(&|v| tick_label(y, yt.style, *v))
        .label_style(("sans-serif", TEXT_PX))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_error)?;
    let style = ("sans-serif", TEXT_PX).into_font().color(&RGBColor(90, 90, 90)).pos(Pos::new(HPos::Left, VPos::Top));
    chart
        .draw_series(band_names.into_iter().map(|(name, at)| Text::new(name, at, style.clone())))
        .map_err(draw_error)?;
    for (s, points) in series.iter().zip(&drawn.series) {
        let c = colour(s.colour);
        let dashes = |width: u32| DashedLineSeries::new(points.clone(), 8, 5, c.stroke_width(width));
        match drawn_mark(s.mark, points) {
            Mark::Line if dashed(s.colour) => chart.draw_series(dashes(2)).map(|_| ()),
            Mark::Line => chart.draw_series(LineSeries::new(points.clone(), c.stroke_width(2))).map(|_| ()),
            Mark::Dashed => chart.draw_series(dashes(2)).map(|_| ()),
            Mark::Points => {
                chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, c.mix(0.6).filled()))).map(|_| ())
            }
            Mark::Area => chart.draw_series([Polygon::new(points.clone(), c.mix(AREA_OPACITY).filled())]).map(|_| ()),
        }
        .map_err(draw_error)?;
    }
    marks::draw_markers(&mut chart, markers, &drawn, ((x0, x1), y0))?;
    if let Some(area) = legend {
        draw_legend(&area, &entries)?;
    }
    Ok(())
}

/// Room for the longest category name at the label font (px).
fn category_label_width(categories: &[String]) -> u32 {
    let longest = categories.iter().map(|c| c.chars().count()).max().unwrap_or(0) as u32;
    (16 + 9 * longest).clamp(80, 400)
}

/// The legend of a bar chart: every group with a bar to draw.
fn bar_entries(groups: &[String], values: &[Vec<f64>]) -> Vec<Entry> {
    groups
        .iter()
        .enumerate()
        .filter(|(g, _)| values.iter().any(|row| row[*g].is_finite()))
        .map(|(g, name)| Entry { name: name.clone(), colour: colour(g), swatch: Swatch::Bar })
        .collect()
}

fn draw_bars<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, plot: &BarPlot) -> Result<()> {
    let BarPlot { value, categories, groups, values, errors } = plot;
    let error = |r: usize, g: usize| errors.get(r).and_then(|row| row.get(g)).copied().filter(|e| e.is_finite());
    let ends = values.iter().enumerate().flat_map(|(r, row)| {
        row.iter().enumerate().flat_map(move |(g, &v)| {
            let e = error(r, g).unwrap_or(0.0);
            [v - e, v + e]
        })
    });
    let (v0, v1) = drawn_range(value, ends.filter(|v| v.is_finite()).chain([0.0]));
    let vt = ticks(value, v0, v1);
    let entries = bar_entries(groups, values);
    let root = root.titled(title, ("sans-serif", TITLE_PX)).map_err(draw_error)?;
    let (plot, legend) = split_for_legend(&root, &entries);
    let rows = categories.len() as f64;
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(category_label_width(categories))
        .build_cartesian_2d(Ticked::new(v0, v1, vt.clone()), -0.5..rows - 0.5)
        .map_err(draw_error)?;
    let names = categories.to_vec();
    chart
        .configure_mesh()
        .x_desc(value.label.as_str())
        .y_labels(categories.len().max(1))
        .y_label_formatter(&move |v| {
            let i = v.round();
            if (v - i).abs() < 0.01 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_label_formatter(&|v| tick_label(value, vt.style, *v))
        .label_style(("sans-serif", TEXT_PX))
        .disable_y_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_error)?;
    let height = 0.8 / groups.len().max(1) as f64;
    for g in 0..groups.len() {
        let c = colour(g);
        let bars = values.iter().enumerate().filter(|(_, row)| row[g].is_finite()).map(|(r, row)| {
            let top = r as f64 - 0.4 + g as f64 * height;
            Rectangle::new([(0.0, top), (row[g], top + height * 0.9)], c.filled())
        });
        chart.draw_series(bars).map_err(draw_error)?;
        let whiskers = values.iter().enumerate().filter_map(|(r, row)| {
            let e = error(r, g).filter(|_| row[g].is_finite())?;
            let mid = r as f64 - 0.4 + (g as f64 + 0.45) * height;
            Some(PathElement::new(vec![(row[g] - e, mid), (row[g] + e, mid)], BLACK.stroke_width(2)))
        });
        chart.draw_series(whiskers).map_err(draw_error)?;
    }
    if let Some(area) = legend {
        draw_legend(&area, &entries)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(axis: &Axis, lo: f64, hi: f64) -> Vec<String> {
        let t = ticks(axis, lo, hi);
        t.bold.iter().map(|v| tick_label(axis, t.style, *v)).collect()
    }

    #[test]
    fn linear_ticks_step_by_one_two_or_five_and_share_their_decimals() {
        assert_eq!(labels(&Axis::linear(""), 38.4, 121.6), ["40", "60", "80", "100", "120"]);
        assert_eq!(labels(&Axis::linear(""), -1.0, 1.0), ["-1.0", "-0.5", "0", "0.5", "1.0"]);
        assert_eq!(labels(&Axis::linear(""), 0.0, 2.5e-4), ["0", "5.0e-5", "1.0e-4", "1.5e-4", "2.0e-4", "2.5e-4"]);
    }

    #[test]
    fn log_ticks_mark_decades_in_one_style() {
        let decimal = |lo: f64, hi: f64| labels(&Axis::log(""), lo.log10(), hi.log10());
        // Decades, plain while every mark lies from 0.001 to 10⁵, scientific otherwise.
        assert_eq!(decimal(3.2e-4, 1.6), ["0.001", "0.01", "0.1", "1"]);
        assert_eq!(decimal(1e-6, 1e-2), ["1e-6", "1e-5", "1e-4", "1e-3", "1e-2"]);
        assert_eq!(decimal(1.2, 120.0), ["2", "5", "10", "20", "50", "100"]);
        assert_eq!(decimal(0.3, 3.0), ["0.5", "1", "2"]);
        assert_eq!(decimal(6.0, 21.0), ["6", "7", "8", "9", "10", "20"]);
    }
}
