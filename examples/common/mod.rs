//! Shared set-up of the two-rate examples: biased plants, the estimator, the executor run,
//! step-response metrics. (Not an example itself: cargo only builds examples/*.rs.)
#![allow(dead_code)]

use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::actuators::{McKibbenPair, McKibbenParameters, ScrewCableSea, StiffSea};
use sinew::can::candump::CandumpWriter;
use sinew::can::protocol::{Function, NodeId};
use sinew::can::{
    open_transport, BoardEstimate, CanBackend, CanBackendConfig, Clock, FaultConfig, Faulty,
    Logged, TransportSpec,
};
use sinew::ddp::{Mpc, RegularizationKind};
use sinew::executor::{
    holding_pressures, mckibben_sim, sim_estimator, Backend, ComputeDelay, Estimator, Executor,
    ExecutorConfig, ExternalTorqueInput, FeedbackLaw, McKibbenEstimator, McKibbenNoise,
    McKibbenSim, McKibbenSimConfig, PneumaticModel, PolicyTerms, RunStats, SafeMode, Sample,
    SimConfig, StateEstimator, TwoMassSim,
};
use sinew::prelude::*;

pub mod mit;

/// MPC knot period (s) and horizon (knots): 0.1 s ahead at 1 kHz.
pub const MPC_DT: f64 = 1e-3;
pub const HORIZON: usize = 100;
/// DDP iterations per MPC tick of the SEAs (the paper's real-time scheme).
pub const MPC_ITERATIONS: usize = 1;
/// DDP iterations per MPC tick when state limits are set.
pub const MPC_CONSTRAINED_ITERATIONS: usize = 2;
/// Fraction by which the MPC tightens the state limits, so that the true plant between knots
/// and under the lag of the multipliers stays within them (measured: `tests/position_limits.rs`).
pub const LIMIT_MARGIN: f64 = 0.05;
/// Fixed augmented-Lagrangian penalty of the MPC ticks on the normalised limit rows (cost
/// units per squared relative violation).
pub const LIMIT_PENALTY: f64 = 3e3;

/// Uniform factors in [1 − bias, 1 + bias] from a seeded stream.
pub struct Bias(pub u64, pub f64);

impl Bias {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        1.0 + self.1 * (2.0 * unit - 1.0)
    }

    fn apply(&mut self, values: &mut [&mut f64]) {
        for value in values {
            **value *= self.next();
        }
    }
}

/// The screw-cable plant with inertias, stiffness, frictions and K_T each biased (R is a
/// design value and stays).
pub fn biased_screw_cable(nominal: &ScrewCableSea, bias: &mut Bias) -> ScrewCableSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    bias.apply(&mut [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ]);
    m
}

/// The stiff-SEA plant biased the same way.
pub fn biased_stiff_sea(nominal: &StiffSea, bias: &mut Bias) -> StiffSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    bias.apply(&mut [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.spring_damping,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ]);
    m
}

/// The two-mass SEAs the examples run side by side (screw-cable, stiff): what an example needs
/// of each, so that its set-up is written once, generically.
pub trait TwoMassSea:
    ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static
{
    /// The actuator's preset (the paper's values for the screw-cable SEA).
    fn preset_model() -> Self;
    /// `self` with its identified parameters biased by the next factors of `bias`.
    fn biased(&self, bias: &mut Bias) -> Self;
    /// The estimator's linear model: Coulomb friction removed (it enters as process noise).
    fn linear(&self) -> Self;
    /// The spring torque k(θm/R − q) (N·m) as a row on the state.
    fn torque_row(&self) -> SVector<f64, 4>;
    /// Reduction R (–), stiffness k (N·m/rad), load inertia J_L (kg·m²), current limit (A).
    fn design(&self) -> Design;
}

/// Design facts of a two-mass SEA the examples size their controllers with.
#[derive(Clone, Copy, Debug)]
pub struct Design {
    /// Reduction R (–).
    pub reduction: f64,
    /// Spring stiffness k (N·m/rad).
    pub stiffness: f64,
    /// Load inertia J_L (kg·m²).
    pub load_inertia: f64,
    /// Current limit (A).
    pub current_limit: f64,
    /// Torque constant K_T (N·m/A).
    pub torque_constant: f64,
}

