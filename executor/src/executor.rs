//! The two-rate executor (paper §3.3, Fig. 5): MPC at f_mpc publishes policies that take
//! effect after a latency; the feedback law runs at f_fb on the estimate from the encoders.
//! This is the deterministic simulated-time mode: one thread, time advanced by the backend.

use std::collections::VecDeque;
use std::time::Instant;

use nalgebra::{SMatrix, SVector};
use sinew_costs::Cost;
use sinew_ddp::Mpc;
use sinew_dynamics::Dynamics;

use crate::{Backend, BackendError, CommandMode, Estimator, FeedbackLaw, Policy, PolicyError};

/// Policies that can be in flight at once (sized once: no allocation per tick).
const IN_FLIGHT: usize = 64;

/// How long a policy takes to reach the board after its MPC tick starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ComputeDelay {
    /// The measured wall time of the MPC update (realistic, not bit-reproducible).
    Measured,
    /// A fixed compute time (s): bit-reproducible runs for tests.
    Fixed(f64),
}

/// Which terms of u = u*(t) + K(t)(x̂ − x*(t)) the board applies (paper Fig. 8–10). With a
/// single term the MPC also stops re-planning from the measurement and continues from its own
/// prediction, so x* is the open-loop plan: "feedforward only" is open-loop optimal control,
/// "feedback only" applies K(x̂ − x*) along that plan without u*.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolicyTerms {
    /// Apply the feedforward u*.
    pub feedforward: bool,
    /// Apply the Riccati feedback K(x̂ − x*).
    pub feedback: bool,
}

impl PolicyTerms {
    /// Both terms (the paper's controller).
    pub const BOTH: Self = Self {
        feedforward: true,
        feedback: true,
    };
}

/// Rates and latency of the executor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecutorConfig {
    /// Feedback-law rate f_fb (Hz), 5 kHz.
    pub feedback_rate_hz: f64,
    /// MPC rate f_mpc (Hz), 1 kHz; f_fb / f_mpc must be an integer.
    pub mpc_rate_hz: f64,
    /// Bus delay between the host and the board (s), 0.2 ms.
    pub bus_delay_s: f64,
    /// Compute time model.
    pub compute_delay: ComputeDelay,
    /// Terms of the policy the board applies.
    pub terms: PolicyTerms,
}

impl Default for ExecutorConfig {
    fn default() -> Self {
        Self {
            feedback_rate_hz: 5000.0,
            mpc_rate_hz: 1000.0,
            bus_delay_s: 2e-4,
            compute_delay: ComputeDelay::Measured,
            terms: PolicyTerms::BOTH,
        }
    }
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    /// The rates are not positive or not an integer ratio.
    #[error("feedback rate {feedback_hz} Hz must be a positive integer multiple of the MPC rate {mpc_hz} Hz")]
    Rates {
        /// f_fb.
        feedback_hz: f64,
        /// f_mpc.
        mpc_hz: f64,
    },
    /// The backend failed.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The MPC produced a policy the board cannot take.
    #[error("policy of MPC tick at t = {time} s: {source}")]
    Policy {
        /// Tick time (s).
        time: f64,
        /// The reason.
        source: PolicyError,
    },
}

/// One feedback tick, for logging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// The estimate x̂ = [θm, θ̇m, q, q̇].
    pub estimate: SVector<f64, 4>,
    /// The commanded current (A).
    pub current: f64,
    /// How the feedback law computed it.
    pub mode: CommandMode,
}

/// Statistics of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Wall time of every MPC update (s).
    pub mpc_compute_s: Vec<f64>,
    /// MPC updates that returned an error (the previous policy kept running).
    pub mpc_errors: usize,
    /// Policies dropped in flight because more than 64 were on their way (latency ≫ MPC
    /// period).
    pub superseded_policies: usize,
    /// Feedback ticks that used the safe mode.
    pub safe_commands: u64,
}

/// MPC + feedback law + estimator over a [`Backend`], for the 4-state single-current actuators
/// (x = `[θm, θ̇m, q, q̇]`, u = `[i]`). `CAP` is the policy capacity in knots (≥ the MPC horizon
/// to publish it whole).
pub struct Executor<D, C, B, const CAP: usize> {
    pub(crate) mpc: Mpc<D, C, 4, 1>,
    pub(crate) law: FeedbackLaw<4, 1, CAP>,
    pub(crate) estimator: Estimator,
    pub(crate) backend: B,
    pub(crate) config: ExecutorConfig,
    /// Policies in flight to the board, in order, with the time each takes effect.
    in_flight: VecDeque<(f64, Policy<4, 1, CAP>)>,
    pub(crate) sequence: u32,
    pub(crate) feedforward: Vec<SVector<f64, 1>>,
    pub(crate) gains: Vec<SMatrix<f64, 1, 4>>,
    mpc_started: bool,
}

