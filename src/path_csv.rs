//! Dense Cartesian paths from CSV text: rows of timed poses for
//! [`Trajectory::from_poses`](crate::trajectory::Trajectory::from_poses).
//!
//! Two layouts, told apart by the header (names trimmed, in this order):
//! - `t,x,y,z,roll,pitch,yaw`: s, mm, rad (R = Rz(yaw)·Ry(pitch)·Rx(roll));
//! - `t,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z`: the rotation row-major, then mm. Each
//!   matrix must be a proper rotation within [`ROTATION_TOLERANCE`](crate::pose::ROTATION_TOLERANCE) (‖RᵀR − I‖_F); it is
//!   never projected onto one.
//!
//! Times must be finite and increase strictly. Lines starting with `#` are comments, blank
//! lines are skipped, fields may be padded with spaces. Every error names the line of the
//! text (from 1, the header is line 1) and the data row (from 1). Text in, rows out: the
//! caller reads the file.
//!
//! Parsing uses the `csv` crate (quoting, line endings, positions); the numbers are parsed
//! by `str::parse::<f64>` (Rust's shortest-round-trip-exact parser).
//!
//! ```
//! use redres::path_csv;
//! let text = "t,x,y,z,roll,pitch,yaw\n0,30,10,10,0,0,0\n1,31,10,10,0,0,0.5\n";
//! let rows = path_csv::parse(text).unwrap();
//! assert_eq!(rows.rows.len(), 2);
//! assert_eq!(rows.lines, vec![2, 3]);
//! let bad = "t,x,y,z,roll,pitch,yaw\n0,30,10,10,0,0,0\n0,31,10,10,0,0,0.5\n";
//! let e = path_csv::parse(bad).unwrap_err().to_string();
//! assert!(e.starts_with("line 3 (row 2)"), "{e}");
//! ```

use crate::error::KinematicsError;
use crate::pose::Pose;
use crate::trajectory::TimedPose;
use thiserror::Error as ThisError;

/// The header of the RPY layout.
pub const RPY_HEADER: [&str; 7] = ["t", "x", "y", "z", "roll", "pitch", "yaw"];

/// The header of the rotation-matrix layout.
pub const MATRIX_HEADER: [&str; 13] = [
    "t", "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33", "x", "y", "z",
];

/// Which of the two layouts a text uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// `t,x,y,z,roll,pitch,yaw`.
    Rpy,
    /// `t,r11,…,r33,x,y,z`.
    Matrix,
}

impl Layout {
    fn columns(self) -> &'static [&'static str] {
        match self {
            Layout::Rpy => &RPY_HEADER,
            Layout::Matrix => &MATRIX_HEADER,
        }
    }
}

/// The parsed rows and where each came from.
#[derive(Debug, Clone, PartialEq)]
pub struct PathRows {
    /// The layout found in the header.
    pub layout: Layout,
    /// The timed poses, in file order.
    pub rows: Vec<TimedPose>,
    /// The text line (from 1) of each row, to name a row in a later error (e.g. the
    /// `index` of a [`crate::trajectory::TrajectoryError`] is an index into these).
    pub lines: Vec<u64>,
}

/// What is wrong with one row.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum RowProblem {
    /// Not as many fields as header columns.
    #[error("{got} fields, the header has {expected}")]
    FieldCount {
        /// Columns in the header.
        expected: usize,
        /// Fields in the row.
        got: usize,
    },
    /// A field that is not a number.
    #[error("column `{column}`: {text:?} is not a number")]
    NotANumber {
        /// The column's name.
        column: &'static str,
        /// The field as written.
        text: String,
    },
    /// A number that is NaN or infinite.
    #[error("column `{column}`: {value} is not finite")]
    NonFinite {
        /// The column's name.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// A rotation matrix that is not a proper rotation.
    #[error("r11..r33 is not a proper rotation: |RᵀR − I| = {deviation:.3e}, det = {det:.6} (tolerance {tolerance:.0e}, det must be > 0)")]
    NotARotation {
        /// ‖RᵀR − I‖_F.
        deviation: f64,
        /// det R.
        det: f64,
        /// The tolerance applied to `deviation`.
        tolerance: f64,
    },
    /// A time not after the previous row's.
    #[error(
        "time {t} s is not after the previous row's {previous} s (times must increase strictly)"
    )]
    TimeNotIncreasing {
        /// This row's time.
        t: f64,
        /// The previous row's time.
        previous: f64,
    },
}

/// Why a CSV path was refused.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum PathCsvError {
    /// The header is neither layout.
    #[error("line 1: header {found:?} is neither `t,x,y,z,roll,pitch,yaw` nor `t,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z`")]
    Header {
        /// The header as read (fields joined by commas).
        found: String,
    },
    /// A row is wrong.
    #[error("line {line} (row {row}): {problem}")]
    Row {
        /// Text line, from 1.
        line: u64,
        /// Data row, from 1.
        row: usize,
        /// What is wrong.
        problem: RowProblem,
    },
    /// The CSV reader failed (e.g. invalid UTF-8 or quoting) at a line.
    #[error("line {line}: {reason}")]
    Syntax {
        /// Text line, from 1.
        line: u64,
        /// The reader's message.
        reason: String,
    },
    /// Fewer than two data rows.
    #[error("a path needs at least 2 rows, got {got}")]
    TooFewRows {
        /// Rows found.
        got: usize,
    },
}

