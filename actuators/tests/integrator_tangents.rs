//! Semi-implicit Euler's and RK4's tangents (the analytic Jacobians chained through the
//! stages, two columns at a time) equal forward-mode AD through the whole discrete step, for
//! 1 to 9 sub-steps, on models with the position-rate shortcut and smoothed dry friction
//! (screw-cable and stiff SEA) and without it, with two inputs (McKibben pair, whose pressure
//! rates take semi-implicit Euler's stage 2 model evaluation); one call for all sub-steps
//! equals `linearize` and `propagate` step by step, bit for bit, and the state is the step's.

use sinew_actuators::{McKibbenPair, ScrewCableSea, StiffSea};
use sinew_dynamics::{
    ContinuousDynamics, Discretized, Dynamics, Integrator, Linearization, Rk4, SMatrix, SVector,
    Scalar, SemiImplicitEuler,
};

/// A model seen through `derivative` and `is_velocity` only: no analytic Jacobian, so that
/// `Discretized` differentiates its whole step by AD.
#[derive(Clone, Copy)]
struct Plain<M>(M);

impl<M: ContinuousDynamics<NX, NU>, const NX: usize, const NU: usize> ContinuousDynamics<NX, NU>
    for Plain<M>
{
    fn derivative<S: Scalar>(&self, x: &SVector<S, NX>, u: &SVector<S, NU>) -> SVector<S, NX> {
        self.0.derivative(x, u)
    }
    fn is_velocity(&self, index: usize) -> bool {
        self.0.is_velocity(index)
    }
}

/// The largest error of a column of `a` relative to the largest entry of that column of `b`
/// (the McKibben pair's columns range from 1 to 1e-19: an entry-wise error with an absolute
/// floor would not see a wrong small column).
fn column_error<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) -> f64 {
    (0..C)
        .map(|j| {
            let scale = b.column(j).amax();
            let error = (a.column(j) - b.column(j)).amax();
            if scale > 0.0 {
                error / scale
            } else {
                error
            }
        })
        .fold(0.0, f64::max)
}

/// `exact_f` for a model whose analytic Jacobian's ẋ is bit for bit its `derivative` (the
/// SEAs), where semi-implicit Euler's linearised state is its step's bit for bit; the McKibben
/// pair's ẋ is to rounding.
fn compare<M, const NX: usize, const NU: usize>(
    name: &str,
    model: M,
    exact_f: bool,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) where
    M: ContinuousDynamics<NX, NU> + Copy,
{
    compare_with(SemiImplicitEuler, name, model, exact_f, x, u);
    // RK4's linearisation sums its stages' rates in another order than its step: f to rounding.
    compare_with(Rk4, name, model, false, x, u);
}

fn compare_with<I, M, const NX: usize, const NU: usize>(
    integrator: I,
    name: &str,
    model: M,
    exact_f: bool,
    x: &SVector<f64, NX>,
    u: &SVector<f64, NU>,
) where
    I: Integrator + Copy + std::fmt::Debug,
    M: ContinuousDynamics<NX, NU> + Copy,
{
    let name = format!("{name}, {integrator:?}");
    let dt = 1e-3;
    for substeps in 1..=9 {
        let fast = Discretized::new(model, integrator, dt).with_substeps(substeps);
        let plain = Discretized::new(Plain(model), integrator, dt).with_substeps(substeps);
        let (mut tangents, mut ad) = (Linearization::default(), Linearization::default());
        fast.linearize(x, u, &mut tangents);
        plain.linearize(x, u, &mut ad);
        let step = fast.step(x, u);
        if exact_f {
            assert_eq!(tangents.f, step, "{name}, {substeps} sub-steps");
        } else {
            let error = column_error(&tangents.f, &step);
            assert!(error < 1e-14, "{name}, {substeps} sub-steps: f {error:e}");
        }
        let error = column_error(&tangents.f_x, &ad.f_x).max(column_error(&tangents.f_u, &ad.f_u));
        assert!(
            error < 1e-12,
            "{name}, {substeps} sub-steps: {error:e} at {x:?}, {u:?}"
        );

        let h = dt / substeps as f64;
        let mut stepwise = Linearization::default();
        assert!(integrator.linearize(&model, x, u, h, &mut stepwise));
        for _ in 1..substeps {
            assert!(integrator.propagate(&model, u, h, &mut stepwise));
        }
        assert_eq!(stepwise, tangents, "{name}, {substeps} sub-steps");
    }
}

#[test]
fn the_tangents_equal_ad_through_the_step_for_every_sub_step_count() {
    let paper = ScrewCableSea::paper();
    assert!(paper.parameters.coulomb_friction > 0.0);
    // A sharper smooth sign: the friction's slope c·C_f·(1 − tanh²) dominates ∂θ̈m/∂θ̇m.
    let mut sharp = paper;
    sharp.parameters.sign_sharpness *= 30.0;
    let stiff = StiffSea::preset();
    for i in -6..=6 {
        let i = i as f64;
        let x = SVector::from([48.0 + 0.3 * i, 0.02 * i, 0.5, -0.01 * i]);
        let u = SVector::from([0.4 * i]);
        compare("screw-cable", paper, true, &x, &u);
        compare("screw-cable, sharp sign", sharp, true, &x, &u);
        compare("stiff SEA", stiff, true, &x, &u);
    }
    let pair = McKibbenPair::preset();
    for i in -4..=4 {
        let i = i as f64;
        let x = SVector::from([0.05 * i, 0.3 * i, 2.0e5 + 1e4 * i, 2.5e5 - 1e4 * i]);
        let u = SVector::from([2.2e5, 2.1e5 + 2e4 * i]);
        compare("McKibben pair", pair, false, &x, &u);
    }
}
