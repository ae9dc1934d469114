//! The stiff SEA against independent truths: the docs/reference.md §2 ranges and criterion, static
//! equilibrium, the locked-output torque plant, and bad parameter files.

use std::f64::consts::PI;

use nalgebra::{Complex, SMatrix, SVector};
use sinew_actuators::{ParameterError, StiffSea};
use sinew_dynamics::{ContinuousDynamics, Discretized, Dynamics, Integrator, Linearization, Rk4};

const PRESET: &str = include_str!("../presets/stiff_sea.toml");

/// The preset text with the line of `key` replaced by `line` (or removed when `line` is empty).
fn preset_with(key: &str, line: &str) -> String {
    let mut found = false;
    let text: Vec<&str> = PRESET
        .lines()
        .map(|l| {
            if l.split_whitespace().next() == Some(key) {
                found = true;
                line
            } else {
                l
            }
        })
        .collect();
    assert!(found, "{key} not in the preset");
    text.join("\n")
}

fn simulate(
    sea: &StiffSea,
    x0: SVector<f64, 4>,
    current: f64,
    dt: f64,
    steps: usize,
) -> SVector<f64, 4> {
    let u = SVector::from([current]);
    (0..steps).fold(x0, |x, _| Rk4.integrate(sea, &x, &u, dt))
}

/// Central differences of ẋ = f(x, u) in x.
fn continuous_jacobian(
    sea: &StiffSea,
    x: &SVector<f64, 4>,
    u: &SVector<f64, 1>,
) -> SMatrix<f64, 4, 4> {
    let mut a = SMatrix::<f64, 4, 4>::zeros();
    for j in 0..4 {
        let h = 1e-6 * x[j].abs().max(1.0);
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += h;
        xm[j] -= h;
        let column: SVector<f64, 4> = (sea.derivative(&xp, u) - sea.derivative(&xm, u)) / (2.0 * h);
        a.set_column(j, &column);
    }
    a
}

/// The two eigenvalues of largest modulus (the motor-side mode when the load is locked).
fn fastest_pair(mut eig: Vec<Complex<f64>>) -> [Complex<f64>; 2] {
    eig.sort_by(|p, q| q.norm().total_cmp(&p.norm()));
    let [p, q] = [eig[0], eig[1]];
    if p.im <= q.im {
        [p, q]
    } else {
        [q, p]
    }
}

/// Roots of J s² + b s + k, lower imaginary part (or more negative real root) first.
fn quadratic_roots(j: f64, b: f64, k: f64) -> [Complex<f64>; 2] {
    let disc = b * b - 4.0 * j * k;
    if disc < 0.0 {
        let (re, im) = (-b / (2.0 * j), (-disc).sqrt() / (2.0 * j));
        [Complex::new(re, -im), Complex::new(re, im)]
    } else {
        let s = disc.sqrt();
        [
            Complex::new((-b - s) / (2.0 * j), 0.0),
            Complex::new((-b + s) / (2.0 * j), 0.0),
        ]
    }
}

/// The preset with the joint locked: a load inertia 10⁹ × J_r and no gravity.
fn locked(coulomb_friction: f64) -> StiffSea {
    let mut p = StiffSea::preset().parameters;
    p.load_inertia = 1e9 * p.reduction * p.reduction * p.motor_inertia;
    p.gravity = 0.0;
    p.coulomb_friction = coulomb_friction;
    StiffSea::new(p).unwrap()
}

#[test]
fn preset_is_stiff_and_within_the_reference_ranges() {
    let sea = StiffSea::preset();
    let p = sea.parameters;
    let reflected = p.reduction * p.reduction * p.motor_inertia;
    let natural = (p.stiffness / reflected).sqrt();
    assert!((sea.reflected_inertia() - 0.2).abs() < 1e-12);
    assert!((sea.locked_natural_frequency() - natural).abs() < 1e-12);
    // "Stiff": ω_n at or above the wanted torque bandwidth, typically ≥ 20 Hz (docs/reference.md §2).
    assert!(natural / (2.0 * PI) >= 20.0, "{} Hz", natural / (2.0 * PI));
    // The [T] ranges of docs/reference.md §2.
    assert!((1e3..=20e3).contains(&p.stiffness));
    assert!((50.0..=160.0).contains(&p.reduction));
    assert!((1e-5..=2e-4).contains(&p.motor_inertia));
    assert!((0.05..=2.0).contains(&reflected));
    assert!((0.03..=0.2).contains(&p.torque_constant));
    let rated = p.reduction * p.torque_constant * p.current_limit;
    assert!((30.0..=300.0).contains(&rated), "{rated} N·m");
    let deflection = (rated / p.stiffness).to_degrees();
    assert!((0.5..=5.0).contains(&deflection), "{deflection}°");
}

