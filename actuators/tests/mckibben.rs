//! The McKibben pair against independent truths: the derived numbers of docs/reference.md §3, the
//! torque balance of equal pressures (found by bisection here), the pressure lags, and bad
//! parameter files.

use nalgebra::SVector;
use sinew_actuators::{McKibbenPair, ParameterError};
use sinew_dynamics::{ContinuousDynamics, Integrator, Rk4};

const PRESET: &str = include_str!("../presets/mckibben_pair.toml");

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

/// docs/reference.md §3 [S], written out here independently of the preset file.
mod source {
    pub const REST_LENGTH: f64 = 0.185; // m
    pub const BRAID_ANGLE_DEG: f64 = 20.0;
    pub const REST_RADIUS: f64 = 0.0085; // m
    pub const END_CORRECTION: f64 = 1.25;
    pub const PULLEY_RADIUS: f64 = 0.015; // m
    pub const LINK_MASS: f64 = 2.6; // kg
    pub const LINK_LENGTH: f64 = 0.32; // m
    pub const GRAVITY: f64 = 9.81; // m/s²

    /// Tondu–Lopez, unclamped: F = πr₀²P[a(1 − kε)² − b].
    pub fn force(pressure: f64, contraction: f64) -> f64 {
        let alpha = BRAID_ANGLE_DEG.to_radians();
        let (a, b) = (3.0 / alpha.tan().powi(2), 1.0 / alpha.sin().powi(2));
        std::f64::consts::PI
            * REST_RADIUS.powi(2)
            * pressure
            * (a * (1.0 - END_CORRECTION * contraction).powi(2) - b)
    }

    pub fn max_contraction() -> f64 {
        let alpha = BRAID_ANGLE_DEG.to_radians();
        let (a, b) = (3.0 / alpha.tan().powi(2), 1.0 / alpha.sin().powi(2));
        (1.0 - (b / a).sqrt()) / END_CORRECTION
    }

    /// Muscle torque minus gravity torque at θ, both muscles at `pressure`.
    pub fn net_torque(theta: f64, pressure: f64, gravity: f64) -> f64 {
        let e1 = PULLEY_RADIUS * theta / REST_LENGTH; // length l₀ − Rθ
        let e2 =
            1.0 - (REST_LENGTH * (1.0 - max_contraction()) + PULLEY_RADIUS * theta) / REST_LENGTH;
        PULLEY_RADIUS * (force(pressure, e1) - force(pressure, e2))
            - LINK_MASS * gravity * 0.5 * LINK_LENGTH * theta.sin()
    }
}

/// The root of `f` in [lo, hi] by bisection (f(lo), f(hi) of opposite signs).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    assert!(f_lo * f(hi) < 0.0, "no sign change on [{lo}, {hi}]");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn without_gravity() -> McKibbenPair {
    let mut p = *McKibbenPair::preset().parameters();
    p.gravity = 0.0;
    McKibbenPair::new(p).unwrap()
}

fn simulate(
    pair: &McKibbenPair,
    x0: SVector<f64, 4>,
    u: [f64; 2],
    dt: f64,
    steps: usize,
) -> SVector<f64, 4> {
    let u = SVector::from(u);
    (0..steps).fold(x0, |x, _| Rk4.integrate(pair, &x, &u, dt))
}

#[test]
fn derived_numbers_are_those_of_the_reference() {
    let pair = McKibbenPair::preset();
    let (a, b) = pair.braid_coefficients();
    // docs/reference.md §3: a = 22.6, b = 8.55, ε_max = 0.31 (as printed, rounded).
    assert!((a - 22.6).abs() < 0.05, "a = {a}");
    assert!((b - 8.55).abs() < 0.005, "b = {b}");
    assert!(
        (pair.max_contraction() - 0.31).abs() < 0.005,
        "{}",
        pair.max_contraction()
    );
    // 1.28 kN at 0.4 MPa and 1.92 kN at 0.6 MPa at ε = 0, i.e. 19–29 N·m on a 15 mm pulley.
    let (f4, f6): (f64, f64) = (pair.muscle_force(0.4e6, 0.0), pair.muscle_force(0.6e6, 0.0));
    assert!((f4 - 1280.0).abs() < 5.0, "{f4} N");
    assert!((f6 - 1920.0).abs() < 5.0, "{f6} N");
    assert!((0.015 * f4 - 19.0).abs() < 0.5 && (0.015 * f6 - 29.0).abs() < 0.5);
    assert!((pair.pressure_limit() - 0.4e6).abs() < 1e-9);
    assert!((pair.link_inertia() - 2.6 * 0.32 * 0.32 / 3.0).abs() < 1e-15);
    assert!((pair.max_contraction() - source::max_contraction()).abs() < 1e-12);
}