macro_rules! two_mass_sea {
    ($model:ty, $preset:expr, $biased:path) => {
        impl TwoMassSea for $model {
            fn preset_model() -> Self {
                $preset
            }
            fn biased(&self, bias: &mut Bias) -> Self {
                $biased(self, bias)
            }
            fn linear(&self) -> Self {
                let mut linear = *self;
                linear.parameters.coulomb_friction = 0.0;
                linear
            }
            fn torque_row(&self) -> SVector<f64, 4> {
                self.spring_torque_row()
            }
            fn design(&self) -> Design {
                let p = &self.parameters;
                Design {
                    reduction: p.reduction,
                    stiffness: p.stiffness,
                    load_inertia: p.load_inertia,
                    current_limit: p.current_limit,
                    torque_constant: p.torque_constant,
                }
            }
        }
    };
}
two_mass_sea!(ScrewCableSea, ScrewCableSea::paper(), biased_screw_cable);
two_mass_sea!(StiffSea, StiffSea::preset(), biased_stiff_sea);

/// The board's Kalman filter on the linearisation at rest of `linear_model` (its Coulomb
/// friction removed by the caller: it enters as process noise), encoder variances from the
/// quantisation step²/12, the spring for the torque estimate.
pub fn estimator<M: ContinuousDynamics<4, 1>>(
    linear_model: M,
    reduction: f64,
    stiffness: f64,
    sim: &SimConfig,
) -> Result<Estimator, Box<dyn std::error::Error>> {
    Ok(sim_estimator(
        linear_model,
        reduction,
        stiffness,
        sim,
        5000.0,
    )?)
}

/// State limits of a two-mass SEA [θm, ωm, q, q̇] that the MPC enforces as path constraints on
/// knots 1..T (augmented-Lagrangian DDP, `docs/constraints.md`).
#[derive(Clone, Copy, Debug, Default)]
pub struct StateLimits {
    /// Reduction ratio R of the deflection θm/R − q (–).
    pub reduction: f64,
    /// |θm/R − q| ≤ this (rad).
    pub deflection_rad: Option<f64>,
    /// |ωm| ≤ this (rad/s, motor side).
    pub motor_speed_rad_s: Option<f64>,
}

impl StateLimits {
    /// Errors on a limit that is not a finite value > 0, naming the option.
    pub fn validate(&self) -> Result<(), String> {
        for (name, value) in [
            ("--deflection-limit", self.deflection_rad),
            ("--speed-limit", self.motor_speed_rad_s),
        ] {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(format!("{name} {v}: must be a finite value > 0"));
            }
        }
        Ok(())
    }

    /// True when no limit is set.
    pub fn is_empty(&self) -> bool {
        self.deflection_rad.is_none() && self.motor_speed_rad_s.is_none()
    }

    /// Adds the limits that are set to `problem`, tightened by [`LIMIT_MARGIN`] and divided
    /// by their limit (|θm/R − q|/(0.95 D) ≤ 1, |ωm|/(0.95 ω_max) ≤ 1): one penalty ρ then
    /// weighs both alike whatever their units.
    pub fn apply<D: Dynamics<4, 1>, C: Cost<4, 1>>(
        &self,
        mut problem: Problem<D, C, 4, 1>,
    ) -> Problem<D, C, 4, 1> {
        let scale = 1.0 / (1.0 - LIMIT_MARGIN);
        let row = |c: [f64; 4]| {
            (
                SVector::from(c) * scale,
                SVector::<f64, 1>::zeros(),
                -1.0,
                1.0,
            )
        };
        if let Some(limit) = self.deflection_rad {
            let r = self.reduction;
            problem = problem.with_constraint(
                "spring deflection",
                Knots::States,
                LinearRows::inequalities(&[row([1.0 / (r * limit), 0.0, -1.0 / limit, 0.0])]),
            );
        }
        if let Some(limit) = self.motor_speed_rad_s {
            problem = problem.with_constraint(
                "motor speed",
                Knots::States,
                LinearRows::inequalities(&[row([0.0, 1.0 / limit, 0.0, 0.0])]),
            );
        }
        problem
    }
}

/// One two-rate run (its settings are the run's description, hence the argument count): MPC
/// ([`MPC_ITERATIONS`] iteration per tick on semi-implicit Euler at 1 ms in 4 sub-steps) of `nominal` with
/// `task`, board feedback at 5 kHz, `backend` as the plant (a [`TwoMassSim`] with the
/// [`Estimator`], or a [`CanBackend`] with the [`BoardEstimate`]). `record` sees every 5 kHz
/// tick.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate<M, C, B, E>(
    nominal: M,
    estimator: E,
    backend: B,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    record: impl FnMut(&Sample<4, 1>, &B),
) -> Result<RunStats, Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1>,
    C: Cost<4, 1>,
    B: Backend<4, 1>,
    E: StateEstimator<4, 1, Measurement = B::Measurement>,
{
    run_two_rate_limited(
        nominal,
        estimator,
        backend,
        task,
        current_limit,
        terms,
        duration_s,
        StateLimits::default(),
        record,
    )
}