#[test]
fn spring_torque_is_stiffness_times_deflection_plus_damping() {
    let sea = StiffSea::preset();
    let delta: f64 = sea.spring_deflection(0.25, 0.002);
    assert!((delta - (0.25 / 100.0 - 0.002)).abs() < 1e-15);
    assert!((sea.spring_torque(delta, 0.0) - 5000.0 * 0.0005).abs() < 1e-12);
    assert!((sea.spring_torque(0.0f64, 0.3) - 1.0 * 0.3).abs() < 1e-12);
}

#[test]
fn at_rest_the_spring_balances_the_external_torque_and_the_current_holds_the_motor() {
    let mut sea = StiffSea::preset();
    sea.external_torque = -20.0; // N·m
    let p = sea.parameters;
    let q: f64 = 0.3; // rad
                      // Link at rest: τ_s = m g l sin q − τ_ext. Motor at rest: K_T i = τ_s / N.
    let spring = p.link_mass * p.gravity * p.link_com_distance * q.sin() - sea.external_torque;
    let current = spring / (p.reduction * p.torque_constant);
    let x = SVector::from([p.reduction * (q + spring / p.stiffness), 0.0, q, 0.0]);
    let xdot: SVector<f64, 4> = sea.derivative(&x, &SVector::from([current]));
    assert!(xdot.norm() < 1e-9, "{xdot}");
    let measured = sea.spring_torque(sea.spring_deflection(x[0], x[2]), 0.0);
    assert!((measured - spring).abs() < 1e-9);
}

#[test]
fn a_constant_current_and_external_torque_settle_where_statics_say() {
    // Dry friction off: its smooth version is a 200 N·m·s/rad damper at rest, which makes the
    // settling take minutes.
    let mut p = StiffSea::preset().parameters;
    p.coulomb_friction = 0.0;
    let mut sea = StiffSea::new(p).unwrap();
    sea.external_torque = 5.0; // N·m
    let current = -0.1; // A: N K_T i = −1 N·m
                        // The whole actuator at rest: N K_T i + τ_ext = m g l sin q.
    let gravity = p.link_mass * p.gravity * p.link_com_distance;
    let q_star =
        ((p.reduction * p.torque_constant * current + sea.external_torque) / gravity).asin();

    let x = simulate(&sea, SVector::zeros(), current, 1e-3, 30_000);
    assert!(x[1].abs() < 1e-7 && x[3].abs() < 1e-9, "not at rest: {x}");
    assert!(
        (x[2] - q_star).abs() < 1e-8,
        "q = {}, expected {q_star}",
        x[2]
    );
    let spring = sea.spring_torque(sea.spring_deflection(x[0], x[2]), 0.0);
    assert!((spring - (gravity * x[2].sin() - sea.external_torque)).abs() < 1e-6);
    assert!((p.torque_constant * current - spring / p.reduction).abs() < 1e-8);
}

#[test]
fn locked_output_resonance_is_sqrt_of_stiffness_over_reflected_inertia() {
    let sea = locked(0.0);
    let p = sea.parameters;
    let reflected = p.reduction * p.reduction * p.motor_inertia;
    let natural = (p.stiffness / reflected).sqrt();
    // J_r s² + (b_r + d_s) s + k_s with b_r = N² b_m (docs/reference.md §2, plus the spring damping).
    let damping = p.reduction * p.reduction * p.motor_damping + p.spring_damping;
    let expected = quadratic_roots(reflected, damping, p.stiffness);
    let (x, u) = (SVector::zeros(), SVector::from([0.0]));

    // Continuous Jacobian by finite differences.
    let a = continuous_jacobian(&sea, &x, &u);
    let poles = fastest_pair(a.complex_eigenvalues().iter().copied().collect());
    for (pole, truth) in poles.iter().zip(&expected) {
        assert!((pole - truth).norm() < 1e-6 * natural, "{pole} vs {truth}");
        assert!((pole.norm() - natural).abs() < 1e-6 * natural);
    }

    // The AD linearisation of the RK4 discretisation: z = e^{λ dt}.
    let dt = 1e-4;
    let mut lin = Linearization::default();
    Discretized::new(sea, Rk4, dt).linearize(&x, &u, &mut lin);
    let poles = fastest_pair(
        lin.f_x
            .complex_eigenvalues()
            .iter()
            .map(|z| z.ln() / dt)
            .collect(),
    );
    for (pole, truth) in poles.iter().zip(&expected) {
        assert!((pole - truth).norm() < 1e-6 * natural, "{pole} vs {truth}");
    }
}

