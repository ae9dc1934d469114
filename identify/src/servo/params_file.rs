//! `params.toml` of the servo-pendulum model: `model`, `friction_law`, the integration's
//! `max_substep_s` (absent: one step per logged interval), the nominal `[parameters]` and one
//! `[effects.NAME]` table per effect.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::{ServoPendulum, FRICTION_LAW, NOMINAL_PARAMETERS, SERVO_PENDULUM};
use crate::effects::EffectKind;
use crate::generic_diagnose::FittedModel;
use crate::model::Parametric;

/// Why a servo parameter file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoParamsError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// Not TOML.
    #[error("{file}: {reason}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// What the TOML parser said.
        reason: String,
    },
    /// `model = ` names another model.
    #[error("{file}: model = `{found}`, expected `{SERVO_PENDULUM}`")]
    WrongModel {
        /// The file.
        file: PathBuf,
        /// The model named.
        found: String,
    },
    /// An `[effects.NAME]` table names no effect of the library.
    #[error("{file}: [effects.{name}]: no such effect (known: {known})")]
    UnknownEffect {
        /// The file.
        file: PathBuf,
        /// The name.
        name: String,
        /// The library's names.
        known: String,
    },
    /// `max_substep_s` is not a positive number of seconds.
    #[error("{file}: max_substep_s = {found}: expected a positive number of seconds")]
    BadSubstep {
        /// The file.
        file: PathBuf,
        /// What the file says.
        found: String,
    },
    /// A parameter is missing or not a number.
    #[error("{file}: [{table}] {key}: missing or not a number ({unit})")]
    MissingParameter {
        /// The file.
        file: PathBuf,
        /// The table.
        table: String,
        /// The key.
        key: String,
        /// Its unit.
        unit: String,
    },
}

/// A servo-pendulum model (its effects) and its parameter values, in the model's order.
pub type ServoParams = FittedModel<ServoPendulum>;

impl ServoParams {
    /// The file's text.
    pub fn to_toml(&self) -> String {
        let infos = self.model.parameters();
        let mut s = format!("model = \"{SERVO_PENDULUM}\"\nfriction_law = \"{FRICTION_LAW}\"\n");
        if let Some(h) = self.model.max_substep() {
            let _ = writeln!(
                s,
                "max_substep_s = {:e}  # s, integration sub-step inside each logged interval",
                h.as_secs_f64()
            );
        }
        s.push_str("\n[parameters]\n");
        let mut at = 0;
        for info in &infos[..NOMINAL_PARAMETERS.len()] {
            let _ = writeln!(s, "{} = {:.9e}  # {}", info.name, self.theta[at], info.unit);
            at += 1;
        }
        for e in self.model.effects() {
            let _ = writeln!(s, "\n[effects.{}]", e.name());
            for info in e.parameters() {
                let _ = writeln!(s, "{} = {:.9e}  # {}", info.name, self.theta[at], info.unit);
                at += 1;
            }
        }
        s
    }

    /// Reads a file.
    pub fn read(path: &Path) -> Result<Self, ServoParamsError> {
        let text = std::fs::read_to_string(path).map_err(|e| ServoParamsError::Io {
            file: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::parse(path, &text)
    }

    /// Parses a file's text; `file` is for error messages.
    pub fn parse(file: &Path, text: &str) -> Result<Self, ServoParamsError> {
        let value: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| ServoParamsError::Syntax {
                    file: file.to_path_buf(),
                    reason: e.to_string(),
                })?;
        let model_name = value.get("model").and_then(|v| v.as_str()).unwrap_or("");
        if model_name != SERVO_PENDULUM {
            return Err(ServoParamsError::WrongModel {
                file: file.to_path_buf(),
                found: model_name.to_string(),
            });
        }
        let number = |table: &str, t: Option<&toml::Value>, key: &str, unit: &str| {
            t.and_then(|t| t.get(key))
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                .filter(|v| v.is_finite())
                .ok_or_else(|| ServoParamsError::MissingParameter {
                    file: file.to_path_buf(),
                    table: table.to_string(),
                    key: key.to_string(),
                    unit: unit.to_string(),
                })
        };
        let max_substep = match value.get("max_substep_s") {
            None => None,
            Some(v) => {
                let seconds = v
                    .as_float()
                    .or_else(|| v.as_integer().map(|i| i as f64))
                    .filter(|h| h.is_finite() && *h > 0.0 && *h < 1e3)
                    .ok_or_else(|| ServoParamsError::BadSubstep {
                        file: file.to_path_buf(),
                        found: v.to_string(),
                    })?;
                Some(Duration::from_secs_f64(seconds))
            }
        };
        let parameters = value.get("parameters");
        let mut theta = Vec::new();
        for info in &NOMINAL_PARAMETERS {
            theta.push(number("parameters", parameters, info.name, info.unit)?);
        }
        let mut effects = Vec::new();
        if let Some(table) = value.get("effects").and_then(|v| v.as_table()) {
            for (name, params) in table {
                let kind =
                    EffectKind::from_name(name).ok_or_else(|| ServoParamsError::UnknownEffect {
                        file: file.to_path_buf(),
                        name: name.clone(),
                        known: EffectKind::ALL.map(EffectKind::name).join(", "),
                    })?;
                for info in kind.parameters() {
                    theta.push(number(
                        &format!("effects.{name}"),
                        Some(params),
                        info.name,
                        info.unit,
                    )?);
                }
                effects.push(kind);
            }
        }
        Ok(Self {
            model: ServoPendulum::new(effects).with_max_substep(max_substep),
            theta,
        })
    }
}
