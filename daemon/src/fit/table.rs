//! A small CSV reader that keeps line numbers, for the measurement files of [`super::samples`].
//!
//! Format: the first line that is neither blank nor a `#` comment is the header, a list of
//! column names separated by commas; every following non-blank, non-comment line is one record
//! with exactly as many fields. Fields are trimmed of surrounding spaces. Quoting is not
//! supported: a field holding `"` is refused rather than misread.

use thiserror::Error;

/// Why a CSV file cannot be read as a table. Every variant names the 1-based line.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TableError {
    /// No header line (the file is empty, blank or only comments).
    #[error("line {line}: the file is empty (expected a header line with the columns {expected})")]
    Empty {
        /// The last line read (0 for a file with no lines at all).
        line: usize,
        /// The required columns, comma separated.
        expected: String,
    },
    /// A header without data records.
    #[error("line {line}: no data rows after the header")]
    NoRows {
        /// The header's line.
        line: usize,
    },
    /// A required column is not in the header.
    #[error("line {line}: missing column \"{column}\" (the header must name {expected})")]
    MissingColumn {
        /// The header's line.
        line: usize,
        /// The missing column.
        column: String,
        /// The required columns, comma separated.
        expected: String,
    },
    /// A column not in the format.
    #[error("line {line}: unknown column \"{column}\" (the format has {expected})")]
    UnknownColumn {
        /// The header's line.
        line: usize,
        /// The unknown column.
        column: String,
        /// The format's columns, comma separated.
        expected: String,
    },
    /// A column named twice.
    #[error("line {line}: column \"{column}\" appears twice")]
    DuplicateColumn {
        /// The header's line.
        line: usize,
        /// The repeated column.
        column: String,
    },
    /// A record with too few or too many fields.
    #[error("line {line}: expected {expected} fields, found {found}")]
    FieldCount {
        /// The record's line.
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in the record.
        found: usize,
    },
    /// A quoted field.
    #[error("line {line}: quoted fields are not supported (found '\"')")]
    Quoted {
        /// The record's line.
        line: usize,
    },
    /// A field that should be a number is not one.
    #[error("line {line}: column \"{column}\": \"{text}\" is not a number")]
    NotANumber {
        /// The record's line.
        line: usize,
        /// The column.
        column: String,
        /// The field as written.
        text: String,
    },
    /// A number that is NaN or infinite.
    #[error("line {line}: column \"{column}\": {text} is not a finite number")]
    NotFinite {
        /// The record's line.
        line: usize,
        /// The column.
        column: String,
        /// The field as written.
        text: String,
    },
    /// An empty field.
    #[error("line {line}: column \"{column}\" is empty")]
    EmptyField {
        /// The record's line.
        line: usize,
        /// The column.
        column: String,
    },
}

/// One record: its line and its fields in the order of the table's columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// 1-based line number in the file.
    pub line: usize,
    fields: Vec<String>,
}

impl Record {
    /// The field of column `index` (as given to [`Table::parse`]) as text, refused when empty.
    /// (An index past the columns reads as an empty field.)
    pub fn text(&self, index: usize, columns: &[&str]) -> Result<&str, TableError> {
        let t = self.fields.get(index).map_or("", String::as_str);
        if t.is_empty() {
            return Err(TableError::EmptyField { line: self.line, column: column_name(columns, index) });
        }
        Ok(t)
    }

    /// The field of column `index` as a finite number.
    pub fn number(&self, index: usize, columns: &[&str]) -> Result<f64, TableError> {
        let t = self.text(index, columns)?;
        let v: f64 = t.parse().map_err(|_| TableError::NotANumber {
            line: self.line,
            column: column_name(columns, index),
            text: t.to_string(),
        })?;
        if !v.is_finite() {
            return Err(TableError::NotFinite {
                line: self.line,
                column: column_name(columns, index),
                text: t.to_string(),
            });
        }
        Ok(v)
    }
}

/// A parsed table: its records, fields reordered to the caller's column order.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The records, in file order.
    pub records: Vec<Record>,
}

