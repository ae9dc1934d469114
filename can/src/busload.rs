//! Frame durations and bus load, computed from the CAN frame formats (ISO 11898-1).
//!
//! **Classic CAN, 11-bit id**: SOF 1, id 11, RTR 1, IDE 1, r0 1, DLC 4, 8n data, CRC 15, CRC
//! delimiter 1, ACK 1, ACK delimiter 1, EOF 7 and interframe space 3: 47 + 8n bits. Bit
//! stuffing covers SOF … CRC (34 + 8n bits) and adds at most ⌊(34 + 8n − 1)/4⌋ bits.
//!
//! **CAN FD, 11-bit id, bit-rate switch**: at the nominal rate the arbitration field (SOF 1,
//! id 11, RRS 1, IDE 1, FDF 1, res 1, BRS 1: 17 bits) and the tail (CRC delimiter 1, ACK 1, ACK
//! delimiter 1, EOF 7, IFS 3: 13 bits); at the data rate ESI 1, DLC 4, 8n data, stuff count 4,
//! CRC (17 bits up to 16 data bytes, 21 above) and the fixed stuff bits of the stuff count and
//! CRC (one per 4 bits plus one: 6 with CRC-17, 7 with CRC-21). Dynamic stuffing covers SOF …
//! data (22 + 8n bits), at most ⌊(22 + 8n − 1)/4⌋ bits; the worst case puts as many as fit
//! (⌊(17 − 1)/4⌋ = 4) into the slow arbitration phase. The switch points (sample points of BRS
//! and of the CRC delimiter) are counted as whole nominal bits, so these are estimates to a
//! fraction of a nominal bit.
//!
//! ```
//! use sinew_can::busload::{classic_frame_bits, fd_frame_time_s};
//!
//! // An 8-byte classic frame: 111 bits, 135 with worst-case stuffing (docs/reference.md §7).
//! assert_eq!(classic_frame_bits(8), (111, 135));
//! // A 64-byte FD frame at 1 Mbit/s nominal, 5 Mbit/s data: 140–170 µs.
//! let (best, worst) = fd_frame_time_s(64, 1e6, 5e6);
//! assert!((best - 139.8e-6).abs() < 1e-9 && (worst - 169.6e-6).abs() < 1e-9);
//! ```

use crate::protocol::Function;

/// (bits without stuffing, bits with worst-case stuffing) of a classic CAN frame with an 11-bit
/// identifier and `data_bytes` (≤ 8) of data.
pub const fn classic_frame_bits(data_bytes: usize) -> (usize, usize) {
    let bits = 47 + 8 * data_bytes;
    let stuffed_region = 34 + 8 * data_bytes;
    (bits, bits + (stuffed_region - 1) / 4)
}

/// (nominal-rate bits, data-rate bits) of a CAN FD frame with an 11-bit identifier and
/// `data_bytes` of data, without dynamic stuff bits (the fixed stuff bits of the CRC field are
/// included).
pub const fn fd_frame_bits(data_bytes: usize) -> (usize, usize) {
    let (crc, fixed_stuff) = if data_bytes <= 16 { (17, 6) } else { (21, 7) };
    (17 + 13, 1 + 4 + 8 * data_bytes + 4 + crc + fixed_stuff)
}

/// (best, worst) duration (s) of a CAN FD frame of `data_bytes` at `nominal_bps` (arbitration)
/// and `data_bps` (data phase): without stuff bits, and with the most dynamic stuff bits.
pub fn fd_frame_time_s(data_bytes: usize, nominal_bps: f64, data_bps: f64) -> (f64, f64) {
    let (nominal, data) = fd_frame_bits(data_bytes);
    let stuff = (22 + 8 * data_bytes - 1) / 4;
    let arbitration_stuff = (17 - 1) / 4;
    let best = nominal as f64 / nominal_bps + data as f64 / data_bps;
    let worst = (nominal + arbitration_stuff) as f64 / nominal_bps
        + (data + stuff - arbitration_stuff) as f64 / data_bps;
    (best, worst)
}

/// The traffic of one actuator: state frames up at `state_hz`, policy publications of
/// `knots` knot frames down at `policy_hz` (Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Traffic {
    /// State frame rate (Hz), the board's feedback rate.
    pub state_hz: f64,
    /// Policy publication rate (Hz), the MPC rate.
    pub policy_hz: f64,
    /// Knot frames per publication (–).
    pub knots: usize,
}

/// Bus load of `traffic` for one actuator, (best, worst) fraction of the bus time (–), with
/// the heartbeat at 10 Hz included.
pub fn actuator_load(traffic: &Traffic, nominal_bps: f64, data_bps: f64) -> (f64, f64) {
    let time = |f: Function| fd_frame_time_s(f.payload_len(), nominal_bps, data_bps);
    let (state, knot, heartbeat) = (
        time(Function::State),
        time(Function::Knot),
        time(Function::Heartbeat),
    );
    let load = |pick: fn((f64, f64)) -> f64| {
        traffic.state_hz * pick(state)
            + traffic.policy_hz * traffic.knots as f64 * pick(knot)
            + 10.0 * pick(heartbeat)
    };
    (load(|t| t.0), load(|t| t.1))
}

/// How many actuators share one bus at `traffic` with the worst-case load ≤ `max_load` (–).
pub fn actuators_per_bus(
    traffic: &Traffic,
    nominal_bps: f64,
    data_bps: f64,
    max_load: f64,
) -> usize {
    let (_, worst) = actuator_load(traffic, nominal_bps, data_bps);
    // Truncation is the floor of this non-negative ratio.
    (max_load / worst) as usize
}

/// The rates of the bus-load table: (state Hz, policy Hz), 3 knots per publication.
pub const TABLE_RATES: [(f64, f64); 5] = [
    (5000.0, 1000.0),
    (5000.0, 500.0),
    (2000.0, 1000.0),
    (1000.0, 1000.0),
    (1000.0, 200.0),
];

/// The bus-load table of the docs (markdown): per actuator load (best–worst %) and actuators
/// per bus at ≤ 75 % worst-case load, at 1 Mbit/s nominal and 2 or 5 Mbit/s data phase.
#[cfg(feature = "std")]
pub fn markdown_table() -> std::string::String {
    use std::fmt::Write;
    let mut out = std::string::String::from(
        "| state frames | policies (3 knot frames) | data phase | load per actuator | actuators per bus (≤ 75 %) |\n|---|---|---|---|---|\n",
    );
    for (state_hz, policy_hz) in TABLE_RATES {
        for data_bps in [2e6, 5e6] {
            let traffic = Traffic {
                state_hz,
                policy_hz,
                knots: 3,
            };
            let (best, worst) = actuator_load(&traffic, 1e6, data_bps);
            let _ = writeln!(
                out,
                "| {:.0} kHz | {} Hz | {:.0} Mbit/s | {:.0}–{:.0} % | {} |",
                state_hz / 1e3,
                policy_hz,
                data_bps / 1e6,
                100.0 * best,
                100.0 * worst,
                actuators_per_bus(&traffic, 1e6, data_bps, 0.75)
            );
        }
    }
    out
}
