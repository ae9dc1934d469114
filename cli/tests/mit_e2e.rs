//! End to end over UDP between two processes: `sinew node --protocol mit` (a simulated MIT
//! motor: 20 kHz impedance loop on the stiff-SEA preset) and the host running the
//! position_control example's MPC and Kalman filter through `MitBackend`, which sends each
//! policy's stiff-joint projection as impedance commands at 5 kHz. The step tracks within 10 %
//! of the in-process two-rate run's integrated error.

mod node_process;

use node_process::NodeProcess;
use sinew::actuators::tasks::{OutputTracking, TaskWeights};
use sinew::actuators::StiffSea;
use sinew::can::two_rate as can_two_rate;
use sinew::can::two_rate::BackendChoice;
use sinew::can::Clock;
use sinew::costs::StepReference;
use sinew::executor::two_rate::{self, TwoMassSea, MPC_DT};
use sinew::executor::{PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;

const STEP: f64 = 0.5; // rad, position_control's default
const STEP_TIME: f64 = 0.05; // s
const DURATION: f64 = 0.3; // s: the step settles in ≈ 0.05 s

fn task() -> OutputTracking<4, 1, StepReference<1>> {
    let r = StiffSea::preset().parameters.reduction;
    OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference: StepReference {
            before: SVector::from([0.0]),
            after: SVector::from([STEP]),
            step_knot: (STEP_TIME / MPC_DT).round() as usize,
        },
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2 / (r * r), 0.0, 1e2]),
        },
    }
}

/// position_control's ideal stiff-SEA run on `choice`: IAE (rad·s).
fn position_step(choice: &BackendChoice) -> f64 {
    let nominal = StiffSea::preset();
    let design = nominal.design();
    let sim = SimConfig {
        seed: 7,
        ..SimConfig::default()
    };
    let (mut time, mut q) = (Vec::new(), Vec::new());
    let record = |sample: &sinew::executor::Sample<4, 1>, joint: f64| {
        time.push(sample.time);
        q.push(joint);
    };
    match choice {
        BackendChoice::Mit(spec) => can_two_rate::run_two_rate_mit(
            spec,
            Clock::Lockstep,
            nominal,
            nominal.linear(),
            design,
            task(),
            PolicyTerms::BOTH,
            DURATION,
            record,
        ),
        _ => can_two_rate::run_two_rate_on(
            choice,
            &can_two_rate::CanOptions::default(),
            nominal,
            two_rate::estimator(nominal.linear(), design.reduction, design.stiffness, &sim)
                .unwrap(),
            SimBackend::new(nominal, sim),
            task(),
            design.current_limit,
            PolicyTerms::BOTH,
            DURATION,
            record,
        ),
    }
    .unwrap();
    two_rate::step_metrics(&time, &q, STEP, STEP_TIME).integrated_abs_error
}

#[test]
fn an_mit_motor_in_another_process_tracks_the_step_like_the_in_process_run() {
    let node = NodeProcess::spawn(["--protocol", "mit", "--actuator", "stiff-sea"]);
    let over_udp = position_step(&format!("mit-udp:{}", node.addr).parse().unwrap());
    let summary = node.finish();
    let ticks = (DURATION / 2e-4).round() as usize;
    assert!(
        summary.contains(&format!("{ticks} commands applied")),
        "{summary}"
    );

    let in_process = position_step(&BackendChoice::Sim);
    println!("IAE MIT over UDP {over_udp:.5} rad·s, in process {in_process:.5} rad·s");
    assert!(
        (over_udp - in_process).abs() <= 0.1 * in_process,
        "MIT over UDP {over_udp:.5} vs in process {in_process:.5} rad·s"
    );
}
