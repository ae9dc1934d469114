//! Each of the nine switchable effects of ScrewCableSea changes derivative() by exactly the
//! term its doc comment states, computed here from the effect's parameters and the state, and
//! touches nothing else. With every effect off the derivative is eq. (1), written out here.
//!
//! Conventions of the docs used below: sgn(v) is the smooth sign tanh(c·v) with c the
//! `sign_sharpness` (paper: "a smooth version of the sign function (i.e. a hyperbolic
//! tangent)"); a friction *level* opposes the motion, entering eq. (1a) as −level·sgn(θ̇m).

use nalgebra::SVector;
use sinew_actuators::effects::{
    AsymmetricStiffness, Backlash, CoggingTorque, CurrentLag, HardeningSpring, LoadCoulombFriction,
    LoadDependentFriction, PositionDependentFriction, StribeckFriction,
};
use sinew_actuators::{Effects, ScrewCableParameters, ScrewCableSea};
use sinew_dynamics::ContinuousDynamics;

type State = SVector<f64, 4>;

fn derivative(sea: &ScrewCableSea, x: &State, current: f64) -> State {
    sea.derivative(x, &SVector::from([current]))
}

/// Eq. (1) written out, with sgn(v) = tanh(c v):
/// J_M θ̈m = μK_T i − (k/R)(θm/R − q) − d_M θ̇m − C_f sgn(θ̇m)
/// J_L q̈  = τ_ext + k(θm/R − q) − d_L q̇
/// Returns ẋ and, per component, the sum of the magnitudes of its terms (the scale against
/// which roundoff is measured).
fn eq_1(p: &ScrewCableParameters, tau_ext: f64, x: &State, i: f64) -> (State, State) {
    let [theta, theta_dot, q, q_dot] = [x[0], x[1], x[2], x[3]];
    let delta = theta / p.reduction - q;
    let motor_terms = [
        p.efficiency * p.torque_constant * i,
        -p.stiffness / p.reduction * delta,
        -p.motor_damping * theta_dot,
        -p.coulomb_friction * (p.sign_sharpness * theta_dot).tanh(),
    ];
    let joint_terms = [tau_ext, p.stiffness * delta, -p.load_damping * q_dot];
    let sum = |t: &[f64]| t.iter().sum::<f64>();
    let size = |t: &[f64]| t.iter().map(|v| v.abs()).sum::<f64>();
    (
        SVector::from([
            theta_dot,
            sum(&motor_terms) / p.motor_inertia,
            q_dot,
            sum(&joint_terms) / p.load_inertia,
        ]),
        SVector::from([
            theta_dot.abs(),
            size(&motor_terms) / p.motor_inertia,
            q_dot.abs(),
            size(&joint_terms) / p.load_inertia,
        ]),
    )
}

fn assert_eq_1(what: &str, code: &State, expected: &(State, State)) {
    let (value, scale) = expected;
    for j in 0..4 {
        assert!(
            (code[j] - value[j]).abs() <= 1e-12 * scale[j],
            "{what}: component {j}: {} vs eq. (1) {} (scale {})",
            code[j],
            value[j],
            scale[j]
        );
    }
}

/// A moving, deflected state: θ̇m = 0.7 rad/s (inside the tanh transition at c = 1, so the
/// smoothing is exercised), δ = θm/R − q ≈ 9.5e-3 rad, τ_s ≈ 5.6 N·m.
fn state() -> State {
    SVector::from([1.3, 0.7, 0.004, -0.2])
}

const CURRENT: f64 = 1.7;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn with_every_effect_off_the_derivative_is_eq_1() {
    let states = [
        state(),
        SVector::from([0.0, 0.0, 0.0, 0.0]),
        SVector::from([-2.0, -35.0, 0.05, 3.0]),
        SVector::from([10.0, 1e-3, 0.1, -1e-3]),
    ];
    for (name, base) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        assert!(
            base.effects.enabled().is_empty(),
            "{name} switches effects on"
        );
        for tau_ext in [0.0, 2.5] {
            let mut sea = base;
            sea.external_torque = tau_ext;
            for x in &states {
                for i in [0.0, CURRENT, -0.6] {
                    let code = derivative(&sea, x, i);
                    let expected = eq_1(&sea.parameters, tau_ext, x, i);
                    assert_eq_1(
                        &format!("{name}, τ_ext {tau_ext}, x {x:?}, i {i}"),
                        &code,
                        &expected,
                    );
                }
            }
        }
    }
}

