//! The two-rate executor (paper §3.3, Fig. 5): MPC at f_mpc publishes policies that take
//! effect after a latency; the feedback law runs at f_fb on the estimate from the encoders.
//! This is the deterministic simulated-time mode: one thread, time advanced by the backend.

use std::collections::VecDeque;
use std::time::Instant;

use nalgebra::{SMatrix, SVector};
use sinew_costs::Cost;
use sinew_ddp::Mpc;
use sinew_dynamics::Dynamics;

use crate::{
    Backend, BackendError, Command, CommandMode, FeedbackLaw, Policy, PolicyError, StateEstimator,
};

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
    /// The MPC's horizon is longer than the policy capacity `CAP` of the executor's feedback
    /// law: its policies could not be published whole.
    #[error("the MPC horizon of {horizon} knots exceeds the policy capacity CAP = {capacity} knots of the feedback law")]
    HorizonExceedsCapacity {
        /// The MPC horizon T (knots).
        horizon: usize,
        /// The capacity `CAP` (knots).
        capacity: usize,
    },
    /// The MPC produced a policy the board cannot take.
    #[error("policy of MPC tick at t = {time} s: {source}")]
    Policy {
        /// Tick time (s).
        time: f64,
        /// The reason.
        source: PolicyError,
    },
}

/// One feedback tick, for logging (NX states, NU inputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const NX: usize, const NU: usize> {
    /// Time (s).
    pub time: f64,
    /// The estimate x̂ (x = [θm, θ̇m, q, q̇] for the two-mass actuators).
    pub estimate: SVector<f64, NX>,
    /// The command u (input units: A, Pa).
    pub command: SVector<f64, NU>,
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
    /// MPC ticks skipped because the previous update was still computing (its compute time
    /// exceeded the MPC period); the board kept running the previous policy meanwhile.
    pub deadline_misses: usize,
}

/// MPC + feedback law + estimator over a [`Backend`], for an actuator with `NX` states and
/// `NU` inputs. `E` is any [`StateEstimator`] that reads the backend's
/// [`Backend::Measurement`]: a [`KalmanFilter`](crate::KalmanFilter) on a
/// [`SimBackend`](crate::SimBackend) with the same sensor model (the two-mass
/// [`Estimator`](crate::Estimator) is one), or the McKibben pair's [`McKibbenEstimator`](crate::McKibbenEstimator). `CAP` is
/// the policy capacity in knots: at least the MPC horizon ([`Executor::new`] refuses a longer
/// horizon).
pub struct Executor<D, C, B, const CAP: usize, E, const NX: usize, const NU: usize>
where
    E: StateEstimator<NX, NU>,
{
    pub(crate) mpc: Mpc<D, C, NX, NU>,
    pub(crate) law: FeedbackLaw<NX, NU, CAP>,
    pub(crate) estimator: E,
    pub(crate) backend: B,
    pub(crate) config: ExecutorConfig,
    /// Policies in flight to the board, in order, with the time each takes effect.
    in_flight: VecDeque<(f64, Policy<NX, NU, CAP>)>,
    pub(crate) sequence: u32,
    pub(crate) feedforward: Vec<SVector<f64, NU>>,
    pub(crate) gains: Vec<SMatrix<f64, NU, NX>>,
    mpc_started: bool,
    /// Simulated time (s) until which the MPC is busy with its last update.
    mpc_busy_until: f64,
    /// Sets the estimated disturbance on the MPC's model before each update.
    pub(crate) disturbance_input: Option<fn(&mut D, &E::Disturbance)>,
}