#[test]
fn force_is_tondu_lopez_where_it_pulls_and_never_pushes() {
    let pair = McKibbenPair::preset();
    let p_max = pair.pressure_limit();
    let eps_max = pair.max_contraction();
    let w = pair.parameters().force_smoothing;
    let area_pressure = std::f64::consts::PI * source::REST_RADIUS.powi(2) * p_max;
    // Well inside [.., ε_max): the source law.
    for i in 0..=100 {
        let eps = -0.1 + (eps_max - 0.05 + 0.1) * i as f64 / 100.0;
        let (model, truth) = (pair.muscle_force(p_max, eps), source::force(p_max, eps));
        assert!(
            (model - truth).abs() < 1e-9 * truth,
            "ε = {eps}: {model} vs {truth}"
        );
    }
    // At ε_max the clamp leaves at most πr₀²P·w·ln 2 (3 N of 1280 N here).
    let at_max = pair.muscle_force(p_max, eps_max);
    assert!(
        at_max > 0.0 && at_max <= area_pressure * w * 2f64.ln() * (1.0 + 1e-12),
        "{at_max}"
    );
    // A muscle cannot push: F ≥ 0 and non-increasing in ε, out to absurd contractions.
    let mut previous = f64::INFINITY;
    for i in 0..=3000 {
        let eps = -0.5 + 3.0 * i as f64 / 3000.0;
        let force = pair.muscle_force(p_max, eps);
        assert!(
            force >= 0.0 && force <= previous,
            "ε = {eps}: {force} after {previous}"
        );
        previous = force;
    }
    assert!(pair.muscle_force(p_max, 0.5) < 1e-6);
    assert!(pair.muscle_force(p_max, 2.0) < 1e-60);
}

#[test]
fn equal_pressures_without_gravity_hold_the_symmetric_angle() {
    let pair = without_gravity();
    // ε₁ = ε₂ ⟺ Rθ/l₀ = ε_max − Rθ/l₀.
    let theta = source::max_contraction() * source::REST_LENGTH / (2.0 * source::PULLEY_RADIUS);
    for pressure in [0.05e6, 0.25e6, 0.4e6] {
        let x = SVector::from([theta, 0.0, pressure, pressure]);
        assert!(
            pair.joint_torque(&x).abs() < 1e-9,
            "{}",
            pair.joint_torque(&x)
        );
        let xdot: SVector<f64, 4> = pair.derivative(&x, &SVector::from([pressure, pressure]));
        assert!(xdot.norm() < 1e-9, "{xdot}");
    }
}

#[test]
fn equal_pressures_hold_the_angle_where_muscles_balance_gravity() {
    let pair = McKibbenPair::preset();
    let symmetric = source::max_contraction() * source::REST_LENGTH / (2.0 * source::PULLEY_RADIUS);
    for pressure in [0.1e6, 0.25e6, 0.4e6] {
        let theta = bisect(
            |t| source::net_torque(t, pressure, source::GRAVITY),
            0.0,
            symmetric,
        );
        assert!(theta > 0.5 && theta < symmetric, "θ* = {theta}");
        let x = SVector::from([theta, 0.0, pressure, pressure]);
        let xdot: SVector<f64, 4> = pair.derivative(&x, &SVector::from([pressure, pressure]));
        assert!(xdot.norm() < 1e-8, "P = {pressure}: {xdot}");
        // And it is where the link settles, from 0.2 rad away, at rest, after 30 s.
        let start = SVector::from([theta + 0.2, 0.0, pressure, pressure]);
        let end = simulate(&pair, start, [pressure, pressure], 1e-3, 30_000);
        assert!(
            (end[0] - theta).abs() < 1e-8 && end[1].abs() < 1e-8,
            "P = {pressure}: {end}"
        );
    }
}

#[test]
fn joint_stiffness_at_the_symmetric_angle_grows_with_the_pressure_sum() {
    // docs/reference.md §3: ΔP drives the position, P₁ + P₂ sets the stiffness. At ε₁ = ε₂ the
    // stiffness −∂τ/∂θ is exactly proportional to P₁ + P₂.
    let pair = without_gravity();
    let theta = pair.max_contraction() * source::REST_LENGTH / (2.0 * source::PULLEY_RADIUS);
    let stiffness = |p1: f64, p2: f64| {
        let h = 1e-6;
        let torque = |t: f64| pair.joint_torque(&SVector::from([t, 0.0, p1, p2]));
        -(torque(theta + h) - torque(theta - h)) / (2.0 * h)
    };
    let base = stiffness(0.25e6, 0.25e6);
    assert!(base > 0.0);
    assert!((stiffness(0.35e6, 0.15e6) - base).abs() < 1e-6 * base);
    assert!((stiffness(0.4e6, 0.4e6) - base * 0.8 / 0.5).abs() < 1e-6 * base);
}

