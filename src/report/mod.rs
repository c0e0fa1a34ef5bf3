//! `report`: the source study's figures and tables drawn from any complete dataset, plus the
//! model's own responses, as one self-contained HTML page (figures inline as SVG) and each
//! figure as SVG and PNG. A section whose data the dataset lacks says so in one line.

mod comfort;
mod data;
mod exposure;
mod factors;
pub mod figure;
mod holding;
mod html;
mod model;
mod organs;
mod population;
mod seat;
mod sickness;
mod wavelengths;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::analysis::analyze::{analyze_tables, open_complete, read_tables, ANALYZED_TABLES};
use crate::error::{Error, Result};
use crate::output::dataset::{write_atomic, Manifest};
use crate::output::schema::DatasetTable;
use crate::output::table::column_str;
pub use data::ReportOptions;
use data::{Data, Rides};
pub use html::Section;

/// What was written.
#[derive(Debug, Clone)]
pub(crate) struct ReportSummary {
    pub(crate) index: PathBuf,
    pub(crate) figures: usize,
    /// Sections left out, each with the one line the page shows.
    pub(crate) absent: Vec<String>,
}

/// Write the report of the dataset in `dir` into `out` (the CLI's default: `dir/report/`):
/// `index.html`, and every figure as SVG and PNG. Nothing else is written, into the dataset or
/// elsewhere.
pub(crate) fn write_report(dir: &Path, out: &Path, options: &ReportOptions) -> Result<ReportSummary> {
    let (manifest, sections) = build_sections(dir, options)?;
    // Written beside and swapped in whole: no half-written report, no stale figure of an
    // earlier one.
    let name = out.file_name().map_or_else(|| "report".into(), |n| n.to_string_lossy().into_owned());
    let partial = out.with_file_name(format!(".{name}-partial"));
    if partial.exists() {
        std::fs::remove_dir_all(&partial).map_err(|e| Error::io(&partial, "remove", e))?;
    }
    std::fs::create_dir_all(&partial).map_err(|e| Error::io(&partial, "create", e))?;
    let mut figures = 0;
    let mut svgs: BTreeMap<String, String> = BTreeMap::new();
    for f in sections.iter().flat_map(|s| &s.figures) {
        let svg = f.svg()?;
        write_atomic(&partial.join(format!("{}.svg", f.name)), svg.as_bytes())?;
        f.png(&partial.join(format!("{}.png", f.name)))?;
        svgs.insert(f.name.clone(), svg);
        figures += 1;
    }
    let page = html::page(&manifest, dir, &sections, &svgs);
    write_atomic(&partial.join("index.html"), page.as_bytes())?;
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(|e| Error::io(out, "remove", e))?;
    }
    std::fs::rename(&partial, out).map_err(|e| Error::io(out, "create", e))?;
    let index = out.join("index.html");
    let absent = sections.iter().filter_map(|s| s.absent.clone()).collect();
    Ok(ReportSummary { index, figures, absent })
}

/// Every section of the report of the dataset in `dir` (runs `analyze` on the same tables),
/// with its figures as data.
pub fn build_sections(dir: &Path, options: &ReportOptions) -> Result<(Manifest, Vec<Section>)> {
    let (dataset, manifest) = open_complete(dir)?;
    let mut names = ANALYZED_TABLES.to_vec();
    names.push(DatasetTable::Spectra);
    let mut tables = read_tables(&dataset, &manifest, &names)?;
    let analysis = analyze_tables(&dataset, &manifest, &tables, options.msi)?;
    let mut take = |table: DatasetTable| tables.remove(&table).unwrap_or_default();
    let data = Data {
        analysis,
        scenarios: take(DatasetTable::Scenarios),
        organs: take(DatasetTable::Organs),
        dose: take(DatasetTable::Dose),
        sensitivity: take(DatasetTable::Sensitivity),
        spectra: take(DatasetTable::Spectra),
        manifest,
    };
    let rides = Rides::read(&data.scenarios)?;
    let sections = vec![
        comfort::comfort(&data, &rides)?,
        sickness::sickness(&data, &rides)?,
        exposure::exposure(&data)?,
        organs::organs(&data, &rides, options)?,
        holding::road_holding(&data, &rides)?,
        seat::seat(&data, &rides)?,
        factors::design_factors(&data)?,
        population::population(&data)?,
        wavelengths::wavelengths(&data, &rides)?,
        model::model(&data, &rides, options)?,
    ];
    Ok((data.manifest, sections))
}
