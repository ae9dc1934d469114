//! Logs as they come: CSV with named columns, `# key = value` header lines for per-log
//! constants, irregular sampling, read into a model's signals through a column map.
//!
//! Every error names the file and the line, column or key it is about.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::model::{ConstantSpec, SignalRole, SignalSpec};

/// The fewest samples a log must have to be simulated and scored.
pub const MIN_NAMED_SAMPLES: usize = 10;

/// Why a named-column log could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NamedLogError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// No line names the columns.
    #[error("{file}: no column line (a line of comma-separated names after the `#` header)")]
    NoColumnLine {
        /// The file.
        file: PathBuf,
    },
    /// A column the model needs is not in the column line.
    #[error("{file}:{line}: no column `{column}` for the model's signal `{signal}` (columns: {available}; map another one with --columns {signal}=NAME)")]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// The line of the column names (1-based).
        line: usize,
        /// The column looked for.
        column: String,
        /// The model's signal it feeds.
        signal: String,
        /// The columns the file has, comma-separated.
        available: String,
    },
    /// A per-log constant the model needs is not in the header.
    #[error("{file}: header constant `{key}` missing ({description}, {unit}; add a line `# {key} = VALUE`)")]
    MissingConstant {
        /// The file.
        file: PathBuf,
        /// The header key.
        key: String,
        /// What it is.
        description: String,
        /// Its unit.
        unit: String,
    },
    /// A header constant is not a finite number.
    #[error("{file}:{line}: header constant `{key}` = `{value}` is not a finite number")]
    BadConstant {
        /// The file.
        file: PathBuf,
        /// The line (1-based).
        line: usize,
        /// The key.
        key: String,
        /// The text found.
        value: String,
    },
    /// A data field is not a finite number.
    #[error("{file}:{line}: column `{column}`: `{value}` is not a finite number")]
    BadValue {
        /// The file.
        file: PathBuf,
        /// The line (1-based).
        line: usize,
        /// The column name.
        column: String,
        /// The text found.
        value: String,
    },
    /// A data line has another number of fields than the column line.
    #[error("{file}:{line}: {found} fields, the column line has {expected}")]
    FieldCount {
        /// The file.
        file: PathBuf,
        /// The line (1-based).
        line: usize,
        /// Fields of the column line.
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// Time does not increase.
    #[error(
        "{file}:{line}: column `{column}`: time {t} s does not increase (previous {previous} s)"
    )]
    TimeNotIncreasing {
        /// The file.
        file: PathBuf,
        /// The line (1-based).
        line: usize,
        /// The time column.
        column: String,
        /// The time on that line (s).
        t: f64,
        /// The previous time (s).
        previous: f64,
    },
    /// Too few samples to simulate and score.
    #[error("{file}: {samples} samples, at least {minimum} are needed")]
    TooShort {
        /// The file.
        file: PathBuf,
        /// Samples found.
        samples: usize,
        /// The minimum.
        minimum: usize,
    },
    /// A column map entry is not `signal=column`, or names no signal of the model.
    #[error("column map entry `{entry}`: {reason}")]
    BadColumnMap {
        /// The entry.
        entry: String,
        /// What is wrong.
        reason: String,
    },
}

/// A CSV log as written: header constants and named columns.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedLog {
    /// Where it was read from.
    pub file: PathBuf,
    /// `# key = value` header lines: value text (before any trailing `# comment`) and line.
    pub header: BTreeMap<String, (String, usize)>,
    /// Column names.
    pub columns: Vec<String>,
    /// The line of the column names (1-based).
    pub column_line: usize,
    /// Data, one vector per column.
    pub data: Vec<Vec<f64>>,
    /// The line each sample came from (1-based).
    pub lines: Vec<usize>,
}

