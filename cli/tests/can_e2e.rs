//! End to end over UDP between two processes: `sinew node` (the board: 5 kHz feedback law,
//! Kalman filter, simulated screw-cable plant) and the host running the position_control
//! example's MPC at 1 kHz through a `CanBackend`. The step tracks within 10 % of the in-process
//! simulation's integrated error, and the board's candump log holds the knots the host sent.

mod node_process;

use node_process::NodeProcess;
use sinew::actuators::tasks;
use sinew::can::candump::parse_line;
use sinew::can::protocol::{decode, Message};
use sinew::can::two_rate as can_two_rate;
use sinew::can::two_rate::BackendChoice;
use sinew::costs::StepReference;
use sinew::executor::two_rate::{self, MPC_DT};
use sinew::executor::{PolicyTerms, SimBackend, SimConfig};
use sinew::prelude::*;

const STEP: f64 = 0.5; // rad, position_control's default
const STEP_TIME: f64 = 0.05; // s
const DURATION: f64 = 0.6; // s: the step settles in ≈ 0.34 s

/// position_control's ideal run (`ideal_ff_fb`) on `choice`: (IAE (rad·s), knots sent).
fn position_step(choice: &BackendChoice) -> f64 {
    let nominal = ScrewCableSea::paper();
    let mut linear = nominal;
    linear.parameters.coulomb_friction = 0.0;
    let p = nominal.parameters;
    let reference = StepReference {
        before: SVector::from([0.0]),
        after: SVector::from([STEP]),
        step_knot: (STEP_TIME / MPC_DT).round() as usize,
    };
    let sim = SimConfig {
        seed: 7,
        ..SimConfig::default()
    };
    let estimator = two_rate::estimator(linear, p.reduction, p.stiffness, &sim).unwrap();
    let (mut time, mut q) = (Vec::new(), Vec::new());
    can_two_rate::run_two_rate_on(
        choice,
        &can_two_rate::CanOptions::default(),
        nominal,
        estimator,
        SimBackend::new(nominal, sim),
        tasks::position(&nominal, reference),
        p.current_limit,
        PolicyTerms::BOTH,
        DURATION,
        |sample, joint| {
            time.push(sample.time);
            q.push(joint);
        },
    )
    .unwrap();
    two_rate::step_metrics(&time, &q, STEP, STEP_TIME).integrated_abs_error
}

#[test]
fn two_processes_over_udp_track_the_step_like_the_in_process_simulation() {
    let log = std::env::temp_dir().join(format!("sinew_can_e2e_{}.log", std::process::id()));
    let node = NodeProcess::spawn([std::ffi::OsStr::new("--log"), log.as_os_str()]);
    let over_can = position_step(&format!("can-udp:{}", node.addr).parse().unwrap());
    let summary = node.finish();
    assert!(summary.contains("policies applied"), "{summary}");

    let in_process = position_step(&BackendChoice::Sim);
    println!("IAE over UDP {over_can:.5} rad·s, in process {in_process:.5} rad·s");
    assert!(
        (over_can - in_process).abs() <= 0.1 * in_process,
        "over UDP {over_can:.5} vs in process {in_process:.5} rad·s"
    );

    // The board's log: every line parses, and it holds one 3-knot publication per MPC tick.
    let text = std::fs::read_to_string(&log).unwrap();
    let _ = std::fs::remove_file(&log);
    let mut knots = 0;
    let mut sequences = std::collections::BTreeSet::new();
    for line in text.lines() {
        let (_, iface, frame) = parse_line(line).unwrap();
        assert_eq!(iface, "can0");
        if let Ok((_, Message::Knot(k))) = decode(&frame) {
            knots += 1;
            sequences.insert(k.sequence);
            assert_eq!(k.count, 3);
        }
    }
    let ticks = (DURATION / MPC_DT).round() as usize;
    assert_eq!(knots, 3 * ticks);
    assert_eq!(sequences.len(), ticks);
}
