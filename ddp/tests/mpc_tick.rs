//! The MPC tick on carried derivatives (`TickScheme::Carried`) against the tick that rolls out
//! the shifted controls first (`TickScheme::Rollout`), on a nonlinear model with active control
//! bounds: held at a fixed state, both reach the same trajectory, the optimum from that state
//! (a converged full solve); in closed loop on the model with a state offset every tick, both
//! track alike; neither allocates per tick.

use nalgebra::{SMatrix, SVector};
use sinew_costs::{Cost, TrackingCost};
use sinew_ddp::{
    ControlBounds, Knots, LinearRows, Mpc, Options, Problem, Solver, TickScheme, WarmStart,
};
use sinew_dynamics::models::Pendulum;
use sinew_dynamics::{Discretized, Dynamics, Rk4, TimeStep};

#[global_allocator]
static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;

const T: usize = 50;
const DT: f64 = 0.01;
/// The torque bound (N·m): gravity at the target takes 4.7 N·m, a swing up to it saturates.
const LIMIT: f64 = 8.0;
const TARGET: f64 = 0.5;

/// The pendulum towards 0.5 rad, the control's reference `u_ref` (N·m).
fn problem(u_ref: f64) -> Problem<impl Dynamics<2, 1> + TimeStep, impl Cost<2, 1>, 2, 1> {
    let cost = TrackingCost::new(
        SMatrix::from_diagonal(&SVector::from([100.0, 1.0])),
        SVector::from([TARGET, 0.0]),
        SMatrix::from_element(0.01),
        SVector::from([u_ref]),
    )
    .with_terminal_weight(SMatrix::from_diagonal(&SVector::from([300.0, 3.0])));
    Problem::new(Discretized::new(Pendulum::default(), Rk4, DT), cost, T)
        .with_bounds(ControlBounds::symmetric(SVector::from([LIMIT])))
}

/// The examples' options; with `tight`, stopping tests that let every tick iterate (the
/// defaults stop a tick whose step is below 1e-9 per knot, well above 1e-8 N·m).
fn options(tight: bool) -> Options {
    let defaults = Options::default();
    Options {
        exact_policy: false,
        tolerance_cost: if tight {
            1e-14
        } else {
            defaults.tolerance_cost
        },
        tolerance_gradient: if tight {
            1e-12
        } else {
            defaults.tolerance_gradient
        },
        tolerance_expected_reduction: if tight {
            1e-20
        } else {
            defaults.tolerance_expected_reduction
        },
        ..defaults
    }
}

fn mpc(
    scheme: TickScheme,
    u_ref: f64,
    iterations: usize,
    tight: bool,
) -> Mpc<impl Dynamics<2, 1> + TimeStep, impl Cost<2, 1>, 2, 1> {
    let mut mpc = Mpc::new(problem(u_ref), options(tight), iterations)
        .unwrap()
        .with_tick_scheme(scheme);
    mpc.initialize(0.0, &SVector::zeros()).unwrap();
    mpc
}

/// Both schemes, `iterations` per tick, from `x` at every tick after a full solve from rest at
/// 0 rad (which swings up against the bound), with tight stopping tests: the largest control difference (N·m) between
/// them, and of each from a converged solve from `x`.
fn hold(x: SVector<f64, 2>, u_ref: f64, iterations: usize) -> [f64; 3] {
    let mut carried = mpc(TickScheme::Carried, u_ref, iterations, true);
    let mut rollout = mpc(TickScheme::Rollout, u_ref, iterations, true);
    let before = sinew_testing::allocations();
    for tick in 1..=400 {
        let t = tick as f64 * DT;
        carried.update(t, &x).unwrap();
        rollout.update(t, &x).unwrap();
    }
    assert_eq!(sinew_testing::allocations() - before, 0, "ticks allocated");
    let mut solver = Solver::new(problem(u_ref), options(true)).unwrap();
    let optimum = solver.solve(&x, WarmStart::Zeros).unwrap();
    assert!(optimum.converged());
    let (c, r) = (carried.solution(), rollout.solution());
    let mut worst = [0.0f64; 3];
    for k in 0..T {
        worst[0] = worst[0].max((c.u[k] - r.u[k]).amax());
        worst[1] = worst[1].max((c.u[k] - optimum.u[k]).amax());
        worst[2] = worst[2].max((r.u[k] - optimum.u[k]).amax());
    }
    worst
}

