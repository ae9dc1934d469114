//! The `servo-pendulum` model of the identify crate deployed two-rate through the generic
//! executor (`examples/servo_pendulum.rs`): its continuous transcription is the identify
//! model's equations, and on a plant with k_t −20 %, mass +20 % and twice the dry friction
//! the MPC's feedforward and the board's feedback together beat either alone.

#[path = "../examples/servo_pendulum.rs"]
#[allow(dead_code)]
mod servo;

use servo::ServoPendulum;
use sinew::executor::PolicyTerms;
use sinew::identify::model::Parametric;
use sinew::identify::servo::ServoPendulum as IdentifiedServo;
use sinew::prelude::*;

/// The example's acceleration (rad/s²) against the identify model's discrete step over
/// dt → 0, in slip (|q̇| ≥ 0.5 rad/s, where the example's tanh(20 q̇) dry friction is the
/// identify model's full budget to 1e-8) and with the duty both inside and at its clip.
#[test]
fn the_transcription_is_the_identify_models_equations() {
    let example = ServoPendulum::nominal();
    let model = IdentifiedServo::nominal();
    let theta: Vec<f64> = model.parameters().iter().map(|p| p.start).collect();
    assert_eq!(theta[3], 0.0, "the example has no angle offset");
    let constants = [example.kp, example.vin, example.mass, example.length];
    let dt = 1e-8;
    let mut checked = 0;
    for q in [-1.2, -0.3, 0.0, 0.4, 1.1] {
        for dq in [-3.0, -0.5, 0.5, 2.0] {
            for goal_offset in [-0.5, -1e-3, 2e-3, 0.8] {
                let x = SVector::from([q, dq]);
                let goal = q + goal_offset;
                let derivative = example.derivative(&x, &SVector::from([goal]));
                let next = model.step(&theta, &constants, &x, &[goal, 1.0], dt);
                let acceleration = (next[1] - dq) / dt;
                assert!(
                    (acceleration - derivative[1]).abs() < 1e-4 * derivative[1].abs().max(1.0),
                    "q {q}, q̇ {dq}, goal {goal}: {acceleration} vs {} rad/s²",
                    derivative[1]
                );
                assert!((next[0] - q) / dt - dq < 1e-5 * dq.abs().max(1.0));
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 80);
}

#[test]
fn feedforward_and_feedback_together_beat_either_alone_on_the_biased_servo() {
    let nominal = ServoPendulum::nominal();
    let biased = nominal.biased();
    let target = 0.5;
    let duration = 1.5;
    let ff = PolicyTerms {
        feedforward: true,
        feedback: false,
    };
    let fb = PolicyTerms {
        feedforward: false,
        feedback: true,
    };
    let run = |real, terms| {
        let (trace, stats) = servo::deploy(nominal, real, target, terms, duration).unwrap();
        assert_eq!(stats.mpc_errors, 0);
        // Only the ticks before the first policy arrives: 1 ms compute + 1 ms bus delay at
        // 1 kHz feedback.
        assert!(
            stats.safe_commands <= 2,
            "{} safe commands",
            stats.safe_commands
        );
        servo::step_figures(&trace, target)
    };
    let (ideal_steady, _, ideal_iae) = run(nominal, PolicyTerms::BOTH);
    let (_, _, ff_iae) = run(biased, ff);
    let (_, _, fb_iae) = run(biased, fb);
    let (both_steady, _, both_iae) = run(biased, PolicyTerms::BOTH);
    println!(
        "IAE (rad·s): ideal {ideal_iae:.4}, biased ff {ff_iae:.4}, fb {fb_iae:.4}, ff+fb {both_iae:.4}; steady (mrad): ideal {:.2}, biased ff+fb {:.2}",
        ideal_steady * 1e3,
        both_steady * 1e3
    );
    assert!(both_iae < ff_iae, "ff+fb {both_iae} vs ff {ff_iae}");
    assert!(both_iae < fb_iae, "ff+fb {both_iae} vs fb {fb_iae}");
    // Both settle on the target to within the encoder's resolution (2π/4096 rad): one count
    // on the nominal plant, two on the biased one.
    let count = std::f64::consts::TAU / 4096.0;
    assert!(ideal_steady < count, "{ideal_steady} rad");
    assert!(both_steady < 2.0 * count, "{both_steady} rad");
}
