//! ScrewCableSea against the physics of paper eq. (1): static equilibrium under a constant
//! external torque, the energy balance of a simulated run, and the natural frequencies of the
//! linearised two-mass-spring system (docs/reference.md §1). Every expected value is computed here from
//! the equations and the parameters, never by calling the model another way.

use nalgebra::{Complex, SMatrix, SVector};
use sinew_actuators::{ScrewCableParameters, ScrewCableSea};
use sinew_dynamics::{ContinuousDynamics, Integrator, Rk4, Scalar};

type State = SVector<f64, 4>;

fn derivative(sea: &ScrewCableSea, x: &State, current: f64) -> State {
    sea.derivative(x, &SVector::from([current]))
}

/// `steps` RK4 steps of `dt` with the current held constant; the final state.
fn simulate(sea: &ScrewCableSea, x0: State, current: f64, dt: f64, steps: usize) -> State {
    let u = SVector::from([current]);
    let mut x = x0;
    for _ in 0..steps {
        x = Rk4.integrate(sea, &x, &u, dt);
    }
    x
}

fn with_external_torque(mut sea: ScrewCableSea, torque: f64) -> ScrewCableSea {
    sea.external_torque = torque;
    sea
}

// ---------------------------------------------------------------------------------------------
// Static equilibrium
// ---------------------------------------------------------------------------------------------

/// The rest state under τ_ext: δ = −τ_ext/k (so τ_s = −τ_ext balances the load), and the
/// current whose motor torque balances the reflected spring torque, i = τ_s/(R μ K_T). At zero
/// velocity the smooth sign tanh(c·0) = 0, so Coulomb friction vanishes. `joint_angle` is
/// arbitrary (the system has no position reference).
fn equilibrium(sea: &ScrewCableSea, joint_angle: f64) -> (State, f64, f64) {
    let p = &sea.parameters;
    let delta = -sea.external_torque / p.stiffness;
    let spring = p.stiffness * delta;
    let current = spring / (p.reduction * p.efficiency * p.torque_constant);
    let motor_angle = p.reduction * (joint_angle + delta);
    (
        SVector::from([motor_angle, 0.0, joint_angle, 0.0]),
        current,
        delta,
    )
}

#[test]
fn derivative_vanishes_at_the_static_equilibrium() {
    for (name, base) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        for tau_ext in [1.5, -0.8, 4.0] {
            let sea = with_external_torque(base, tau_ext);
            let p = sea.parameters;
            let (x, current, delta) = equilibrium(&sea, 0.3);
            let xdot = derivative(&sea, &x, current);
            // Scale of each acceleration: the largest torque in its equation over the inertia.
            let motor_scale = (tau_ext / p.reduction).abs() / p.motor_inertia;
            let joint_scale = tau_ext.abs() / p.load_inertia;
            assert_eq!(xdot[0], 0.0, "{name}: θ̇m");
            assert_eq!(xdot[2], 0.0, "{name}: q̇");
            assert!(
                xdot[1].abs() <= 1e-9 * motor_scale,
                "{name}, τ_ext = {tau_ext}: θ̈m = {} (scale {motor_scale})",
                xdot[1]
            );
            assert!(
                xdot[3].abs() <= 1e-9 * joint_scale,
                "{name}, τ_ext = {tau_ext}: q̈ = {} (scale {joint_scale})",
                xdot[3]
            );
            // The deflection the model sees is the one we put there.
            let seen = sea.spring_deflection(x[0], x[2]);
            assert!((seen - delta).abs() <= 1e-12 * delta.abs(), "{name}: δ");
        }
    }
}

#[test]
fn a_simulation_started_at_the_equilibrium_stays_there() {
    for (name, base, dt) in [
        ("paper", ScrewCableSea::paper(), 1e-4),
        // The unloaded bench's free–free mode is 2.6e3 rad/s: RK4 needs ωh < 2.8.
        ("romeo_code", ScrewCableSea::romeo_code(), 2e-5),
    ] {
        let sea = with_external_torque(base, 1.5);
        let (x0, current, delta) = equilibrium(&sea, 0.3);
        let steps = (0.5 / dt) as usize;
        let x = simulate(&sea, x0, current, dt, steps);
        let drift = sea.spring_deflection(x[0], x[2]) - delta;
        assert!(
            drift.abs() <= 1e-9 * delta.abs(),
            "{name}: δ drifted by {drift:e} rad in 0.5 s (δ = {delta:e})"
        );
        assert!(x[1].abs() < 1e-9 && x[3].abs() < 1e-9, "{name}: {x:?}");
        assert!((x[2] - 0.3).abs() < 1e-9, "{name}: q drifted to {}", x[2]);
    }
}

