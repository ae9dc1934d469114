//! Position control of a series-elastic actuator with the two-rate scheme of the paper
//! (§3.3, Fig. 8–10): a DDP running as MPC at 1 kHz publishes u*, x* and the Riccati gains; the
//! feedback law at 5 kHz computes the current from a Kalman estimate of the encoders; the plant
//! is integrated at 20 kHz with quantised encoders and current noise. A step from 0 to 0.5 rad,
//! on the ideal plant with feedforward + feedback, and on a plant whose parameters are biased by
//! up to ±50 % (seeded) with feedforward only, feedback only, and both.
//!
//!     cargo run --release --example position_control -- --out out/position_control
//!
//! With `--actuator mckibben` the plant is the antagonistic McKibben pair (x = [θ, θ̇, P₁, P₂],
//! u = the two pressure references in [0, P_max]): the step starts at rest at the pair's
//! equal-pressure angle 1.90 rad (held against gravity at 0.2 MPa mean pressure) and goes to
//! 1.90 rad + `--step`; the board estimates θ̇ and the pressures from the joint encoder and the
//! pressure sensors ([`McKibbenEstimator`](sinew::executor::McKibbenEstimator)), the MPC looks
//! 0.5 s ahead at 200 Hz. The `current` columns then hold P₁_ref (Pa) and `current2` P₂_ref.
//!
//! With `--backend can-udp:HOST:PORT` (or `can:IFACE`) the plant is a board behind the CAN FD
//! protocol, e.g. `sinew node --transport udp:HOST:PORT`: the board runs the feedback law, the
//! estimator and its own (unbiased preset) plant; one run `can_ff_fb`, q from the board's joint
//! encoder. Start a fresh node for each run.
//!
//! With `--actuator stiff-sea --backend mit-udp:HOST:PORT` the plant is an MIT-protocol motor,
//! e.g. `sinew node --protocol mit --actuator stiff-sea --transport udp:HOST:PORT`: the host
//! runs the MPC and the Kalman filter and sends each policy's stiff-joint projection as
//! impedance commands at 5 kHz (docs/mit_protocol.md); one run `mit_ff_fb`, q from the motor's
//! output encoder.
//!
//! Writes `<run>.csv`, `position.svg`, `current.svg` and `summary.json` to `--out`.
//!
//! `options.rs` is the command line, `runs.rs` the runs (SEA, behind a backend, McKibben),
//! `output.rs` what is printed and written.

mod error;
mod options;
mod output;
mod runs;

use std::process::ExitCode;

use clap::Parser;
use sinew::actuators::{McKibbenPair, StiffSea};
use sinew::can::two_rate::BackendChoice;
use sinew::executor::two_rate::{self, Bias};
use sinew::executor::PolicyTerms;
use sinew::prelude::*;

use error::PositionControlError;
use options::{Actuator, Args};
use runs::{actuated, all_runs, run_mckibben};

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("position_control: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), PositionControlError> {
    let mut bias = Bias::new(args.seed, args.bias);
    let results = match args.actuator {
        Actuator::ScrewCable | Actuator::Mckibben
            if matches!(args.backend, BackendChoice::Mit(_)) =>
        {
            return Err(PositionControlError::MitActuator {
                actuator: match args.actuator {
                    Actuator::Mckibben => "mckibben",
                    _ => "screw-cable",
                },
            });
        }
        Actuator::ScrewCable => all_runs(&actuated::<ScrewCableSea>(&mut bias), args)?,
        Actuator::StiffSea => all_runs(&actuated::<StiffSea>(&mut bias), args)?,
        Actuator::Mckibben if matches!(args.backend, BackendChoice::Can(_)) => {
            return Err(PositionControlError::CanMckibben);
        }
        Actuator::Mckibben => {
            let nominal = McKibbenPair::preset();
            let biased = two_rate::biased_mckibben(&nominal, &mut bias);
            let feedforward_only = PolicyTerms {
                feedforward: true,
                feedback: false,
            };
            let feedback_only = PolicyTerms {
                feedforward: false,
                feedback: true,
            };
            vec![
                run_mckibben("ideal_ff_fb", nominal, nominal, PolicyTerms::BOTH, args)?,
                run_mckibben("biased_ff", nominal, biased, feedforward_only, args)?,
                run_mckibben("biased_fb", nominal, biased, feedback_only, args)?,
                run_mckibben("biased_ff_fb", nominal, biased, PolicyTerms::BOTH, args)?,
            ]
        }
    };
    output::write(args, &results)?;
    Ok(())
}
