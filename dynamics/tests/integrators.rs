//! Integrators against analytic solutions and conservation laws, and the continuous models
//! against the physics they describe.

use nalgebra::SVector;
use proptest::prelude::*;
use sinew_dynamics::models::{CartPole, Pendulum};
use sinew_dynamics::{
    ContinuousDynamics, Discretized, Dynamics, ExplicitEuler, Integrator, Rk4, Scalar,
    SemiImplicitEuler,
};

/// The undamped linear oscillator p̈ = −ω² p, x = [p, v]; the control is ignored.
#[derive(Clone, Copy)]
struct Oscillator {
    omega: f64,
}

impl ContinuousDynamics<2, 1> for Oscillator {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 2>, _u: &SVector<S, 1>) -> SVector<S, 2> {
        SVector::from([x[1], x[0] * (-self.omega * self.omega)])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1
    }
}

const OMEGA: f64 = 2.0;
const P0: f64 = 1.0;
const V0: f64 = 0.5;

/// The exact solution p(t) = p₀ cos ωt + (v₀/ω) sin ωt, v = ṗ.
fn oscillator_exact(t: f64) -> SVector<f64, 2> {
    let (s, c) = (OMEGA * t).sin_cos();
    SVector::from([P0 * c + V0 / OMEGA * s, -P0 * OMEGA * s + V0 * c])
}

fn oscillator_energy(x: &SVector<f64, 2>) -> f64 {
    0.5 * x[1] * x[1] + 0.5 * OMEGA * OMEGA * x[0] * x[0]
}

/// `n` steps of `model` from `x0` with zero control; the whole trajectory, x0 first.
fn simulate<D: Dynamics<NX, 1>, const NX: usize>(
    model: &D,
    x0: SVector<f64, NX>,
    n: usize,
) -> Vec<SVector<f64, NX>> {
    let u = SVector::from([0.0]);
    let mut out = Vec::with_capacity(n + 1);
    out.push(x0);
    for _ in 0..n {
        let next = model.step(out.last().unwrap(), &u);
        out.push(next);
    }
    out
}

/// The error ‖x(1) − x_exact(1)‖∞ of `integrator` with `n` steps of 1/n s.
fn oscillator_error_at_one_second<I: Integrator>(integrator: I, n: usize) -> f64 {
    let model = Discretized::new(Oscillator { omega: OMEGA }, integrator, 1.0 / n as f64);
    let x1 = *simulate(&model, SVector::from([P0, V0]), n).last().unwrap();
    (x1 - oscillator_exact(1.0)).amax()
}

/// Ratios error(dt)/error(dt/2) for dt = 1/n, 1/(2n), 1/(4n).
fn halving_ratios<I: Integrator + Copy>(integrator: I, n: usize) -> [f64; 2] {
    let e: Vec<f64> = [n, 2 * n, 4 * n]
        .iter()
        .map(|&n| oscillator_error_at_one_second(integrator, n))
        .collect();
    [e[0] / e[1], e[1] / e[2]]
}

// Truth: the analytic oscillator solution — RK4's global error is O(dt⁴) (halving dt: ÷16).
#[test]
fn rk4_is_fourth_order_on_the_oscillator() {
    let coarse = oscillator_error_at_one_second(Rk4, 50);
    assert!(
        coarse > 1e-10 && coarse < 1e-6,
        "error at dt = 0.02: {coarse:e}"
    );
    for ratio in halving_ratios(Rk4, 50) {
        assert!((12.0..=20.0).contains(&ratio), "RK4 halving ratio {ratio}");
    }
}

// Truth: the analytic oscillator solution — explicit Euler's global error is O(dt) (÷2).
#[test]
fn explicit_euler_is_first_order_on_the_oscillator() {
    for ratio in halving_ratios(ExplicitEuler, 1000) {
        assert!((1.7..=2.3).contains(&ratio), "Euler halving ratio {ratio}");
    }
}

// Truth: the analytic oscillator solution — symplectic Euler is first order too (÷2).
#[test]
fn semi_implicit_euler_is_first_order_on_the_oscillator() {
    for ratio in halving_ratios(SemiImplicitEuler, 1000) {
        assert!(
            (1.7..=2.3).contains(&ratio),
            "semi-implicit halving ratio {ratio}"
        );
    }
}

