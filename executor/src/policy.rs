//! The time-varying affine policy the host publishes (docs/reference.md §7):
//! u(t) = u*(t) + K(t)(x̂(t) − x*(t)), stored as knots of fixed capacity.

use core::fmt;

use nalgebra::{SMatrix, SVector};

/// Distance (in knot periods) within which a time counts as the knot's.
const KNOT_SNAP: f64 = 1e-9;

/// A DDP policy over a horizon of knots, indexed by absolute time, in fixed-size storage.
///
/// Knot k sits at t_k = t0 + k·dt and holds the feedforward u*_k, the planned state x*_k and
/// the Riccati gain K_k, so that near t_k the control is u*_k + K_k(x − x*_k) — the policy
/// `u_k(x) = u[k] + gains[k]·(x − x[k])` of a `sinew_ddp::Solution`. A policy of `len` knots
/// covers [t0, t0 + len·dt) ([`Policy::end_time`]); the optional terminal state (the
/// solution's x_T) is the planned state at the end time.
///
/// The struct is `Copy` and never touches the heap: `CAP` bounds the number of knots, and a
/// longer horizon is an error, not a truncation. Every stored value is finite (checked on
/// construction).
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use sinew_executor::Policy;
///
/// // Two knots 1 ms apart of a 4-state, 1-input actuator, room for 8.
/// let u = [SVector::from([0.5]), SVector::from([0.7])];
/// let x = [SVector::zeros(), SVector::from([0.01, 1.0, 0.0, 0.0])];
/// let k = [SMatrix::<f64, 1, 4>::from_row_slice(&[-2.0, -0.1, 0.0, 0.0]); 2];
/// let policy: Policy<4, 1, 8> = Policy::from_slices(10.0, 1e-3, 7, &u, &x, &k).unwrap();
/// assert_eq!(policy.len(), 2);
/// assert!((policy.end_time() - 10.002).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Policy<const NX: usize, const NU: usize, const CAP: usize> {
    t0: f64,
    dt: f64,
    sequence: u32,
    len: usize,
    feedforward: [SVector<f64, NU>; CAP],
    states: [SVector<f64, NX>; CAP],
    gains: [SMatrix<f64, NU, NX>; CAP],
    terminal_state: SVector<f64, NX>,
}

/// Which value of a knot is not finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KnotQuantity {
    /// The feedforward `u*[input]` (input units, e.g. A).
    Feedforward {
        /// Input index.
        input: usize,
    },
    /// The planned state `x*[state]` (state units, e.g. rad or rad/s).
    State {
        /// State index.
        state: usize,
    },
    /// The gain `K[input, state]` (input units per state unit, e.g. A/rad).
    Gain {
        /// Row: input index.
        input: usize,
        /// Column: state index.
        state: usize,
    },
}

/// Why [`Policy::from_slices`] refused its arguments. Each variant names the offending value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PolicyError {
    /// One of the slices is empty: a policy needs at least one knot.
    #[error("a policy needs at least one knot, got 0")]
    NoKnots,
    /// The horizon has more knots than the policy can hold: a longer horizon is not cut
    /// silently (the board would run out of plan early); give the policy a `CAP` of at least
    /// the horizon.
    #[error("a horizon of {knots} knots does not fit a policy of capacity {capacity} knots")]
    HorizonExceedsCapacity {
        /// Knots offered (the shortest of the feedforward, state and gain slices).
        knots: usize,
        /// The policy's capacity `CAP` (knots).
        capacity: usize,
    },
    /// The start time t0 (s) is NaN or infinite.
    #[error("start time t0 = {t0} s is not finite")]
    NonFiniteStartTime {
        /// The offending t0 (s).
        t0: f64,
    },
    /// The knot period dt (s) is ≤ 0 or not finite, or t0 + len·dt overflows.
    #[error("knot period dt = {dt} s must be finite and > 0 (with a finite end time)")]
    InvalidKnotPeriod {
        /// The offending dt (s).
        dt: f64,
    },
    /// A knot value is NaN or infinite. The terminal state is knot `len`.
    #[error("knot {knot}: {quantity} = {value} is not finite")]
    NonFinite {
        /// Knot index.
        knot: usize,
        /// Which value.
        quantity: KnotQuantity,
        /// The offending value.
        value: f64,
    },
}