/// [`run_two_rate`] with state `limits` as path constraints of the MPC (knots 1..T): MPC
/// ([`MPC_ITERATIONS`] iteration per tick on semi-implicit Euler at 1 ms in 4 sub-steps) of `nominal` with
/// `task`, board feedback at 5 kHz, `backend` as the plant (a [`TwoMassSim`] with the
/// [`Estimator`], or a [`CanBackend`] with the [`BoardEstimate`]). `record` sees every 5 kHz
/// tick.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_limited<M, C, B, E>(
    nominal: M,
    estimator: E,
    backend: B,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    limits: StateLimits,
    record: impl FnMut(&Sample<4, 1>, &B),
) -> Result<RunStats, Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1>,
    C: Cost<4, 1>,
    B: Backend<4, 1>,
    E: StateEstimator<4, 1, Measurement = B::Measurement>,
{
    // 4 sub-steps of 0.25 ms: the smoothed friction at rest is a ~7500 s⁻¹ damper on the
    // motor (C_f·c/J_M, docs/reference.md §1) and explicit rules need h·7500 < 2. Semi-implicit Euler
    // predicts the plant within 0.8 mrad over the 0.1 s horizon (RK4 at 4 sub-steps: 1e-5 rad)
    // at half RK4's cost; the closed loop is the same with either.
    let dynamics = Discretized::new(nominal, SemiImplicitEuler, MPC_DT).with_substeps(4);
    limits.validate()?;
    let problem = limits.apply(
        Problem::new(dynamics, task, HORIZON)
            .with_bounds(ControlBounds::symmetric(SVector::from([current_limit]))),
    );
    // The paper's scheme: one valid DDP step per tick, published with the gains of that step's
    // backward pass (no extra policy pass at the new trajectory).
    let mut options = Options {
        exact_policy: false,
        ..Options::default()
    };
    // With limits: two iterations per tick at a fixed penalty on the normalised rows (one
    // iteration lags the multipliers behind the plant: 8 % over the deflection limit).
    let iterations = if limits.is_empty() {
        MPC_ITERATIONS
    } else {
        options.constraints.penalty_mpc = LIMIT_PENALTY;
        MPC_CONSTRAINED_ITERATIONS
    };
    let mpc = Mpc::new(problem, options, iterations)?;
    let law = FeedbackLaw::<4, 1, HORIZON>::symmetric(
        SVector::from([current_limit]),
        SafeMode::ZeroCurrent,
    )?;
    // A fixed 0.2 ms compute latency keeps runs reproducible; the measured tick times are
    // reported separately.
    let config = ExecutorConfig {
        terms,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, estimator, backend, config)?;
    Ok(executor.run_simulated(duration_s, record)?)
}

/// Where a two-rate run's plant lives: `sim` (simulated in process), `can-udp:HOST:PORT` or
/// `can:IFACE` (a board behind the CAN FD protocol, e.g. `sinew node`; the board's own plant),
/// `mit-udp:HOST:PORT` or `mit:IFACE` (an MIT-protocol motor, e.g.
/// `sinew node --protocol mit`; see [`mit`]).
#[derive(Clone, Debug)]
pub enum BackendChoice {
    Sim,
    Can(TransportSpec),
    Mit(TransportSpec),
}

impl std::str::FromStr for BackendChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sim" => Ok(Self::Sim),
            _ => {
                let (spec, mit) = match s.split_once(':') {
                    Some(("can-udp", addr)) => (format!("udp:{addr}"), false),
                    Some(("can", _)) => (s.to_string(), false),
                    Some(("mit-udp", addr)) => (format!("udp:{addr}"), true),
                    Some(("mit", iface)) => (format!("can:{iface}"), true),
                    _ => {
                        return Err(format!(
                            "`{s}`: expected sim, can-udp:HOST:PORT, can:IFACE, mit-udp:HOST:PORT or mit:IFACE"
                        ))
                    }
                };
                let spec = spec
                    .parse()
                    .map_err(|e: sinew::can::TransportError| e.to_string())?;
                Ok(if mit {
                    Self::Mit(spec)
                } else {
                    Self::Can(spec)
                })
            }
        }
    }
}