#[test]
fn from_rest_the_deflection_settles_at_the_equilibrium() {
    // Start with a slack spring (δ = 0) and apply the equilibrium current: the load sags, the
    // motor follows, damping makes it settle at δ = −τ_ext/k.
    for (name, base, dt, duration) in [
        ("paper", ScrewCableSea::paper(), 1e-4, 20.0),
        ("romeo_code", ScrewCableSea::romeo_code(), 2e-5, 4.0),
    ] {
        let sea = with_external_torque(base, 1.5);
        let (_, current, delta) = equilibrium(&sea, 0.0);
        let steps = (duration / dt) as usize;
        let x = simulate(&sea, SVector::zeros(), current, dt, steps);
        let settled = sea.spring_deflection(x[0], x[2]);
        println!(
            "{name}: δ = {settled:.9e} after {duration} s, equilibrium {delta:.9e}, \
             θ̇m = {:.2e}, q̇ = {:.2e}",
            x[1], x[3]
        );
        assert!(
            (settled - delta).abs() <= 1e-6 * delta.abs(),
            "{name}: δ = {settled:e}, expected {delta:e}"
        );
        assert!(x[1].abs() < 1e-6 && x[3].abs() < 1e-6, "{name}: {x:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Energy balance
// ---------------------------------------------------------------------------------------------

/// The model augmented with time and three running integrals, so that RK4 integrates the power
/// terms with the same order (and the same stages) as the motion:
/// x = [θm, θ̇m, q, q̇, t, W_motor, W_ext, D] with
/// Ẇ_motor = μK_T i θ̇m, Ẇ_ext = τ_ext q̇, Ḋ = d_M θ̇m² + d_L q̇² + C_f tanh(c θ̇m) θ̇m,
/// and the current a smooth function of t (the control input is ignored).
struct WithPower {
    sea: ScrewCableSea,
}

impl WithPower {
    fn current<S: Scalar>(t: S) -> S {
        (t * (2.0 * std::f64::consts::PI * 7.0)).sin() * 2.0
            + (t * (2.0 * std::f64::consts::PI * 31.0)).cos() * 0.8
            + 0.3
    }
}

impl ContinuousDynamics<8, 1> for WithPower {
    fn derivative<S: Scalar>(&self, x: &SVector<S, 8>, _u: &SVector<S, 1>) -> SVector<S, 8> {
        let p = &self.sea.parameters;
        let i = Self::current(x[4]);
        let xdot = self.sea.derivative(
            &SVector::from([x[0], x[1], x[2], x[3]]),
            &SVector::from([i]),
        );
        let (wm, wl) = (x[1], x[3]);
        SVector::from([
            xdot[0],
            xdot[1],
            xdot[2],
            xdot[3],
            S::from(1.0),
            i * wm * (p.efficiency * p.torque_constant),
            wl * self.sea.external_torque,
            wm * wm * p.motor_damping
                + wl * wl * p.load_damping
                + (wm * p.sign_sharpness).tanh() * wm * p.coulomb_friction,
        ])
    }
}

fn stored_energy(p: &ScrewCableParameters, x: &SVector<f64, 8>) -> f64 {
    let delta = x[0] / p.reduction - x[2];
    0.5 * p.motor_inertia * x[1] * x[1]
        + 0.5 * p.load_inertia * x[3] * x[3]
        + 0.5 * p.stiffness * delta * delta
}

/// Runs 0.2 s from a moving, deflected state; returns (relative residual of the balance,
/// input work, dissipated energy, stored-energy change).
fn energy_balance(sea: ScrewCableSea, dt: f64) -> (f64, f64, f64, f64) {
    let model = WithPower { sea };
    let p = sea.parameters;
    let x0 = SVector::<f64, 8>::from([0.4, 30.0, 0.002, -0.5, 0.0, 0.0, 0.0, 0.0]);
    let steps = (0.2 / dt).round() as usize;
    let u = SVector::from([0.0]);
    let mut x = x0;
    for _ in 0..steps {
        x = Rk4.integrate(&model, &x, &u, dt);
    }
    assert!((x[4] - 0.2).abs() < 1e-12, "time {}", x[4]);
    // The external work in closed form as a check of the augmented integral.
    let external_exact = sea.external_torque * (x[2] - x0[2]);
    assert!((x[6] - external_exact).abs() <= 1e-9 * external_exact.abs());
    let input = x[5] + x[6];
    let dissipated = x[7];
    let stored = stored_energy(&p, &x) - stored_energy(&p, &x0);
    let residual = input - dissipated - stored;
    let scale = x[5].abs() + x[6].abs() + dissipated.abs() + stored.abs();
    (residual.abs() / scale, input, dissipated, stored)
}

#[test]
fn energy_balance_over_a_driven_run() {
    // Every effect off (the presets switch none on). The paper preset has C_f = 0.1 N·m,
    // counted as dissipation C_f tanh(c θ̇m) θ̇m ≥ 0; the romeo_code preset has C_f = 0.
    //
    // Accuracy: the exact solution satisfies the balance identically, so the residual is the
    // integration error of RK4 on the augmented system. For the stiffest mode (free–free,
    // 834 rad/s paper, 2.6e3 rad/s romeo_code) ωh ≤ 0.026 at h = 1e-5 s, and RK4 loses
    // (ωh)⁶/72 ≈ 4e-12 of the oscillation energy per step, 1e-7 over 2e4 steps; roundoff adds
    // ~2e4 · 1e-16. Halving the step must shrink the residual (it is truncation, not roundoff,
    // until it reaches ~1e-12), which is checked below.
    for (name, base) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        let sea = with_external_torque(base, 0.7);
        let (coarse, ..) = energy_balance(sea, 2e-5);
        let (fine, input, dissipated, stored) = energy_balance(sea, 1e-5);
        println!(
            "{name}: input work {input:.6e} J, dissipated {dissipated:.6e} J, \
             ΔE {stored:.6e} J; relative residual {fine:.2e} at h = 1e-5 s, \
             {coarse:.2e} at 2e-5 s"
        );
        assert!(fine < 1e-6, "{name}: relative energy residual {fine:e}");
        assert!(
            fine <= coarse || fine < 1e-11,
            "{name}: {fine:e} vs {coarse:e}"
        );
        // The run is not trivial: each term carries real energy.
        assert!(input.abs() > 1e-3 && dissipated > 1e-3 && stored.abs() > 1e-4);
    }
}

// ---------------------------------------------------------------------------------------------
// Linearisation and natural frequencies
// ---------------------------------------------------------------------------------------------

/// ∂f/∂x at (x, u) by central differences (exact up to roundoff for a linear model).
fn jacobian(sea: &ScrewCableSea, x: &State, current: f64) -> SMatrix<f64, 4, 4> {
    let mut jac = SMatrix::<f64, 4, 4>::zeros();
    for j in 0..4 {
        let h = 1e-4 * x[j].abs().max(1.0);
        let mut plus = *x;
        let mut minus = *x;
        plus[j] += h;
        minus[j] -= h;
        let column =
            (derivative(sea, &plus, current) - derivative(sea, &minus, current)) / (2.0 * h);
        jac.set_column(j, &column);
    }
    jac
}

/// The Jacobian of eq. (1) at rest (θ̇m = 0, where d tanh(cv)/dv = c), written out.
fn analytic_jacobian(p: &ScrewCableParameters) -> SMatrix<f64, 4, 4> {
    let (jm, jl, k, r) = (p.motor_inertia, p.load_inertia, p.stiffness, p.reduction);
    let motor_friction = p.motor_damping + p.coulomb_friction * p.sign_sharpness;
    #[rustfmt::skip]
    let rows = [
        0.0,               1.0,                 0.0,           0.0,
        -k / (r * r * jm), -motor_friction / jm, k / (r * jm), 0.0,
        0.0,               0.0,                 0.0,           1.0,
        k / (r * jl),      0.0,                 -k / jl,       -p.load_damping / jl,
    ];
    SMatrix::<f64, 4, 4>::from_row_slice(&rows)
}

fn undamped(mut p: ScrewCableParameters) -> ScrewCableSea {
    p.motor_damping = 0.0;
    p.load_damping = 0.0;
    p.coulomb_friction = 0.0;
    ScrewCableSea::new(p).unwrap()
}

/// Eigenvalues of the model's Jacobian at rest, sorted by imaginary part.
fn eigenvalues(sea: &ScrewCableSea) -> Vec<Complex<f64>> {
    let jac = jacobian(sea, &SVector::zeros(), 0.0);
    let mut eig: Vec<_> = jac.complex_eigenvalues().iter().copied().collect();
    eig.sort_by(|a, b| a.im.total_cmp(&b.im));
    eig
}

/// Checks the spectrum is {0, 0, ±iω} and returns the measured ω.
fn oscillation_frequency(sea: &ScrewCableSea, expected: f64, what: &str) -> f64 {
    let eig = eigenvalues(sea);
    let measured = eig[3].im;
    // The oscillating pair to 1e-9 relative; the double zero (rigid-body mode, a Jordan block)
    // splits by √(roundoff) under any perturbation, so it gets 1e-6 of ω.
    for (lambda, (im, tolerance)) in eig.iter().zip([
        (-expected, 1e-9),
        (0.0, 1e-6),
        (0.0, 1e-6),
        (expected, 1e-9),
    ]) {
        assert!(
            lambda.re.abs() <= 1e-6 * expected && (lambda.im - im).abs() <= tolerance * expected,
            "{what}: eigenvalues {eig:?}, expected 0, 0, ±{expected}i"
        );
    }
    println!("{what}: eigenvalues {eig:?}");
    measured
}

#[test]
fn jacobian_at_rest_is_the_linearised_eq_1() {
    for (name, sea) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        let numeric = jacobian(&sea, &SVector::zeros(), 0.0);
        let analytic = analytic_jacobian(&sea.parameters);
        for (a, b) in numeric.iter().zip(analytic.iter()) {
            assert!(
                (a - b).abs() <= 1e-7 * b.abs().max(1.0),
                "{name}: numeric\n{numeric}\nanalytic\n{analytic}"
            );
        }
    }
}

#[test]
fn natural_frequencies_are_the_two_mass_spring_values() {
    for (name, base) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        let p = base.parameters;
        let (jm, jl, k, r) = (p.motor_inertia, p.load_inertia, p.stiffness, p.reduction);

        // Free–free: the two inertias J_M R² and J_L (joint side) on the spring k.
        let free_free = (k / (r * r * jm) + k / jl).sqrt();
        let measured = oscillation_frequency(&undamped(p), free_free, name);

        // Load locked: J_L → ∞.
        let locked = (k / (r * r * jm)).sqrt();
        let mut locked_parameters = p;
        locked_parameters.load_inertia = 1e12;
        let measured_locked = oscillation_frequency(
            &undamped(locked_parameters),
            locked,
            &format!("{name} locked"),
        );
        println!(
            "{name}: free–free ω = {measured:.6} rad/s ({:.3} Hz, analytic {free_free:.6}); \
             locked ω = {measured_locked:.6} rad/s ({:.4} Hz, analytic {locked:.6})",
            measured / std::f64::consts::TAU,
            measured_locked / std::f64::consts::TAU,
        );
    }
}

