//! Writes the DBC description of the MIT frames for one motor model and id (default: motor 1
//! on an AK80-9, the shipped `can/mit_ak80-9.dbc`).
//!
//!     cargo run -p sinew-can --example write_mit_dbc -- AK80-9 1 > can/mit_ak80-9.dbc

use std::process::ExitCode;

use sinew_can::mit::ModelTableError;

/// Why the DBC could not be written.
#[derive(Debug, thiserror::Error)]
enum WriteMitDbcError {
    /// The second argument is not a motor id.
    #[error("the motor id {0:?} (second argument) is not an integer in 0–255")]
    MotorId(String),
    /// The first argument is not in the motor table.
    #[error(transparent)]
    Model(#[from] ModelTableError),
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("write_mit_dbc: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), WriteMitDbcError> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "AK80-9".into());
    let id: u8 = match args.next() {
        None => 1,
        Some(s) => s.parse().map_err(|_| WriteMitDbcError::MotorId(s))?,
    };
    let model = sinew_can::mit::model(&name)?;
    print!("{}", sinew_can::mit::dbc(&model.name, &model.limits, id, 0));
    Ok(())
}
