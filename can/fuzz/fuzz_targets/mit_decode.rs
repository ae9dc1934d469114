//! The MIT frame decoder on arbitrary bytes: the first five bytes pick the ranges (p_max,
//! v_max, kp_max, kd_max, τ_max), the rest is the frame. It must never panic, every decoded
//! value must lie in its range, and re-encoding must give each raw field back (or one below,
//! the firmware's truncation). The body is `sinew_can::mit::check_decoder`, which a proptest
//! also runs (can/tests/mit_codec.rs).
//!
//!     cargo fuzz run mit_decode --sanitizer none      # from can/
#![no_main]

use libfuzzer_sys::fuzz_target;
use sinew_can::mit::{check_decoder, Limits};

fuzz_target!(|data: &[u8]| {
    let Some((ranges, frame)) = data.split_at_checked(5) else {
        return;
    };
    let limits = Limits::symmetric(
        0.5 + ranges[0] as f32,
        1.0 + ranges[1] as f32,
        1.0 + 4.0 * ranges[2] as f32,
        0.1 + 0.1 * ranges[3] as f32,
        1.0 + ranges[4] as f32,
    );
    let _ = check_decoder(&limits, frame);
});
