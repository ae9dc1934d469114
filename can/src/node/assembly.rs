//! Assembling a policy publication from its knot frames: knots of one sequence number are
//! collected until all `count` arrived; then the profile turns them into a [`Policy`].

use nalgebra::{SMatrix, SVector};
use sinew_executor::{Policy, PolicyError};

use crate::profile::FrameProfile;
use crate::protocol::{self, KnotFrame, MAX_KNOTS};

/// Serial-number order of sequence numbers: `a` is newer than `b`.
pub(crate) fn newer(a: u32, b: u32) -> bool {
    let ahead = a.wrapping_sub(b);
    ahead != 0 && ahead < 1 << 31
}

/// What one knot did to the publication being assembled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Progress {
    /// Stored; the publication is not complete yet.
    Pending,
    /// The publication is complete: [`Assembler::policy`] builds it.
    Complete,
    /// The knot belongs to a publication older than the one being assembled.
    Stale,
    /// The knot disagrees with its publication's layout (start, period, count).
    Malformed,
}

/// The knots of one publication being received.
#[derive(Clone, Copy)]
struct Assembly {
    first: KnotFrame,
    received: u8,
    knots: [KnotFrame; MAX_KNOTS],
}

/// Collects the knot frames of the newest publication.
#[derive(Clone, Copy, Default)]
pub(crate) struct Assembler {
    current: Option<Assembly>,
    complete: Option<Assembly>,
}

impl Assembler {
    /// Drops the publication being assembled.
    pub(crate) fn clear(&mut self) {
        self.current = None;
    }

    /// Takes one knot; the flag is true if it abandoned an unfinished older publication.
    pub(crate) fn take(&mut self, knot: KnotFrame) -> (Progress, bool) {
        let mut abandoned = false;
        let mut assembly = match self.current {
            Some(a) if a.first.sequence == knot.sequence => {
                let f = a.first;
                if (f.start_time_us, f.knot_period_us, f.count)
                    != (knot.start_time_us, knot.knot_period_us, knot.count)
                {
                    return (Progress::Malformed, false);
                }
                a
            }
            Some(a) if newer(a.first.sequence, knot.sequence) => return (Progress::Stale, false),
            other => {
                abandoned = other.is_some();
                Assembly {
                    first: knot,
                    received: 0,
                    knots: [knot; MAX_KNOTS],
                }
            }
        };
        assembly.knots[knot.index as usize] = knot;
        assembly.received |= 1 << knot.index;
        if assembly.received.count_ones() as usize != knot.count as usize {
            self.current = Some(assembly);
            return (Progress::Pending, abandoned);
        }
        self.current = None;
        self.complete = Some(assembly);
        (Progress::Complete, abandoned)
    }

    /// The completed publication as a policy of count − 1 knots (the last knot's state is
    /// the terminal state), its slots read through `profile`; `None` if none completed.
    pub(crate) fn policy<const NX: usize>(
        &mut self,
        profile: &FrameProfile<NX>,
    ) -> Option<Result<Policy<NX, 1, MAX_KNOTS>, PolicyError>> {
        let assembly = self.complete.take()?;
        let count = assembly.first.count as usize;
        let knots = &assembly.knots[..count];
        let knot = |k: usize| &knots[k.min(count - 1)];
        let u: [SVector<f64, 1>; MAX_KNOTS] =
            core::array::from_fn(|k| SVector::from([knot(k).feedforward as f64]));
        let x: [SVector<f64, NX>; MAX_KNOTS] =
            core::array::from_fn(|k| profile.state_from_knot(knot(k)));
        let gains: [SMatrix<f64, 1, NX>; MAX_KNOTS] =
            core::array::from_fn(|k| profile.gain_from_knot(knot(k)));
        let first = assembly.first;
        Some(Policy::from_slices(
            protocol::seconds(first.start_time_us),
            first.knot_period_us as f64 * 1e-6,
            first.sequence,
            &u[..count - 1],
            &x[..count],
            &gains[..count - 1],
        ))
    }
}
