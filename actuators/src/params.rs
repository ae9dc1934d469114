//! Parameter files: TOML, one per preset, validated with errors that name the file, the field
//! and the value.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A parameter set that cannot be used. Every variant names where it came from.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParameterError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        reason: String,
    },
    /// The TOML is malformed, a field is missing or unknown (an unknown effect name, say), or a
    /// value has the wrong type. The message of the TOML parser names the field and line.
    #[error("{file}: {reason}")]
    Syntax {
        /// The file (or `<string>`).
        file: PathBuf,
        /// What the parser says, with line and column.
        reason: String,
    },
    /// A field has a value outside its physical range.
    #[error("{file}: `{field}` = {value}: {reason}")]
    Invalid {
        /// The file (or `<string>`).
        file: PathBuf,
        /// The field, with its table (e.g. `parameters.motor_inertia`).
        field: String,
        /// The offending value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// The file describes another model.
    #[error("{file}: `model` = \"{found}\", expected \"{expected}\"")]
    WrongModel {
        /// The file.
        file: PathBuf,
        /// The model named in the file.
        found: String,
        /// The model asked for.
        expected: &'static str,
    },
    /// A parameter of an effect that is switched off was addressed.
    #[error("`{field}`: that effect is off in this model (switch it on first)")]
    EffectOff {
        /// The parameter path (`effect.field`).
        field: &'static str,
    },
}

impl ParameterError {
    /// The same error attributed to another file name.
    pub fn in_file(self, path: &Path) -> Self {
        let file = path.to_path_buf();
        match self {
            Self::Io { reason, .. } => Self::Io { file, reason },
            Self::Syntax { reason, .. } => Self::Syntax { file, reason },
            Self::Invalid {
                field,
                value,
                reason,
                ..
            } => Self::Invalid {
                file,
                field,
                value,
                reason,
            },
            Self::WrongModel {
                found, expected, ..
            } => Self::WrongModel {
                file,
                found,
                expected,
            },
            Self::EffectOff { field } => Self::EffectOff { field },
        }
    }
}

/// The source name used for parameters parsed from a string.
pub(crate) fn string_source() -> PathBuf {
    PathBuf::from("<string>")
}

/// Reads and deserialises a TOML file.
pub(crate) fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<T, ParameterError> {
    let text = std::fs::read_to_string(path).map_err(|e| ParameterError::Io {
        file: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    parse_toml(&text).map_err(|e| e.in_file(path))
}

/// Deserialises TOML text.
pub(crate) fn parse_toml<T: DeserializeOwned>(text: &str) -> Result<T, ParameterError> {
    toml::from_str(text).map_err(|e| ParameterError::Syntax {
        file: string_source(),
        reason: e.to_string().trim_end().replace('\n', " "),
    })
}

/// Range checks on named fields, collecting the first failure.
pub(crate) struct Check {
    table: &'static str,
}

impl Check {
    pub(crate) fn new(table: &'static str) -> Self {
        Self { table }
    }

    fn fail(&self, field: &str, value: f64, reason: &'static str) -> ParameterError {
        ParameterError::Invalid {
            file: string_source(),
            field: format!("{}.{}", self.table, field),
            value,
            reason,
        }
    }

    /// value > 0 and finite.
    pub(crate) fn positive(&self, field: &str, value: f64) -> Result<(), ParameterError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(self.fail(field, value, "must be finite and > 0"))
        }
    }

    /// value ≥ 0 and finite.
    pub(crate) fn non_negative(&self, field: &str, value: f64) -> Result<(), ParameterError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(self.fail(field, value, "must be finite and ≥ 0"))
        }
    }

    /// value finite and non-zero.
    pub(crate) fn non_zero(&self, field: &str, value: f64) -> Result<(), ParameterError> {
        if value.is_finite() && value != 0.0 {
            Ok(())
        } else {
            Err(self.fail(field, value, "must be finite and ≠ 0"))
        }
    }

    /// value finite.
    pub(crate) fn finite(&self, field: &str, value: f64) -> Result<(), ParameterError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(self.fail(field, value, "must be finite"))
        }
    }

    /// lo ≤ value ≤ hi.
    pub(crate) fn within(
        &self,
        field: &str,
        value: f64,
        lo: f64,
        hi: f64,
        reason: &'static str,
    ) -> Result<(), ParameterError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(self.fail(field, value, reason))
        }
    }
}

/// The file format of a model without effects: `model = "<name>"` and a `[parameters]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile<P> {
    model: String,
    parameters: P,
}

/// Refuses a file written for another model.
pub(crate) fn check_model(found: String, expected: &'static str) -> Result<(), ParameterError> {
    if found == expected {
        Ok(())
    } else {
        Err(ParameterError::WrongModel {
            file: string_source(),
            found,
            expected,
        })
    }
}

/// The `[parameters]` of a `model = expected` file; errors name the file.
pub(crate) fn parameters_from_file<P: DeserializeOwned>(
    path: &Path,
    expected: &'static str,
) -> Result<P, ParameterError> {
    let file: ParameterFile<P> = read_toml(path)?;
    check_model(file.model, expected).map_err(|e| e.in_file(path))?;
    Ok(file.parameters)
}

/// The `[parameters]` of `model = expected` text.
pub(crate) fn parameters_from_str<P: DeserializeOwned>(
    text: &str,
    expected: &'static str,
) -> Result<P, ParameterError> {
    let file: ParameterFile<P> = parse_toml(text)?;
    check_model(file.model, expected)?;
    Ok(file.parameters)
}

/// The file text of a model without effects.
pub(crate) fn parameters_to_toml<P: Serialize>(model: &'static str, parameters: &P) -> String {
    #[derive(Serialize)]
    struct Out<'a, P> {
        model: &'static str,
        parameters: &'a P,
    }
    toml::to_string(&Out { model, parameters }).expect("plain numbers always serialise")
}
