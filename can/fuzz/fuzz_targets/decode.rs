//! The frame decoder on arbitrary bytes (`[id low, id high, payload…]`): it must never panic,
//! and whatever it accepts must re-encode to the same frame. The body is
//! `sinew_can::protocol::decode_arbitrary`, which a proptest also runs on arbitrary bytes.
//!
//!     cargo fuzz run decode --sanitizer none      # from can/
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sinew_can::protocol::decode_arbitrary(data);
});