/// What switching one effect on must do to the 4-state derivative: the added motor-side torque
/// (N·m, in eq. 1a), the added load-side torque (N·m, in eq. 1b), and the change of the spring
/// torque τ_s (N·m, which enters 1a as −Δτ_s/R and 1b as +Δτ_s).
#[derive(Default)]
struct Change {
    motor_torque: f64,
    load_torque: f64,
    spring_torque: f64,
}

/// One effect, and the change its doc comment states at `x` (parameters p, smooth sign c).
fn cases(p: &ScrewCableParameters, x: &State) -> Vec<(&'static str, Effects, Change)> {
    let [theta, theta_dot, q, q_dot] = [x[0], x[1], x[2], x[3]];
    let c = p.sign_sharpness;
    let sgn_motor = (c * theta_dot).tanh();
    let delta = theta / p.reduction - q;
    let tau_s = p.stiffness * delta;
    let none = Effects::default();
    let mut out = Vec::new();

    // "the motor-side Coulomb level becomes C_f + a·sin(nφ) + b·cos(nφ), φ = θm/screw_ratio"
    let (n, a, b, ratio) = (3, 0.04, -0.025, 2.5);
    let phi = theta / ratio;
    out.push((
        "position_dependent_friction",
        Effects {
            position_dependent_friction: Some(PositionDependentFriction {
                harmonic: n,
                sin_amplitude: a,
                cos_amplitude: b,
                screw_ratio: ratio,
            }),
            ..none
        },
        Change {
            motor_torque: -(a * (n as f64 * phi).sin() + b * (n as f64 * phi).cos()) * sgn_motor,
            ..Change::default()
        },
    ));

    // "(F_s − F_c)·exp(−(θ̇m/v_s)²) added to the dry-friction level"
    // (v_s scaled to the state so that the bump is neither 1 nor lost.)
    let (excess, vs) = (0.05, 1.2 * theta_dot.abs());
    out.push((
        "stribeck_friction",
        Effects {
            stribeck_friction: Some(StribeckFriction {
                stiction_excess: excess,
                stribeck_velocity: vs,
            }),
            ..none
        },
        Change {
            motor_torque: -excess * (-(theta_dot / vs).powi(2)).exp() * sgn_motor,
            ..Change::default()
        },
    ));

    // "− F_L·sgn(q̇) on the load side", the sign smoothed as tanh(c·|R|·q̇).
    let fl = 0.9;
    out.push((
        "load_coulomb_friction",
        Effects {
            load_coulomb_friction: Some(LoadCoulombFriction { coulomb: fl }),
            ..none
        },
        Change {
            load_torque: -fl * (c * p.reduction.abs() * q_dot).tanh(),
            ..Change::default()
        },
    ));

    // "c₁·|τ_s|/|R| added to the dry-friction level"
    let c1 = 0.12;
    out.push((
        "load_dependent_friction",
        Effects {
            load_dependent_friction: Some(LoadDependentFriction { coefficient: c1 }),
            ..none
        },
        Change {
            motor_torque: -c1 * tau_s.abs() / p.reduction.abs() * sgn_motor,
            ..Change::default()
        },
    ));

    // "+ A·sin(N_c θm + ψ) on the motor side"
    let (amp, nc, psi) = (0.03, 12, -0.4);
    out.push((
        "cogging_torque",
        Effects {
            cogging_torque: Some(CoggingTorque {
                amplitude: amp,
                cycles_per_revolution: nc,
                phase: psi,
            }),
            ..none
        },
        Change {
            motor_torque: amp * (nc as f64 * theta + psi).sin(),
            ..Change::default()
        },
    ));

    // "τ_s = k·δ + (Δ/2)·|δ|"
    let diff = 150.0;
    out.push((
        "asymmetric_stiffness",
        Effects {
            asymmetric_stiffness: Some(AsymmetricStiffness {
                stiffness_difference: diff,
            }),
            ..none
        },
        Change {
            spring_torque: 0.5 * diff * delta.abs(),
            ..Change::default()
        },
    ));

    // "τ_s = k·δ + k₃·δ³", k₃ such that the cubic term is half the linear one.
    let k3 = 0.5 * p.stiffness / (delta * delta);
    out.push((
        "hardening_spring",
        Effects {
            hardening_spring: Some(HardeningSpring {
                cubic_stiffness: k3,
            }),
            ..none
        },
        Change {
            spring_torque: k3 * delta.powi(3),
            ..Change::default()
        },
    ));

    // "τ_s = k·dz(δ; β)": |δ| is 700 smoothing widths beyond β, so dz = δ ∓ β to roundoff
    // (the softplus tail there is e^(−700)).
    let (beta, width) = (0.3 * delta.abs(), 1e-3 * delta.abs());
    out.push((
        "backlash",
        Effects {
            backlash: Some(Backlash {
                half_width: beta,
                smoothing: width,
            }),
            ..none
        },
        Change {
            spring_torque: p.stiffness * (delta - beta * delta.signum()) - tau_s,
            ..Change::default()
        },
    ));
    out
}

