//! Bench logs: CSV with a header in SI units, `t` (s), `current` (A), `theta_m` (rad), `q`
//! (rad) and an optional `tau_ext` (N·m); `#` lines are comments, extra columns are ignored.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// The fewest samples a log may have (a smoothed derivative and one fit window need more).
pub const MIN_SAMPLES: usize = 20;

/// Relative jitter of the sample period that is still "uniform sampling".
const PERIOD_TOLERANCE: f64 = 0.01;

/// A bench log that cannot be used. Every variant names the file and, where it applies, the
/// line (1-based, counting comments and the header) and the column.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LogError {
    /// The file could not be read or written.
    #[error("{file}: {reason}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// A required column is not in the header.
    #[error("{file}: line {line}: no column `{column}` in the header (required: t, current, theta_m, q)")]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// The header line.
        line: u64,
        /// The missing column.
        column: &'static str,
    },
    /// A field is not a number.
    #[error("{file}: line {line}, column {column_index} (`{column}`): `{text}` is not a number")]
    NotANumber {
        /// The file.
        file: PathBuf,
        /// The line.
        line: u64,
        /// The column name.
        column: &'static str,
        /// The column number (1-based).
        column_index: usize,
        /// The text found.
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("{file}: line {line}, column {column_index} (`{column}`): {value} is not finite")]
    NotFinite {
        /// The file.
        file: PathBuf,
        /// The line.
        line: u64,
        /// The column name.
        column: &'static str,
        /// The column number (1-based).
        column_index: usize,
        /// The value read.
        value: f64,
    },
    /// A row has the wrong number of fields, or the CSV is otherwise malformed.
    #[error("{file}: line {line}: {reason}")]
    Malformed {
        /// The file.
        file: PathBuf,
        /// The line.
        line: u64,
        /// What the CSV reader says.
        reason: String,
    },
    /// Time does not increase.
    #[error("{file}: line {line}, column {column_index} (`t`): t = {t} s does not increase (previous sample {previous} s)")]
    NonIncreasingTime {
        /// The file.
        file: PathBuf,
        /// The line.
        line: u64,
        /// The column number of `t` (1-based).
        column_index: usize,
        /// This time (s).
        t: f64,
        /// The previous time (s).
        previous: f64,
    },
    /// The sample period changes (the fit integrates at one fixed rate).
    #[error("{file}: line {line}, column {column_index} (`t`): sample period {period} s differs from the first one, {expected} s, by more than 1 %")]
    IrregularSampling {
        /// The file.
        file: PathBuf,
        /// The line.
        line: u64,
        /// The column number of `t` (1-based).
        column_index: usize,
        /// This period (s).
        period: f64,
        /// The first period (s).
        expected: f64,
    },
    /// Too few samples.
    #[error("{file}: {found} samples, at least {MIN_SAMPLES} needed")]
    TooShort {
        /// The file.
        file: PathBuf,
        /// Samples found.
        found: usize,
    },
    /// Columns given in memory have different lengths.
    #[error("{file}: column `{column}` has {found} samples, `t` has {expected}")]
    LengthMismatch {
        /// The source name.
        file: PathBuf,
        /// The column.
        column: &'static str,
        /// Its length.
        found: usize,
        /// The length of `t`.
        expected: usize,
    },
}

/// A bench log: uniformly sampled signals in SI units.
///
/// ```
/// use sinew_identify::BenchLog;
///
/// let mut text = String::from("# bench run 3\nt,current,theta_m,q,note\n");
/// for k in 0..30 {
///     text += &format!("{},0.5,{},{},x\n", k as f64 * 1e-3, 0.01 * k as f64, 1e-4 * k as f64);
/// }
/// let log = BenchLog::from_csv_str(&text).unwrap();
/// assert_eq!(log.len(), 30);
/// assert!((log.sample_period() - 1e-3).abs() < 1e-12);
/// assert!(log.tau_ext.is_none());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct BenchLog {
    /// Time (s), increasing, uniformly sampled.
    pub t: Vec<f64>,
    /// Motor current (A).
    pub current: Vec<f64>,
    /// Motor encoder angle θm (rad).
    pub theta_m: Vec<f64>,
    /// Joint encoder angle q (rad).
    pub q: Vec<f64>,
    /// Known external joint torque τ_ext (N·m), if logged.
    pub tau_ext: Option<Vec<f64>>,
    /// Where the log came from (a file, or `<string>` / `<memory>`).
    pub source: PathBuf,
}

