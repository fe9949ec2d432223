//! Reports, the one way every run of the three crates shows its results: markdown tables
//! ([`Table`]), plotters figures ([`figure`]), all written atomically, and the chapters'
//! results documents gathered from the runs' reports ([`results`]).

pub mod figure;
pub mod results;

pub use figure::{draw_legend, extent, line_swatch, padded_range, render_svg, write_svg, Canvas};

/// Errors of drawing and writing a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// Values a chart's axis cannot show (none, not finite, or spanning more than an f64).
    #[error("{what}: {reason}")]
    Axis {
        /// The figure or series.
        what: String,
        /// Why.
        reason: String,
    },
    /// plotters could not draw.
    #[error("drawing: {0}")]
    Draw(String),
    /// A report's source, such as a run's `report.md`, could not be read.
    #[error("reading {path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// Writing the report.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for ReportError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        Self::Draw(e.to_string())
    }
}

/// `lines` as a section of another report: every markdown heading `levels` deeper, each line
/// ending in a newline.
pub fn nest_headings<'a>(lines: impl IntoIterator<Item = &'a str>, levels: usize) -> String {
    let deeper = "#".repeat(levels);
    let mut out = String::new();
    for line in lines {
        if line.starts_with('#') {
            out.push_str(&deeper);
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// A markdown table: a header row, then rows of cells, each cell as given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with the columns `header`.
    pub fn new<S: ToString>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(|h| h.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row of `cells`.
    pub fn row<S: ToString>(&mut self, cells: impl IntoIterator<Item = S>) -> &mut Self {
        self.rows
            .push(cells.into_iter().map(|c| c.to_string()).collect());
        self
    }

    /// Rows added so far.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether it has no row.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The table as markdown: `| a | b |`, the `|---|---|` rule, one line per row, each line
    /// ending in a newline.
    pub fn to_markdown(&self) -> String {
        let line = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
        let mut out = line(&self.header);
        out.push_str(&format!("|{}\n", "---|".repeat(self.header.len())));
        for row in &self.rows {
            out.push_str(&line(row));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_markdown_with_its_rule() {
        let mut t = Table::new(["model", "AUC"]);
        t.row(["EMI", "0.81"]).row(["Itti", "0.80"]);
        assert_eq!(
            t.to_markdown(),
            "| model | AUC |\n|---|---|\n| EMI | 0.81 |\n| Itti | 0.80 |\n"
        );
        assert_eq!(t.len(), 2);
    }
}