/// How the host talks to a CAN board.
#[derive(Clone, Copy, Debug)]
pub struct CanOptions<'a> {
    /// Who drives the board's clock.
    pub clock: Clock,
    /// Where the host writes the candump log of the link, if anywhere.
    pub log: Option<&'a std::path::Path>,
    /// Faults injected into the host's knot frames (loss, reordering, delay).
    pub faults: FaultConfig,
}

impl Default for CanOptions<'_> {
    fn default() -> Self {
        Self {
            clock: Clock::Lockstep,
            log: None,
            faults: FaultConfig {
                only: Some(Function::Knot),
                ..FaultConfig::default()
            },
        }
    }
}

/// [`run_two_rate`] on the chosen backend: the simulator (`sim_backend` with `estimator`), or
/// the board at the CAN address (node 1) with `can` options, which runs the feedback law and
/// its own plant. `record` gets every tick and the joint angle q (rad): the simulator's true
/// one, or the board's joint encoder. Prints the link's counters after a CAN run.
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_on<M, C>(
    choice: &BackendChoice,
    can: &CanOptions<'_>,
    nominal: M,
    estimator: Estimator,
    sim_backend: TwoMassSim<M>,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    mut record: impl FnMut(&Sample<4, 1>, f64),
) -> Result<RunStats, Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
    C: Cost<4, 1>,
{
    run_two_rate_on_limited(
        choice,
        can,
        nominal,
        estimator,
        sim_backend,
        task,
        current_limit,
        terms,
        duration_s,
        StateLimits::default(),
        |sample, q, _| record(sample, q),
    )
}

/// [`run_two_rate_on`] with state `limits` on the MPC; `record` also gets the simulator's true
/// state (`None` from a CAN board, whose plant the host cannot see).
#[allow(clippy::too_many_arguments)]
pub fn run_two_rate_on_limited<M, C>(
    choice: &BackendChoice,
    can: &CanOptions<'_>,
    nominal: M,
    estimator: Estimator,
    sim_backend: TwoMassSim<M>,
    task: C,
    current_limit: f64,
    terms: PolicyTerms,
    duration_s: f64,
    limits: StateLimits,
    mut record: impl FnMut(&Sample<4, 1>, f64, Option<SVector<f64, 4>>),
) -> Result<RunStats, Box<dyn std::error::Error>>
where
    M: ContinuousDynamics<4, 1> + ExternalTorqueInput,
    C: Cost<4, 1>,
{
    match choice {
        BackendChoice::Sim => run_two_rate_limited(
            nominal,
            estimator,
            sim_backend,
            task,
            current_limit,
            terms,
            duration_s,
            limits,
            |sample, backend| {
                let x = backend.true_state();
                record(sample, x[2], Some(*x))
            },
        ),
        BackendChoice::Mit(_) => {
            Err("an MIT motor runs through common::mit::run_two_rate_mit (it needs K_T)".into())
        }
        BackendChoice::Can(spec) => {
            let options = can;
            let config = CanBackendConfig {
                clock: options.clock,
                ..CanBackendConfig::new(
                    "actuator (node 1)",
                    NodeId::new(1).expect("1 is a node id"),
                )
            };
            let mut link = open_transport(spec, false)?;
            if let Some(path) = options.log {
                link = Box::new(Logged::new(link, CandumpWriter::create(path, "can0")?));
            }
            let mut can = CanBackend::connect(config, Faulty::new(link, options.faults))?;
            // The executor borrows the backend, so that it can report the link afterwards.
            let result = run_two_rate_limited(
                nominal,
                BoardEstimate,
                &mut can,
                task,
                current_limit,
                terms,
                duration_s,
                limits,
                |sample, b| {
                    let q = b.latest().map_or(f64::NAN, |l| l.joint_angle);
                    record(sample, q, None)
                },
            );
            let _ = can.disable();
            if let (Ok(s), Some(c)) = (&result, can.board_counters()) {
                let safe = s.safe_commands;
                println!(
                    "  CAN link: {} publications sent, {} knot frames dropped and {} reordered on purpose; board at its last heartbeat (t = {:.1} s): {} applied, refused {} malformed, {} bad values, {} stale, {} incomplete, {} watchdog trips; {safe} safe-mode ticks",
                    can.counters().publications, can.transport().counts().dropped, can.transport().counts().reordered, c.time_us as f64 * 1e-6, c.applied, c.malformed, c.bad_values, c.stale, c.incomplete, c.watchdog_trips
                );
            }
            result
        }
    }
}

