//! Fit windows: short stretches of the log, each simulated from the measured state at its start
//! (a free simulation of the whole log drifts), split time-blocked into training and held-out.

use nalgebra::SVector;
use serde::Serialize;
use sinew_actuators::{ScrewCableParameter, ScrewCableSea, PARAMETER_COUNT};
use sinew_dynamics::Scalar;

use crate::fit::options::FitOptions;
use crate::log::BenchLog;
use crate::smoothing::smoothed_derivative;
use crate::stepping::step;

/// One window: samples `start ..= start + length` of the log; residuals are taken from sample
/// `start + settle` on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Window {
    /// First sample (the measured initial state).
    pub start: usize,
    /// Number of simulated steps.
    pub length: usize,
    /// True for a held-out (validation) window.
    pub heldout: bool,
}

/// A model's simulated angles over one window (see [`predict`](crate::predict)).
#[derive(Clone, Debug, PartialEq)]
pub struct WindowTrace {
    /// The window.
    pub window: Window,
    /// (log sample k, simulated θm (rad), simulated q (rad)) for every sample after its start.
    pub samples: Vec<(usize, f64, f64)>,
}

/// Which windows to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowSet {
    /// The training windows.
    Training,
    /// The held-out windows.
    Heldout,
    /// All windows.
    All,
}

/// The windows of a log and the measured initial states (velocities by Savitzky–Golay).
///
/// ```
/// use sinew_identify::{simulate_bench, BenchConfig, Windows};
/// use sinew_actuators::ScrewCableSea;
///
/// let log = simulate_bench(&ScrewCableSea::paper(), &BenchConfig { duration: 1.0, ..Default::default() }).unwrap();
/// let windows = Windows::new(&log, 0.1, 0.01, 5, 8);
/// assert_eq!(windows.windows.len(), 9); // 1 s in 0.1 s windows, the last sample closes the 9th
/// assert_eq!(windows.windows.iter().filter(|w| w.heldout).count(), 1);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Windows {
    /// The windows, in time order.
    pub windows: Vec<Window>,
    /// Samples skipped at the start of each window before residuals count (the measured
    /// initial velocities are noisy; their error decays within a few ms).
    pub settle: usize,
    /// Smoothed motor velocity θ̇m (rad/s) at every sample.
    pub motor_velocity: Vec<f64>,
    /// Smoothed joint velocity q̇ (rad/s) at every sample.
    pub joint_velocity: Vec<f64>,
}

impl Windows {
    /// Windows of `length` s (at least 2 samples more than `settle` s), every
    /// `holdout_every`-th one held out (0: none), velocities smoothed over
    /// 2·`half_width` + 1 samples.
    pub fn new(
        log: &BenchLog,
        length: f64,
        settle: f64,
        holdout_every: usize,
        half_width: usize,
    ) -> Self {
        let dt = log.sample_period();
        let settle = (settle / dt).round().max(0.0) as usize;
        let steps = ((length / dt).round() as usize).max(settle + 2);
        let mut windows = Vec::new();
        let mut start = 0;
        while start + steps < log.len() {
            let index = windows.len();
            windows.push(Window {
                start,
                length: steps,
                heldout: holdout_every > 0 && index % holdout_every == holdout_every - 1,
            });
            start += steps;
        }
        Self {
            windows,
            settle,
            motor_velocity: smoothed_derivative(&log.theta_m, dt, half_width),
            joint_velocity: smoothed_derivative(&log.q, dt, half_width),
        }
    }

    /// The windows a [`fit`](crate::fit) with these options uses (the same split and
    /// velocities, for [`evaluate`](crate::evaluate) and [`predict`](crate::predict)).
    pub fn from_options(log: &BenchLog, options: &FitOptions) -> Self {
        Self::new(
            log,
            options.window,
            options.settle,
            options.holdout_every,
            options.derivative_half_width,
        )
    }

