//! Numeric CSV tables with a header (recordings, reference trajectories): columns found by name,
//! every cell a finite number, errors naming the line, the column and the value.
//!
//! The first non-blank line is the header (a UTF-8 byte-order mark is skipped); blank lines are
//! skipped; a column name may appear once. Joint columns are named `LONG_i_UNIT` or `SHORTi`
//! (`q_3_rad` or `q3`), i = 1…6, as in the simulator's own `timeseries.csv`.

use controllers::DOF;

/// A problem at one line of a table.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TableError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong (names the column and value).
    pub message: String,
}

/// A parsed table: header and the cells of every data row.
#[derive(Clone, Debug)]
pub struct CsvTable<'a> {
    header: Vec<&'a str>,
    header_line: usize,
    rows: Vec<(usize, Vec<&'a str>)>,
}

/// One data row.
#[derive(Clone, Copy, Debug)]
pub struct Row<'t, 'a> {
    /// 1-based line of the row.
    pub line: usize,
    cells: &'t [&'a str],
    header: &'t [&'a str],
}

impl<'a> CsvTable<'a> {
    /// Splits `text` into header and rows.
    ///
    /// # Errors
    /// An empty text, or a column name given twice.
    pub fn parse(text: &'a str) -> Result<CsvTable<'a>, TableError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (index, header_text) = lines.next().ok_or_else(|| TableError {
            line: 1,
            message: "empty file: expected a header line".into(),
        })?;
        let header_line = index + 1;
        let header: Vec<&str> = header_text
            .trim_start_matches('\u{feff}')
            .split(',')
            .map(str::trim)
            .collect();
        if let Some((k, name)) = header
            .iter()
            .enumerate()
            .find(|(k, n)| header[..*k].contains(n))
        {
            return Err(TableError {
                line: header_line,
                message: format!("column `{name}` appears twice (column {})", k + 1),
            });
        }
        let rows = lines
            .map(|(k, l)| (k + 1, l.split(',').map(str::trim).collect()))
            .collect();
        Ok(CsvTable {
            header,
            header_line,
            rows,
        })
    }

    /// The header's line (1-based).
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// The index of the first of `names` in the header.
    pub fn column(&self, names: &[&str]) -> Option<usize> {
        names
            .iter()
            .find_map(|n| self.header.iter().position(|h| h == n))
    }

    /// The columns `LONG_i_UNIT` (or `SHORTi`) of joints 1…6, `None` if any joint's is missing.
    pub fn joint_columns(&self, long: &str, unit: &str, short: &str) -> Option<[usize; DOF]> {
        let mut out = [0; DOF];
        for (i, slot) in out.iter_mut().enumerate() {
            let j = i + 1;
            *slot = self.column(&[&format!("{long}_{j}_{unit}"), &format!("{short}{j}")])?;
        }
        Some(out)
    }

    /// The time column `t_s` (or `t`) and the position columns `q_i_rad` (or `qi`).
    ///
    /// # Errors
    /// At the header line, naming the missing column.
    pub fn time_and_position_columns(&self) -> Result<(usize, [usize; DOF]), TableError> {
        let err = |message: &str| TableError {
            line: self.header_line,
            message: message.to_string(),
        };
        let t = self
            .column(&["t_s", "t"])
            .ok_or_else(|| err("no time column `t_s` (or `t`)"))?;
        let q = self
            .joint_columns("q", "rad", "q")
            .ok_or_else(|| err("missing a position column `q_i_rad` (or `qi`), i = 1…6"))?;
        Ok((t, q))
    }

    /// Whether some joint has a `LONG_i_UNIT` or `SHORTi` column (to tell "absent" from
    /// "incomplete").
    pub fn has_any_joint_column(&self, long: &str, unit: &str, short: &str) -> bool {
        (1..=DOF).any(|j| {
            self.column(&[&format!("{long}_{j}_{unit}"), &format!("{short}{j}")])
                .is_some()
        })
    }

    /// The data rows in file order.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_, 'a>> {
        self.rows.iter().map(|(line, cells)| Row {
            line: *line,
            cells,
            header: &self.header,
        })
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True if there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

impl Row<'_, '_> {
    /// The finite number in column `c`.
    ///
    /// # Errors
    /// A missing cell, a cell that is not a number, or a non-finite one, naming the column.
    pub fn value(&self, c: usize) -> Result<f64, TableError> {
        let err = |message| TableError {
            line: self.line,
            message,
        };
        let name = self.header.get(c).copied().unwrap_or("?");
        let cell = self.cells.get(c).ok_or_else(|| {
            err(format!(
                "column `{name}` missing ({} cells)",
                self.cells.len()
            ))
        })?;
        let v: f64 = cell
            .parse()
            .map_err(|_| err(format!("`{name}` = {cell:?} is not a number")))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(err(format!("`{name}` = {cell} is not finite")))
        }
    }

    /// The numbers in the six columns `cols`.
    ///
    /// # Errors
    /// As [`Row::value`].
    pub fn joints(&self, cols: &[usize; DOF]) -> Result<[f64; DOF], TableError> {
        let mut out = [0.0; DOF];
        for (o, &c) in out.iter_mut().zip(cols) {
            *o = self.value(c)?;
        }
        Ok(out)
    }
}
