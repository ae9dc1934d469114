//! Identifying the joint: the generic fit, nothing model-specific but the list of parameters
//! and signals below, on simulated bench logs.

use std::path::PathBuf;

use sinew::executor::{
    encoder_step, two_mass_encoders, Backend, LinearSensor, SimBackend, SimSettings,
};
use sinew::identify::generic_fit::{fit_model, GenericFit, GenericFitError, GenericFitOptions};
use sinew::identify::model::{
    rk4, ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec,
};
use sinew::identify::named_log::SignalLog;
use sinew::identify::Excitation;
use sinew::prelude::*;

use super::error::CustomActuatorError;
use super::joint::HarmonicDriveJoint;

/// Free: p of [`HarmonicDriveJoint::equations`]. K_T and N stay fixed: with the current in and
/// angles out, scaling K_T and p by one factor leaves the motion unchanged.
impl Parametric<4, 2> for HarmonicDriveJoint {
    fn name(&self) -> &str {
        "harmonic-drive-joint"
    }
    fn parameters(&self) -> Vec<ParameterInfo> {
        let names = [
            ("motor_inertia", "kg·m²"),
            ("motor_damping", "N·m·s/rad"),
            ("flex_stiffness", "N·m/rad"),
            ("link_inertia", "kg·m²"),
            ("link_damping", "N·m·s/rad"),
            ("gravity_torque", "N·m"),
        ];
        names
            .iter()
            .zip(self.identified())
            .map(|(&(name, unit), start)| ParameterInfo {
                name,
                unit,
                lower: 1e-3 * start,
                upper: 1e3 * start,
                start,
                sign: Sign::Positive,
                effect: "nominal",
            })
            .collect()
    }
    fn signals(&self) -> &[SignalSpec] {
        &SIGNALS
    }
    fn constants(&self) -> &[ConstantSpec] {
        &[]
    }
    fn initial_state(&self, _c: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 4> {
        SVector::from([y0[0] * self.ratio, 0.0, y0[1], 0.0])
    }
    fn step<S: Scalar>(
        &self,
        p: &[S],
        _c: &[f64],
        x: &SVector<S, 4>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 4> {
        let f = |x: &SVector<S, 4>| self.equations(p, x, S::from(u[0]));
        rk4(f, &rk4(f, x, 0.5 * dt), 0.5 * dt)
    }
    fn output<S: Scalar>(&self, x: &SVector<S, 4>) -> SVector<S, 2> {
        SVector::from([x[0] * (1.0 / self.ratio), x[2]])
    }
}

/// The log's signals: the current (A); the motor encoder referred to the joint θm/N and the
/// joint encoder q (rad).
const SIGNALS: [SignalSpec; 3] = [
    SignalSpec {
        name: "current",
        default_column: "current",
        role: SignalRole::Input,
        unit: "A",
    },
    SignalSpec {
        name: "motor_angle",
        default_column: "motor_angle",
        role: SignalRole::Output,
        unit: "rad",
    },
    SignalSpec {
        name: "joint_angle",
        default_column: "joint_angle",
        role: SignalRole::Output,
        unit: "rad",
    },
];

/// Current noise of the identification bench (A): an unmeasured input error.
pub const CURRENT_NOISE: f64 = 2e-3;

/// Joint encoder counts per revolution of the identification bench: finer than the joint's own
/// 2^14 counts, whose 0.38 mrad step is a third of the flexspline's deflection here.
pub const BENCH_JOINT_COUNTS: u32 = 1 << 17;

/// Six 1.2 s logs of `real` on a simulated bench (the 4096-count motor encoder,
/// [`BENCH_JOINT_COUNTS`], [`CURRENT_NOISE`]) at 1 kHz from rest, the current a 0.6 s chirp
/// (repeated) through the flexspline resonance on a slow multisine.
pub fn bench_logs(real: HarmonicDriveJoint) -> Result<Vec<SignalLog>, CustomActuatorError> {
    bench_logs_of(real, real.ratio)
}

/// [`bench_logs`] of any plant with the joint's four states and current input, its motor
/// encoder read through a gear ratio `ratio`: the simulator integrates the plant's own
/// equations (RK4 at 20 kHz), not the identified model's step.
pub fn bench_logs_of<P>(real: P, ratio: f64) -> Result<Vec<SignalLog>, CustomActuatorError>
where
    P: ContinuousDynamics<4, 1> + Clone,
{
    let (dt, n) = (1e-3, 1200);
    let steps = SVector::from([encoder_step(4096), encoder_step(BENCH_JOINT_COUNTS)]);
    (0..6)
        .map(|i| {
            let chirp = Excitation::Chirp {
                amplitude: 0.3,
                start_frequency: 2.0 + i as f64,
                end_frequency: 80.0,
                duration: 0.6,
            };
            let slow = Excitation::Multisine {
                amplitude: 0.4,
                frequencies: Excitation::log_frequencies(0.5 + 0.2 * i as f64, 8.0, 5),
            };
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            let current: Vec<f64> = chirp
                .sample(dt, n)
                .iter()
                .zip(slow.sample(dt, n))
                .map(|(c, s)| c + sign * s)
                .collect();
            let settings = SimSettings {
                input_noise_std: SVector::from([CURRENT_NOISE]),
                seed: 10 + i as u64,
                ..SimSettings::new(LinearSensor::new(
                    two_mass_encoders(),
                    SVector::zeros(),
                    steps,
                )?)
            };
            let mut sim = SimBackend::new(real.clone(), settings);
            let (mut t, mut u, mut y) = (Vec::new(), Vec::new(), Vec::new());
            let bench = |source| CustomActuatorError::Bench { log: i, source };
            for (k, &c) in current.iter().enumerate() {
                let reading = sim.read().map_err(bench)?;
                t.push(k as f64 * dt);
                u.push(vec![c]);
                // The encoders round down: the centre of the count is the unbiased angle.
                y.push(vec![
                    (reading.outputs[0] + 0.5 * steps[0]) / ratio,
                    reading.outputs[1] + 0.5 * steps[1],
                ]);
                sim.write_command(&SVector::from([c])).map_err(bench)?;
                sim.advance_to((k + 1) as f64 * dt).map_err(bench)?;
            }
            Ok(SignalLog {
                file: PathBuf::from(format!("bench_{i}.csv")),
                t,
                u,
                y,
                constants: vec![],
            })
        })
        .collect()
}

/// Fits the joint's p to `logs` from `start`, with K_T and N of `model` (the datasheet's): first on the logs' first 0.15 s (under six
/// periods of the resonance, so a start 20 % off is inside the basin), then on the whole logs.
pub fn identify(
    model: HarmonicDriveJoint,
    logs: &[SignalLog],
    start: &[f64],
) -> Result<GenericFit, GenericFitError> {
    let options = GenericFitOptions {
        max_iterations: 200,
        tolerance: 1e-10,
        ..GenericFitOptions::default()
    };
    let heads: Vec<SignalLog> = logs
        .iter()
        .map(|l| SignalLog {
            file: l.file.clone(),
            t: l.t[..150].to_vec(),
            u: l.u[..150].to_vec(),
            y: l.y[..150].to_vec(),
            constants: vec![],
        })
        .collect();
    let head = fit_model(&model, &heads, start, &options)?;
    fit_model(&model, logs, &head.theta(), &options)
}