    /// The training windows cut into windows of `length` s (held-out ones dropped), for a
    /// first fit that short windows keep convex around an oscillatory mode.
    pub fn subdivided(&self, length: f64, sample_period: f64) -> Self {
        let steps = ((length / sample_period).round() as usize).max(self.settle + 2);
        let mut windows = Vec::new();
        for w in self.select(WindowSet::Training) {
            let pieces = (w.length / steps).max(1);
            let size = w.length / pieces;
            for i in 0..pieces {
                let length = if i + 1 == pieces {
                    w.length - size * i
                } else {
                    size
                };
                windows.push(Window {
                    start: w.start + size * i,
                    length,
                    heldout: false,
                });
            }
        }
        Self {
            windows,
            ..self.clone()
        }
    }

    /// The windows of a set.
    pub fn select(&self, set: WindowSet) -> impl Iterator<Item = &Window> + '_ {
        self.windows.iter().filter(move |w| match set {
            WindowSet::Training => !w.heldout,
            WindowSet::Heldout => w.heldout,
            WindowSet::All => true,
        })
    }
}

/// The measured state at a window's start: encoder angles, smoothed velocities and (5-state
/// form) the logged current.
pub(crate) fn measured_state<const NX: usize>(
    log: &BenchLog,
    windows: &Windows,
    window: &Window,
) -> SVector<f64, NX> {
    let k0 = window.start;
    let mut x = SVector::<f64, NX>::zeros();
    x[0] = log.theta_m[k0];
    x[1] = windows.motor_velocity[k0];
    x[2] = log.q[k0];
    x[3] = windows.joint_velocity[k0];
    if NX == 5 {
        x[4] = log.current[k0];
    }
    x
}

/// Command history (s) that sets a window's initial current (5-state form).
const LAG_HISTORY: f64 = 0.2;

/// The motor current (A) at sample `k0` of the 5-state form: the current loop's response
/// (exact for a command held over each sample) to the logged commands of the 0.2 s before
/// it, so the current is set by the command history rather than being one more free state
/// per window (which would let a slow lag absorb any window-start mismatch). In the
/// parameters' scalar, so the fit's sensitivities include τ_c's effect on it.
fn lagged_command<S: Scalar>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    log: &BenchLog,
    k0: usize,
) -> S {
    if model.effects.current_lag.is_none() {
        return S::from(log.current[k0]);
    }
    let dt = log.sample_period();
    // A history of fixed length (≥ 10 τ_c up to τ_c = 20 ms): one that followed τ_c would make
    // the residuals jump whenever it gained a sample.
    let history = ((LAG_HISTORY / dt).ceil() as usize).min(k0);
    let tau = values[ScrewCableParameter::CurrentTimeConstant as usize];
    let decay = (-(tau.recip() * dt)).exp();
    let mut current = S::from(log.current[k0 - history]);
    for &command in &log.current[k0 - history..k0] {
        current = decay * current + (S::from(1.0) - decay) * command;
    }
    current
}

/// Simulates one window from the state `x` at its start with the logged current and τ_ext
/// held over each sample, calling `visit(k, θm, q)` with the simulated motor and joint angles
/// at every sample k after the start. Returns false if the state became non-finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_window<S: Scalar, const NX: usize>(
    model: &ScrewCableSea,
    values: &[S; PARAMETER_COUNT],
    log: &BenchLog,
    window: &Window,
    mut x: SVector<S, NX>,
    substeps: usize,
    mut visit: impl FnMut(usize, S, S),
) -> bool {
    let k0 = window.start;
    let h = log.sample_period() / substeps as f64;
    if NX == 5 {
        x[4] = lagged_command(model, values, log, k0);
    }
    let mut plant = *model;
    for k in k0..k0 + window.length {
        plant.external_torque = log.external_torque(k);
        let u = S::from(log.current[k]);
        for _ in 0..substeps {
            x = step(&plant, values, &x, u, h);
        }
        if !x[0].re().is_finite() || !x[2].re().is_finite() {
            return false;
        }
        visit(k + 1, x[0], x[2]);
    }
    true
}