#[test]
fn reference_section_1_numbers() {
    use std::f64::consts::TAU;
    // romeo_code (docs/reference.md §1, derived from the Romeo set): R²J_M = 0.169 kg·m²,
    // k/R² = 0.064 N·m/rad, locked-load mode 59 rad/s (9.4 Hz), K_T·R = 5.6 N·m/A (2.9 with μ).
    let p = ScrewCableSea::romeo_code().parameters;
    let r2 = p.reduction * p.reduction;
    assert!(
        (r2 * p.motor_inertia - 0.169).abs() < 0.0005,
        "{}",
        r2 * p.motor_inertia
    );
    assert!(
        (p.stiffness / r2 - 0.064).abs() < 0.0005,
        "{}",
        p.stiffness / r2
    );
    assert!((p.torque_constant * p.reduction - 5.6).abs() < 0.05);
    assert!((p.efficiency * p.torque_constant * p.reduction - 2.9).abs() < 0.05);
    let mut locked = p;
    locked.load_inertia = 1e12;
    let omega = eigenvalues(&undamped(locked))[3].im;
    assert!((omega - 59.0).abs() < 0.5, "locked ω = {omega}");
    assert!(
        (omega / TAU - 9.4).abs() < 0.05,
        "locked f = {} Hz",
        omega / TAU
    );

    // The "CEA" variant of docs/reference.md §1 (k = 588, R = 91.2, J_M = 1.38e-5, J_L = 0.0323):
    // locked 11.4 Hz, free–free 24 Hz. K_T and μ are not given there; they do not enter.
    let cea = ScrewCableParameters {
        reduction: 91.2,
        motor_inertia: 1.38e-5,
        load_inertia: 0.0323,
        motor_damping: 3e-3,
        load_damping: 3.7e-3,
        ..ScrewCableSea::paper().parameters
    };
    let free_free = eigenvalues(&undamped(cea))[3].im / TAU;
    let mut cea_locked = cea;
    cea_locked.load_inertia = 1e12;
    let locked = eigenvalues(&undamped(cea_locked))[3].im / TAU;
    println!("CEA: locked {locked:.3} Hz, free–free {free_free:.3} Hz");
    assert!((locked - 11.4).abs() < 0.05, "CEA locked {locked} Hz");
    assert!(
        (free_free - 24.0).abs() < 0.5,
        "CEA free–free {free_free} Hz"
    );

    // The paper preset (Table 1) shares k, R and J_M with CEA's J_M: R²J_M = 0.1274 kg·m².
    let p = ScrewCableSea::paper().parameters;
    assert!((p.reduction * p.reduction * p.motor_inertia - 0.1274).abs() < 5e-5);
}