impl fmt::Display for KnotQuantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Feedforward { input } => write!(f, "feedforward u*[{input}]"),
            Self::State { state } => write!(f, "state x*[{state}]"),
            Self::Gain { input, state } => write!(f, "gain K[{input}, {state}]"),
        }
    }
}

impl<const NX: usize, const NU: usize, const CAP: usize> Policy<NX, NU, CAP> {
    /// A policy from per-knot slices, as a `sinew_ddp::Solution` holds them
    /// (`from_slices(t0, dt, seq, &s.u, &s.x, &s.gains)`).
    ///
    /// - `t0`: absolute time of knot 0 (s); `dt`: knot period (s), > 0;
    /// - `sequence`: the publication number, compared by [`crate::FeedbackLaw::set_policy`];
    /// - `feedforward`, `states`, `gains`: u*_k (input units), x*_k (state units),
    ///   K_k (input units per state unit).
    ///
    /// The policy takes n = min(feedforward.len(), gains.len(), states.len()) knots, and
    /// refuses a horizon it cannot hold whole: n > `CAP` is
    /// [`PolicyError::HorizonExceedsCapacity`] (naming both). If `states` has an entry beyond
    /// those (a solution's x has T + 1 states for T controls), `states[n]` becomes the
    /// terminal state, the planned state at the end time; otherwise the terminal state is
    /// x*_{n−1}. Values past n + 1 are ignored unchecked.
    pub fn from_slices(
        t0: f64,
        dt: f64,
        sequence: u32,
        feedforward: &[SVector<f64, NU>],
        states: &[SVector<f64, NX>],
        gains: &[SMatrix<f64, NU, NX>],
    ) -> Result<Self, PolicyError> {
        let len = feedforward.len().min(gains.len()).min(states.len());
        if len == 0 {
            return Err(PolicyError::NoKnots);
        }
        if len > CAP {
            return Err(PolicyError::HorizonExceedsCapacity {
                knots: len,
                capacity: CAP,
            });
        }
        if !t0.is_finite() {
            return Err(PolicyError::NonFiniteStartTime { t0 });
        }
        if !(dt.is_finite() && dt > 0.0 && (t0 + len as f64 * dt).is_finite()) {
            return Err(PolicyError::InvalidKnotPeriod { dt });
        }
        let mut policy = Self {
            t0,
            dt,
            sequence,
            len,
            feedforward: [SVector::zeros(); CAP],
            states: [SVector::zeros(); CAP],
            gains: [SMatrix::zeros(); CAP],
            terminal_state: SVector::zeros(),
        };
        for knot in 0..len {
            check_state(knot, &states[knot])?;
            for (input, &value) in feedforward[knot].iter().enumerate() {
                if !value.is_finite() {
                    let quantity = KnotQuantity::Feedforward { input };
                    return Err(PolicyError::NonFinite {
                        knot,
                        quantity,
                        value,
                    });
                }
            }
            for input in 0..NU {
                for state in 0..NX {
                    let value = gains[knot][(input, state)];
                    if !value.is_finite() {
                        let quantity = KnotQuantity::Gain { input, state };
                        return Err(PolicyError::NonFinite {
                            knot,
                            quantity,
                            value,
                        });
                    }
                }
            }
            policy.feedforward[knot] = feedforward[knot];
            policy.states[knot] = states[knot];
            policy.gains[knot] = gains[knot];
        }
        policy.terminal_state = match states.get(len) {
            Some(terminal) => {
                check_state(len, terminal)?;
                *terminal
            }
            None => states[len - 1],
        };
        Ok(policy)
    }

