//! The parameters a fit moves: which ones (the default set, the μ·K_T product), their
//! transformed start values φ (logarithms of the positive ones) and the box that optional
//! bounds put around them.

use nalgebra::DVector;
use sinew_actuators::{ParameterError, ScrewCableParameter, ScrewCableSea};

use super::options::FitError;
use super::substeps::STICK_SLIP_MAX_STEP;
use crate::problem::Transform;

/// The parameters fitted by default: eq. (1) without R (a design value) and μ (only μ·K_T is
/// identifiable), plus every parameter of the switched-on effects.
pub fn default_free_parameters(model: &ScrewCableSea) -> Vec<ScrewCableParameter> {
    model
        .available_parameters()
        .into_iter()
        .filter(|p| {
            !matches!(
                p,
                ScrewCableParameter::Reduction | ScrewCableParameter::Efficiency
            )
        })
        .collect()
}

/// Box bounds for a fit: every free eq. (1) parameter (not an effect's) within `factor` of
/// its value in `reference`, so that a refit cannot wander into a degenerate corner (e.g. a
/// motor inertia ×1e5 that turns θm into a position source).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds {
    pub(crate) reference: ScrewCableSea,
    pub(crate) factor: f64,
}

/// The parameters to fit, sorted and without repeats; μ is dropped (with a warning) when K_T
/// is fitted too, since the model holds only their product.
pub(crate) fn fitted_parameters(
    initial: &ScrewCableSea,
    free: &[ScrewCableParameter],
    warnings: &mut Vec<String>,
) -> Vec<ScrewCableParameter> {
    let mut free: Vec<ScrewCableParameter> = free.to_vec();
    free.sort();
    free.dedup();
    if free.contains(&ScrewCableParameter::Efficiency)
        && free.contains(&ScrewCableParameter::TorqueConstant)
    {
        free.retain(|&p| p != ScrewCableParameter::Efficiency);
        warnings.push(format!(
            "efficiency (μ) and torque_constant (K_T) enter the model only as their product μ·K_T: \
             they cannot both be fitted; μ is held at {} and the product is fitted (motor_torque_gain)",
            initial.parameters.efficiency
        ));
    }
    free
}

/// Each free parameter's transform (logarithm of a positive one, a scaled copy of a signed
/// one) and its start value φ in `initial`; a positive parameter must start above zero.
pub(crate) fn start_values(
    initial: &ScrewCableSea,
    free: &[ScrewCableParameter],
) -> Result<(Vec<Transform>, DVector<f64>), FitError> {
    let mut transforms = Vec::with_capacity(free.len());
    let mut phi = DVector::zeros(free.len());
    for (j, &p) in free.iter().enumerate() {
        let value = initial
            .parameter(p)
            .ok_or(ParameterError::EffectOff { field: p.name() })?;
        let transform = if p.is_signed() {
            Transform::Linear(if value != 0.0 { value.abs() } else { 1.0 })
        } else {
            if value <= 0.0 {
                return Err(FitError::NonPositiveStart {
                    parameter: p.name(),
                    value,
                });
            }
            Transform::Log
        };
        phi[j] = transform.to_phi(value);
        transforms.push(transform);
    }
    Ok((transforms, phi))
}

/// The box (in φ) of every free parameter: `bounds` around each positive eq. (1) parameter,
/// unbounded otherwise.
pub(crate) fn box_bounds(
    free: &[ScrewCableParameter],
    transforms: &[Transform],
    bounds: Option<&Bounds>,
) -> Vec<(f64, f64)> {
    free.iter()
        .zip(transforms)
        .map(|(&p, t)| match (bounds, t) {
            (Some(b), Transform::Log)
                if p == ScrewCableParameter::StribeckVelocity
                    && b.reference.friction == sinew_actuators::FrictionLaw::StickSlip =>
            {
                // Under stick–slip a Stribeck velocity below the velocity change of one step
                // under the Coulomb friction acts only on a body at rest: v_s → 0 with the
                // excess → ∞ is a pure break-away term, a degenerate direction of the fit
                // (it ends at v_s ~ 1e-59 rad/s on the independent bench's Stribeck log).
                let r = &b.reference.parameters;
                let floor = STICK_SLIP_MAX_STEP * r.coulomb_friction / r.motor_inertia;
                if floor > 0.0 && floor.is_finite() {
                    (t.to_phi(floor), f64::INFINITY)
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                }
            }
            (Some(b), Transform::Log) if p.effect().is_none() => {
                let centre = b.reference.parameter(p).unwrap_or(0.0);
                if centre > 0.0 {
                    (t.to_phi(centre / b.factor), t.to_phi(centre * b.factor))
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                }
            }
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        })
        .collect()
}
