//! The screw-cable model a command starts from (a shipped preset or a parameter file) and the
//! dry-friction law as a command-line value.

use std::path::Path;

use sinew::actuators::{FrictionLaw, ScrewCableSea};
use sinew::identify::servo::SERVO_PENDULUM;

use crate::error::CliError;

/// `--model` (only `screw-cable` here), `--preset` (paper | romeo-code) or a parameter file,
/// which wins over the preset.
pub(crate) fn load_model(
    model: &str,
    preset: &str,
    file: Option<&Path>,
) -> Result<ScrewCableSea, CliError> {
    if model != "screw-cable" {
        return Err(CliError::Usage(format!(
            "unknown model `{model}` (expected screw-cable, or {SERVO_PENDULUM} for diagnose and evaluate)"
        )));
    }
    match (file, preset) {
        (Some(path), _) => Ok(ScrewCableSea::from_toml_file(path)?),
        (None, "paper") => Ok(ScrewCableSea::paper()),
        (None, "romeo-code") => Ok(ScrewCableSea::romeo_code()),
        (None, other) => Err(CliError::Usage(format!(
            "unknown preset `{other}` (expected paper or romeo-code)"
        ))),
    }
}

/// A dry-friction law on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FrictionArg {
    /// sgn(v) ≈ tanh(c·v), c the model's sign sharpness.
    Smooth,
    /// The torque that would stop the body, clipped to the friction budget.
    StickSlip,
}

impl FrictionArg {
    /// The law this value names.
    pub fn law(self) -> FrictionLaw {
        match self {
            Self::Smooth => FrictionLaw::Smooth,
            Self::StickSlip => FrictionLaw::StickSlip,
        }
    }
}
