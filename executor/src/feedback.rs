//! The drive-side feedback law: evaluates the held [`Policy`] at the actuator rate, clamps the
//! input, and falls back to a [`SafeMode`] when it cannot track.

use core::fmt;

use nalgebra::{SMatrix, SVector};

use crate::policy::Policy;

/// What the drive commands when it cannot track a policy (no policy, stale policy, bad input).
///
/// The default is [`SafeMode::ZeroInput`]: it needs no tuning and is always finite. Damping
/// is used only when the user provides the gains, typically on the motor velocity alone
/// ([`SafeMode::motor_velocity_damping`]: kp = 0, kd > 0, docs/reference.md §7).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum SafeMode<const NX: usize, const NU: usize> {
    /// u = 0 (input units: zero current, zero torque, …).
    #[default]
    ZeroInput,
    /// u = −gains·x̂, clamped to the limits; u = 0 instead whenever that product is not finite
    /// (non-finite x̂ or gains).
    Damping {
        /// The damping gains (input units per state unit, e.g. A·s/rad on a velocity).
        gains: SMatrix<f64, NU, NX>,
    },
}

impl SafeMode<4, 1> {
    /// Damping on the motor velocity of the two-mass actuator x = [θm, θ̇m, q, q̇]:
    /// i = −kd·θ̇m, `kd` in A·s/rad (≥ 0 brakes the motor).
    pub fn motor_velocity_damping(kd: f64) -> Self {
        Self::Damping {
            gains: SMatrix::from_row_slice(&[0.0, kd, 0.0, 0.0]),
        }
    }
}

impl<const NX: usize, const NU: usize> SafeMode<NX, NU> {
    /// The safe command for `x_hat`, unclamped but always finite.
    fn input(&self, x_hat: &SVector<f64, NX>) -> SVector<f64, NU> {
        match self {
            Self::ZeroInput => SVector::zeros(),
            Self::Damping { gains } => {
                let u = -(gains * x_hat);
                if all_finite(&u) {
                    u
                } else {
                    SVector::zeros()
                }
            }
        }
    }
}

/// How a [`Command`] was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandMode {
    /// The policy was tracked: i* = u*(t) + K(t)(x̂ − x*(t)).
    Tracking,
    /// The held policy is older than its horizon (t ≥ end time): safe mode.
    Stale,
    /// No policy has been set (or it was cleared): safe mode.
    NoPolicy,
    /// x̂ or t is NaN or infinite, or the policy overflowed on a huge x̂: safe mode.
    BadInput,
}

/// One output of [`FeedbackLaw::command`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<const NU: usize> {
    /// The commanded input u (input units: A for a motor current, Pa for pressures), finite
    /// and within the limits.
    pub input: SVector<f64, NU>,
    /// How it was computed.
    pub mode: CommandMode,
    /// True if at least one component was clamped to a limit.
    pub clamped: bool,
}

/// Invalid input limits (A).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitsError {
    /// Input index.
    pub input: usize,
    /// Its lower limit (input units, e.g. A).
    pub lower: f64,
    /// Its upper limit (input units, e.g. A).
    pub upper: f64,
}

impl fmt::Display for LimitsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "input {}: limits [{}, {}] must be finite with lower ≤ 0 ≤ upper",
            self.input, self.lower, self.upper
        )
    }
}

impl core::error::Error for LimitsError {}

/// A policy refused by [`FeedbackLaw::set_policy`] because it is not newer than the held one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SequenceError {
    /// Sequence number of the held policy (–).
    pub held: u32,
    /// Sequence number of the refused policy (–).
    pub offered: u32,
}

impl fmt::Display for SequenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "policy {} is not newer than the held policy {}: kept the held one",
            self.offered, self.held
        )
    }
}

impl core::error::Error for SequenceError {}

/// The feedback law the drive runs at its own rate (5 kHz): holds the latest policy, the input
/// limits and the safe mode, and turns (t, x̂) into a clamped, finite command. It never panics
/// and never allocates.
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use sinew_executor::{CommandMode, FeedbackLaw, Policy, SafeMode};
///
/// // ±2 A, brake the motor with 0.01 A·s/rad when there is nothing to track.
/// let mut law: FeedbackLaw<4, 1, 16> = FeedbackLaw::symmetric(
///     SVector::from([2.0]),
///     SafeMode::motor_velocity_damping(0.01),
/// )
/// .unwrap();
/// let x_hat = SVector::from([0.0, 30.0, 0.0, 0.0]);
/// let braking = law.command(0.0, &x_hat);
/// assert_eq!(braking.mode, CommandMode::NoPolicy);
/// assert!((braking.input[0] + 0.3).abs() < 1e-12);
///
/// let k = [SMatrix::<f64, 1, 4>::from_row_slice(&[0.0, -0.02, 0.0, 0.0]); 2];
/// let x = [SVector::zeros(); 2];
/// let u = [SVector::from([1.0]), SVector::from([1.5])];
/// law.set_policy(Policy::from_slices(0.0, 1e-3, 1, &u, &x, &k).unwrap()).unwrap();
/// // Halfway between the knots: 1.25 − 0.02·30 = 0.65 A.
/// let tracking = law.command(0.5e-3, &x_hat);
/// assert_eq!(tracking.mode, CommandMode::Tracking);
/// assert!((tracking.input[0] - 0.65).abs() < 1e-12);
/// // Past the horizon (2 knots of 1 ms) the law brakes again.
/// assert_eq!(law.command(2e-3, &x_hat).mode, CommandMode::Stale);
/// ```
#[derive(Clone, Debug)]
pub struct FeedbackLaw<const NX: usize, const NU: usize, const CAP: usize> {
    policy: Option<Policy<NX, NU, CAP>>,
    lower: SVector<f64, NU>,
    upper: SVector<f64, NU>,
    safe_mode: SafeMode<NX, NU>,
    safe_commands: u64,
}

