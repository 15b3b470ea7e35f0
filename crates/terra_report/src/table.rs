//! The "thesis beside ours" markdown tables (Tables 3-1, 3-2, 5-1, 5-2
//! and the like): one renderer ([`ThesisTable`]) and the cell texts
//! ([`Stat`], [`thesis_text`]).

use serde::Serialize;

use crate::stats::{MeanStd, ci_text};

/// A markdown table: a header row and body rows of text cells. An empty
/// cell renders as `| |`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ThesisTable {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    right_aligned: Vec<usize>,
}

impl ThesisTable {
    /// A table with these column titles.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Self {
        ThesisTable {
            header: header.iter().map(|s| s.as_ref().to_string()).collect(),
            rows: Vec::new(),
            right_aligned: Vec::new(),
        }
    }

    /// Right-align these columns (`---:` in the rule under the header), as
    /// for columns of numbers.
    pub fn align_right(&mut self, columns: impl IntoIterator<Item = usize>) -> &mut Self {
        self.right_aligned.extend(columns);
        self
    }

    /// Append a body row (shorter rows are padded with empty cells when
    /// rendered, longer ones keep their cells).
    pub fn row<I, S>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.rows.push(cells.into_iter().map(Into::into).collect());
        self
    }

    /// Number of body rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no body rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The table as markdown, one line per row, each ending in `\n`.
    pub fn markdown(&self) -> String {
        let cols = self.header.len();
        let mut s = line(&self.header, cols);
        s.push('|');
        for k in 0..cols {
            s.push_str(if self.right_aligned.contains(&k) {
                "---:|"
            } else {
                "---|"
            });
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&line(r, cols));
        }
        s
    }
}

fn line(cells: &[String], cols: usize) -> String {
    let mut s = String::from("|");
    for k in 0..cols.max(cells.len()) {
        match cells.get(k).map(String::as_str) {
            None | Some("") => s.push_str(" |"),
            Some(c) => {
                s.push(' ');
                s.push_str(c);
                s.push_str(" |");
            }
        }
    }
    s.push('\n');
    s
}

/// Which figure of a [`MeanStd`] a table row shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stat {
    /// The mean with its 95 % interval.
    Mean,
    /// The standard deviation with its 95 % interval.
    Std,
}

impl Stat {
    /// The cell text of `m` (`scale` 100: percentages).
    pub fn text(self, m: &MeanStd, scale: f64) -> String {
        match self {
            Stat::Mean => m.mean_text(scale),
            Stat::Std => m.std_text(scale),
        }
    }
}

/// A thesis value `[value, lower, upper]` as `value [lower – upper]`.
pub fn thesis_text(v: [f64; 3], scale: f64) -> String {
    ci_text(Some(v[0]), Some([v[1], v[2]]), scale)
}

/// One column of a `%TP` / `%FP` table (Tables 3-1, 5-1, 5-2): each rate
/// over data sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateColumn {
    /// Column title.
    pub name: String,
    /// %TP over data sets.
    pub true_positive: MeanStd,
    /// %FP over data sets.
    pub false_positive: MeanStd,
    /// %TP/(%TP + %FP) over data sets.
    pub tp_over_tp_plus_fp: MeanStd,
}

/// The thesis's numbers for one [`RateColumn`]: `[value, lower, upper]`
/// fractions per row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThesisRates {
    /// Mean %TP.
    pub mean_tp: [f64; 3],
    /// St. dev. of %TP.
    pub std_tp: [f64; 3],
    /// Mean %FP.
    pub mean_fp: [f64; 3],
    /// St. dev. of %FP.
    pub std_fp: [f64; 3],
    /// Mean %TP/(%TP+%FP).
    pub mean_ratio: [f64; 3],
    /// St. dev. of %TP/(%TP+%FP).
    pub std_ratio: [f64; 3],
}

/// One row of a rate table: its label, the statistic it shows, the scale
/// (100: percent) and where its numbers come from.
#[derive(Debug, Clone, Copy)]
pub struct RateRow {
    /// Row label, as in the thesis.
    pub label: &'static str,
    /// Mean or standard deviation.
    pub stat: Stat,
    /// 100 for percentages, 1 for ratios.
    pub scale: f64,
    /// Our value.
    pub ours: fn(&RateColumn) -> &MeanStd,
    /// The thesis's value.
    pub thesis: fn(&ThesisRates) -> [f64; 3],
}