#[test]
fn pressures_reach_63_percent_of_a_step_after_one_time_constant() {
    let pair = McKibbenPair::preset();
    let p_max = pair.pressure_limit();
    let x0 = SVector::from([1.0, 0.0, 0.0, 0.0]);
    let target = 1.0 - (-1.0f64).exp(); // 0.632
    for (index, tau) in [(2, 0.18), (3, 0.13)] {
        let steps = 1000;
        let x = simulate(&pair, x0, [p_max, p_max], tau / steps as f64, steps);
        let fraction = x[index] / p_max;
        assert!(
            (fraction - target).abs() < 1e-9,
            "P{} at τ = {tau}: {fraction}",
            index - 1
        );
        assert!((fraction - 0.632).abs() < 5e-4);
    }
}

#[test]
fn preset_round_trips_through_toml_and_loads_from_its_file() {
    let pair = McKibbenPair::preset();
    assert_eq!(McKibbenPair::from_toml_str(&pair.to_toml()).unwrap(), pair);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/presets/mckibben_pair.toml");
    assert_eq!(McKibbenPair::from_toml_file(path).unwrap(), pair);
}

fn error_of(text: &str) -> String {
    McKibbenPair::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn bad_files_name_the_field_and_the_value() {
    let missing = error_of(&preset_with("rest_radius", ""));
    assert!(missing.contains("rest_radius"), "{missing}");

    let negative = error_of(&preset_with("link_mass", "link_mass = -2.6"));
    assert!(
        negative.contains("parameters.link_mass") && negative.contains("-2.6"),
        "{negative}"
    );

    let zero = error_of(&preset_with("pulley_radius", "pulley_radius = 0.0"));
    assert!(
        zero.contains("parameters.pulley_radius") && zero.contains("= 0"),
        "{zero}"
    );

    // 60° > 54.7°: no force at rest (a < b).
    let angle = error_of(&preset_with(
        "braid_angle",
        "braid_angle = 1.0471975511965976",
    ));
    assert!(
        angle.contains("parameters.braid_angle") && angle.contains("1.047"),
        "{angle}"
    );

    let unknown = error_of(&preset_with(
        "gravity",
        "gravity = 9.81\nbase_pressure = 250000.0",
    ));
    assert!(unknown.contains("base_pressure"), "{unknown}");

    let text = preset_with("model", "model = \"stiff-sea\"");
    let model = error_of(&text);
    assert!(
        model.contains("stiff-sea") && model.contains("mckibben-pair"),
        "{model}"
    );
    assert!(matches!(
        McKibbenPair::from_toml_str(&text),
        Err(ParameterError::WrongModel { .. })
    ));
}

#[test]
fn a_bad_file_on_disk_is_named_in_the_error() {
    let path = std::env::temp_dir().join(format!("sinew_mckibben_{}.toml", std::process::id()));
    std::fs::write(
        &path,
        preset_with("agonist_time_constant", "agonist_time_constant = -0.18"),
    )
    .unwrap();
    let e = McKibbenPair::from_toml_file(&path).unwrap_err();
    std::fs::remove_file(&path).unwrap();
    let text = e.to_string();
    assert!(text.contains(&path.display().to_string()), "{text}");
    assert!(
        text.contains("parameters.agonist_time_constant") && text.contains("-0.18"),
        "{text}"
    );
}

#[test]
fn automatic_derivatives_match_finite_differences_across_the_clamp() {
    use sinew_dynamics::{check, Discretized, Dynamics, Linearization};
    let model = Discretized::new(McKibbenPair::preset(), Rk4, 0.01);
    let u = SVector::from([0.3e6, 0.1e6]);
    // θ = 0 puts the antagonist at ε_max (the clamp), θ < 0 beyond it, θ = 4 the agonist.
    for theta in [-0.2, -0.02, 0.0, 0.02, 1.2, 4.0] {
        let x = SVector::from([theta, 0.5, 0.2e6, 0.25e6]);
        let mut ad = Linearization::default();
        model.linearize(&x, &u, &mut ad);
        assert!(ad.is_finite());
        let fd = check::finite_difference_linearization(&model, &x, &u, 1e-6);
        let error = check::max_relative_error(ad.f_x.as_slice(), fd.f_x.as_slice()).max(
            check::max_relative_error(ad.f_u.as_slice(), fd.f_u.as_slice()),
        );
        assert!(error < 1e-6, "θ = {theta}: {error}");
    }
}