impl<D, C, B, const CAP: usize, E, const NX: usize, const NU: usize>
    Executor<D, C, B, CAP, E, NX, NU>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
    B: Backend<NX, NU>,
    E: StateEstimator<NX, NU, Measurement = B::Measurement>,
{
    /// Assembles an executor; the MPC is initialised on the first tick. Errors: rates that are
    /// not a positive integer ratio, and an MPC horizon longer than the policy capacity `CAP`
    /// ([`ExecutorError::HorizonExceedsCapacity`]).
    pub fn new(
        mpc: Mpc<D, C, NX, NU>,
        law: FeedbackLaw<NX, NU, CAP>,
        estimator: E,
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
        if horizon > CAP {
            return Err(ExecutorError::HorizonExceedsCapacity {
                horizon,
                capacity: CAP,
            });
        }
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
            mpc_busy_until: f64::NEG_INFINITY,
            disturbance_input: None,
        })
    }

    /// Offset-free MPC: before each update of the full scheme (feedforward + feedback), the
    /// estimator's [`disturbance`](StateEstimator::disturbance), when it has one, is written
    /// into the MPC's model by `set`, so the plan cancels a constant error (biased force
    /// scale, gravity, load) instead of leaving a steady-state offset. With one term alone
    /// the MPC plans from its own prediction and gets no disturbance. For a discretised
    /// McKibben pair (a joint torque d (N·m)): `|dynamics, d| dynamics.model.external_torque =
    /// d[0]`.
    pub fn with_disturbance_input(mut self, set: fn(&mut D, &E::Disturbance)) -> Self {
        self.disturbance_input = Some(set);
        self
    }

    /// The backend (e.g. the simulator's true state).
    pub fn backend(&self) -> &B {
        &self.backend
    }

    /// Takes the backend back (e.g. to read a bus backend's counters, or to close its link).
    pub fn into_backend(self) -> B {
        self.backend
    }

    /// The MPC (e.g. to move its reference in place).
    pub fn mpc_mut(&mut self) -> &mut Mpc<D, C, NX, NU> {
        &mut self.mpc
    }

    /// The state estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// Runs `duration_s` seconds of simulated time; `observe` sees every feedback tick and the
    /// backend after the command was written.
    ///
    /// With a backend whose board runs the feedback law ([`Backend::runs_feedback`]) the
    /// executor's own law stays idle: each policy goes to [`Backend::send_policy`] when the MPC
    /// publishes it (the bus, not [`ExecutorConfig::bus_delay_s`], supplies the latency), and
    /// the samples report the board's command ([`Backend::board_command`]).
    pub fn run_simulated(
        &mut self,
        duration_s: f64,
        mut observe: impl FnMut(&Sample<NX, NU>, &B),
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
        let mut last_command = SVector::<f64, NU>::zeros();
        let remote = self.backend.runs_feedback();
        let mut board_safe_commands = 0;
        for tick in 0..ticks {
            let t = start + tick as f64 * feedback_period;
            let m = self.backend.read()?;
            let estimate = self.estimator.update(&m, &last_command);
            if tick % ratio == 0 {
                // One MPC thread: a tick that finds it still computing is a missed deadline.
                if t + 1e-12 < self.mpc_busy_until {
                    stats.deadline_misses += 1;
                } else {
                    self.mpc_tick(t, &estimate, &mut stats)?;
                }
            }
            if remote {
                let command = board_command(&self.backend);
                board_safe_commands += u64::from(command.mode != CommandMode::Tracking);
                last_command = command.input;
                observe(
                    &Sample {
                        time: t,
                        estimate,
                        command: last_command,
                        mode: command.mode,
                    },
                    &self.backend,
                );
                self.backend.advance_to(t + feedback_period)?;
                continue;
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
            last_command = command.input;
            self.backend.write_command(&last_command)?;
            observe(
                &Sample {
                    time: t,
                    estimate,
                    command: last_command,
                    mode: command.mode,
                },
                &self.backend,
            );
            self.backend.advance_to(t + feedback_period)?;
        }
        stats.safe_commands = if remote {
            board_safe_commands
        } else {
            self.law.safe_commands()
        };
        Ok(stats)
    }

    fn mpc_tick(
        &mut self,
        t: f64,
        estimate: &SVector<f64, NX>,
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
        feed_disturbance(
            &mut self.mpc,
            self.disturbance_input,
            self.estimator.disturbance(),
            terms,
        );
        if self.mpc.update(t, &start).is_err() {
            stats.mpc_errors += 1;
        }
        let compute = started.elapsed().as_secs_f64();
        stats.mpc_compute_s.push(compute);
        let compute_delay = match self.config.compute_delay {
            ComputeDelay::Measured => compute,
            ComputeDelay::Fixed(s) => s,
        };
        self.mpc_busy_until = t + compute_delay;
        let delay = compute_delay + self.config.bus_delay_s;
        self.sequence = self.sequence.wrapping_add(1);
        let policy = publishable(
            &self.mpc,
            self.config.terms,
            self.sequence,
            &mut self.feedforward,
            &mut self.gains,
        )
        .map_err(|source| ExecutorError::Policy { time: t, source })?;
        if self.backend.runs_feedback() {
            self.backend.send_policy(&policy)?;
            return Ok(());
        }
        if self.in_flight.len() == IN_FLIGHT {
            // The bus is saturated: the oldest policy in flight is dropped.
            self.in_flight.pop_front();
            stats.superseded_policies += 1;
        }
        self.in_flight.push_back((t + delay, policy));
        Ok(())
    }
}

/// The board's command at the last read; before the board reported one, zero in
/// [`CommandMode::NoPolicy`].
pub(crate) fn board_command<B: Backend<NX, NU>, const NU: usize, const NX: usize>(
    backend: &B,
) -> Command<NU> {
    backend.board_command().unwrap_or(Command {
        input: SVector::zeros(),
        mode: CommandMode::NoPolicy,
        clamped: false,
    })
}

/// Writes the estimated disturbance torque (N·m) into the MPC's model with `set`, in the full
/// scheme only (with one term the MPC plans from its own prediction).
pub(crate) fn feed_disturbance<D, C, W, const NX: usize, const NU: usize>(
    mpc: &mut Mpc<D, C, NX, NU>,
    set: Option<fn(&mut D, &W)>,
    disturbance: Option<W>,
    terms: PolicyTerms,
) where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    if let (Some(set), Some(d), true) = (set, disturbance, terms.feedforward && terms.feedback) {
        set(mpc.problem_mut().dynamics_mut(), &d);
    }
}

/// The held MPC trajectory at time t (linear between knots, held at the ends).
pub(crate) fn predicted_state<D, C, const NX: usize, const NU: usize>(
    mpc: &Mpc<D, C, NX, NU>,
    t: f64,
) -> SVector<f64, NX>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
{
    let s = mpc.solution();
    let position = ((t - mpc.t0()) / mpc.dt()).max(0.0);
    let k = (position.floor() as usize).min(s.x.len() - 1);
    let next = (k + 1).min(s.x.len() - 1);
    let fraction = (position - k as f64).clamp(0.0, 1.0);
    s.x[k] + (s.x[next] - s.x[k]) * fraction
}

/// The policy the board gets from the MPC's held solution, with the selected terms.
pub(crate) fn publishable<D, C, const CAP: usize, const NX: usize, const NU: usize>(
    mpc: &Mpc<D, C, NX, NU>,
    terms: PolicyTerms,
    sequence: u32,
    feedforward: &mut [SVector<f64, NU>],
    gains: &mut [SMatrix<f64, NU, NX>],
) -> Result<Policy<NX, NU, CAP>, PolicyError>
where
    D: Dynamics<NX, NU>,
    C: Cost<NX, NU>,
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