fn column_name(columns: &[&str], index: usize) -> String {
    columns.get(index).map_or_else(|| format!("column {index}"), |c| c.to_string())
}

fn is_skipped(line: &str) -> bool {
    let t = line.trim();
    t.is_empty() || t.starts_with('#')
}

impl Table {
    /// Parses `text` whose header must hold exactly the names in `columns` (any order); each
    /// record's fields are returned in the order of `columns`.
    pub fn parse(text: &str, columns: &[&str]) -> Result<Self, TableError> {
        let expected = columns.join(", ");
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !is_skipped(l));
        let Some((header_line, header)) = lines.next() else {
            return Err(TableError::Empty { line: text.lines().count(), expected });
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        for (i, n) in names.iter().enumerate() {
            if !columns.contains(n) {
                return Err(TableError::UnknownColumn { line: header_line, column: n.to_string(), expected });
            }
            if names[..i].contains(n) {
                return Err(TableError::DuplicateColumn { line: header_line, column: n.to_string() });
            }
        }
        let mut order = Vec::with_capacity(columns.len());
        for c in columns {
            let at = names.iter().position(|n| n == c).ok_or_else(|| TableError::MissingColumn {
                line: header_line,
                column: c.to_string(),
                expected: expected.clone(),
            })?;
            order.push(at);
        }
        let mut records = Vec::new();
        for (line, l) in lines {
            if l.contains('"') {
                return Err(TableError::Quoted { line });
            }
            let fields: Vec<&str> = l.split(',').map(str::trim).collect();
            if fields.len() != names.len() {
                return Err(TableError::FieldCount { line, expected: names.len(), found: fields.len() });
            }
            let fields = order.iter().map(|&i| fields.get(i).map_or_else(String::new, |f| f.to_string())).collect();
            records.push(Record { line, fields });
        }
        if records.is_empty() {
            return Err(TableError::NoRows { line: header_line });
        }
        Ok(Self { records })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLS: &[&str] = &["a", "b"];

    #[test]
    fn reorders_columns_and_keeps_lines() {
        let t = Table::parse("# comment\nb, a\n\n2, 1\n4,3\n", COLS).unwrap();
        assert_eq!(t.records.len(), 2);
        assert_eq!(t.records[0].line, 4);
        assert_eq!(t.records[1].line, 5);
        assert_eq!(t.records[1].number(0, COLS).unwrap(), 3.0);
        assert_eq!(t.records[1].number(1, COLS).unwrap(), 4.0);
    }

    #[test]
    fn refuses_malformed_tables_naming_the_line() {
        let err = |text: &str| Table::parse(text, COLS).unwrap_err();
        assert_eq!(err(""), TableError::Empty { line: 0, expected: "a, b".into() });
        assert!(matches!(err("\n# only a comment\n"), TableError::Empty { line: 2, .. }));
        assert_eq!(err("a,b\n"), TableError::NoRows { line: 1 });
        assert!(matches!(err("a\n1\n"), TableError::MissingColumn { line: 1, ref column, .. } if column == "b"));
        assert!(matches!(err("a,b,c\n1,2,3\n"), TableError::UnknownColumn { line: 1, .. }));
        assert!(matches!(err("a,a,b\n"), TableError::DuplicateColumn { line: 1, .. }));
        assert_eq!(err("a,b\n1,2\n1\n"), TableError::FieldCount { line: 3, expected: 2, found: 1 });
        assert_eq!(err("a,b\n1,\"2\"\n"), TableError::Quoted { line: 2 });
        let t = Table::parse("a,b\n1,x\n1,NaN\n1,\n", COLS).unwrap();
        assert!(matches!(t.records[0].number(1, COLS), Err(TableError::NotANumber { line: 2, .. })));
        assert!(matches!(t.records[1].number(1, COLS), Err(TableError::NotFinite { line: 3, .. })));
        assert!(matches!(t.records[2].number(1, COLS), Err(TableError::EmptyField { line: 4, .. })));
        assert!(err("").to_string().starts_with("line 0:"));
    }
}