impl NamedLog {
    /// Reads a file.
    pub fn read(path: &Path) -> Result<Self, NamedLogError> {
        let text = std::fs::read_to_string(path).map_err(|e| NamedLogError::Io {
            file: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::parse(path, &text)
    }

    /// Parses the text of a log; `file` is for error messages.
    pub fn parse(file: &Path, text: &str) -> Result<Self, NamedLogError> {
        let file_buf = file.to_path_buf();
        let mut header = BTreeMap::new();
        let mut columns: Option<(Vec<String>, usize)> = None;
        let mut data: Vec<Vec<f64>> = Vec::new();
        let mut lines = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() {
                continue;
            }
            if let Some(comment) = trimmed.strip_prefix('#') {
                if columns.is_none() {
                    if let Some((key, value)) = comment.split_once('=') {
                        let value = value.split('#').next().unwrap_or("").trim();
                        let key = key.trim();
                        if !key.is_empty() && !key.contains(' ') {
                            header.insert(key.to_string(), (value.to_string(), line));
                        }
                    }
                }
                continue;
            }
            let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
            match &columns {
                None => {
                    data = vec![Vec::new(); fields.len()];
                    columns = Some((fields.iter().map(|s| s.to_string()).collect(), line));
                }
                Some((names, _)) => {
                    if fields.len() != names.len() {
                        return Err(NamedLogError::FieldCount {
                            file: file_buf,
                            line,
                            expected: names.len(),
                            found: fields.len(),
                        });
                    }
                    for (c, field) in fields.iter().enumerate() {
                        match field.parse::<f64>() {
                            Ok(v) if v.is_finite() => data[c].push(v),
                            _ => {
                                return Err(NamedLogError::BadValue {
                                    file: file_buf,
                                    line,
                                    column: names[c].clone(),
                                    value: field.to_string(),
                                })
                            }
                        }
                    }
                    lines.push(line);
                }
            }
        }
        let (columns, column_line) = columns.ok_or(NamedLogError::NoColumnLine {
            file: file_buf.clone(),
        })?;
        Ok(Self {
            file: file_buf,
            header,
            columns,
            column_line,
            data,
            lines,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// A header constant as a number.
    pub fn constant(&self, spec: &ConstantSpec) -> Result<f64, NamedLogError> {
        let Some((value, line)) = self.header.get(spec.key) else {
            return Err(NamedLogError::MissingConstant {
                file: self.file.clone(),
                key: spec.key.to_string(),
                description: spec.description.to_string(),
                unit: spec.unit.to_string(),
            });
        };
        match value.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(NamedLogError::BadConstant {
                file: self.file.clone(),
                line: *line,
                key: spec.key.to_string(),
                value: value.clone(),
            }),
        }
    }

    /// A column by name.
    pub fn column(&self, name: &str, signal: &str) -> Result<&[f64], NamedLogError> {
        match self.columns.iter().position(|c| c == name) {
            Some(i) => Ok(&self.data[i]),
            None => Err(NamedLogError::MissingColumn {
                file: self.file.clone(),
                line: self.column_line,
                column: name.to_string(),
                signal: signal.to_string(),
                available: self.columns.join(", "),
            }),
        }
    }
}

/// Which CSV column feeds which model signal, where a log differs from the model's defaults.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ColumnMap {
    /// Signal name → column name.
    pub map: BTreeMap<String, String>,
    /// The time column (default `t`).
    pub time: Option<String>,
}

impl ColumnMap {
    /// Parses `signal=column` entries (`t=COLUMN` renames the time column), checking the
    /// signal names against the model's.
    pub fn parse(entries: &[String], signals: &[SignalSpec]) -> Result<Self, NamedLogError> {
        let mut out = Self::default();
        for entry in entries {
            let Some((signal, column)) = entry.split_once('=') else {
                return Err(NamedLogError::BadColumnMap {
                    entry: entry.clone(),
                    reason: "expected signal=column".into(),
                });
            };
            let (signal, column) = (signal.trim(), column.trim());
            if signal == "t" {
                out.time = Some(column.to_string());
            } else if signals.iter().any(|s| s.name == signal) {
                out.map.insert(signal.to_string(), column.to_string());
            } else {
                let known: Vec<_> = signals.iter().map(|s| s.name).collect();
                return Err(NamedLogError::BadColumnMap {
                    entry: entry.clone(),
                    reason: format!(
                        "no signal `{signal}` in the model (signals: t, {})",
                        known.join(", ")
                    ),
                });
            }
        }
        Ok(out)
    }
}

/// A log read into one model's signals: time, inputs and disturbances, outputs, constants.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalLog {
    /// Where it came from.
    pub file: PathBuf,
    /// Sample times (s), strictly increasing, possibly irregular.
    pub t: Vec<f64>,
    /// Inputs then disturbances per sample (the model's order).
    pub u: Vec<Vec<f64>>,
    /// Outputs per sample (the model's order).
    pub y: Vec<Vec<f64>>,
    /// The model's per-log constants, in its order.
    pub constants: Vec<f64>,
}

impl SignalLog {
    /// Binds a log to a model's signals and constants.
    pub fn from_named(
        log: &NamedLog,
        signals: &[SignalSpec],
        constants: &[ConstantSpec],
        map: &ColumnMap,
    ) -> Result<Self, NamedLogError> {
        let time_name = map.time.as_deref().unwrap_or("t");
        let t = log.column(time_name, "t")?.to_vec();
        let column = |s: &SignalSpec| {
            let name = map
                .map
                .get(s.name)
                .map(String::as_str)
                .unwrap_or(s.default_column);
            log.column(name, s.name)
        };
        let driving: Vec<&[f64]> = signals
            .iter()
            .filter(|s| s.role != SignalRole::Output)
            .map(column)
            .collect::<Result<_, _>>()?;
        let measured: Vec<&[f64]> = signals
            .iter()
            .filter(|s| s.role == SignalRole::Output)
            .map(column)
            .collect::<Result<_, _>>()?;
        let constants = constants
            .iter()
            .map(|c| log.constant(c))
            .collect::<Result<Vec<_>, _>>()?;
        if t.len() < MIN_NAMED_SAMPLES {
            return Err(NamedLogError::TooShort {
                file: log.file.clone(),
                samples: t.len(),
                minimum: MIN_NAMED_SAMPLES,
            });
        }
        for k in 1..t.len() {
            if t[k] <= t[k - 1] {
                return Err(NamedLogError::TimeNotIncreasing {
                    file: log.file.clone(),
                    line: log.lines[k],
                    column: time_name.to_string(),
                    t: t[k],
                    previous: t[k - 1],
                });
            }
        }
        let n = t.len();
        Ok(Self {
            file: log.file.clone(),
            u: (0..n)
                .map(|k| driving.iter().map(|c| c[k]).collect())
                .collect(),
            y: (0..n)
                .map(|k| measured.iter().map(|c| c[k]).collect())
                .collect(),
            t,
            constants,
        })
    }