// Truth: the analytic oscillator solution — 2 RK4 substeps per period divide the error by ~16.
#[test]
fn substeps_refine_the_integration() {
    // They are exactly 2n steps of dt/2.
    let one = Discretized::new(Oscillator { omega: OMEGA }, Rk4, 0.02);
    let two = one.with_substeps(2);
    let exact = oscillator_exact(1.0);
    let e1 = (simulate(&one, SVector::from([P0, V0]), 50)[50] - exact).amax();
    let e2 = (simulate(&two, SVector::from([P0, V0]), 50)[50] - exact).amax();
    assert!(
        (12.0..=20.0).contains(&(e1 / e2)),
        "substep ratio {}",
        e1 / e2
    );
    assert!((e2 - oscillator_error_at_one_second(Rk4, 100)).abs() < 1e-14);
}

// Truth: the oscillator conserves ½v² + ½ω²p²; symplectic Euler keeps it in a narrow band.
#[test]
fn semi_implicit_euler_keeps_oscillator_energy_bounded() {
    let model = Discretized::new(Oscillator { omega: OMEGA }, SemiImplicitEuler, 0.01);
    let x0 = SVector::from([P0, V0]);
    let e0 = oscillator_energy(&x0);
    let drift = simulate(&model, x0, 10_000)
        .iter()
        .map(|x| (oscillator_energy(x) - e0).abs() / e0)
        .fold(0.0, f64::max);
    assert!(drift < 0.05, "semi-implicit Euler energy drift {drift}");
}

// Truth: energy conservation; explicit Euler multiplies the energy by (1 + ω²dt²) per step.
#[test]
fn explicit_euler_makes_oscillator_energy_grow() {
    let model = Discretized::new(Oscillator { omega: OMEGA }, ExplicitEuler, 0.01);
    let x0 = SVector::from([P0, V0]);
    let e0 = oscillator_energy(&x0);
    let growth = (oscillator_energy(simulate(&model, x0, 10_000).last().unwrap()) - e0) / e0;
    assert!(growth > 0.5, "explicit Euler energy growth {growth}");
    // The exact growth factor of the linear map is (1 + ω²dt²)^n.
    let expected = (1.0 + (OMEGA * 0.01) * (OMEGA * 0.01)).powi(10_000) - 1.0;
    assert!((growth - expected).abs() / expected < 1e-9);
}

fn pendulum_energy(p: &Pendulum, x: &SVector<f64, 2>) -> f64 {
    let inertia = p.mass * p.length * p.length;
    // Potential energy from the hanging position, so E > 0 and a relative drift is meaningful.
    0.5 * inertia * x[1] * x[1] + p.mass * p.gravity * p.length * (1.0 - x[0].cos())
}

// Truth: an undamped, unforced pendulum conserves ½ml²ω² + mgl(1 − cos θ).
#[test]
fn rk4_conserves_undamped_pendulum_energy() {
    let pendulum = Pendulum {
        mass: 0.7,
        length: 1.3,
        damping: 0.0,
        gravity: 9.81,
    };
    let model = Discretized::new(pendulum, Rk4, 1e-3);
    for x0 in [[1.0, 0.5], [2.5, -1.0], [0.1, 0.0]] {
        let x0 = SVector::from(x0);
        let e0 = pendulum_energy(&pendulum, &x0);
        let drift = simulate(&model, x0, 2000)
            .iter()
            .map(|x| (pendulum_energy(&pendulum, x) - e0).abs() / e0)
            .fold(0.0, f64::max);
        assert!(drift < 1e-9, "from {x0:?}: energy drift {drift:e}");
    }
}

