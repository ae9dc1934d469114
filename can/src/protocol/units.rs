//! The fixed-point units of the wire: µs of the board clock, mA.

/// Seconds → µs of the board's clock, rounded; `None` if negative, not finite or past the
/// u32 range (71.6 min).
pub fn micros(seconds: f64) -> Option<u32> {
    // No f64::round without std: round half up by hand on the checked, non-negative range.
    let us = seconds * 1e6 + 0.5;
    (us.is_finite() && (0.0..u32::MAX as f64 + 1.0).contains(&us)).then_some(us as u32)
}

/// µs of the board's clock → seconds.
pub fn seconds(micros: u32) -> f64 {
    micros as f64 * 1e-6
}

/// A current (A) as the state frame's mA, rounded; `None` if not finite or beyond ±32.767 A.
pub fn milliamps(current: f64) -> Option<i16> {
    let ma = current * 1e3;
    if !(ma.is_finite() && ma.abs() < i16::MAX as f64 + 0.5) {
        return None;
    }
    // Round half away from zero by hand (no f64::round without std).
    let magnitude = (ma.abs() + 0.5) as i16;
    Some(if ma < 0.0 { -magnitude } else { magnitude })
}
