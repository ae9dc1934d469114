//! Diagnosing the joint: the generic discrepancy workflow on the user's model. The joint
//! declares the one balance of its equations an effect may enter — the flexspline's torque —
//! and carries an effect set whose spring terms it adds there; the workflow then tries the
//! library's spring effects (a hardening and an asymmetric stiffness) on held-out logs.

use sinew::identify::effects::{Balance, EffectKind, EffectSet, SpringContext};
use sinew::identify::generic_diagnose::{
    diagnose_model, Diagnosable, ModelDiagnoseError, ModelDiagnoseOptions, ModelDiagnosis,
};
use sinew::identify::generic_fit::GenericFitOptions;
use sinew::identify::model::{rk4, ConstantSpec, ParameterInfo, Parametric, SignalSpec};
use sinew::identify::named_log::SignalLog;
use sinew::prelude::*;

use super::identification::CURRENT_NOISE;
use super::joint::HarmonicDriveJoint;

/// The flexspline's typical deflection (rad): about its deflection under the link's weight
/// (m g l / k_j = 2 N·m / 2000 N·m/rad). Spring effects are sized at it.
pub const REFERENCE_DEFLECTION: f64 = 1e-3;

/// The joint with effects on its flexspline: p of [`HarmonicDriveJoint::equations`], then the
/// effects' parameters.
#[derive(Clone, Debug)]
pub struct DiagnosedJoint {
    /// The joint (its K_T and N, and p as the fits' start values).
    pub joint: HarmonicDriveJoint,
    effects: EffectSet,
}

impl DiagnosedJoint {
    /// The joint with no effect.
    pub fn new(joint: HarmonicDriveJoint) -> Self {
        Self {
            joint,
            effects: EffectSet::new(6),
        }
    }

    /// The fitted cubic stiffness of a hardening flexspline, k₃ = h·k_j/δ_ref² (N·m/rad³),
    /// from `theta` of this model (`None` without that effect).
    pub fn cubic_stiffness(&self, theta: &[f64]) -> Option<f64> {
        self.effects
            .offsets()
            .find(|&(e, _)| e == EffectKind::HardeningSpring)
            .map(|(_, at)| theta[at] * theta[2] / REFERENCE_DEFLECTION.powi(2))
    }
}

impl Parametric<4, 2> for DiagnosedJoint {
    fn name(&self) -> &str {
        "harmonic-drive-joint"
    }
    fn parameters(&self) -> Vec<ParameterInfo> {
        let mut p = self.joint.parameters();
        p.extend(self.effects.parameters());
        p
    }
    fn signals(&self) -> &[SignalSpec] {
        self.joint.signals()
    }
    fn constants(&self) -> &[ConstantSpec] {
        &[]
    }
    fn initial_state(&self, c: &[f64], y0: &[f64], u0: &[f64]) -> SVector<f64, 4> {
        self.joint.initial_state(c, y0, u0)
    }
    fn step<S: Scalar>(
        &self,
        p: &[S],
        _c: &[f64],
        x: &SVector<S, 4>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 4> {
        let extra = |deflection: S| {
            let c = SpringContext {
                deflection,
                stiffness: p[2],
                reference_deflection: REFERENCE_DEFLECTION,
            };
            self.effects.spring_torque(p, &c)
        };
        let f = |x: &SVector<S, 4>| self.joint.equations_with(p, x, S::from(u[0]), extra);
        rk4(f, &rk4(f, x, 0.5 * dt), 0.5 * dt)
    }
    fn output<S: Scalar>(&self, x: &SVector<S, 4>) -> SVector<S, 2> {
        self.joint.output(x)
    }
    fn plausible(&self, theta: &[f64]) -> Result<(), String> {
        self.effects.plausible(theta)
    }
}

impl Diagnosable<4, 2> for DiagnosedJoint {
    fn balances(&self) -> &[Balance] {
        &[Balance::Spring]
    }
    fn effect_set(&self) -> &EffectSet {
        &self.effects
    }
    fn with_effect(&self, effect: EffectKind) -> Self {
        Self {
            joint: self.joint,
            effects: self.effects.with(effect),
        }
    }
}

/// The workflow on `logs` from `joint` (its p the fits' start: an identified joint), three
/// folds of two logs each; the bench's current noise sets the input noise floor.
pub fn diagnose(
    joint: HarmonicDriveJoint,
    logs: &[SignalLog],
) -> Result<ModelDiagnosis<DiagnosedJoint>, ModelDiagnoseError> {
    let options = ModelDiagnoseOptions {
        fit: GenericFitOptions {
            max_iterations: 100,
            tolerance: 1e-9,
            ..GenericFitOptions::default()
        },
        input_noise: vec![CURRENT_NOISE],
        ..ModelDiagnoseOptions::default()
    };
    diagnose_model(&DiagnosedJoint::new(joint), logs, &options)
}