/// Held at the target with the gravity torque as the control's reference, the optimum is to
/// stay: the held trajectory is its own shift, and one iteration per tick takes both schemes
/// from the full solve's swing-up to it.
#[test]
fn held_at_rest_both_schemes_reach_the_optimum() {
    let gravity = 9.81 * TARGET.sin();
    let [between, carried, rollout] = hold(SVector::from([TARGET, 0.0]), gravity, 1);
    assert!(between <= 1e-8, "carried vs rollout: {between:e} N·m");
    assert!(carried <= 1e-8, "carried vs the optimum: {carried:e} N·m");
    assert!(rollout <= 1e-8, "rollout vs the optimum: {rollout:e} N·m");
}

/// Held 0.3 rad below the target, the optimum swings up against the bound and its shift is
/// not its own continuation. With three iterations per tick both schemes reach it; with one,
/// each stops where one step from its shifted trajectory returns it, about 2e-4 N·m from
/// the optimum, the carried tick no farther than the other.
#[test]
fn held_below_the_target_both_schemes_reach_the_optimum() {
    let x = SVector::from([TARGET - 0.3, 0.0]);
    let [between, carried, rollout] = hold(x, 0.0, 3);
    assert!(between <= 1e-8, "carried vs rollout: {between:e} N·m");
    assert!(carried <= 1e-8, "carried vs the optimum: {carried:e} N·m");
    assert!(rollout <= 1e-8, "rollout vs the optimum: {rollout:e} N·m");
    let [between, carried, rollout] = hold(x, 0.0, 1);
    assert!(
        carried <= 5e-4 && rollout <= 5e-4,
        "{carried:e}, {rollout:e} N·m"
    );
    assert!(
        carried <= rollout,
        "carried {carried:e} vs rollout {rollout:e} N·m"
    );
    assert!(between <= carried + rollout);
}

/// In closed loop on the model itself, a deterministic state offset added every tick (a
/// disturbance the MPC does not know): both schemes hold the plant near 0.5 rad alike.
#[test]
fn in_closed_loop_with_an_offset_every_tick_both_schemes_track_alike() {
    let plant = Discretized::new(Pendulum::default(), Rk4, DT);
    let mut errors = [0.0; 2];
    let mut finals = [SVector::<f64, 2>::zeros(); 2];
    for (i, scheme) in [TickScheme::Carried, TickScheme::Rollout]
        .into_iter()
        .enumerate()
    {
        let mut mpc = mpc(scheme, 0.0, 1, false);
        let mut x = SVector::<f64, 2>::zeros();
        let mut saturated = false;
        for tick in 1..=300 {
            saturated |= mpc.solution().u[0][0].abs() == LIMIT;
            x = plant.step(&x, &mpc.solution().u[0]);
            // ±2 mrad and ±20 mrad/s, the sign pattern of a 3-tick and a 7-tick period.
            let offset = SVector::from([
                2e-3 * if tick % 3 == 0 { -1.0 } else { 1.0 },
                2e-2 * if tick % 7 < 3 { -1.0 } else { 1.0 },
            ]);
            x += offset;
            mpc.update(tick as f64 * DT, &x).unwrap();
            errors[i] += (x[0] - 0.5).abs() * DT;
        }
        finals[i] = x;
        assert!(saturated, "{scheme:?}: the bound was never active");
    }
    assert!(
        (errors[0] - errors[1]).abs() <= 1e-3 * errors[1],
        "IAE carried {} vs rollout {} rad·s",
        errors[0],
        errors[1]
    );
    for x in finals {
        assert!((x[0] - TARGET).abs() < 0.02, "ends at {} rad", x[0]);
    }
}