#[test]
fn locked_output_torque_plant_matches_the_transfer_function() {
    // τ_s/(N K_T i) = (d_s s + k_s)/(J_r s² + (b_r + d_s) s + k_s), from the AD Jacobians.
    let sea = locked(0.0);
    let p = sea.parameters;
    let (x, u) = (SVector::zeros(), SVector::from([0.0]));
    let (a, b) = {
        // The continuous (A, B) from the explicit-Euler map x⁺ = x + h f: (f_x − I)/h, f_u/h.
        let h = 1.0;
        let mut lin = Linearization::default();
        Discretized::new(sea, sinew_dynamics::ExplicitEuler, h).linearize(&x, &u, &mut lin);
        (
            (lin.f_x - SMatrix::<f64, 4, 4>::identity()) / h,
            lin.f_u / h,
        )
    };
    // Measured torque row: τ_s = k_s(θm/N − q) + d_s(θ̇m/N − q̇).
    let n = p.reduction;
    let c = [
        p.stiffness / n,
        p.spring_damping / n,
        -p.stiffness,
        -p.spring_damping,
    ];
    let reflected = n * n * p.motor_inertia;
    let damping = n * n * p.motor_damping + p.spring_damping;
    for omega in [1.0, 50.0, sea.locked_natural_frequency(), 500.0] {
        let s = Complex::new(0.0, omega);
        let m = SMatrix::<Complex<f64>, 4, 4>::from_fn(|i, j| {
            let delta = if i == j { s } else { Complex::new(0.0, 0.0) };
            delta - a[(i, j)]
        });
        let bc = b.map(|v| Complex::new(v, 0.0));
        let response = m.lu().solve(&bc).unwrap();
        let torque: Complex<f64> = (0..4).map(|i| response[i] * c[i]).sum();
        let plant = torque / (n * p.torque_constant);
        let truth =
            (s * p.spring_damping + p.stiffness) / (s * s * reflected + s * damping + p.stiffness);
        assert!(
            (plant - truth).norm() < 1e-6 * truth.norm(),
            "ω = {omega}: {plant} vs {truth}"
        );
    }
}

#[test]
fn smooth_dry_friction_adds_its_slope_to_the_motor_damping_at_rest() {
    let sea = locked(StiffSea::preset().parameters.coulomb_friction);
    let p = sea.parameters;
    let n = p.reduction;
    // d/dv [C_f tanh(c v)] at v = 0 is c C_f: overdamped with the preset numbers.
    let damping =
        n * n * (p.motor_damping + p.sign_sharpness * p.coulomb_friction) + p.spring_damping;
    let expected = quadratic_roots(n * n * p.motor_inertia, damping, p.stiffness);
    let a = continuous_jacobian(&sea, &SVector::zeros(), &SVector::from([0.0]));
    let poles = fastest_pair(a.complex_eigenvalues().iter().copied().collect());
    let mut reals = [poles[0].re, poles[1].re];
    reals.sort_by(f64::total_cmp);
    for (pole, truth) in reals.iter().zip(&expected) {
        assert!(
            (pole - truth.re).abs() < 1e-6 * truth.norm(),
            "{pole} vs {truth}"
        );
    }
    assert!(poles.iter().all(|p| p.im.abs() < 1e-9));
}

#[test]
fn preset_round_trips_through_toml_and_loads_from_its_file() {
    let sea = StiffSea::preset();
    assert_eq!(StiffSea::from_toml_str(&sea.to_toml()).unwrap(), sea);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/presets/stiff_sea.toml");
    assert_eq!(StiffSea::from_toml_file(path).unwrap(), sea);
}

fn error_of(text: &str) -> String {
    let e = StiffSea::from_toml_str(text).unwrap_err();
    e.to_string()
}

#[test]
fn bad_files_name_the_field_and_the_value() {
    let missing = error_of(&preset_with("stiffness", ""));
    assert!(missing.contains("stiffness"), "{missing}");

    let negative = error_of(&preset_with("motor_inertia", "motor_inertia = -1e-4"));
    assert!(negative.contains("parameters.motor_inertia"), "{negative}");
    assert!(negative.contains("-0.0001"), "{negative}");

    let zero = error_of(&preset_with("reduction", "reduction = 0.0"));
    assert!(
        zero.contains("parameters.reduction") && zero.contains("= 0"),
        "{zero}"
    );

    let unknown = error_of(&preset_with(
        "gravity",
        "gravity = 9.81\nspring_preload = 3.0",
    ));
    assert!(unknown.contains("spring_preload"), "{unknown}");

    let model = error_of(&preset_with("model", "model = \"screw-cable\""));
    assert!(
        model.contains("screw-cable") && model.contains("stiff-sea"),
        "{model}"
    );
    assert!(matches!(
        StiffSea::from_toml_str(&preset_with("model", "model = \"screw-cable\"")),
        Err(ParameterError::WrongModel { .. })
    ));
}

#[test]
fn a_bad_file_on_disk_is_named_in_the_error() {
    let path = std::env::temp_dir().join(format!("sinew_stiff_sea_{}.toml", std::process::id()));
    std::fs::write(&path, preset_with("load_inertia", "load_inertia = -0.35")).unwrap();
    let e = StiffSea::from_toml_file(&path).unwrap_err();
    std::fs::remove_file(&path).unwrap();
    let text = e.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(
        text.contains("parameters.load_inertia") && text.contains("-0.35"),
        "{text}"
    );
    assert!(matches!(e, ParameterError::Invalid { .. }));
}
