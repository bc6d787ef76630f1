//! The studies' tables, written twice from one set of cells: as CSV at full precision
//! (the data) and as Markdown rounded to six significant digits (for reading).

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Cell {
    /// Words.
    Text(String),
    /// A number.
    Number(f64),
    /// Nothing (a quantity a column does not have).
    Empty,
}

impl From<f64> for Cell {
    fn from(v: f64) -> Cell {
        Cell::Number(v)
    }
}

impl From<usize> for Cell {
    fn from(v: usize) -> Cell {
        Cell::Number(v as f64)
    }
}

impl From<String> for Cell {
    fn from(v: String) -> Cell {
        Cell::Text(v)
    }
}

impl From<&str> for Cell {
    fn from(v: &str) -> Cell {
        Cell::Text(v.to_string())
    }
}

impl<T: Into<Cell>> From<Option<T>> for Cell {
    fn from(v: Option<T>) -> Cell {
        v.map_or(Cell::Empty, Into::into)
    }
}

/// A table: a header row and rows of cells.
#[derive(Debug, Clone, Default)]
pub(super) struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<Cell>>,
}

/// `v` to six significant digits: fixed point between 1e-3 and 1e5, else scientific.
pub(super) fn rounded(v: f64) -> String {
    let magnitude = v.abs();
    if v == 0.0 || !v.is_finite() || (v.fract() == 0.0 && magnitude < 1e15) {
        // Counts, and exact whole numbers, as they are.
        format!("{v}")
    } else if (1e-3..1e5).contains(&magnitude) {
        let decimals = (5 - magnitude.log10().floor() as i64).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.5e}")
    }
}

impl Table {
    /// The table as CSV: numbers in Rust's shortest round-trip form, words quoted where
    /// they hold a comma, a quote or a line break.
    pub(super) fn csv(&self) -> String {
        let quote = |t: &str| {
            if t.contains([',', '"', '\n']) {
                format!("\"{}\"", t.replace('"', "\"\""))
            } else {
                t.to_string()
            }
        };
        let line = |cells: Vec<String>| cells.join(",") + "\n";
        let mut csv = line(self.header.iter().map(|h| quote(h)).collect());
        for row in &self.rows {
            csv += &line(
                row.iter()
                    .map(|c| match c {
                        Cell::Text(t) => quote(t),
                        Cell::Number(v) => format!("{v}"),
                        Cell::Empty => String::new(),
                    })
                    .collect(),
            );
        }
        csv
    }

    /// The table as Markdown, numbers [`rounded`].
    pub(super) fn markdown(&self) -> String {
        let escape = |t: &str| t.replace('|', "\\|");
        let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
        let mut text = line(self.header.iter().map(|h| escape(h)).collect());
        text += &line(vec!["---".to_string(); self.header.len()]);
        for row in &self.rows {
            text += &line(
                row.iter()
                    .map(|c| match c {
                        Cell::Text(t) => escape(t),
                        Cell::Number(v) => rounded(*v),
                        Cell::Empty => String::new(),
                    })
                    .collect(),
            );
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_to_six_significant_digits() {
        assert_eq!(rounded(0.33436854066464816), "0.334369");
        assert_eq!(rounded(3.6525e-4), "3.65250e-4");
        assert_eq!(rounded(4.15), "4.15000");
        assert_eq!(rounded(123456.7), "1.23457e5");
        assert_eq!(rounded(34.0), "34");
        assert_eq!(rounded(-0.0151), "-0.0151000");
        assert_eq!(rounded(0.0), "0");
    }

    #[test]
    fn both_forms_hold_the_same_cells() {
        let table = Table {
            header: vec!["quantity".into(), "a, b".into()],
            rows: vec![
                vec!["objective".into(), 0.5.into()],
                vec!["status".into(), Cell::Empty],
                vec!["note".into(), "x | \"y\"".into()],
            ],
        };
        assert_eq!(
            table.csv(),
            "quantity,\"a, b\"\nobjective,0.5\nstatus,\nnote,\"x | \"\"y\"\"\"\n"
        );
        assert_eq!(
            table.markdown(),
            "| quantity | a, b |\n| --- | --- |\n| objective | 0.500000 |\n| status |  |\n| note | x \\| \"y\" |\n"
        );
    }
}
