//! Writes the protocol's DBC file (boards 1–4) and prints the bus-load table of the docs.
//!
//!     cargo run -p sinew-can --example write_dbc            # writes can/sinew.dbc
//!     cargo run -p sinew-can --example write_dbc -- OUT.dbc

use std::path::PathBuf;
use std::process::ExitCode;

use sinew_can::protocol::NodeId;

/// The DBC file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing {path}: {source}", path = .path.display())]
struct WriteError {
    /// The DBC path.
    path: PathBuf,
    /// Why.
    source: std::io::Error,
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("write_dbc: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), WriteError> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sinew.dbc"));
    let nodes: Vec<NodeId> = (1..=4).filter_map(NodeId::new).collect();
    std::fs::write(&path, sinew_can::dbc::dbc(&nodes)).map_err(|source| WriteError {
        path: path.clone(),
        source,
    })?;
    println!("wrote {}\n", path.display());
    print!("{}", sinew_can::busload::markdown_table());
    Ok(())
}
