//! [`Diagnosable`]: what the generic discrepancy workflow needs of a model beyond
//! [`Parametric`] — the balances of its equations effects may enter, the effects it carries,
//! and how to add one — and [`FittedModel`], a model with its parameter values.

use crate::effects::{Balance, EffectKind, EffectSet};
use crate::model::Parametric;

/// A [`Parametric`] model the discrepancy workflow
/// ([`diagnose_model`](super::diagnose_model)) can extend with effects of the library: it
/// declares the balances its equations have, carries an [`EffectSet`] and calls its terms
/// there (see the set's methods), and gives the same model with one more effect, whose
/// parameters follow the current ones in `theta`.
///
/// ```
/// use nalgebra::SVector;
/// use sinew_dynamics::Scalar;
/// use sinew_identify::effects::{Balance, EffectKind, EffectSet, SpringContext};
/// use sinew_identify::generic_diagnose::Diagnosable;
/// use sinew_identify::model::{ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec};
///
/// /// A mass on a spring driven by a force u: m·ẍ = u − k·x (m = 1 kg), k fitted.
/// #[derive(Clone)]
/// struct Spring { effects: EffectSet }
/// impl Parametric<2, 1> for Spring {
///     fn name(&self) -> &str { "spring" }
///     fn parameters(&self) -> Vec<ParameterInfo> {
///         let mut p = vec![ParameterInfo { name: "k", unit: "N/m", lower: 1.0, upper: 1e3,
///                                          start: 100.0, sign: Sign::Positive, effect: "nominal" }];
///         p.extend(self.effects.parameters());
///         p
///     }
///     fn signals(&self) -> &[SignalSpec] {
///         &[SignalSpec { name: "u", default_column: "u", role: SignalRole::Input, unit: "N" },
///           SignalSpec { name: "x", default_column: "x", role: SignalRole::Output, unit: "m" }]
///     }
///     fn constants(&self) -> &[ConstantSpec] { &[] }
///     fn initial_state(&self, _c: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 2> {
///         SVector::from([y0[0], 0.0])
///     }
///     fn step<S: Scalar>(&self, theta: &[S], _c: &[f64], x: &SVector<S, 2>, u: &[f64], dt: f64)
///         -> SVector<S, 2> {
///         let c = SpringContext { deflection: x[0], stiffness: theta[0], reference_deflection: 0.01 };
///         let spring = theta[0] * x[0] + self.effects.spring_torque(theta, &c);
///         let v = x[1] + (S::from(u[0]) - spring) * dt; // semi-implicit Euler
///         SVector::from([x[0] + v * dt, v])
///     }
///     fn output<S: Scalar>(&self, x: &SVector<S, 2>) -> SVector<S, 1> { SVector::from([x[0]]) }
///     fn plausible(&self, theta: &[f64]) -> Result<(), String> { self.effects.plausible(theta) }
/// }
/// impl Diagnosable<2, 1> for Spring {
///     fn balances(&self) -> &[Balance] { &[Balance::Spring] }
///     fn effect_set(&self) -> &EffectSet { &self.effects }
///     fn with_effect(&self, effect: EffectKind) -> Self {
///         Spring { effects: self.effects.with(effect) }
///     }
/// }
/// let nominal = Spring { effects: EffectSet::new(1) };
/// let offered: Vec<_> = nominal.offered(&EffectKind::ALL).collect();
/// assert_eq!(offered, [EffectKind::HardeningSpring, EffectKind::AsymmetricStiffness]);
/// assert_eq!(nominal.with_effect(offered[0]).parameters().len(), 2);
/// ```
pub trait Diagnosable<const NX: usize, const NY: usize>:
    Parametric<NX, NY> + Clone + Send + Sync
{
    /// The balances of its equations effects may enter.
    fn balances(&self) -> &[Balance];
    /// The effects it carries on top of its nominal equations.
    fn effect_set(&self) -> &EffectSet;
    /// The same model with one more effect (its parameters last in `theta`).
    fn with_effect(&self, effect: EffectKind) -> Self;
    /// Starts of the nominal model's fit; the best fit is kept (an output-error cost may have
    /// local minima). Default: the parameters' start values.
    fn nominal_starts(&self) -> Vec<Vec<f64>> {
        vec![self.parameters().iter().map(|p| p.start).collect()]
    }
    /// The effects of `library` it can take: those entering one of its balances, not already
    /// carried and not excluded by one it carries.
    fn offered<'a>(&'a self, library: &'a [EffectKind]) -> impl Iterator<Item = EffectKind> + 'a {
        library.iter().copied().filter(move |&e| {
            self.balances().contains(&e.enters())
                && !self
                    .effect_set()
                    .kinds()
                    .iter()
                    .any(|&c| c == e || c.excludes(e))
        })
    }
}

/// A model and its parameter values (in the model's order).
#[derive(Clone, Debug, PartialEq)]
pub struct FittedModel<M> {
    /// The model (its structure: which effects).
    pub model: M,
    /// The values, in the order of its parameters.
    pub theta: Vec<f64>,
}