impl<const NX: usize, const NU: usize, const CAP: usize> FeedbackLaw<NX, NU, CAP> {
    /// A law with no policy yet, input limits `lower` ≤ u ≤ `upper` (input units, e.g. A;
    /// finite, lower ≤ 0 ≤ upper so that zero input is admissible) and a safe mode.
    pub fn new(
        lower: SVector<f64, NU>,
        upper: SVector<f64, NU>,
        safe_mode: SafeMode<NX, NU>,
    ) -> Result<Self, LimitsError> {
        check_limits(&lower, &upper)?;
        Ok(Self {
            policy: None,
            lower,
            upper,
            safe_mode,
            safe_commands: 0,
        })
    }

    /// [`FeedbackLaw::new`] with limits −`limit` ≤ u ≤ `limit` (input units, e.g. A).
    pub fn symmetric(
        limit: SVector<f64, NU>,
        safe_mode: SafeMode<NX, NU>,
    ) -> Result<Self, LimitsError> {
        Self::new(-limit, limit, safe_mode)
    }

    /// Replaces the held policy by `policy` if its sequence number is newer; otherwise keeps
    /// the held one and returns the refusal. Sequence numbers compare in wrapping (serial
    /// number) arithmetic, so the count may roll over u32::MAX → 0: `offered` is newer than
    /// `held` when `offered − held` (mod 2³²) lies in [1, 2³¹). Any policy is accepted when
    /// none is held.
    pub fn set_policy(&mut self, policy: Policy<NX, NU, CAP>) -> Result<(), SequenceError> {
        if let Some(held) = &self.policy {
            let (held, offered) = (held.sequence(), policy.sequence());
            let ahead = offered.wrapping_sub(held);
            if ahead == 0 || ahead >= 1 << 31 {
                return Err(SequenceError { held, offered });
            }
        }
        self.policy = Some(policy);
        Ok(())
    }

    /// Drops the held policy (e.g. on a bus watchdog): the law goes to the safe mode, and the
    /// next policy is accepted whatever its sequence number.
    pub fn clear_policy(&mut self) {
        self.policy = None;
    }

    /// The held policy.
    pub fn policy(&self) -> Option<&Policy<NX, NU, CAP>> {
        self.policy.as_ref()
    }

    /// Replaces the input limits (input units, e.g. A), with the checks of
    /// [`FeedbackLaw::new`]; on error the old limits stay.
    pub fn set_limits(
        &mut self,
        lower: SVector<f64, NU>,
        upper: SVector<f64, NU>,
    ) -> Result<(), LimitsError> {
        check_limits(&lower, &upper)?;
        self.lower = lower;
        self.upper = upper;
        Ok(())
    }

    /// The (lower, upper) input limits (input units, e.g. A).
    pub fn limits(&self) -> (&SVector<f64, NU>, &SVector<f64, NU>) {
        (&self.lower, &self.upper)
    }

    /// The safe mode.
    pub fn safe_mode(&self) -> &SafeMode<NX, NU> {
        &self.safe_mode
    }

    /// Replaces the safe mode.
    pub fn set_safe_mode(&mut self, safe_mode: SafeMode<NX, NU>) {
        self.safe_mode = safe_mode;
    }

    /// How many commands so far were not [`CommandMode::Tracking`] (–).
    pub fn safe_commands(&self) -> u64 {
        self.safe_commands
    }

    /// The command at absolute time `t` (s) for the state estimate `x_hat` (state units).
    ///
    /// Checked in this order: non-finite t or x̂ → [`CommandMode::BadInput`]; no policy →
    /// [`CommandMode::NoPolicy`]; t ≥ the policy's end time → [`CommandMode::Stale`];
    /// otherwise [`CommandMode::Tracking`] with [`Policy::evaluate`] (a non-finite result,
    /// from an x̂ so large the product overflows, is reported as `BadInput`). Every mode but
    /// `Tracking` uses the safe mode. The result is clamped to the limits, and is always finite.
    pub fn command(&mut self, t: f64, x_hat: &SVector<f64, NX>) -> Command<NU> {
        let (mode, raw) = if !(t.is_finite() && all_finite(x_hat)) {
            (CommandMode::BadInput, self.safe_mode.input(x_hat))
        } else {
            match &self.policy {
                None => (CommandMode::NoPolicy, self.safe_mode.input(x_hat)),
                Some(policy) => match policy.evaluate(t, x_hat) {
                    None => (CommandMode::Stale, self.safe_mode.input(x_hat)),
                    Some(u) if all_finite(&u) => (CommandMode::Tracking, u),
                    Some(_) => (CommandMode::BadInput, self.safe_mode.input(x_hat)),
                },
            }
        };
        if mode != CommandMode::Tracking {
            self.safe_commands = self.safe_commands.wrapping_add(1);
        }
        let mut input = raw;
        let mut clamped = false;
        for i in 0..NU {
            let value = raw[i].clamp(self.lower[i], self.upper[i]);
            clamped |= value != raw[i];
            input[i] = value;
        }
        Command {
            input,
            mode,
            clamped,
        }
    }
}

fn check_limits<const NU: usize>(
    lower: &SVector<f64, NU>,
    upper: &SVector<f64, NU>,
) -> Result<(), LimitsError> {
    for input in 0..NU {
        let (l, u) = (lower[input], upper[input]);
        // Also refuses NaN: every comparison with NaN is false.
        if !(l.is_finite() && u.is_finite() && l <= 0.0 && 0.0 <= u) {
            return Err(LimitsError {
                input,
                lower: l,
                upper: u,
            });
        }
    }
    Ok(())
}

fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}
