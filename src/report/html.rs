//! The report page: sections of text, inline SVG figures with their captions, and tables;
//! self-contained (no script, no external style or font).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use plotters::style::RGBColor;

use super::figure::{Figure, Plot, XyPlot, WARNING_SHADE};
use crate::output::dataset::Manifest;

/// One section of the page.
#[derive(Debug, Clone)]
pub struct Section {
    pub(crate) id: String,
    pub(crate) title: String,
    pub(crate) paragraphs: Vec<String>,
    /// Its figures, in order.
    pub figures: Vec<Figure>,
    /// (caption, header, rows)
    pub(crate) tables: Vec<(String, Vec<String>, Vec<Vec<String>>)>,
    /// The line shown for what this dataset cannot draw.
    pub(crate) absent: Option<String>,
}

impl Section {
    pub(crate) fn new(id: &str, title: &str) -> Self {
        Section {
            id: id.into(),
            title: title.into(),
            paragraphs: vec![],
            figures: vec![],
            tables: vec![],
            absent: None,
        }
    }

    pub(crate) fn text(mut self, text: &str) -> Self {
        self.paragraphs.push(text.into());
        self
    }

    /// Add `figure` where the data give it meaning ([`Figure::drawable`]); otherwise name it
    /// in the section's not-drawn line with the reason.
    pub(crate) fn figure(mut self, figure: Figure) -> Self {
        let title = figure.title.clone();
        match figure.drawable() {
            Ok(figure) => self.figures.push(figure),
            Err(why) => self = self.absent_line(&format!("{title}: not drawn ({why})")),
        }
        self
    }

    pub(crate) fn table(mut self, caption: &str, header: &[&str], rows: Vec<Vec<String>>) -> Self {
        self.tables.push((caption.into(), header.iter().map(|h| h.to_string()).collect(), rows));
        self
    }

    pub(crate) fn absent_line(mut self, line: &str) -> Self {
        self.absent = Some(match self.absent.take() {
            Some(previous) => format!("{previous}; {line}"),
            None => line.into(),
        });
        self
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Prose as HTML: escaped, with each `quoted` command or key set as code (a lone backtick
/// stays as it is).
fn prose(text: &str) -> String {
    let parts: Vec<&str> = text.split('`').collect();
    if parts.len() % 2 == 0 {
        return escape(text);
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, part)| match i % 2 {
            1 => format!("<code>{}</code>", escape(part)),
            _ => escape(part),
        })
        .collect()
}

impl Section {
    /// Whether the section draws anything: a figure or a table (not only a line of what is
    /// absent).
    pub(crate) fn has_content(&self) -> bool {
        !self.figures.is_empty() || !self.tables.is_empty()
    }
}

const STYLE: &str = "body{font-family:sans-serif;max-width:960px;margin:2em auto;color:#222;line-height:1.45}\
figure{margin:1.5em 0}figure svg{width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:0.9em;color:#555}table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}\
caption{text-align:left;font-weight:bold;padding:4px 0}.absent{color:#955;font-style:italic}\
nav a{margin-right:1em}";

/// The whole page; `svgs` holds each figure's SVG by name.
pub(crate) fn page(manifest: &Manifest, dir: &Path, sections: &[Section], svgs: &BTreeMap<String, String>) -> String {
    let mut h = String::new();
    writeln!(h, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">").ok();
    writeln!(
        h,
        "<title>ridesweep report: {}</title><style>{STYLE}</style></head><body>",
        escape(&dir.display().to_string())
    )
    .ok();
    writeln!(h, "<h1>ridesweep report</h1>").ok();
    writeln!(
        h,
        "<p>Dataset <code>{}</code>: {} scenarios of <code>{}</code>, {} method, {} contact, Δt = {} s.</p>",
        escape(&dir.display().to_string()),
        manifest.scenario_count,
        escape(&manifest.scenario_file),
        escape(manifest.method.name()),
        escape(&manifest.contact),
        manifest.dt_s
    )
    .ok();
    write!(h, "<nav>").ok();
    for s in sections.iter().filter(|s| s.has_content()) {
        write!(h, "<a href=\"#{}\">{}</a>", s.id, escape(&s.title)).ok();
    }
    writeln!(h, "</nav>").ok();
    for s in sections {
        writeln!(h, "<section id=\"{}\"><h2>{}</h2>", s.id, escape(&s.title)).ok();
        for p in &s.paragraphs {
            writeln!(h, "<p>{}</p>", prose(p)).ok();
        }
        if let Some(line) = &s.absent {
            writeln!(h, "<p class=\"absent\">{}.</p>", prose(line)).ok();
        }
        for f in &s.figures {
            let svg = svgs.get(&f.name).map_or("", String::as_str);
            // The SVG's own XML declaration does not belong inside HTML.
            let svg = svg.trim_start().strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>").unwrap_or(svg);
            // A figure that shades a limit names the shade, so that a check of the page can find it.
            let warning = match &f.plot {
                Plot::Xy(XyPlot { bands, .. }) if bands.iter().any(|b| b.warning) => {
                    let RGBColor(r, g, b) = WARNING_SHADE;
                    format!(" data-warning=\"#{r:02x}{g:02x}{b:02x}\"")
                }
                _ => String::new(),
            };
            // Each drawn series' colour and whether the legend names it, so that a check of
            // the page can tell a plot with data from an empty one.
            let series = f
                .plot
                .drawn_series()
                .into_iter()
                .map(|(RGBColor(r, g, b), named)| format!("#{r:02x}{g:02x}{b:02x}:{}", u8::from(named)))
                .collect::<Vec<_>>()
                .join(" ");
            writeln!(
                h,
                "<figure id=\"fig-{name}\"{warning} data-series=\"{series}\" data-legend-left=\"{}\">{svg}<figcaption><b>{}</b>. {} (<a href=\"{name}.svg\">SVG</a>, \
                 <a href=\"{name}.png\">PNG</a>)</figcaption></figure>",
                f.plot.legend_left_px(),
                escape(&f.title),
                prose(&f.caption),
                name = f.name
            )
            .ok();
        }
        for (caption, header, rows) in &s.tables {
            write!(h, "<table><caption>{}</caption><tr>", escape(caption)).ok();
            for c in header {
                write!(h, "<th>{}</th>", escape(c)).ok();
            }
            writeln!(h, "</tr>").ok();
            for row in rows {
                write!(h, "<tr>").ok();
                for c in row {
                    write!(h, "<td>{}</td>", escape(c)).ok();
                }
                writeln!(h, "</tr>").ok();
            }
            writeln!(h, "</table>").ok();
        }
        writeln!(h, "</section>").ok();
    }
    writeln!(h, "</body></html>").ok();
    h
}
