//! Writes the protocol's DBC file (boards 1–4) and prints the bus-load table of the docs.
//!
//!     cargo run -p sinew-can --example write_dbc            # writes can/sinew.dbc
//!     cargo run -p sinew-can --example write_dbc -- OUT.dbc

use std::path::PathBuf;

use sinew_can::protocol::NodeId;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sinew.dbc"));
    let nodes: Vec<NodeId> = (1..=4).filter_map(NodeId::new).collect();
    std::fs::write(&path, sinew_can::dbc::dbc(&nodes))?;
    println!("wrote {}\n", path.display());
    print!("{}", sinew_can::busload::markdown_table());
    Ok(())
}
