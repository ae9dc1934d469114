//! The subcommands of `sinew`, one module each: its arguments (clap) and its run, which prints
//! a short summary on stdout and returns a [`CliError`] on failure.
// The doc comments of the arguments are the `--help` texts, which write units as `[s]`.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod bench;
pub mod diagnose;
pub mod evaluate;
pub mod identify;
mod model;
pub use model::FrictionArg;
pub mod node;
pub mod simulate;

use clap::{Parser, Subcommand};

use crate::error::CliError;

/// Sinew: optimal control of flexible robot actuators.
#[derive(Parser)]
#[command(name = "sinew", version, about)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// A subcommand of `sinew`.
#[derive(Subcommand)]
pub enum Command {
    /// Time repeated cold-start solves of a benchmark problem (the problems of
    /// shared/anchors/results.md, for side-by-side comparison with crocoddyl).
    Bench(bench::BenchArgs),
    /// Make a synthetic bench log (CSV: t [s], current [A], theta_m [rad], q [rad], tau_ext
    /// [N·m]): the model under the paper's low-gain PID on q following an excitation, with
    /// encoder quantisation and current noise.
    Simulate(simulate::SimulateArgs),
    /// Fit a model to a bench log (output error over re-initialised windows, Levenberg–
    /// Marquardt): writes params.toml (a loadable preset), report.json (parameters, standard
    /// errors, correlations, held-out RMSE per signal, warnings) and overlay SVG/CSV in --out.
    Identify(identify::IdentifyArgs),
    /// Find where a model and a bench log disagree and name the missing effect: fits the
    /// nominal model, scores every effect of the library by refitting the model plus that
    /// effect, adds effects while one pays (ΔBIC > 10 with effective N, held-out gain,
    /// plausibility) and writes report.json, report.md and SVG figures in --out.
    Diagnose(diagnose::DiagnoseArgs),
    /// Score a fitted model on logs: simulates each log closed-loop from its first sample
    /// (inputs goal_position and torque_enable) and writes evaluation.json ({"logs": [{"file",
    /// "mae_rad", "rmse_rad"}], "mean_mae_rad"}; MAE = mean over samples of |q_sim − q_log|)
    /// and one measured-vs-simulated q figure per log in --out.
    Evaluate(evaluate::EvaluateArgs),
    /// Run a virtual actuator board: the 5 kHz feedback law, the Kalman filter and a simulated
    /// plant behind the CAN FD protocol (can/README.md), until the host is silent for
    /// `--idle-exit` seconds. Prints `listening on ADDR` first, a summary at the end. With
    /// `--protocol mit`: a simulated MIT-protocol motor instead (docs/mit_protocol.md), its
    /// 20 kHz impedance loop on the plant.
    Node(node::NodeArgs),
}

impl Command {
    /// The subcommand's name, as typed.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Bench(_) => "bench",
            Self::Simulate(_) => "simulate",
            Self::Identify(_) => "identify",
            Self::Diagnose(_) => "diagnose",
            Self::Evaluate(_) => "evaluate",
            Self::Node(_) => "node",
        }
    }

    /// Runs the subcommand.
    pub fn run(&self) -> Result<(), CliError> {
        match self {
            Self::Bench(args) => bench::run(args),
            Self::Simulate(args) => simulate::run(args),
            Self::Identify(args) => identify::run(args),
            Self::Diagnose(args) => diagnose::run(args),
            Self::Evaluate(args) => evaluate::run(args),
            Self::Node(args) => node::run(args),
        }
    }
}