/// McKibben pair: MPC knot period (s); with [`HORIZON`] knots it looks 0.5 s ahead, a few
/// pressure time constants (0.13 s, 0.18 s). The MPC runs at 200 Hz (one knot per update).
pub const MCKIBBEN_MPC_DT: f64 = 5e-3;
/// DDP iterations per MPC tick of the McKibben pair (at 200 Hz there is time for two).
pub const MCKIBBEN_MPC_ITERATIONS: usize = 2;
/// The pair's equal-pressure rest angle ε_max·l₀/(2R) (rad), the middle of its 0 … 3.8 rad
/// range: the runs start there, at rest.
pub const MCKIBBEN_REST_ANGLE: f64 = 1.90;
/// Mean (co-contraction) pressure of the initial holding state (Pa).
pub const MCKIBBEN_MEAN_PRESSURE: f64 = 0.2e6;

/// The McKibben plant with its force scale (muscle radius r₀), link mass and length (inertia,
/// gravity), joint friction and both pressure time constants each biased; the braid and pulley
/// geometry (l₀, α₀, k, R) are design values and stay.
pub fn biased_mckibben(nominal: &McKibbenPair, bias: &mut Bias) -> McKibbenPair {
    let mut p: McKibbenParameters = *nominal.parameters();
    bias.apply(&mut [
        &mut p.rest_radius,
        &mut p.link_mass,
        &mut p.link_length,
        &mut p.viscous_friction,
        &mut p.agonist_time_constant,
        &mut p.antagonist_time_constant,
    ]);
    McKibbenPair::new(p).expect("biased parameters stay in range")
}

/// The state at rest at `angle` (rad) held by the nominal pressures at the mean pressure.
pub fn mckibben_rest_state(
    pair: &McKibbenPair,
    angle: f64,
) -> Result<SVector<f64, 4>, Box<dyn std::error::Error>> {
    let [p1, p2] = holding_pressures(pair, angle, MCKIBBEN_MEAN_PRESSURE)
        .ok_or_else(|| format!("no holding pressures at {angle} rad"))?;
    Ok(SVector::from([angle, 0.0, p1, p2]))
}

/// The McKibben position task: θ tracks `reference`, effort 1e-10 per Pa² on each reference
/// (10⁵ Pa costs as much as a 10 mrad error), arrive at rest.
pub fn mckibben_task<R: Reference<1>>(reference: R) -> OutputTracking<4, 2, R> {
    OutputTracking {
        output: SVector::from([1.0, 0.0, 0.0, 0.0]),
        reference,
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-10, 1e-10]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2, 0.0, 0.0]),
        },
    }
}

