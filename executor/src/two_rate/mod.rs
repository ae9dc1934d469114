//! The reference two-rate set-up of the examples and the end-to-end tests, written once: an
//! MPC at 1 kHz (one DDP iteration per tick, the paper's real-time scheme) publishing
//! policies to the 5 kHz feedback law, on a plant whose parameters are biased from the
//! nominal model the MPC uses.
//!
//! - [`Bias`] and [`TwoMassSea::biased`] / [`biased_mckibben`]: reproducible parameter bias;
//! - [`TwoMassSea`]: what the set-up needs of a two-mass SEA (both shipped SEAs implement it);
//! - [`StateLimits`]: spring-deflection and motor-speed limits as MPC path constraints;
//! - [`run_two_rate`] / [`run_two_rate_limited`]: one run on any [`Backend`](crate::Backend);
//! - [`run_mckibben`] and its constants: the same for the McKibben pair at 200 Hz;
//! - [`step_metrics`], [`tick_times_us`]: what the examples report.
//!
//! ```
//! use sinew_actuators::{tasks, ScrewCableSea};
//! use sinew_costs::StepReference;
//! use sinew_executor::two_rate::{estimator, run_two_rate, step_metrics, Bias, TwoMassSea};
//! use sinew_executor::two_rate::MPC_DT;
//! use sinew_executor::{PolicyTerms, SimBackend, SimConfig};
//! use nalgebra::SVector;
//!
//! // A 0.2 rad step at t = 0.02 s on the paper's actuator, the plant biased by up to 10 %.
//! let nominal = ScrewCableSea::paper();
//! let plant = nominal.biased(&mut Bias::new(1, 0.1));
//! let design = nominal.design();
//! let sim = SimConfig::default();
//! let filter = estimator(nominal.linear(), design.reduction, design.stiffness, &sim).unwrap();
//! let reference = StepReference {
//!     before: SVector::from([0.0]),
//!     after: SVector::from([0.2]),
//!     step_knot: (0.02 / MPC_DT) as usize,
//! };
//! let task = tasks::position(&nominal, reference);
//! let (mut t, mut q) = (Vec::new(), Vec::new());
//! let stats = run_two_rate(
//!     nominal,
//!     filter,
//!     SimBackend::new(plant, sim),
//!     task,
//!     design.current_limit,
//!     PolicyTerms::BOTH,
//!     0.4,
//!     |sample, backend| {
//!         t.push(sample.time);
//!         q.push(backend.true_state()[2]);
//!     },
//! )
//! .unwrap();
//! assert_eq!(stats.mpc_errors, 0);
//! let metrics = step_metrics(&t, &q, 0.2, 0.02);
//! assert!(metrics.settling_time_s.is_some_and(|s| s < 0.38), "{:?}", metrics.settling_time_s);
//! ```

mod bias;
mod error;
mod limits;
mod mckibben;
mod metrics;
mod run;
mod sea;

pub use bias::{biased_mckibben, biased_screw_cable, biased_stiff_sea, Bias};
pub use error::TwoRateError;
pub use limits::{StateLimits, LIMIT_MARGIN, LIMIT_PENALTY};
pub use mckibben::{
    mckibben_rest_state, mckibben_task, run_mckibben, MCKIBBEN_MEAN_PRESSURE, MCKIBBEN_MPC_DT,
    MCKIBBEN_MPC_ITERATIONS, MCKIBBEN_REST_ANGLE,
};
pub use metrics::{
    format_tick_times, format_time, step_metrics, tick_times_us, StepMetrics, TickTimes,
};
pub use run::{
    run_two_rate, run_two_rate_limited, HORIZON, MPC_CONSTRAINED_ITERATIONS, MPC_DT, MPC_ITERATIONS,
};
pub use sea::{estimator, Design, TwoMassSea};