impl<D, C, B, const CAP: usize> Executor<D, C, B, CAP>
where
    D: Dynamics<4, 1>,
    C: Cost<4, 1>,
    B: Backend,
{
    /// Assembles an executor; the MPC is initialised on the first tick.
    pub fn new(
        mpc: Mpc<D, C, 4, 1>,
        law: FeedbackLaw<4, 1, CAP>,
        estimator: Estimator,
        backend: B,
        config: ExecutorConfig,
    ) -> Result<Self, ExecutorError> {
        let ratio = config.feedback_rate_hz / config.mpc_rate_hz;
        if !(config.mpc_rate_hz > 0.0 && ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-9) {
            return Err(ExecutorError::Rates {
                feedback_hz: config.feedback_rate_hz,
                mpc_hz: config.mpc_rate_hz,
            });
        }
        let horizon = mpc.solution().u.len();
        Ok(Self {
            mpc,
            law,
            estimator,
            backend,
            config,
            in_flight: VecDeque::with_capacity(IN_FLIGHT),
            sequence: 0,
            feedforward: vec![SVector::zeros(); horizon],
            gains: vec![SMatrix::zeros(); horizon],
            mpc_started: false,
        })
    }

    /// The backend (e.g. the simulator's true state).
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// The MPC (e.g. to move its reference in place).
    pub fn mpc_mut(&mut self) -> &mut Mpc<D, C, 4, 1> {
        &mut self.mpc
    }

    /// Runs `duration_s` seconds of simulated time; `observe` sees every feedback tick and the
    /// backend after the command was written.
    pub fn run_simulated(
        &mut self,
        duration_s: f64,
        mut observe: impl FnMut(&Sample, &B),
    ) -> Result<RunStats, ExecutorError> {
        let feedback_period = 1.0 / self.config.feedback_rate_hz;
        let ratio = (self.config.feedback_rate_hz / self.config.mpc_rate_hz).round() as usize;
        let ticks = (duration_s * self.config.feedback_rate_hz).round() as usize;
        let start = self.backend.time();
        // Sized once: no allocation per tick.
        let mut stats = RunStats {
            mpc_compute_s: Vec::with_capacity(ticks / ratio + 1),
            ..RunStats::default()
        };
        let mut last_current = 0.0;
        for tick in 0..ticks {
            let t = start + tick as f64 * feedback_period;
            let m = self.backend.read()?;
            let estimate = *self
                .estimator
                .update([m.motor_angle, m.joint_angle], last_current);
            if tick % ratio == 0 {
                self.mpc_tick(t, &estimate, &mut stats)?;
            }
            while self
                .in_flight
                .front()
                .is_some_and(|(effective, _)| *effective <= t + 1e-12)
            {
                let (_, policy) = self.in_flight.pop_front().expect("checked above");
                // A rejected (older) policy leaves the held one running.
                let _ = self.law.set_policy(policy);
            }
            let command = self.law.command(t, &estimate);
            last_current = command.current[0];
            self.backend.write_current(last_current)?;
            observe(
                &Sample {
                    time: t,
                    estimate,
                    current: last_current,
                    mode: command.mode,
                },
                &self.backend,
            );
            self.backend.advance_to(t + feedback_period)?;
        }
        stats.safe_commands = self.law.safe_commands();
        Ok(stats)
    }

    fn mpc_tick(
        &mut self,
        t: f64,
        estimate: &SVector<f64, 4>,
        stats: &mut RunStats,
    ) -> Result<(), ExecutorError> {
        let started = Instant::now();
        // Only the full scheme re-plans from the measurement; with one term alone the MPC
        // restarts from its own prediction, so x* is the open-loop plan: "feedforward only"
        // is then open-loop optimal control and "feedback only" is K(x̂ − x*) along that plan.
        let terms = self.config.terms;
        let start = if (terms.feedforward && terms.feedback) || !self.mpc_started {
            *estimate
        } else {
            predicted_state(&self.mpc, t)
        };
        self.mpc_started = true;
        if self.mpc.update(t, &start).is_err() {
            stats.mpc_errors += 1;
        }
        let compute = started.elapsed().as_secs_f64();
        stats.mpc_compute_s.push(compute);
        let delay = match self.config.compute_delay {
            ComputeDelay::Measured => compute,
            ComputeDelay::Fixed(s) => s,
        } + self.config.bus_delay_s;
        self.sequence = self.sequence.wrapping_add(1);
        let policy = publishable(
            &self.mpc,
            self.config.terms,
            self.sequence,
            &mut self.feedforward,
            &mut self.gains,
        )
        .map_err(|source| ExecutorError::Policy { time: t, source })?;
        if self.in_flight.len() == IN_FLIGHT {
            // The bus is saturated: the oldest policy in flight is dropped.
            self.in_flight.pop_front();
            stats.superseded_policies += 1;
        }
        self.in_flight.push_back((t + delay, policy));
        Ok(())
    }
}

/// The held MPC trajectory at time t (linear between knots, held at the ends).
pub(crate) fn predicted_state<D, C>(mpc: &Mpc<D, C, 4, 1>, t: f64) -> SVector<f64, 4>
where
    D: Dynamics<4, 1>,
    C: Cost<4, 1>,
{
    let s = mpc.solution();
    let position = ((t - mpc.t0()) / mpc.dt()).max(0.0);
    let k = (position.floor() as usize).min(s.x.len() - 1);
    let next = (k + 1).min(s.x.len() - 1);
    let fraction = (position - k as f64).clamp(0.0, 1.0);
    s.x[k] + (s.x[next] - s.x[k]) * fraction
}

/// The policy the board gets from the MPC's held solution, with the selected terms.
pub(crate) fn publishable<D, C, const CAP: usize>(
    mpc: &Mpc<D, C, 4, 1>,
    terms: PolicyTerms,
    sequence: u32,
    feedforward: &mut [SVector<f64, 1>],
    gains: &mut [SMatrix<f64, 1, 4>],
) -> Result<Policy<4, 1, CAP>, PolicyError>
where
    D: Dynamics<4, 1>,
    C: Cost<4, 1>,
{
    let s = mpc.solution();
    for (k, (u, gain)) in s.u.iter().zip(&s.gains).enumerate() {
        feedforward[k] = if terms.feedforward {
            *u
        } else {
            SVector::zeros()
        };
        gains[k] = if terms.feedback {
            *gain
        } else {
            SMatrix::zeros()
        };
    }
    Policy::from_slices(mpc.t0(), mpc.dt(), sequence, feedforward, &s.x, gains)
}
