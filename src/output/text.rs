//! Text tables for the terminal: aligned columns (comfy-table, no borders), numbers written
//! as a person reads them.

use comfy_table::{presets::NOTHING, CellAlignment, Table};

/// `x` to `sig` significant digits: plain from 10⁻³ up to 10⁵ ("1.043", "120", "0.0316"),
/// scientific outside ("3.4e-16", "2.1e5"); "0" for zero and "-" for a value that is not
/// finite. Trailing zeros of the plain form are dropped.
pub(crate) fn number(x: f64, sig: usize) -> String {
    let sig = sig.max(1);
    if !x.is_finite() {
        return "-".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    // The exponent after rounding, so that 99 999.7 is written as 1.00e5.
    let scientific = format!("{x:.*e}", sig - 1);
    let exponent = scientific.split('e').nth(1).and_then(|e| e.parse::<i32>().ok()).unwrap_or(0);
    if !(-3..5).contains(&exponent) {
        return scientific;
    }
    let decimals = (sig as i32 - 1 - exponent).max(0) as usize;
    let text = format!("{x:.decimals$}");
    match text.contains('.') {
        true => text.trim_end_matches('0').trim_end_matches('.').to_string(),
        false => text,
    }
}

/// An optional number: `number`, or "-".
pub(crate) fn maybe(x: Option<f64>, sig: usize) -> String {
    x.map_or_else(|| "-".into(), |v| number(v, sig))
}

/// `rows` under `header` in aligned columns, each line indented by `indent` spaces: a column
/// whose cells are all numbers (or "-") is right-aligned, any other left-aligned.
pub(crate) fn table(header: &[&str], rows: &[Vec<String>], indent: usize) -> String {
    let mut t = Table::new();
    t.load_preset(NOTHING);
    t.set_header(header.to_vec());
    for row in rows {
        t.add_row(row.clone());
    }
    let is_number = |c: &str| c == "-" || c.split_whitespace().next().is_some_and(|w| w.parse::<f64>().is_ok());
    for (i, column) in t.column_iter_mut().enumerate() {
        if !rows.is_empty() && rows.iter().all(|r| r.get(i).is_none_or(|c| is_number(c))) {
            column.set_cell_alignment(CellAlignment::Right);
        }
        column.set_padding((0, 2));
    }
    let pad = " ".repeat(indent);
    t.lines().map(|l| format!("{pad}{}\n", l.trim_end())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_a_person_writes_them() {
        assert_eq!(number(1.04318, 4), "1.043");
        assert_eq!(number(120.0, 4), "120");
        assert_eq!(number(0.0316228, 3), "0.0316");
        assert_eq!(number(3.4e-16, 2), "3.4e-16");
        assert_eq!(number(-0.072, 3), "-0.072");
        assert_eq!(number(2.1e5, 2), "2.1e5");
        assert_eq!(number(99_999.7, 3), "1.00e5");
        assert_eq!(number(0.0, 3), "0");
        assert_eq!(number(f64::NAN, 3), "-");
    }

    #[test]
    fn numeric_columns_align_right() {
        let rows = vec![vec!["ovtv_m_s2".to_string(), "0.5".into()], vec!["x".into(), "12.25".into()]];
        let text = table(&["metric", "value"], &rows, 2);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        // The numbers end in one column; the names start in one.
        let ends: Vec<usize> = lines.iter().map(|l| l.len()).collect();
        assert!(ends.iter().all(|&e| e == ends[0]), "{text}");
        assert!(lines.iter().all(|l| l.starts_with("  ") && !l.starts_with("   ")), "{text}");
    }
}
