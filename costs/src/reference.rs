//! Time-varying references indexed by knot.

use nalgebra::SVector;

/// A reference signal sampled at absolute knots k = 0, 1, … (in the units of the tracked
/// quantity).
///
/// Implemented by a constant vector, a [`StepReference`], a [`TrajectoryReference`] and any
/// `Fn(usize) -> SVector<f64, N>`.
pub trait Reference<const N: usize> {
    /// The reference value at knot `k`.
    fn at(&self, k: usize) -> SVector<f64, N>;
}

impl<const N: usize> Reference<N> for SVector<f64, N> {
    #[inline]
    fn at(&self, _k: usize) -> SVector<f64, N> {
        *self
    }
}

impl<const N: usize, F: Fn(usize) -> SVector<f64, N>> Reference<N> for F {
    #[inline]
    fn at(&self, k: usize) -> SVector<f64, N> {
        self(k)
    }
}

/// `before` for knots k < `step_knot`, `after` from `step_knot` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReference<const N: usize> {
    /// Value before the step.
    pub before: SVector<f64, N>,
    /// Value from the step on.
    pub after: SVector<f64, N>,
    /// First knot at the `after` value.
    pub step_knot: usize,
}

impl<const N: usize> Reference<N> for StepReference<N> {
    #[inline]
    fn at(&self, k: usize) -> SVector<f64, N> {
        if k < self.step_knot {
            self.before
        } else {
            self.after
        }
    }
}

/// A sampled trajectory, one value per knot from `start_knot` on; before it the first value
/// holds, after its end the last one does. Knots are absolute (see [`Cost`](crate::Cost)): a
/// receding horizon reads later samples as it moves on, with nothing to update here.
/// `start_knot` re-times the trajectory in place (e.g. to start a new motion at the current
/// knot of an MPC) without reallocating.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryReference<const N: usize> {
    /// The samples (at least one).
    pub samples: Vec<SVector<f64, N>>,
    /// The knot of `samples[0]`.
    pub start_knot: isize,
}

impl<const N: usize> TrajectoryReference<N> {
    /// A trajectory starting at knot 0. An empty sample list is read as zeros.
    pub fn new(samples: Vec<SVector<f64, N>>) -> Self {
        Self {
            samples,
            start_knot: 0,
        }
    }
}

impl<const N: usize> Reference<N> for TrajectoryReference<N> {
    #[inline]
    fn at(&self, k: usize) -> SVector<f64, N> {
        let Some(last) = self.samples.len().checked_sub(1) else {
            return SVector::zeros();
        };
        let index = (k as isize - self.start_knot).clamp(0, last as isize) as usize;
        self.samples[index]
    }
}