/// Without dry friction eq. (1) is linear, and its exact discretisation keeps the static
/// equilibrium under an external torque where the equations put it: τ_s = −τ_ext on the load,
/// μK_T·i = τ_s/R on the motor, at rest.
#[test]
fn exact_discretisation_holds_the_static_equilibrium() {
    use sinew_dynamics::Dynamics;
    let tau_ext = 0.8;
    let sea = with_external_torque(ScrewCableSea::romeo_code(), tau_ext);
    let p = sea.parameters;
    let spring = -tau_ext;
    let current = spring / (p.reduction * p.efficiency * p.torque_constant);
    let q = 0.3;
    let rest = State::from([p.reduction * (q + spring / p.stiffness), 0.0, q, 0.0]);
    for dt in [1e-4, 1e-3, 1e-2] {
        let exact = sea.zero_order_hold(dt).unwrap();
        let next = exact.step(&rest, &SVector::from([current]));
        assert!(
            (next - rest).amax() <= 1e-12 * rest.amax(),
            "dt = {dt}: {next} vs {rest}"
        );
        // A step of current leaves rest at once (the motor accelerates).
        let pushed = exact.step(&rest, &SVector::from([current + 0.1]));
        assert!(pushed[1] > 0.0);
    }
    // Dry friction or an effect make the equations nonlinear: refused, with the reason.
    assert_eq!(
        ScrewCableSea::paper()
            .zero_order_hold(1e-3)
            .unwrap_err()
            .to_string(),
        "coulomb_friction = 0.1 N·m: eq. (1) is linear only without dry friction"
    );
    let cogging = sinew_actuators::Effects {
        cogging_torque: Some(sinew_actuators::effects::CoggingTorque {
            amplitude: 0.01,
            cycles_per_revolution: 6,
            phase: 0.0,
        }),
        ..Default::default()
    };
    let with_effect = ScrewCableSea::romeo_code().with_effects(cogging).unwrap();
    assert!(matches!(
        with_effect.zero_order_hold(1e-3),
        Err(sinew_actuators::LinearModelError::EffectOn)
    ));
}
