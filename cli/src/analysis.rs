//! Frequency-domain analysis of series-elastic actuators: the locked-output torque plant, the
//! optimal (LQR) torque controller computed by Sinew's solver, and the closed-loop torque
//! frequency response and bandwidth (the torque-bandwidth study of the paper, §3).

use std::f64::consts::PI;

use sinew::costs::QuadraticCost;
use sinew::ddp::{Options, Problem, ProblemError, SolveError, Solver, WarmStart};
use sinew::dynamics::models::LinearDynamics;
use sinew::dynamics::{ContinuousDynamics, Discretized, Dynamics, Linearization, Rk4};
use sinew::nalgebra::{Complex, Matrix2, Matrix3, RowVector2, SMatrix, SVector, Vector2, Vector3};

/// The discrete torque plant of an actuator with its output locked (q ≡ 0):
/// x⁺ = A x + B i, τ_s = c·x, x = [θm (rad), θ̇m (rad/s)], sampled at `dt` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorquePlant {
    /// A (2 × 2).
    pub a: Matrix2<f64>,
    /// B (2), per A.
    pub b: Vector2<f64>,
    /// c: spring torque per unit of [θm, θ̇m] (N·m/rad, N·m·s/rad).
    pub c: Vector2<f64>,
    /// Sample period (s).
    pub dt: f64,
}

/// Linearises a 4-state actuator model x = [θm, θ̇m, q, q̇] (AD through an RK4 step of `dt`
/// seconds) about rest and keeps the motor block: with q and q̇ held at 0 that block is exactly
/// the locked-output torque plant. `torque_row` maps the 4-state to the spring torque (N·m).
pub fn locked_torque_plant<M: ContinuousDynamics<4, 1>>(
    model: M,
    torque_row: SVector<f64, 4>,
    dt: f64,
) -> TorquePlant {
    let discrete = Discretized::new(model, Rk4, dt);
    let mut lin = Linearization::default();
    discrete.linearize(&SVector::zeros(), &SVector::zeros(), &mut lin);
    TorquePlant {
        a: lin.f_x.fixed_view::<2, 2>(0, 0).into_owned(),
        b: lin.f_u.fixed_view::<2, 1>(0, 0).into_owned(),
        c: torque_row.fixed_rows::<2>(0).into_owned(),
        dt,
    }
}

/// i = g_r·τ_ref + K·(x − x_ss·τ_ref) written as i = g_r·τ_ref + K·x: the stationary Riccati
/// gain K (A per state unit) and the reference gain g_r (A/(N·m)) that makes the DC gain 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueController {
    /// K (1 × 2), u = … + K x.
    pub gain: RowVector2<f64>,
    /// g_r (A per N·m of reference).
    pub reference_gain: f64,
}

/// Why no controller could be built.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The LQR problem is invalid (e.g. a negative weight).
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The Riccati solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// No steady state holds a torque (the plant cannot produce a static torque).
    #[error("the torque plant has no steady state for a constant torque")]
    NoSteadyState,
}

/// The optimal controller for the stage cost w_τ(τ_s − τ_ref)² + w_i i²: the Riccati gain from
/// Sinew's solver over `horizon_s` seconds (long enough that the first gain is the stationary
/// one), and the reference gain through the exact steady state.
pub fn lqr_torque_controller(
    plant: &TorquePlant,
    torque_weight: f64,
    current_weight: f64,
    horizon_s: f64,
) -> Result<TorqueController, AnalysisError> {
    let horizon = (horizon_s / plant.dt).ceil().max(1.0) as usize;
    let dynamics = LinearDynamics::<2, 1>::new(plant.a, plant.b, SVector::zeros());
    let q = plant.c * plant.c.transpose() * (2.0 * torque_weight);
    let cost = QuadraticCost::new(q, SMatrix::from_element(2.0 * current_weight))
        .with_terminal(q, SVector::zeros());
    let mut solver = Solver::new(Problem::new(dynamics, cost, horizon), Options::default())?;
    // Any x0: the gains of a linear-quadratic problem do not depend on it.
    let gain = solver
        .solve(&SVector::from([1.0, 0.0]), WarmStart::Zeros)?
        .gains[0];
    // Steady state at τ_s = 1 N·m: (A − I) x + B u = 0, c·x = 1.
    let (a, b, c) = (&plant.a, &plant.b, &plant.c);
    let m = Matrix3::new(
        a[(0, 0)] - 1.0,
        a[(0, 1)],
        b[0],
        a[(1, 0)],
        a[(1, 1)] - 1.0,
        b[1],
        c[0],
        c[1],
        0.0,
    );
    let steady = m
        .lu()
        .solve(&Vector3::new(0.0, 0.0, 1.0))
        .ok_or(AnalysisError::NoSteadyState)?;
    let x_ss = Vector2::new(steady[0], steady[1]);
    Ok(TorqueController {
        gain,
        reference_gain: steady[2] - (gain * x_ss)[0],
    })
}

/// The closed-loop transfer function τ_s/τ_ref at `f_hz`: c (zI − A − BK)⁻¹ B g_r with
/// z = e^{j2πf·dt}.
pub fn torque_response(
    plant: &TorquePlant,
    controller: &TorqueController,
    f_hz: f64,
) -> Complex<f64> {
    let a_cl = plant.a + plant.b * controller.gain;
    let z = Complex::from_polar(1.0, 2.0 * PI * f_hz * plant.dt);
    let real = |v: f64| Complex::new(v, 0.0);
    let (m00, m01, m10, m11) = (
        z - a_cl[(0, 0)],
        real(-a_cl[(0, 1)]),
        real(-a_cl[(1, 0)]),
        z - a_cl[(1, 1)],
    );
    let det = m00 * m11 - m01 * m10;
    let (b0, b1) = (
        real(plant.b[0] * controller.reference_gain),
        real(plant.b[1] * controller.reference_gain),
    );
    let x0 = (m11 * b0 - m01 * b1) / det;
    let x1 = (m00 * b1 - m10 * b0) / det;
    x0 * plant.c[0] + x1 * plant.c[1]
}

/// The first frequency (Hz) among `frequencies` (increasing) where |T| falls below 1/√2 of its
/// low-frequency value, interpolated in log frequency; `None` if it never does.
pub fn bandwidth_hz(
    plant: &TorquePlant,
    controller: &TorqueController,
    frequencies: &[f64],
) -> Option<f64> {
    let dc = torque_response(plant, controller, 0.0).norm();
    let target_db = 20.0 * (dc / 2f64.sqrt()).log10();
    let mut previous: Option<(f64, f64)> = None;
    for &f in frequencies {
        let db = 20.0 * torque_response(plant, controller, f).norm().log10();
        if db < target_db {
            let (f0, db0) = previous?;
            let s = (target_db - db0) / (db - db0);
            return Some(10f64.powf(f0.log10() + s * (f.log10() - f0.log10())));
        }
        previous = Some((f, db));
    }
    None
}