const REQUIRED: [&str; 4] = ["t", "current", "theta_m", "q"];

impl BenchLog {
    /// A log from columns (validated like a file, source `<memory>`).
    pub fn from_columns(
        t: Vec<f64>,
        current: Vec<f64>,
        theta_m: Vec<f64>,
        q: Vec<f64>,
        tau_ext: Option<Vec<f64>>,
    ) -> Result<Self, LogError> {
        let log = Self {
            t,
            current,
            theta_m,
            q,
            tau_ext,
            source: PathBuf::from("<memory>"),
        };
        let file = || log.source.clone();
        let n = log.t.len();
        let columns: [(&'static str, Option<&Vec<f64>>); 4] = [
            ("current", Some(&log.current)),
            ("theta_m", Some(&log.theta_m)),
            ("q", Some(&log.q)),
            ("tau_ext", log.tau_ext.as_ref()),
        ];
        for (column, values) in columns {
            if let Some(values) = values {
                if values.len() != n {
                    return Err(LogError::LengthMismatch {
                        file: file(),
                        column,
                        found: values.len(),
                        expected: n,
                    });
                }
            }
        }
        if n < MIN_SAMPLES {
            return Err(LogError::TooShort {
                file: file(),
                found: n,
            });
        }
        // Row k is reported as "line k + 2" (as if written with a header line).
        for k in 0..n {
            let line = k as u64 + 2;
            let row = [
                ("t", log.t[k]),
                ("current", log.current[k]),
                ("theta_m", log.theta_m[k]),
                ("q", log.q[k]),
            ];
            for (index, (column, value)) in row.into_iter().enumerate() {
                if !value.is_finite() {
                    return Err(LogError::NotFinite {
                        file: file(),
                        line,
                        column,
                        column_index: index + 1,
                        value,
                    });
                }
            }
            if let Some(tau) = &log.tau_ext {
                if !tau[k].is_finite() {
                    return Err(LogError::NotFinite {
                        file: file(),
                        line,
                        column: "tau_ext",
                        column_index: 5,
                        value: tau[k],
                    });
                }
            }
        }
        let lines: Vec<u64> = (0..n as u64).map(|k| k + 2).collect();
        check_time(&log.source, &log.t, &lines, 1)?;
        Ok(log)
    }

    /// Reads a log file; errors name the file, line and column.
    pub fn from_csv_file(path: impl AsRef<Path>) -> Result<Self, LogError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| LogError::Io {
            file: path.to_path_buf(),
            reason: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parses log text (errors name `<string>` as the file).
    pub fn from_csv_str(text: &str) -> Result<Self, LogError> {
        Self::parse(text, Path::new("<string>"))
    }

    fn parse(text: &str, file: &Path) -> Result<Self, LogError> {
        let source = file.to_path_buf();
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let malformed = |e: csv::Error| {
            let line = match e.kind() {
                csv::ErrorKind::UnequalLengths { pos: Some(p), .. } => p.line(),
                _ => e.position().map_or(0, |p| p.line()),
            };
            LogError::Malformed {
                file: source.clone(),
                line,
                reason: e.to_string(),
            }
        };
        let headers = reader.headers().map_err(malformed)?.clone();
        let header_line = reader.position().line().saturating_sub(1).max(1);
        let mut index = [0usize; 4];
        for (slot, name) in index.iter_mut().zip(REQUIRED) {
            *slot = headers
                .iter()
                .position(|h| h == name)
                .ok_or(LogError::MissingColumn {
                    file: source.clone(),
                    line: header_line,
                    column: name,
                })?;
        }
        let tau_index = headers.iter().position(|h| h == "tau_ext");
        let mut columns: [Vec<f64>; 5] = Default::default();
        let mut lines = Vec::new();
        for record in reader.records() {
            let record = record.map_err(malformed)?;
            let line = record.position().map_or(0, |p| p.line());
            let fields = index
                .iter()
                .zip(REQUIRED)
                .map(|(&i, name)| (i, name))
                .chain(tau_index.map(|i| (i, "tau_ext")));
            for (slot, (i, name)) in fields.enumerate() {
                let text = record.get(i).unwrap_or("");
                let value: f64 = text.parse().map_err(|_| LogError::NotANumber {
                    file: source.clone(),
                    line,
                    column: name,
                    column_index: i + 1,
                    text: text.to_string(),
                })?;
                if !value.is_finite() {
                    return Err(LogError::NotFinite {
                        file: source.clone(),
                        line,
                        column: name,
                        column_index: i + 1,
                        value,
                    });
                }
                columns[slot].push(value);
            }
            lines.push(line);
        }
        let [t, current, theta_m, q, tau] = columns;
        if t.len() < MIN_SAMPLES {
            return Err(LogError::TooShort {
                file: source,
                found: t.len(),
            });
        }
        check_time(&source, &t, &lines, index[0] + 1)?;
        Ok(Self {
            t,
            current,
            theta_m,
            q,
            tau_ext: tau_index.map(|_| tau),
            source,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The sample period (s): the mean spacing of `t`.
    pub fn sample_period(&self) -> f64 {
        let n = self.t.len();
        if n < 2 {
            return f64::NAN;
        }
        (self.t[n - 1] - self.t[0]) / (n - 1) as f64
    }

    /// τ_ext at sample k (N·m), 0 when not logged.
    pub fn external_torque(&self, k: usize) -> f64 {
        self.tau_ext.as_ref().map_or(0.0, |tau| tau[k])
    }

    /// The log as CSV text (header `t,current,theta_m,q[,tau_ext]`), exact to f64 round trip.
    pub fn to_csv_string(&self) -> String {
        let mut text = String::from("t,current,theta_m,q");
        if self.tau_ext.is_some() {
            text.push_str(",tau_ext");
        }
        text.push('\n');
        for k in 0..self.len() {
            text += &format!(
                "{:e},{:e},{:e},{:e}",
                self.t[k], self.current[k], self.theta_m[k], self.q[k]
            );
            if let Some(tau) = &self.tau_ext {
                text += &format!(",{:e}", tau[k]);
            }
            text.push('\n');
        }
        text
    }

    /// Writes [`to_csv_string`](Self::to_csv_string) to a file.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), LogError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_csv_string()).map_err(|e| LogError::Io {
            file: path.to_path_buf(),
            reason: format!("cannot write: {e}"),
        })
    }
}

/// Time increases with a uniform period (to 1 %).
fn check_time(file: &Path, t: &[f64], lines: &[u64], column_index: usize) -> Result<(), LogError> {
    let mut expected = None;
    for k in 1..t.len() {
        let period = t[k] - t[k - 1];
        if period <= 0.0 {
            return Err(LogError::NonIncreasingTime {
                file: file.to_path_buf(),
                line: lines[k],
                column_index,
                t: t[k],
                previous: t[k - 1],
            });
        }
        let first = *expected.get_or_insert(period);
        if (period - first).abs() > PERIOD_TOLERANCE * first {
            return Err(LogError::IrregularSampling {
                file: file.to_path_buf(),
                line: lines[k],
                column_index,
                period,
                expected: first,
            });
        }
    }
    Ok(())
}