/// One two-rate run on the McKibben pair (or a [`PneumaticModel`] built on it): MPC at 200 Hz (RK4 at 5 ms in 5 sub-steps,
/// [`MCKIBBEN_MPC_ITERATIONS`] iterations per tick, state-space regularisation since the inputs are in Pa) of `nominal`
/// with `task`, pressure references in [0, P_max], board feedback at 5 kHz on the
/// [`McKibbenEstimator`], `plant` simulated from rest at `x0`; `offset_free` feeds the
/// estimator's disturbance torque to the MPC.
#[allow(clippy::too_many_arguments)]
pub fn run_mckibben<M, C>(
    nominal: M,
    plant: M,
    task: C,
    terms: PolicyTerms,
    duration_s: f64,
    x0: SVector<f64, 4>,
    seed: u64,
    offset_free: bool,
    record: impl FnMut(&Sample<4, 2>, &McKibbenSim<M>),
) -> Result<RunStats, Box<dyn std::error::Error>>
where
    M: PneumaticModel + ExternalTorqueInput + Copy + Send,
    C: Cost<4, 2>,
{
    let limit = nominal.pair().pressure_limit();
    let upper = SVector::from([limit, limit]);
    let dynamics = Discretized::new(nominal, Rk4, MCKIBBEN_MPC_DT).with_substeps(5);
    let problem = Problem::new(dynamics, task, HORIZON)
        .with_bounds(ControlBounds::new(SVector::zeros(), upper));
    let mut options = Options::default();
    options.regularization.kind = RegularizationKind::State;
    let mpc = Mpc::new(problem, options, MCKIBBEN_MPC_ITERATIONS)?;
    // Safe mode: each reference follows its estimated pressure (u = [P̂₁, P̂₂]), which freezes
    // the pressures and so holds the link, instead of venting both muscles and dropping it.
    let hold = SafeMode::Damping {
        gains: SMatrix::from_row_slice(&[0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
    };
    let law = FeedbackLaw::<4, 2, HORIZON>::new(SVector::zeros(), upper, hold)?;
    let sim = McKibbenSimConfig {
        seed,
        ..McKibbenSimConfig::default()
    };
    // Offset-free: the estimator tracks the joint torque the nominal model misses and the MPC
    // plans with it (a biased force scale or link mass otherwise leaves the link short).
    // Off in the examples by default: it trades overshoot for the offset (±20 % bias: 13 %
    // overshoot and 16 mrad short, against 1 % and 57 mrad) and doubles the knee's error.
    let noise = if offset_free {
        McKibbenNoise::for_sim(&sim).with_disturbance()
    } else {
        McKibbenNoise::for_sim(&sim)
    };
    let mut estimator = McKibbenEstimator::new(nominal, 1.0 / 5000.0, noise);
    estimator.reset(x0);
    let backend = mckibben_sim(plant, sim).with_state(x0);
    let config = ExecutorConfig {
        terms,
        mpc_rate_hz: 1.0 / MCKIBBEN_MPC_DT,
        compute_delay: ComputeDelay::Fixed(2e-4),
        ..ExecutorConfig::default()
    };
    let mut executor = Executor::new(mpc, law, estimator, backend, config)?;
    if offset_free {
        executor = executor
            .with_disturbance_input(|dynamics, torque| dynamics.model.set_external_torque(torque));
    }
    Ok(executor.run_simulated(duration_s, record)?)
}

/// Mean and 99th percentile of the MPC tick compute times (µs).
pub fn tick_times_us(stats: &RunStats) -> (f64, f64) {
    let mut ticks: Vec<f64> = stats.mpc_compute_s.iter().map(|s| s * 1e6).collect();
    ticks.sort_by(f64::total_cmp);
    let mean = ticks.iter().sum::<f64>() / ticks.len() as f64;
    (
        mean,
        ticks[((ticks.len() as f64 * 0.99) as usize).min(ticks.len() - 1)],
    )
}

/// Step-response figures of a signal y(t) stepping from 0 to `target` at `step_time`.
pub struct StepMetrics {
    /// 10–90 % rise time (s); `None` if y never reaches 90 % of the target.
    pub rise_time_s: Option<f64>,
    /// Time after the step from which y stays within 2 % of the target (s); `None` if it is
    /// still outside that band at the end of the run.
    pub settling_time_s: Option<f64>,
    /// Peak overshoot (% of the step).
    pub overshoot_pct: f64,
    /// Mean |y − target| over the last 10 % of the run.
    pub steady_state_error: f64,
    /// ∫|y − target| dt after the step.
    pub integrated_abs_error: f64,
}

pub fn step_metrics(time: &[f64], y: &[f64], target: f64, step_time: f64) -> StepMetrics {
    let after: Vec<(f64, f64)> = time
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= step_time)
        .map(|(t, y)| (*t, *y))
        .collect();
    let first = |level: f64| {
        after
            .iter()
            .find(|(_, y)| *y >= level * target)
            .map(|(t, _)| *t)
    };
    let band = 0.02 * target.abs();
    let settling = after
        .iter()
        .rposition(|(_, y)| (y - target).abs() > band)
        .map_or(Some(0.0), |i| after.get(i + 1).map(|p| p.0 - step_time));
    let peak = after
        .iter()
        .map(|(_, y)| *y)
        .fold(f64::NEG_INFINITY, f64::max);
    let tail = &after[after.len() * 9 / 10..];
    let dt = if time.len() > 1 {
        time[1] - time[0]
    } else {
        0.0
    };
    StepMetrics {
        rise_time_s: first(0.9).zip(first(0.1)).map(|(t90, t10)| t90 - t10),
        settling_time_s: settling,
        overshoot_pct: 100.0 * ((peak - target) / target).max(0.0),
        steady_state_error: tail.iter().map(|(_, y)| (y - target).abs()).sum::<f64>()
            / tail.len() as f64,
        integrated_abs_error: after
            .iter()
            .map(|(_, y)| (y - target).abs() * dt)
            .sum::<f64>(),
    }
}

/// A time for a printed summary: `0.123 s`, or `not reached` when there is none.
pub fn format_time(t: Option<f64>) -> String {
    t.map_or_else(|| "not reached".to_string(), |t| format!("{t:.3} s"))
}