/// With a path constraint (a speed limit, through the augmented Lagrangian) the ticks take the
/// rollout path whatever the scheme, as its terms come with the derivative pass: both schemes
/// publish the same controls, bit for bit, and the limit holds on the model's trajectory.
#[test]
fn with_a_path_constraint_both_schemes_tick_alike() {
    const SPEED: f64 = 1.2; // rad/s; the unconstrained swing-up reaches 1.65
    let constrained = || {
        problem(0.0).with_constraint(
            "speed",
            Knots::States,
            LinearRows::state_magnitude(1, SPEED),
        )
    };
    let mut unconstrained_peak = 0.0f64;
    let x = SVector::<f64, 2>::zeros();
    let mut schemes = [TickScheme::Carried, TickScheme::Rollout].map(|scheme| {
        let mut mpc = Mpc::new(constrained(), options(false), 2)
            .unwrap()
            .with_tick_scheme(scheme);
        mpc.initialize(0.0, &x).unwrap();
        mpc
    });
    let mut free = mpc(TickScheme::Carried, 0.0, 1, false);
    let plant = Discretized::new(Pendulum::default(), Rk4, DT);
    let (mut x, mut x_free) = (x, x);
    let mut peak = 0.0f64;
    for tick in 1..=100 {
        x = plant.step(&x, &schemes[0].solution().u[0]);
        x_free = plant.step(&x_free, &free.solution().u[0]);
        let t = tick as f64 * DT;
        for mpc in &mut schemes {
            mpc.update(t, &x).unwrap();
        }
        free.update(t, &x_free).unwrap();
        assert_eq!(
            schemes[0].solution().u,
            schemes[1].solution().u,
            "tick {tick}"
        );
        peak = peak.max(x[1].abs());
        unconstrained_peak = unconstrained_peak.max(x_free[1].abs());
    }
    assert!(
        unconstrained_peak > 1.2 * SPEED,
        "free peak {unconstrained_peak} rad/s"
    );
    assert!(peak <= 1.02 * SPEED, "peak {peak} rad/s against {SPEED}");
}

/// Estimates that jump far from the held trajectory (±0.4 rad and ±4 rad/s every fifth tick)
/// make the value model of the gap poor, so that some full steps are rejected and judged
/// against the true rollout at step length 0, or searched shorter from it. Whatever path a
/// carried tick takes, it holds a rollout from the estimate: x_0 = x̂, every x_{k+1} the
/// model's step from (x_k, u_k), the controls inside the bounds, the reported cost that
/// trajectory's.
#[test]
fn a_carried_tick_always_holds_a_rollout_from_the_estimate() {
    let mut mpc = mpc(TickScheme::Carried, 0.0, 1, false);
    let model = Discretized::new(Pendulum::default(), Rk4, DT);
    let mut x = SVector::<f64, 2>::zeros();
    let mut shorter = 0;
    for tick in 1..=200 {
        x = model.step(&x, &mpc.solution().u[0]);
        if tick % 5 == 0 {
            let sign = if tick % 10 == 0 { -1.0 } else { 1.0 };
            x += SVector::from([0.4 * sign, -4.0 * sign]);
        }
        let update = mpc.update(tick as f64 * DT, &x).unwrap();
        let s = mpc.solution();
        if s.log[0].step_length < 1.0 {
            shorter += 1;
        }
        assert_eq!(s.x[0], x, "tick {tick}");
        let (c, start) = (mpc.problem().cost(), mpc.start_knot());
        let mut cost = c.terminal(start + T, &s.x[T]);
        for k in 0..T {
            assert!(s.u[k][0].abs() <= LIMIT, "tick {tick}, knot {k}");
            let next = model.step(&s.x[k], &s.u[k]);
            assert!((next - s.x[k + 1]).amax() <= 1e-12, "tick {tick}, knot {k}");
            cost += c.running(start + k, &s.x[k], &s.u[k]);
        }
        assert!(
            (update.cost - cost).abs() <= 1e-9 * cost.max(1.0),
            "tick {tick}: reported {} vs {cost}",
            update.cost
        );
    }
    assert!(shorter > 0, "no full step was rejected");
}
