//! Writes the DBC description of the MIT frames for one motor model and id (default: motor 1
//! on an AK80-9, the shipped `can/mit_ak80-9.dbc`).
//!
//!     cargo run -p sinew-can --example write_mit_dbc -- AK80-9 1 > can/mit_ak80-9.dbc

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "AK80-9".into());
    let id: u8 = args.next().map_or(Ok(1), |s| s.parse())?;
    let model = sinew_can::mit::model(&name)?;
    print!("{}", sinew_can::mit::dbc(&model.name, &model.limits, id, 0));
    Ok(())
}
