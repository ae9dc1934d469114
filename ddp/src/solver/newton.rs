//! The backward pass's step when no bound is hit: the Newton step of the stage QP.

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::ControlBounds;

/// The Newton step −Q_uu⁻¹Q_u and gain −Q_uu⁻¹Q_ux when Q_uu is positive definite and (with
/// bounds) the step stays inside the box [lower − u, upper − u]: then it is the box-QP's
/// minimiser with every row free, which the projected-Newton iteration would reach in its first
/// step, so the QP is skipped (most knots of a tracking MPC). `None` when Q_uu is not positive
/// definite, or when a bound is hit (the box-QP decides).
#[inline]
pub(super) fn interior_newton_step<const NX: usize, const NU: usize>(
    bounded: bool,
    q_uu: &SMatrix<f64, NU, NU>,
    q_u: &SVector<f64, NU>,
    q_ux: &SMatrix<f64, NU, NX>,
    u: &SVector<f64, NU>,
    bounds: &ControlBounds<NU>,
) -> Option<(SVector<f64, NU>, SMatrix<f64, NU, NX>)> {
    if NU == 1 {
        // One control: Q_uu is a number, positive definite when > 0 (false for NaN), and one
        // division serves the step and every gain.
        let curvature = q_uu[(0, 0)];
        if curvature.is_nan() || curvature <= 0.0 {
            return None;
        }
        let scale = -1.0 / curvature;
        let step = q_u * scale;
        let inside =
            !bounded || (bounds.lower[0] - u[0] <= step[0] && step[0] <= bounds.upper[0] - u[0]);
        return inside.then(|| (step, q_ux * scale));
    }
    let factor = Cholesky::new(*q_uu)?;
    let step = -factor.solve(q_u);
    let inside = !bounded
        || (0..NU).all(|i| bounds.lower[i] - u[i] <= step[i] && step[i] <= bounds.upper[i] - u[i]);
    inside.then(|| (step, -factor.solve(q_ux)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One control takes the scalar branch; it must agree with the Cholesky solve of the
    /// general one, and refuse Q_uu ≤ 0 and NaN as Cholesky does.
    #[test]
    fn scalar_newton_step_matches_cholesky() {
        let bounds = ControlBounds::symmetric(SVector::from([10.0]));
        let q_ux = SMatrix::<f64, 1, 4>::from([[0.3], [-1.7], [2.5e3], [4e-4]]);
        for (curvature, gradient) in [(2.0, 0.7), (3.1e-6, -2e-6), (7.5e4, 1.2e3)] {
            let q_uu = SMatrix::<f64, 1, 1>::from([[curvature]]);
            let q_u = SVector::from([gradient]);
            let (step, gain) =
                interior_newton_step(true, &q_uu, &q_u, &q_ux, &SVector::zeros(), &bounds)
                    .expect("inside the box");
            let factor = Cholesky::new(q_uu).unwrap();
            let want_step = -factor.solve(&q_u);
            let want_gain = -factor.solve(&q_ux);
            assert!((step - want_step).amax() <= 1e-15 * want_step.amax());
            assert!((gain - want_gain).amax() <= 1e-15 * want_gain.amax());
        }
        let q_u = SVector::from([1.0]);
        for curvature in [0.0, -1.0, f64::NAN] {
            let q_uu = SMatrix::<f64, 1, 1>::from([[curvature]]);
            assert!(
                interior_newton_step(false, &q_uu, &q_u, &q_ux, &SVector::zeros(), &bounds)
                    .is_none()
            );
        }
        // Outside the box: the box-QP decides.
        let q_uu = SMatrix::<f64, 1, 1>::from([[1.0]]);
        let far = SVector::from([-20.0]);
        assert!(
            interior_newton_step(true, &q_uu, &far, &q_ux, &SVector::zeros(), &bounds).is_none()
        );
    }
}