    /// Absolute time of knot 0 (s).
    pub fn start_time(&self) -> f64 {
        self.t0
    }

    /// Knot period (s).
    pub fn knot_period(&self) -> f64 {
        self.dt
    }

    /// End of the horizon, t0 + len·dt (s): from then on the policy is stale.
    pub fn end_time(&self) -> f64 {
        self.t0 + self.len as f64 * self.dt
    }

    /// The publication sequence number (–).
    pub fn sequence(&self) -> u32 {
        self.sequence
    }

    /// Number of valid knots (≥ 1, ≤ `CAP`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a policy has at least one knot.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The feedforward u*_k of the valid knots (input units, e.g. A).
    pub fn feedforward(&self) -> &[SVector<f64, NU>] {
        &self.feedforward[..self.len]
    }

    /// The planned states x*_k of the valid knots (state units, e.g. rad, rad/s).
    pub fn states(&self) -> &[SVector<f64, NX>] {
        &self.states[..self.len]
    }

    /// The gains K_k of the valid knots (input units per state unit, e.g. A/rad, A·s/rad).
    pub fn gains(&self) -> &[SMatrix<f64, NU, NX>] {
        &self.gains[..self.len]
    }

    /// The planned state at the end time (state units): the terminal state passed to
    /// [`Policy::from_slices`], or the last knot's state.
    pub fn terminal_state(&self) -> &SVector<f64, NX> {
        &self.terminal_state
    }

    /// Evaluates the policy at absolute time `t` (s) for the state estimate `x_hat`, unclamped.
    ///
    /// u*(t) and x*(t) are interpolated linearly between knots; K(t) is knot k's gain on
    /// [t0 + k·dt, t0 + (k+1)·dt). Before t0 the values of knot 0 are used. On the last
    /// interval x*(t) runs towards the terminal state and u*(t) holds u*_{len−1} (there is
    /// no next control). Times within 1e-9·dt of a knot time count as that knot, so that
    /// rounding in t cannot select the previous gain. `None` when t ≥ [`Policy::end_time`] or t is NaN. The result may be
    /// non-finite if `x_hat` is (or is so large that the product overflows).
    pub fn evaluate(&self, t: f64, x_hat: &SVector<f64, NX>) -> Option<SVector<f64, NU>> {
        if t.is_nan() || t >= self.end_time() {
            return None;
        }
        let last = self.len - 1;
        let mut s = (t - self.t0) / self.dt;
        // Absolute times carry rounding (t0 + k·dt − t0 ≠ k·dt): within 1e-9 knot periods of
        // a knot counts as the knot, so that the gain switches there and not a few ulps later.
        let nearest = (s + 0.5).max(0.0) as usize as f64;
        if (s - nearest).abs() < KNOT_SNAP {
            s = nearest;
        }
        let (knot, fraction) = if s > 0.0 {
            // Truncation is floor for s > 0; rounding near the end cannot pass the last knot.
            let knot = (s as usize).min(last);
            (knot, (s - knot as f64).clamp(0.0, 1.0))
        } else {
            (0, 0.0)
        };
        let (next_u, next_x) = if knot < last {
            (&self.feedforward[knot + 1], &self.states[knot + 1])
        } else {
            (&self.feedforward[last], &self.terminal_state)
        };
        let u_star = self.feedforward[knot] + (next_u - self.feedforward[knot]) * fraction;
        let x_star = self.states[knot] + (next_x - self.states[knot]) * fraction;
        Some(u_star + self.gains[knot] * (x_hat - x_star))
    }
}

fn check_state<const NX: usize>(knot: usize, x: &SVector<f64, NX>) -> Result<(), PolicyError> {
    for (state, &value) in x.iter().enumerate() {
        if !value.is_finite() {
            let quantity = KnotQuantity::State { state };
            return Err(PolicyError::NonFinite {
                knot,
                quantity,
                value,
            });
        }
    }
    Ok(())
}