/// The line (from 1) holding byte `byte` of `text`.
fn line_at(text: &str, byte: u64) -> u64 {
    let end = (byte as usize).min(text.len());
    1 + text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64
}

/// Where the record the reader placed at `byte` really starts: past the blank lines and
/// comment lines the reader skipped (its position is where it started looking).
fn record_start(text: &str, byte: u64) -> usize {
    let b = text.as_bytes();
    let mut i = (byte as usize).min(b.len());
    while i < b.len() {
        match b[i] {
            b'\n' | b'\r' => i += 1,
            b'#' => match b[i..].iter().position(|&c| c == b'\n') {
                Some(k) => i += k + 1,
                None => i = b.len(),
            },
            _ => break,
        }
    }
    i
}

fn syntax(e: &csv::Error, text: &str) -> PathCsvError {
    PathCsvError::Syntax {
        line: e.position().map_or(1, |p| line_at(text, p.byte())),
        reason: e.to_string(),
    }
}

/// Parse CSV text into timed poses (see the module docs for the layouts and the checks).
pub fn parse(text: &str) -> Result<PathRows, PathCsvError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| syntax(&e, text))?.clone();
    let names: Vec<&str> = header.iter().collect();
    let layout = if names == RPY_HEADER {
        Layout::Rpy
    } else if names == MATRIX_HEADER {
        Layout::Matrix
    } else {
        return Err(PathCsvError::Header {
            found: names.join(","),
        });
    };
    let columns = layout.columns();
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    let mut values = vec![0.0; columns.len()];
    let (mut counted_to, mut counted_lines) = (0usize, 0u64);
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| syntax(&e, text))?;
        // The line from the record's byte offset: the reader's own line count skips
        // blank lines.
        let byte = record_start(text, record.position().map_or(0, |p| p.byte()));
        let upto = byte.clamp(counted_to, text.len());
        counted_lines += text.as_bytes()[counted_to..upto]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        counted_to = upto;
        let line = counted_lines + 1;
        let row = i + 1;
        let fail = |problem| PathCsvError::Row { line, row, problem };
        if record.len() != columns.len() {
            return Err(fail(RowProblem::FieldCount {
                expected: columns.len(),
                got: record.len(),
            }));
        }
        for ((v, field), &column) in values.iter_mut().zip(record.iter()).zip(columns) {
            *v = field.parse::<f64>().map_err(|_| {
                fail(RowProblem::NotANumber {
                    column,
                    text: field.to_string(),
                })
            })?;
            if !v.is_finite() {
                return Err(fail(RowProblem::NonFinite { column, value: *v }));
            }
        }
        let t = values[0];
        if let Some(prev) = rows.last().map(|r: &TimedPose| r.t) {
            if !(t > prev) {
                return Err(fail(RowProblem::TimeNotIncreasing { t, previous: prev }));
            }
        }
        let pose = Pose::from_slice(&values[1..]).map_err(|e| match e {
            KinematicsError::NotARotation {
                deviation,
                det,
                tolerance,
            } => fail(RowProblem::NotARotation {
                deviation,
                det,
                tolerance,
            }),
            // Finite numbers of the right count: from_slice has no other failure; keep
            // its message should that change.
            other => PathCsvError::Syntax {
                line,
                reason: other.to_string(),
            },
        })?;
        rows.push(TimedPose { t, pose });
        lines.push(line);
    }
    if rows.len() < 2 {
        return Err(PathCsvError::TooFewRows { got: rows.len() });
    }
    Ok(PathRows {
        layout,
        rows,
        lines,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_refusal_names_its_line_and_row() {
        let head = "t,x,y,z,roll,pitch,yaw\n0,30,10,10,0,0,0\n";
        for (row, want) in [
            ("1,30,10\n", "line 3 (row 2): 3 fields, the header has 7"),
            (
                "1,30,10,abc,0,0,0\n",
                "line 3 (row 2): column `z`: \"abc\" is not a number",
            ),
            (
                "1,30,10,inf,0,0,0\n",
                "line 3 (row 2): column `z`: inf is not finite",
            ),
            (
                "-1,30,10,10,0,0,0\n",
                "line 3 (row 2): time -1 s is not after",
            ),
        ] {
            let e = parse(&format!("{head}{row}")).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e}");
        }
        let e = parse("t,x,y\n0,1,2\n").unwrap_err().to_string();
        assert!(e.starts_with("line 1: header \"t,x,y\""), "{e}");
        assert_eq!(
            parse(head).unwrap_err(),
            PathCsvError::TooFewRows { got: 1 }
        );
        // Comments and padding.
        let text = "# a path\n t , x,y,z,roll,pitch,yaw\n0,30,10,10,0,0,0\n\n# note\n\r\n1, 31 ,10,10,0,0,0\n";
        let ok = parse(text).unwrap();
        assert_eq!(ok.lines, vec![3, 7]);
    }
}