    /// Reads a file and binds it to a model's signals.
    pub fn read(
        path: &Path,
        signals: &[SignalSpec],
        constants: &[ConstantSpec],
        map: &ColumnMap,
    ) -> Result<Self, NamedLogError> {
        Self::from_named(&NamedLog::read(path)?, signals, constants, map)
    }

    /// The log's samples up to `seconds` after its first (at least two samples).
    ///
    /// ```
    /// use sinew_identify::named_log::SignalLog;
    /// let log = SignalLog { file: "a.csv".into(), t: vec![0.0, 0.1, 0.2, 0.3],
    ///                       u: vec![vec![0.0]; 4], y: vec![vec![1.0]; 4], constants: vec![] };
    /// assert_eq!(log.head(0.15).t, [0.0, 0.1]);
    /// assert_eq!(log.head(0.0).t.len(), 2);
    /// ```
    pub fn head(&self, seconds: f64) -> SignalLog {
        let t0 = self.t.first().copied().unwrap_or(0.0);
        let n = self
            .t
            .iter()
            .take_while(|&&t| t - t0 <= seconds)
            .count()
            .clamp(2.min(self.t.len()), self.t.len());
        SignalLog {
            file: self.file.clone(),
            t: self.t[..n].to_vec(),
            u: self.u[..n].to_vec(),
            y: self.y[..n].to_vec(),
            constants: self.constants.clone(),
        }
    }

    /// The file's name without folders (for reports).
    pub fn file_name(&self) -> String {
        self.file
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.file.display().to_string())
    }
}