impl RateRow {
    /// Our cell text.
    pub fn ours_text(&self, c: &RateColumn) -> String {
        self.stat.text((self.ours)(c), self.scale)
    }

    /// The thesis's cell text.
    pub fn thesis_text(&self, t: &ThesisRates) -> String {
        thesis_text((self.thesis)(t), self.scale)
    }
}

/// The six rows of Tables 3-1, 5-1 and 5-2.
pub const RATE_ROWS: [RateRow; 6] = [
    RateRow {
        label: "Mean % True Positive",
        stat: Stat::Mean,
        scale: 100.0,
        ours: |c| &c.true_positive,
        thesis: |t| t.mean_tp,
    },
    RateRow {
        label: "St. Dev. of % True Positive",
        stat: Stat::Std,
        scale: 100.0,
        ours: |c| &c.true_positive,
        thesis: |t| t.std_tp,
    },
    RateRow {
        label: "Mean % False Positive",
        stat: Stat::Mean,
        scale: 100.0,
        ours: |c| &c.false_positive,
        thesis: |t| t.mean_fp,
    },
    RateRow {
        label: "St. Dev. of % False Positive",
        stat: Stat::Std,
        scale: 100.0,
        ours: |c| &c.false_positive,
        thesis: |t| t.std_fp,
    },
    RateRow {
        label: "Mean %TP/(%TP + %FP)",
        stat: Stat::Mean,
        scale: 1.0,
        ours: |c| &c.tp_over_tp_plus_fp,
        thesis: |t| t.mean_ratio,
    },
    RateRow {
        label: "St. Dev. of %TP/(%TP + %FP)",
        stat: Stat::Std,
        scale: 1.0,
        ours: |c| &c.tp_over_tp_plus_fp,
        thesis: |t| t.std_ratio,
    },
];

/// The "Warnings" section of a markdown report: `\n## Warnings\n\n` and one
/// bullet per warning, at most `shown` of them and then a line pointing to
/// `json_name` for the rest; empty without warnings.
///
/// ```
/// let w: Vec<String> = (0..3).map(|k| format!("w{k}")).collect();
/// let md = terra_report::table::warnings_section(&w, 2, "x.json");
/// assert_eq!(md, "\n## Warnings\n\n* w0\n* w1\n* ... 1 more in x.json\n");
/// assert!(terra_report::table::warnings_section::<&str>(&[], 2, "x.json").is_empty());
/// ```
pub fn warnings_section<S: AsRef<str>>(warnings: &[S], shown: usize, json_name: &str) -> String {
    if warnings.is_empty() {
        return String::new();
    }
    let mut s = String::from("\n## Warnings\n\n");
    for w in warnings.iter().take(shown) {
        s.push_str("* ");
        s.push_str(w.as_ref());
        s.push('\n');
    }
    if warnings.len() > shown {
        s.push_str(&format!(
            "* ... {} more in {json_name}\n",
            warnings.len() - shown
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_markdown_with_empty_cells() {
        let mut t = ThesisTable::new(&["", "thesis", "ours"]);
        t.row(["Mean", "95.1 % [93.1 – 97.1]", "—"]).row(["short"]);
        assert_eq!(
            t.markdown(),
            "| | thesis | ours |\n|---|---|---|\n| Mean | 95.1 % [93.1 – 97.1] | — |\n| short | | |\n"
        );
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn right_aligned_columns() {
        let mut t = ThesisTable::new(&["terrain", "runs", "source"]);
        t.align_right([1]).row(["sand", "12", "BorealTC"]);
        assert_eq!(
            t.markdown(),
            "| terrain | runs | source |\n|---|---:|---|\n| sand | 12 | BorealTC |\n"
        );
    }

    #[test]
    fn cell_texts() {
        assert_eq!(
            thesis_text([0.951, 0.931, 0.971], 100.0),
            "95.1 % [93.1 – 97.1]"
        );
        assert_eq!(thesis_text([0.95, 0.93, 0.97], 1.0), "0.95 [0.93 – 0.97]");
        let m = MeanStd::of(&[1.0, 1.0]);
        assert_eq!(Stat::Mean.text(&m, 1.0), "1.00 [1.00 – 1.00]");
    }
}