/// Checks `on − off` against the stated change, component by component.
fn check_change(name: &str, p: &ScrewCableParameters, off: &State, on: &State, change: &Change) {
    let motor = (change.motor_torque - change.spring_torque / p.reduction) / p.motor_inertia;
    let load = (change.load_torque + change.spring_torque) / p.load_inertia;
    let expected = [0.0, motor, 0.0, load];
    for j in 0..4 {
        let actual = on[j] - off[j];
        if expected[j] == 0.0 {
            // The effect-free model takes eq. (1)'s fast path, which multiplies by the
            // reciprocal inertias where the general form divides: equal to rounding.
            assert!(
                on[j] == off[j] || rel(on[j], off[j]) < 1e-14,
                "{name}: component {j} must be untouched ({} vs {})",
                on[j],
                off[j]
            );
        } else {
            // Sensitivity guard: the term is not lost in the rest of the equation.
            assert!(
                expected[j].abs() > 1e-3 * off[j].abs(),
                "{name}: term too small to test"
            );
            assert!(
                rel(actual, expected[j]) < 1e-12,
                "{name}: component {j} changed by {actual:e}, the doc says {:e} (rel {:e})",
                expected[j],
                rel(actual, expected[j])
            );
        }
    }
}

#[test]
fn each_effect_adds_exactly_its_documented_term() {
    let mut covered = Vec::new();
    for (preset, base) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        let mut base = base;
        base.external_torque = 1.2;
        // τ_s ≈ 5.6 N·m, then θ̇m < 0, then a small τ_s ≈ 0.35 N·m, then δ < 0.
        let states = [
            state(),
            SVector::from([1.3, -2.5, 0.004, 0.05]),
            SVector::from([0.44, 0.7, 0.004, -0.2]),
            SVector::from([0.1, 1.1, 0.008, 0.3]),
        ];
        for x in states {
            let off = derivative(&base, &x, CURRENT);
            for (name, effects, change) in cases(&base.parameters, &x) {
                let sea = base.with_effects(effects).unwrap();
                assert_eq!(sea.effects.enabled(), vec![name]);
                let on = derivative(&sea, &x, CURRENT);
                check_change(
                    &format!("{preset} {name} at {x:?}"),
                    &sea.parameters,
                    &off,
                    &on,
                    &change,
                );
                covered.push(name);
            }
        }
    }
    covered.push("current_lag"); // tested below, in the 5-state form
    for name in Effects::NAMES {
        assert!(covered.contains(&name), "no test for the effect {name}");
    }
}

