//! Any shipped actuator model, loaded from a parameter file by its `model` field.

use std::path::Path;

use serde::Deserialize;

use crate::params::{parse_toml, ParameterError};
use crate::{McKibbenPair, ScrewCableSea, StiffSea};

/// One of the actuator models, as named by a parameter file's `model` field.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyActuator {
    /// `model = "screw-cable"`.
    ScrewCable(ScrewCableSea),
    /// `model = "stiff-sea"`.
    StiffSea(StiffSea),
    /// `model = "mckibben-pair"`.
    McKibbenPair(McKibbenPair),
}

#[derive(Deserialize)]
struct ModelName {
    model: String,
}

impl AnyActuator {
    /// The model names parameter files may use.
    pub const MODELS: [&'static str; 3] = ["screw-cable", "stiff-sea", "mckibben-pair"];

    /// Loads a parameter file of any model; errors name the file, the field and the value.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, ParameterError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ParameterError::Io {
            file: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| e.in_file(path))
    }

    /// Parses parameter-file text of any model.
    pub fn from_toml_str(text: &str) -> Result<Self, ParameterError> {
        // Only `model` is read here (other fields are ignored); the model's parser checks the rest.
        let name = parse_toml::<ModelName>(text)?.model;
        match name.as_str() {
            "screw-cable" => ScrewCableSea::from_toml_str(text).map(Self::ScrewCable),
            "stiff-sea" => StiffSea::from_toml_str(text).map(Self::StiffSea),
            "mckibben-pair" => McKibbenPair::from_toml_str(text).map(Self::McKibbenPair),
            _ => Err(ParameterError::WrongModel {
                file: crate::params::string_source(),
                found: name,
                expected: "one of screw-cable, stiff-sea, mckibben-pair",
            }),
        }
    }

    /// The model name of the file format.
    pub fn model(&self) -> &'static str {
        match self {
            Self::ScrewCable(_) => "screw-cable",
            Self::StiffSea(_) => "stiff-sea",
            Self::McKibbenPair(_) => "mckibben-pair",
        }
    }

    /// The parameter-file text, loadable again.
    pub fn to_toml(&self) -> String {
        match self {
            Self::ScrewCable(m) => m.to_toml(),
            Self::StiffSea(m) => m.to_toml(),
            Self::McKibbenPair(m) => m.to_toml(),
        }
    }
}
