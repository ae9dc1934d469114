//! Records a short host ↔ board session as a candump log and writes what was sent, for the
//! cantools check (`can/scripts/check_candump.py`, run by CI):
//!
//!     cargo run -p sinew-can --example record_candump -- OUT_DIR
//!
//! The host enables a virtual screw-cable board in lock-step, publishes three policies and
//! runs 3 ms. `OUT_DIR/traffic.log` is the host's log (both directions);
//! `OUT_DIR/expected.jsonl` has one line per logged frame: its id and the physical value of
//! every DBC signal. For knot frames these come from the published policies themselves
//! (f64, before the f32 encoding); for the other frames from the message structs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use nalgebra::{SMatrix, SVector};
use sinew_actuators::ScrewCableSea;
use sinew_can::candump::{parse_line, CandumpWriter, LogError};
use sinew_can::dbc::field_values;
use sinew_can::node::{Node, NodeConfig};
use sinew_can::profile::FrameProfile;
use sinew_can::protocol::{decode, DecodeError, Message, NodeId};
use sinew_can::{CanBackend, CanBackendConfig, InProcess, Logged, TransportError};
use sinew_executor::{
    sim_estimator, Backend, BackendError, FeedbackLaw, Policy, PolicyError, SafeMode, SimBackend,
    SimConfig,
};

/// Why the session could not be recorded.
#[derive(Debug, thiserror::Error)]
enum RecordError {
    /// No output folder on the command line.
    #[error("usage: record_candump OUT_DIR")]
    Usage,
    /// A file or folder could not be read or written.
    #[error("{path}: {source}", path = .path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The candump log could not be opened.
    #[error("opening the candump log: {0}")]
    OpenLog(#[from] TransportError),
    /// A policy of the session is invalid.
    #[error("a policy of the session: {0}")]
    Policy(#[from] PolicyError),
    /// The host's link to the board failed.
    #[error("the host's link to the board: {0}")]
    Link(#[from] BackendError),
    /// The virtual board's thread panicked.
    #[error("the board thread panicked")]
    Board,
    /// A line of the recorded log does not parse.
    #[error("reading back the log: {0}")]
    ParseLog(#[from] LogError),
    /// A recorded frame does not decode.
    #[error("decoding a recorded frame: {0}")]
    Decode(#[from] DecodeError),
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RecordError + '_ {
    move |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("record_candump: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), RecordError> {
    let out = PathBuf::from(std::env::args().nth(1).ok_or(RecordError::Usage)?);
    std::fs::create_dir_all(&out).map_err(io(&out))?;
    let log_path = out.join("traffic.log");
    let id = NodeId::new(1).expect("1 is a node id");

    let (host_end, mut board_end) = InProcess::pair();
    let board = std::thread::spawn(move || {
        let plant = ScrewCableSea::paper();
        let p = plant.parameters;
        let sim = SimConfig::default();
        let estimator = sim_estimator(plant, p.reduction, p.stiffness, &sim, 5000.0).unwrap();
        let law =
            FeedbackLaw::symmetric(SVector::from([p.current_limit]), SafeMode::ZeroInput).unwrap();
        let mut node = Node::new(
            NodeConfig::new(id),
            FrameProfile::two_mass(),
            law,
            estimator,
            SimBackend::new(plant, sim),
        )
        .unwrap();
        node.run_lockstep(&mut board_end, Duration::from_millis(300))
            .unwrap();
    });
    let link = Logged::new(host_end, CandumpWriter::create(&log_path, "can0")?);
    let mut can = CanBackend::connect(
        CanBackendConfig::new("knee", id),
        FrameProfile::two_mass(),
        link,
    )?;
    let mut policies = Vec::new();
    for n in 0..3u32 {
        let t0 = n as f64 * 1e-3;
        let u: Vec<_> = (0..4)
            .map(|k| SVector::from([0.25 * k as f64 - 0.4 + 0.01 * n as f64]))
            .collect();
        let x: Vec<_> = (0..5)
            .map(|k| SVector::from([0.9 * k as f64, 12.5 - k as f64, 0.0093 * k as f64, 0.11]))
            .collect();
        let gains: Vec<_> = (0..4)
            .map(|k| SMatrix::<f64, 1, 4>::from_row_slice(&[-2.5 - k as f64, -0.031, -241.7, -3.3]))
            .collect();
        let policy: Policy<4, 1, 8> = Policy::from_slices(t0, 1e-3, n + 1, &u, &x, &gains)?;
        can.send_policy(&policy)?;
        policies.push(policy);
        can.advance_to(t0 + 1e-3)?;
        can.read()?;
    }
    can.disable()?;
    drop(can); // flushes the log
    board.join().map_err(|_| RecordError::Board)?;

    let mut expected = String::new();
    for line in std::fs::read_to_string(&log_path)
        .map_err(io(&log_path))?
        .lines()
    {
        let (_, _, frame) = parse_line(line)?;
        let (_, message) = decode(&frame)?;
        let mut values = field_values(&message);
        if let Message::Knot(k) = message {
            // The values the host meant to send: the policy's own.
            let policy = &policies[k.sequence as usize - 1];
            let i = k.index as usize;
            let state = policy.states()[i];
            let gain = policy.gains()[i.min(policy.len() - 1)];
            for (name, value) in values.iter_mut() {
                *value = match *name {
                    "start_time" => policy.start_time(),
                    "knot_period" => policy.knot_period(),
                    "u_ff" => policy.feedforward()[i.min(policy.len() - 1)][0],
                    "x_motor_angle" => state[0],
                    "x_motor_velocity" => state[1],
                    "x_joint_angle" => state[2],
                    "x_joint_velocity" => state[3],
                    "k_motor_angle" => gain[(0, 0)],
                    "k_motor_velocity" => gain[(0, 1)],
                    "k_joint_angle" => gain[(0, 2)],
                    "k_joint_velocity" => gain[(0, 3)],
                    _ => *value,
                };
            }
        }
        let signals: Vec<String> = values
            .iter()
            .map(|(n, v)| format!("\"{n}\": {v:e}"))
            .collect();
        expected.push_str(&format!(
            "{{\"id\": {}, \"signals\": {{{}}}}}\n",
            frame.id(),
            signals.join(", ")
        ));
    }
    let expected_path = out.join("expected.jsonl");
    std::fs::write(&expected_path, expected).map_err(io(&expected_path))?;
    println!(
        "wrote {} and {}",
        log_path.display(),
        out.join("expected.jsonl").display()
    );
    Ok(())
}
