//! References loaded from CSV: a header with `t` (s) and the named column, `#` comment lines,
//! resampled at the control knots by linear interpolation.

use std::path::{Path, PathBuf};

use nalgebra::SVector;
use sinew_costs::TrajectoryReference;
use thiserror::Error;

/// A reference file that cannot be used; every variant names the file and, where it applies,
/// the line and column.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ReferenceError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// A required column is missing from the header.
    #[error("{file}: line {line}: no column `{column}` in the header")]
    MissingColumn {
        /// The file.
        file: PathBuf,
        /// The header line.
        line: usize,
        /// The column name.
        column: String,
    },
    /// A field is not a finite number.
    #[error("{file}: line {line}, column `{column}`: `{text}` is not a finite number")]
    BadNumber {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// The column name.
        column: String,
        /// The text found.
        text: String,
    },
    /// Time does not increase.
    #[error("{file}: line {line}: t = {t} s does not increase (previous {previous} s)")]
    NonIncreasingTime {
        /// The file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// This time.
        t: f64,
        /// The previous time.
        previous: f64,
    },
    /// Fewer than two samples.
    #[error("{file}: needs at least 2 samples, found {found}")]
    TooShort {
        /// The file.
        file: PathBuf,
        /// Samples found.
        found: usize,
    },
    /// The knot period is not positive.
    #[error("knot period dt = {dt} s must be > 0")]
    BadPeriod {
        /// The period.
        dt: f64,
    },
}

/// Loads column `column` of a CSV with a `t` column and resamples it at t₀ + k·dt, k = 0 … up
/// to the last sample (linear interpolation; the result holds the last value beyond it).
///
/// ```no_run
/// let q_ref = sinew_actuators::load_reference_csv("step.csv", "q_ref", 1e-3).unwrap();
/// ```
pub fn load_reference_csv(
    path: impl AsRef<Path>,
    column: &str,
    dt: f64,
) -> Result<TrajectoryReference<1>, ReferenceError> {
    let path = path.as_ref();
    let file = path.to_path_buf();
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ReferenceError::BadPeriod { dt });
    }
    let text = std::fs::read_to_string(path).map_err(|e| ReferenceError::Io {
        file: file.clone(),
        reason: e.to_string(),
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or(ReferenceError::TooShort {
        file: file.clone(),
        found: 0,
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| {
        names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| ReferenceError::MissingColumn {
                file: file.clone(),
                line: header_line,
                column: name.to_string(),
            })
    };
    let (t_index, v_index) = (find("t")?, find(column)?);
    let mut samples: Vec<(f64, f64)> = Vec::new();
    for (line, text) in lines {
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        let parse = |index: usize, name: &str| -> Result<f64, ReferenceError> {
            let raw = fields.get(index).copied().unwrap_or("");
            raw.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| ReferenceError::BadNumber {
                    file: file.clone(),
                    line,
                    column: name.to_string(),
                    text: raw.to_string(),
                })
        };
        let t = parse(t_index, "t")?;
        let v = parse(v_index, column)?;
        if let Some(&(previous, _)) = samples.last() {
            if t <= previous {
                return Err(ReferenceError::NonIncreasingTime {
                    file: file.clone(),
                    line,
                    t,
                    previous,
                });
            }
        }
        samples.push((t, v));
    }
    if samples.len() < 2 {
        return Err(ReferenceError::TooShort {
            file,
            found: samples.len(),
        });
    }
    let (t0, t_end) = (samples[0].0, samples[samples.len() - 1].0);
    let knots = ((t_end - t0) / dt + 1e-9).floor() as usize + 1;
    let mut segment = 0;
    let values = (0..knots)
        .map(|k| {
            let t = t0 + k as f64 * dt;
            while segment + 2 < samples.len() && samples[segment + 1].0 < t {
                segment += 1;
            }
            let ((ta, va), (tb, vb)) = (samples[segment], samples[segment + 1]);
            let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            SVector::from([va + s * (vb - va)])
        })
        .collect();
    Ok(TrajectoryReference::new(values))
}
