//! [`EffectSet`]: the effects a model carries on top of its nominal parameters, where their
//! parameters sit in `theta`, and the terms the model's equations call at each balance.

use sinew_dynamics::Scalar;

use super::effect::{SpringContext, StepContext};
use super::kind::EffectKind;
use crate::model::ParameterInfo;

/// The effects of a model, in the order their parameters follow the model's `nominal`
/// parameters in `theta`. A model calls [`friction_budget`](EffectSet::friction_budget),
/// [`actuation_torque`](EffectSet::actuation_torque),
/// [`supply_resistance`](EffectSet::supply_resistance) or
/// [`spring_torque`](EffectSet::spring_torque) where its equations compute that quantity;
/// with no effect each returns the nominal value.
///
/// ```
/// use sinew_identify::effects::{EffectKind, EffectSet, SpringContext};
///
/// // A model with one nominal parameter (its stiffness k) and a hardening spring.
/// let set = EffectSet::new(1).with(EffectKind::HardeningSpring);
/// assert_eq!(set.parameters().len(), 1);
/// let theta = [1000.0_f64, 0.5]; // k = 1000 N·m/rad, 50 % stiffer at the reference deflection
/// let c = SpringContext { deflection: 2e-3, stiffness: theta[0], reference_deflection: 2e-3 };
/// // Added torque at δ = δ_ref: h·k·δ = 0.5·1000·0.002 N·m.
/// assert!((set.spring_torque(&theta, &c) - 1.0).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct EffectSet {
    nominal: usize,
    kinds: Vec<EffectKind>,
}

impl EffectSet {
    /// No effect, after `nominal` parameters of the model's own.
    pub fn new(nominal: usize) -> Self {
        Self {
            nominal,
            kinds: Vec::new(),
        }
    }

    /// These effects, in this order, after `nominal` parameters.
    pub fn of(nominal: usize, kinds: Vec<EffectKind>) -> Self {
        Self { nominal, kinds }
    }

    /// The same set with one more effect (its parameters last).
    pub fn with(&self, kind: EffectKind) -> Self {
        let mut kinds = self.kinds.clone();
        kinds.push(kind);
        Self {
            nominal: self.nominal,
            kinds,
        }
    }

    /// The effects, in order.
    pub fn kinds(&self) -> &[EffectKind] {
        &self.kinds
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The number of the model's own parameters before the effects'.
    pub fn nominal_parameters(&self) -> usize {
        self.nominal
    }

    /// The effects' parameters, in the order of `theta` after the nominal ones.
    pub fn parameters(&self) -> Vec<ParameterInfo> {
        self.kinds
            .iter()
            .flat_map(|k| k.parameters().iter().copied())
            .collect()
    }

    /// Each effect and where its parameters start in `theta`.
    pub fn offsets(&self) -> impl Iterator<Item = (EffectKind, usize)> + '_ {
        let mut at = self.nominal;
        self.kinds.iter().map(move |&e| {
            let start = at;
            at += e.parameters().len();
            (e, start)
        })
    }

    /// Every effect's plausibility rule on its slice of `theta`; the first failure names it.
    pub fn plausible(&self, theta: &[f64]) -> Result<(), String> {
        for (e, at) in self.offsets() {
            let n = e.parameters().len();
            let Some(slice) = theta.get(at..at + n) else {
                return Err(format!("{}: {} parameters missing", e.name(), n));
            };
            e.plausible(slice)
                .map_err(|why| format!("{}: {why}", e.name()))?;
        }
        Ok(())
    }

    /// `nominal` plus every effect's added dry-friction budget (N·m).
    pub fn friction_budget<S: Scalar>(&self, theta: &[S], nominal: S, c: &StepContext<S>) -> S {
        self.offsets()
            .fold(nominal, |b, (e, at)| b + e.friction_budget(&theta[at..], c))
    }

    /// The actuation torque `tau` (N·m) through every effect, in order.
    pub fn actuation_torque<S: Scalar>(&self, theta: &[S], tau: S) -> S {
        self.offsets()
            .fold(tau, |t, (e, at)| e.actuation_torque(&theta[at..], t))
    }

    /// The effects' added supply resistance (Ω).
    pub fn supply_resistance<S: Scalar>(&self, theta: &[S]) -> S {
        self.offsets().fold(S::zero(), |r, (e, at)| {
            r + e.supply_resistance(&theta[at..])
        })
    }

    /// The effects' added spring torque at the context's deflection (N·m).
    pub fn spring_torque<S: Scalar>(&self, theta: &[S], c: &SpringContext<S>) -> S {
        self.offsets()
            .fold(S::zero(), |t, (e, at)| t + e.spring_torque(&theta[at..], c))
    }
}
