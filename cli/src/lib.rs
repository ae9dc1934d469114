//! # sinew-cli
//!
//! The `sinew` command line and the applications behind it, each callable as a library
//! function so that tests and examples drive the same code the binary runs:
//!
//! - [`benchmarks`]: the problems of `sinew bench` (the ones Sinew is measured against
//!   crocoddyl on) and their timing;
//! - [`identify`]: `sinew identify` as a call — a fit written as `params.toml`, `report.json`
//!   and overlay figures;
//! - [`diagnose`]: `sinew diagnose` as a call — the discrepancy workflow of
//!   [`sinew::identify::diagnose`] written as `report.json`, `report.md` and figures;
//! - [`servo`]: `sinew evaluate` and `sinew diagnose --model servo-pendulum` on named-column
//!   logs;
//! - [`analysis`]: the torque-bandwidth study (locked-output plant, LQR torque controller,
//!   frequency response);
//! - [`report`]: CSV, SVG and JSON output in one `--out` folder;
//! - [`commands`]: one module per subcommand (its arguments and its run), and [`CliError`],
//!   the one error type of the binary, with its exit codes.
//!
//! The library crates themselves are reached through the [`sinew`] facade.
//!
//! ```
//! use sinew_cli::benchmarks::{self, BenchProblem};
//! use sinew::ddp::Options;
//!
//! // crocoddyl's unicycle, T = 20, timed over 2 solves.
//! let report = benchmarks::run_with(BenchProblem::Unicycle, 20, 2, Options::default(), None).unwrap();
//! assert!(report.status.starts_with("Converged"), "{}", report.status);
//! ```
#![deny(missing_docs)]

pub mod analysis;
pub mod benchmarks;
pub mod commands;
pub mod diagnose;
mod error;
pub mod identify;
pub mod report;
pub mod servo;

pub use error::CliError;