#[test]
fn asymmetric_stiffness_is_k_plus_and_k_minus_on_each_side() {
    // The doc's primary statement: k₊ = k + Δ/2 for δ > 0, k₋ = k − Δ/2 for δ < 0.
    let diff = 200.0;
    let sea = ScrewCableSea::paper()
        .with_effects(Effects {
            asymmetric_stiffness: Some(AsymmetricStiffness {
                stiffness_difference: diff,
            }),
            ..Effects::default()
        })
        .unwrap();
    let k = sea.parameters.stiffness;
    for delta in [0.02, 3e-3, -3e-3, -0.02] {
        let stiffness = if delta > 0.0 {
            k + diff / 2.0
        } else {
            k - diff / 2.0
        };
        let torque: f64 = sea.spring_torque(delta);
        assert!(
            rel(torque, stiffness * delta) < 1e-12,
            "δ = {delta}: {torque}"
        );
    }
}

#[test]
fn backlash_is_a_dead_zone() {
    let (beta, width) = (0.003, 3e-6);
    let sea = ScrewCableSea::paper()
        .with_effects(Effects {
            backlash: Some(Backlash {
                half_width: beta,
                smoothing: width,
            }),
            ..Effects::default()
        })
        .unwrap();
    let k = sea.parameters.stiffness;
    // Inside |δ| < β (≥ 300 widths from the edges) the spring transmits nothing.
    for delta in [0.0, 1e-3, -2e-3] {
        let torque: f64 = sea.spring_torque(delta);
        assert!(
            torque.abs() < k * width * 1e-100,
            "δ = {delta}: τ_s = {torque:e}"
        );
    }
    // Outside, k(δ ∓ β).
    for delta in [0.01, -0.01, 0.0045] {
        let torque: f64 = sea.spring_torque(delta);
        let expected = k * (delta - beta * delta.signum());
        assert!(
            rel(torque, expected) < 1e-12,
            "δ = {delta}: {torque} vs {expected}"
        );
    }
    // At the edge δ = β, the smoothing width·ln(1 + e^0) = width·ln 2 (smooth_relu's doc).
    let torque: f64 = sea.spring_torque(beta);
    assert!(
        rel(torque, k * width * std::f64::consts::LN_2) < 1e-9,
        "{torque:e}"
    );
}

#[test]
fn current_lag_adds_the_current_state() {
    let tau_c = 8e-5;
    for (preset, base) in [
        ("paper", ScrewCableSea::paper()),
        ("romeo_code", ScrewCableSea::romeo_code()),
    ] {
        let mut base = base;
        base.external_torque = -0.4;
        let lagged = base
            .with_effects(Effects {
                current_lag: Some(CurrentLag {
                    time_constant: tau_c,
                }),
                ..Effects::default()
            })
            .unwrap();
        assert_eq!(lagged.effects.enabled(), vec!["current_lag"]);
        assert_eq!(lagged.state_dimension(), 5);
        assert_eq!(base.state_dimension(), 4);
        let x4 = state();
        let (current, command) = (0.9, -0.3);
        let x5 = SVector::from([x4[0], x4[1], x4[2], x4[3], current]);
        let u = SVector::from([command]);
        let on: SVector<f64, 5> = lagged.derivative(&x5, &u);
        let off: SVector<f64, 5> = base.derivative(&x5, &u);

        // The motor runs on the state current i, not on the command u: eq. (1) at i.
        let expected = eq_1(&lagged.parameters, lagged.external_torque, &x4, current);
        assert_eq_1(preset, &on.fixed_rows::<4>(0).into_owned(), &expected);
        // Switching the lag on leaves the mechanics untouched.
        for j in 0..4 {
            assert_eq!(on[j], off[j], "{preset}: component {j}");
        }
        // di/dt = (u − i)/τ_c; off, the 5-state form tracks u with its documented 1 µs.
        assert!(
            rel(on[4], (command - current) / tau_c) < 1e-12,
            "{preset}: {}",
            on[4]
        );
        assert!(
            rel(off[4], (command - current) / 1e-6) < 1e-12,
            "{preset}: {}",
            off[4]
        );

        // The 4-state form has no current state and applies the command directly.
        let direct = derivative(&lagged, &x4, command);
        assert_eq!(direct, derivative(&base, &x4, command));
        assert!(
            rel(direct[1], on[1]) > 1e-3,
            "the state current must matter"
        );
    }
}