// Truth: small-angle period 2π√(l/g)(1 + θ₀²/16) of a pendulum released at rest from θ₀.
#[test]
fn undamped_pendulum_has_the_physical_period() {
    let pendulum = Pendulum {
        damping: 0.0,
        ..Pendulum::default()
    };
    let (theta0, dt) = (0.05, 1e-4);
    let model = Discretized::new(pendulum, Rk4, dt);
    let trajectory = simulate(&model, SVector::from([theta0, 0.0]), 30_000);
    // Released at rest at θ₀ > 0 it swings back (ω < 0) and reaches θ = −θ₀, where ω turns
    // positive, after half a period.
    let k = trajectory
        .windows(2)
        .position(|w| w[0][1] < 0.0 && w[1][1] >= 0.0)
        .expect("ω changes sign");
    // Linear interpolation of the zero crossing of ω between knots k and k + 1.
    let (w0, w1) = (trajectory[k][1], trajectory[k + 1][1]);
    let half_period = (k as f64 + w0 / (w0 - w1)) * dt;
    let expected = std::f64::consts::PI
        * (pendulum.length / pendulum.gravity).sqrt()
        * (1.0 + theta0 * theta0 / 16.0);
    // The next term of the series is 11θ₀⁴/3072 ≈ 2e-8 relative.
    assert!(
        (half_period - expected).abs() / expected < 1e-6,
        "half period {half_period}, expected {expected}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    // Truth: power balance dE/dt = ω(τ − bω) of a damped, driven pendulum.
    #[test]
    fn pendulum_power_balance(
        theta in -3.2..3.2f64,
        omega in -5.0..5.0f64,
        tau in -5.0..5.0f64,
    ) {
        let p = Pendulum { mass: 0.7, length: 1.3, damping: 0.3, gravity: 9.81 };
        let xdot = p.derivative(&SVector::from([theta, omega]), &SVector::from([tau]));
        prop_assert_eq!(xdot[0], omega);
        let de_dt = p.mass * p.length * p.length * omega * xdot[1]
            + p.mass * p.gravity * p.length * theta.sin() * xdot[0];
        let power = omega * (tau - p.damping * omega);
        prop_assert!((de_dt - power).abs() < 1e-12 * (1.0 + power.abs()), "{de_dt} vs {power}");
    }

    // Truth: Newton's laws for the cart-pole, written from scratch at random states.
    #[test]
    fn cartpole_obeys_newton(
        theta in -3.2..3.2f64,
        p_dot in -3.0..3.0f64,
        theta_dot in -5.0..5.0f64,
        force in -10.0..10.0f64,
    ) {
        let cp = CartPole { cart_mass: 1.3, pole_mass: 0.4, pole_length: 0.7, gravity: 9.81 };
        let x = SVector::from([0.2, theta, p_dot, theta_dot]);
        let xdot = cp.derivative(&x, &SVector::from([force]));
        prop_assert_eq!(xdot[0], p_dot);
        prop_assert_eq!(xdot[1], theta_dot);
        // The rail's horizontal force F equals m_c p̈ + m_p ẍ_tip, and the massless rod only
        // pulls along itself, so the tip's tangential acceleration is −g sin θ.
        let (p_acc, theta_acc) = (xdot[2], xdot[3]);
        let (s, c, l) = (theta.sin(), theta.cos(), cp.pole_length);
        // Tip at (p + l sin θ, −l cos θ) (θ = 0 hanging down).
        let tip_acc_x = p_acc + l * theta_acc * c - l * theta_dot * theta_dot * s;
        let tip_acc_y = l * theta_acc * s + l * theta_dot * theta_dot * c;
        let horizontal = cp.cart_mass * p_acc + cp.pole_mass * tip_acc_x;
        prop_assert!(
            (horizontal - force).abs() < 1e-10 * (1.0 + force.abs()),
            "{horizontal} vs {force}"
        );
        // Tangent to the tip's circle: (cos θ, sin θ).
        let tangential = tip_acc_x * c + tip_acc_y * s;
        prop_assert!(
            (tangential + cp.gravity * s).abs() < 1e-10,
            "{tangential} vs {}",
            -cp.gravity * s
        );
    }
}

fn cartpole_energy(cp: &CartPole, x: &SVector<f64, 4>) -> f64 {
    let (mc, mp, l, g) = (cp.cart_mass, cp.pole_mass, cp.pole_length, cp.gravity);
    let (pd, td, c) = (x[2], x[3], x[1].cos());
    0.5 * mc * pd * pd + 0.5 * mp * (pd * pd + 2.0 * pd * l * td * c + l * l * td * td)
        - mp * g * l * c
}

fn cartpole_momentum(cp: &CartPole, x: &SVector<f64, 4>) -> f64 {
    (cp.cart_mass + cp.pole_mass) * x[2] + cp.pole_mass * cp.pole_length * x[3] * x[1].cos()
}

// Truth: with no force, the cart-pole conserves energy and horizontal momentum.
#[test]
fn unforced_cartpole_conserves_energy_and_momentum() {
    let cp = CartPole::default();
    let model = Discretized::new(cp, Rk4, 1e-3);
    let x0 = SVector::from([0.0, 2.0, 0.3, -1.0]);
    let (e0, m0) = (cartpole_energy(&cp, &x0), cartpole_momentum(&cp, &x0));
    for x in simulate(&model, x0, 2000) {
        let energy_error = (cartpole_energy(&cp, &x) - e0).abs() / e0.abs().max(1.0);
        assert!(energy_error < 1e-8, "energy error {energy_error:e}");
        assert!((cartpole_momentum(&cp, &x) - m0).abs() < 1e-8);
    }
}

// Truth: a cart-pole at rest with the pole hanging and no force is in equilibrium.
#[test]
fn cartpole_hanging_at_rest_stays_at_rest() {
    let cp = CartPole::default();
    let x = SVector::from([0.4, 0.0, 0.0, 0.0]);
    let zero = SVector::from([0.0]);
    assert_eq!(cp.derivative(&x, &zero), SVector::<f64, 4>::zeros());
    let end = *simulate(&Discretized::new(cp, Rk4, 0.01), x, 1000)
        .last()
        .unwrap();
    assert_eq!(end, x);
}

// Truth: the upright pole (θ = π) at rest with no force is an (unstable) equilibrium.
#[test]
fn cartpole_upright_at_rest_is_an_equilibrium() {
    let cp = CartPole::default();
    let x = SVector::from([-0.3, std::f64::consts::PI, 0.0, 0.0]);
    // sin(π) ≈ 1.2e-16 in floating point, hence a tolerance rather than exact zeros.
    assert!(cp.derivative(&x, &SVector::from([0.0])).amax() < 1e-14);
    let end = *simulate(&Discretized::new(cp, Rk4, 0.01), x, 100)
        .last()
        .unwrap();
    assert!((end - x).amax() < 1e-12, "moved to {end:?}");
}

// Truth: Newton at θ = θ̇ = 0 — p̈ = F/m_c, θ̈ = −F/(m_c l), centre of mass at F/(m_c + m_p).
#[test]
fn small_force_on_hanging_cartpole_accelerates_the_cart_alone() {
    // The vertical massless rod cannot push the bob sideways, so at that instant the cart alone
    // takes F; only the centre of mass of cart and bob accelerates at F/(m_c + m_p).
    let cp = CartPole::default();
    let (mc, mp, l) = (cp.cart_mass, cp.pole_mass, cp.pole_length);
    for force in [0.1, -0.25, 1e-3] {
        let xdot = cp.derivative(
            &SVector::from([0.7, 0.0, 0.0, 0.0]),
            &SVector::from([force]),
        );
        let (p_acc, theta_acc) = (xdot[2], xdot[3]);
        assert!(
            (p_acc - force / mc).abs() < 1e-15,
            "p̈ = {p_acc}, expected F/m_c"
        );
        assert!(
            (theta_acc + force / (mc * l)).abs() < 1e-15,
            "θ̈ = {theta_acc}"
        );
        // The bob is at (p + l sin θ, −l cos θ): at θ = θ̇ = 0 its horizontal acceleration
        // is p̈ + l θ̈.
        let bob_acc = p_acc + l * theta_acc;
        assert!(bob_acc.abs() < 1e-15, "bob accelerates sideways: {bob_acc}");
        let centre_of_mass_acc = (mc * p_acc + mp * bob_acc) / (mc + mp);
        assert!((centre_of_mass_acc - force / (mc + mp)).abs() < 1e-15);
    }
}
