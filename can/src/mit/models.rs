//! The motor-model table: each model's field ranges, read from TOML (the shipped table is
//! `can/mit_motors.toml`, with the source of every entry).

use std::collections::BTreeMap;

use serde::Deserialize;

use super::Limits;

/// The shipped table's text.
pub const SHIPPED_TABLE: &str = include_str!("../../mit_motors.toml");

/// One motor model.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorModel {
    /// Its name (`AK80-9`).
    pub name: String,
    /// Its field ranges.
    pub limits: Limits,
    /// The motor's gearbox reduction (–), for reference (the protocol is output side).
    pub gear_ratio: Option<f64>,
    /// Where the ranges come from.
    pub source: String,
}

/// Why a model table could not be read. Names the file, the model and the field.
#[derive(Debug, thiserror::Error)]
pub enum ModelTableError {
    /// Not TOML of the expected shape.
    #[error("{file}: {message}")]
    Parse {
        /// The table's file (or `<shipped>`).
        file: String,
        /// The TOML parser's message (with line and column).
        message: String,
    },
    /// A range is not finite with min < max.
    #[error("{file}: model `{model}`: {source}")]
    Range {
        /// The file.
        file: String,
        /// The model.
        model: String,
        /// The range.
        source: super::LimitsError,
    },
    /// No model of that name.
    #[error("no MIT motor model `{name}` in {file} (known: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The file.
        file: String,
        /// The names it has.
        known: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    models: BTreeMap<String, Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    source: String,
    gear_ratio: Option<f64>,
    position: [f32; 2],
    velocity: [f32; 2],
    kp: [f32; 2],
    kd: [f32; 2],
    torque: [f32; 2],
}

/// The models of a table's text; `file` names it in errors.
///
/// ```
/// use sinew_can::mit::{models_from_str, SHIPPED_TABLE};
///
/// let models = models_from_str(SHIPPED_TABLE, "mit_motors.toml").unwrap();
/// let ak80_9 = models.iter().find(|m| m.name == "AK80-9").unwrap();
/// assert_eq!((ak80_9.limits.torque.min, ak80_9.limits.torque.max), (-18.0, 18.0));
/// ```
pub fn models_from_str(text: &str, file: &str) -> Result<Vec<MotorModel>, ModelTableError> {
    let table: Table = toml::from_str(text).map_err(|e| ModelTableError::Parse {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    table
        .models
        .into_iter()
        .map(|(name, e)| {
            let pair = |r: [f32; 2]| (r[0], r[1]);
            let limits = Limits::new(
                pair(e.position),
                pair(e.velocity),
                pair(e.kp),
                pair(e.kd),
                pair(e.torque),
            )
            .map_err(|source| ModelTableError::Range {
                file: file.to_string(),
                model: name.clone(),
                source,
            })?;
            Ok(MotorModel {
                name,
                limits,
                gear_ratio: e.gear_ratio,
                source: e.source,
            })
        })
        .collect()
}

/// The shipped models (`can/mit_motors.toml`).
pub fn models() -> Vec<MotorModel> {
    models_from_str(SHIPPED_TABLE, "can/mit_motors.toml").expect("the shipped table is valid")
}

/// The shipped model `name` (case-insensitive: `ak80-9` is `AK80-9`).
///
/// ```
/// let m = sinew_can::mit::model("ak10-9").unwrap();
/// assert_eq!(m.limits.torque.max, 65.0);
/// assert!(sinew_can::mit::model("AK99-1").unwrap_err().to_string().contains("AK80-9"));
/// ```
pub fn model(name: &str) -> Result<MotorModel, ModelTableError> {
    let all = models();
    let known = all
        .iter()
        .map(|m| m.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    all.iter()
        .find(|m| m.name.eq_ignore_ascii_case(name))
        .cloned()
        .ok_or_else(|| ModelTableError::Unknown {
            name: name.to_string(),
            file: "can/mit_motors.toml".into(),
            known,
        })
}
