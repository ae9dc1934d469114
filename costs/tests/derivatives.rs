//! The analytic derivatives of every cost term against the trait's AD defaults and against
//! central finite differences of `running::<f64>` / `terminal::<f64>`, the Gauss–Newton
//! derivatives of `ResidualCost` against a finite-difference Jacobian of its residual, and the
//! reference signals against their specification.
//!
//! Step size. Every term except `ResidualCost` is (piecewise) quadratic, and central
//! differences of a quadratic are exact: the truncation error involves third derivatives,
//! which vanish. So `H = 1e-3` is chosen large to keep round-off small, O(ε|l|/H²) ≈ 1e-8 for
//! |l| ≲ 100, against the 1e-6 tolerance. For the barrier the test points stay more than 2H
//! away from every limit, so no stencil crosses a kink.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use sinew_costs::{
    Cost, CostDerivatives, CostExt, QuadraticCost, Reference, Residual, ResidualCost, Scalar,
    StateLimitBarrier, StepReference, TerminalDerivatives, TrackingCost, TrajectoryReference,
};
use sinew_dynamics::check::max_relative_error;

const NX: usize = 4;
const NU: usize = 2;
/// Finite-difference step for the (piecewise) quadratic terms (exact up to round-off).
const H: f64 = 1e-3;
/// Relative tolerance against finite differences.
const FD_TOL: f64 = 1e-6;
/// Relative tolerance analytic vs AD: both are exact, they differ by round-off only.
const AD_TOL: f64 = 1e-12;

/// A cost seen only through `running` and `terminal`: its derivatives are the trait's AD defaults.
struct AdOnly<C>(C);

impl<C: Cost<X, U>, const X: usize, const U: usize> Cost<X, U> for AdOnly<C> {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, X>, u: &SVector<S, U>) -> S {
        self.0.running(k, x, u)
    }
    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, X>) -> S {
        self.0.terminal(k, x)
    }
}

/// SplitMix64: deterministic test points without a dev-dependency.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn vector<const N: usize>(&mut self, lo: f64, hi: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.uniform(lo, hi))
    }
    fn matrix<const R: usize, const C: usize>(&mut self) -> SMatrix<f64, R, C> {
        SMatrix::from_fn(|_, _| self.uniform(-1.0, 1.0))
    }
    /// MᵀM + shift·I: symmetric positive definite.
    fn spd<const N: usize>(&mut self, shift: f64) -> SMatrix<f64, N, N> {
        let m = self.matrix::<N, N>();
        m.transpose() * m + SMatrix::identity() * shift
    }
}

/// Central-difference gradient and Hessian of `f` at `z` with step `h`.
fn fd_gradient_hessian(
    f: impl Fn(&DVector<f64>) -> f64,
    z: &DVector<f64>,
    h: f64,
) -> (DVector<f64>, DMatrix<f64>) {
    let n = z.len();
    let shifted = |i: usize, a: f64, j: usize, b: f64| {
        let mut w = z.clone();
        w[i] += a;
        w[j] += b;
        f(&w)
    };
    let gradient = DVector::from_fn(n, |i, _| {
        (shifted(i, h, i, 0.0) - shifted(i, -h, i, 0.0)) / (2.0 * h)
    });
    let hessian = DMatrix::from_fn(n, n, |i, j| {
        (shifted(i, h, j, h) - shifted(i, h, j, -h) - shifted(i, -h, j, h) + shifted(i, -h, j, -h))
            / (4.0 * h * h)
    });
    (gradient, hessian)
}

fn stack<const X: usize, const U: usize>(x: &SVector<f64, X>, u: &SVector<f64, U>) -> DVector<f64> {
    DVector::from_iterator(X + U, x.iter().chain(u.iter()).copied())
}

fn split<const X: usize, const U: usize>(z: &DVector<f64>) -> (SVector<f64, X>, SVector<f64, U>) {
    (
        SVector::from_fn(|i, _| z[i]),
        SVector::from_fn(|i, _| z[X + i]),
    )
}

/// Derivative blocks filled with NaN: an implementation that leaves any block unwritten fails.
fn poisoned<const X: usize, const U: usize>() -> CostDerivatives<X, U> {
    CostDerivatives {
        value: f64::NAN,
        l_x: SVector::repeat(f64::NAN),
        l_u: SVector::repeat(f64::NAN),
        l_xx: SMatrix::repeat(f64::NAN),
        l_uu: SMatrix::repeat(f64::NAN),
        l_ux: SMatrix::repeat(f64::NAN),
    }
}

fn poisoned_terminal<const X: usize>() -> TerminalDerivatives<X> {
    TerminalDerivatives {
        value: f64::NAN,
        l_x: SVector::repeat(f64::NAN),
        l_xx: SMatrix::repeat(f64::NAN),
    }
}

fn assert_close(what: &str, actual: &[f64], expected: &[f64], tol: f64) {
    let error = max_relative_error(actual, expected);
    assert!(
        error < tol,
        "{what}: relative error {error:e}\nactual   {actual:?}\nexpected {expected:?}"
    );
}

/// `running_derivatives` of `cost` equals the AD default and central differences of `running`.
fn check_running<C: Cost<X, U>, const X: usize, const U: usize>(
    label: &str,
    cost: &C,
    k: usize,
    x: &SVector<f64, X>,
    u: &SVector<f64, U>,
) -> CostDerivatives<X, U> {
    let mut analytic = poisoned();
    cost.running_derivatives(k, x, u, &mut analytic);
    let mut ad = poisoned();
    AdOnly(cost).running_derivatives(k, x, u, &mut ad);

    let what = |block: &str| format!("{label}, knot {k}, x = {x:?}, u = {u:?}: {block}");
    let pairs: [(&str, &[f64], &[f64]); 6] = [
        ("value", &[analytic.value], &[ad.value]),
        ("l_x", analytic.l_x.as_slice(), ad.l_x.as_slice()),
        ("l_u", analytic.l_u.as_slice(), ad.l_u.as_slice()),
        ("l_xx", analytic.l_xx.as_slice(), ad.l_xx.as_slice()),
        ("l_uu", analytic.l_uu.as_slice(), ad.l_uu.as_slice()),
        ("l_ux", analytic.l_ux.as_slice(), ad.l_ux.as_slice()),
    ];
    for (block, a, b) in pairs {
        assert_close(&what(&format!("{block} vs AD")), a, b, AD_TOL);
    }

    let f = |z: &DVector<f64>| {
        let (xz, uz) = split::<X, U>(z);
        cost.running::<f64>(k, &xz, &uz)
    };
    let (g, hess) = fd_gradient_hessian(f, &stack(x, u), H);
    let fd_xx = SMatrix::<f64, X, X>::from_fn(|i, j| hess[(i, j)]);
    let fd_uu = SMatrix::<f64, U, U>::from_fn(|i, j| hess[(X + i, X + j)]);
    let fd_ux = SMatrix::<f64, U, X>::from_fn(|i, j| hess[(X + i, j)]);
    let value = cost.running::<f64>(k, x, u);
    let pairs: [(&str, &[f64], &[f64]); 6] = [
        ("value", &[analytic.value], &[value]),
        ("l_x", analytic.l_x.as_slice(), &g.as_slice()[..X]),
        ("l_u", analytic.l_u.as_slice(), &g.as_slice()[X..]),
        ("l_xx", analytic.l_xx.as_slice(), fd_xx.as_slice()),
        ("l_uu", analytic.l_uu.as_slice(), fd_uu.as_slice()),
        ("l_ux", analytic.l_ux.as_slice(), fd_ux.as_slice()),
    ];
    for (block, a, b) in pairs {
        let tol = if block == "value" { AD_TOL } else { FD_TOL };
        assert_close(&what(&format!("{block} vs FD")), a, b, tol);
    }
    analytic
}

/// `terminal_derivatives` of `cost` equals the AD default and central differences of `terminal`.
fn check_terminal<C: Cost<X, U>, const X: usize, const U: usize>(
    label: &str,
    cost: &C,
    k: usize,
    x: &SVector<f64, X>,
) -> TerminalDerivatives<X> {
    let mut analytic = poisoned_terminal();
    Cost::<X, U>::terminal_derivatives(cost, k, x, &mut analytic);
    let mut ad = poisoned_terminal();
    Cost::<X, U>::terminal_derivatives(&AdOnly(cost), k, x, &mut ad);
    let what = |block: &str| format!("{label}, terminal at knot {k}, x = {x:?}: {block}");
    assert_close(&what("value vs AD"), &[analytic.value], &[ad.value], AD_TOL);
    assert_close(
        &what("l_x vs AD"),
        analytic.l_x.as_slice(),
        ad.l_x.as_slice(),
        AD_TOL,
    );
    assert_close(
        &what("l_xx vs AD"),
        analytic.l_xx.as_slice(),
        ad.l_xx.as_slice(),
        AD_TOL,
    );

    let f = |z: &DVector<f64>| {
        Cost::<X, U>::terminal::<f64>(cost, k, &SVector::<f64, X>::from_fn(|i, _| z[i]))
    };
    let z = DVector::from_column_slice(x.as_slice());
    let (g, hess) = fd_gradient_hessian(f, &z, H);
    let value = Cost::<X, U>::terminal::<f64>(cost, k, x);
    assert_close(&what("value vs FD"), &[analytic.value], &[value], AD_TOL);
    assert_close(
        &what("l_x vs FD"),
        analytic.l_x.as_slice(),
        g.as_slice(),
        FD_TOL,
    );
    assert_close(
        &what("l_xx vs FD"),
        analytic.l_xx.as_slice(),
        hess.as_slice(),
        FD_TOL,
    );
    analytic
}

fn quadratic(rng: &mut Rng) -> QuadraticCost<NX, NU> {
    QuadraticCost::new(rng.spd(1.0), rng.spd(0.5))
        .with_cross(rng.matrix())
        .with_linear(rng.vector(-1.0, 1.0), rng.vector(-1.0, 1.0))
        .with_terminal(rng.spd(2.0), rng.vector(-1.0, 1.0))
}

fn step_tracking(rng: &mut Rng) -> TrackingCost<NX, NU, StepReference<NX>, SVector<f64, NU>> {
    let reference = StepReference {
        before: rng.vector(-1.0, 1.0),
        after: rng.vector(-1.0, 1.0),
        step_knot: 7,
    };
    TrackingCost::new(rng.spd(0.5), reference, rng.spd(0.1), rng.vector(-1.0, 1.0))
        .with_terminal_weight(rng.spd(3.0))
}

fn trajectory_tracking(
    rng: &mut Rng,
) -> TrackingCost<NX, NU, TrajectoryReference<NX>, TrajectoryReference<NU>> {
    let mut states = TrajectoryReference::new((0..6).map(|_| rng.vector(-2.0, 2.0)).collect());
    states.start_knot = 3;
    let mut controls = TrajectoryReference::new((0..4).map(|_| rng.vector(-1.0, 1.0)).collect());
    controls.start_knot = -2;
    TrackingCost::new(rng.spd(0.5), states, rng.spd(0.2), controls)
}

/// Components 0..4: a two-sided box, an upper limit only, a lower limit only, a two-sided box.
fn barrier() -> StateLimitBarrier<NX> {
    StateLimitBarrier::new(
        SVector::from([-1.0, f64::NEG_INFINITY, 0.5, -2.0]),
        SVector::from([1.0, 2.0, f64::INFINITY, -0.5]),
    )
    .with_weights(SVector::from([2.0, 0.5, 3.0, 7.0]))
}

/// A point strictly inside the box of `barrier()`, at least 0.05 (≫ 2H) from every limit.
fn inside(rng: &mut Rng) -> SVector<f64, NX> {
    SVector::from([
        rng.uniform(-0.95, 0.95),
        rng.uniform(-3.0, 1.95),
        rng.uniform(0.55, 3.0),
        rng.uniform(-1.95, -0.55),
    ])
}

/// A point with some components strictly outside the box of `barrier()` (≥ 0.05 beyond a
/// limit) and the others strictly inside.
fn outside(rng: &mut Rng) -> SVector<f64, NX> {
    let mut x = inside(rng);
    let beyond = |rng: &mut Rng| rng.uniform(0.05, 1.5);
    let pattern = (rng.uniform(0.0, 15.0) as usize) + 1; // 1..=15: never all inside
    if pattern & 1 != 0 {
        x[0] = if rng.uniform(0.0, 1.0) < 0.5 {
            1.0 + beyond(rng)
        } else {
            -1.0 - beyond(rng)
        };
    }
    if pattern & 2 != 0 {
        x[1] = 2.0 + beyond(rng);
    }
    if pattern & 4 != 0 {
        x[2] = 0.5 - beyond(rng);
    }
    if pattern & 8 != 0 {
        x[3] = if rng.uniform(0.0, 1.0) < 0.5 {
            -0.5 + beyond(rng)
        } else {
            -2.0 - beyond(rng)
        };
    }
    x
}

// Truth: the AD default of the same cost, and central differences of `running`/`terminal`.
#[test]
fn quadratic_cost_with_cross_and_linear_terms() {
    let mut rng = Rng(1);
    for _ in 0..4 {
        let cost = quadratic(&mut rng);
        for _ in 0..8 {
            let (x, u) = (rng.vector(-2.0, 2.0), rng.vector(-2.0, 2.0));
            let d = check_running("quadratic", &cost, 3, &x, &u);
            // The cross term must actually be exercised.
            assert!(d.l_ux.amax() > 0.1);
            check_terminal::<_, NX, NU>("quadratic", &cost, 20, &x);
        }
    }
}

// Truth: the AD default and central differences, on both sides of the step and at the horizon.
#[test]
fn tracking_cost_with_step_reference() {
    let mut rng = Rng(2);
    for _ in 0..4 {
        let cost = step_tracking(&mut rng);
        for k in [0, 6, 7, 8, 19] {
            let (x, u) = (rng.vector(-2.0, 2.0), rng.vector(-2.0, 2.0));
            check_running("step tracking", &cost, k, &x, &u);
        }
        for k in [6, 7, 20] {
            check_terminal::<_, NX, NU>("step tracking", &cost, k, &rng.vector(-2.0, 2.0));
        }
    }
}

// Truth: the AD default and central differences, before, along and after the sampled reference.
#[test]
fn tracking_cost_with_trajectory_reference() {
    let mut rng = Rng(3);
    for _ in 0..4 {
        let cost = trajectory_tracking(&mut rng);
        for k in 0..12 {
            let (x, u) = (rng.vector(-2.0, 2.0), rng.vector(-2.0, 2.0));
            check_running("trajectory tracking", &cost, k, &x, &u);
        }
        for k in [0, 5, 15] {
            let x = rng.vector(-2.0, 2.0);
            check_terminal::<_, NX, NU>("trajectory tracking", &cost, k, &x);
        }
    }
}

// Truth: the penalty is identically zero inside the box (plus the AD default and central FD).
#[test]
fn state_limit_barrier_strictly_inside() {
    let mut rng = Rng(4);
    let b = barrier();
    for _ in 0..16 {
        let (x, u) = (inside(&mut rng), rng.vector::<NU>(-2.0, 2.0));
        let d = check_running("barrier inside", &b, 0, &x, &u);
        assert_eq!(d, CostDerivatives::default());
        let t = check_terminal::<_, NX, NU>("barrier inside", &b, 10, &x);
        assert_eq!(t, TerminalDerivatives::default());
    }
}

// Truth: the AD default and central differences where some limits are violated.
#[test]
fn state_limit_barrier_strictly_outside() {
    let mut rng = Rng(5);
    let mut b = barrier();
    for _ in 0..32 {
        let (x, u) = (outside(&mut rng), rng.vector::<NU>(-2.0, 2.0));
        let d = check_running("barrier outside", &b, 0, &x, &u);
        assert!(d.value > 0.0 && d.l_x.amax() > 0.0, "no violation at {x:?}");
        b.terminal = true;
        let t = check_terminal::<_, NX, NU>("barrier outside", &b, 10, &x);
        assert_eq!(t.value, d.value);
        b.terminal = false;
        let t = check_terminal::<_, NX, NU>("barrier outside, terminal off", &b, 10, &x);
        assert_eq!(t, TerminalDerivatives::default());
    }
}

// Truth: the AD default and central differences of weighted sums of heterogeneous terms.
#[test]
fn sums_and_scaled_combinations() {
    let mut rng = Rng(6);
    let quadratic = quadratic(&mut rng);
    let tracking = trajectory_tracking(&mut rng);
    let sum = quadratic
        .plus(tracking.clone().scaled(3.0))
        .plus(CostExt::<NX, NU>::scaled(barrier(), 50.0));
    let scaled_sum = quadratic.plus(step_tracking(&mut rng)).scaled(-0.7);
    let nested = CostExt::<NX, NU>::plus(barrier(), quadratic.scaled(0.25)).scaled(2.0);
    for k in 0..10 {
        let x = if k % 2 == 0 {
            inside(&mut rng)
        } else {
            outside(&mut rng)
        };
        let u = rng.vector(-2.0, 2.0);
        check_running("sum", &sum, k, &x, &u);
        check_running("scaled sum", &scaled_sum, k, &x, &u);
        check_running("nested", &nested, k, &x, &u);
        check_terminal::<_, NX, NU>("sum", &sum, k + 1, &x);
        check_terminal::<_, NX, NU>("scaled sum", &scaled_sum, k + 1, &x);
        check_terminal::<_, NX, NU>("nested", &nested, k + 1, &x);
    }
}

// Truth: a sum's value is the sum of its terms' values, evaluated separately (linearity).
#[test]
fn sum_value_is_the_weighted_sum_of_term_values() {
    let mut rng = Rng(7);
    let (q, t, b) = (quadratic(&mut rng), step_tracking(&mut rng), barrier());
    let sum = q
        .plus(t.clone().scaled(3.0))
        .plus(CostExt::<NX, NU>::scaled(b, 50.0));
    for k in 0..8 {
        let (x, u) = (outside(&mut rng), rng.vector::<NU>(-2.0, 2.0));
        let expected = q.running(k, &x, &u)
            + 3.0 * t.running(k, &x, &u)
            + 50.0 * Cost::<NX, NU>::running(&b, k, &x, &u);
        let actual = sum.running(k, &x, &u);
        assert!((actual - expected).abs() <= 1e-12 * expected.abs().max(1.0));
    }
}

/// A nonlinear residual r ∈ ℝ⁴ of (x ∈ ℝ³, u ∈ ℝ²) minus a target, so that a zero-residual
/// point can be built: r(x*, u*) = 0 when `target = g(x*, u*)`.
struct Nonlinear {
    target: SVector<f64, 4>,
    terminal_target: SVector<f64, 4>,
}

impl Nonlinear {
    fn g<S: Scalar>(k: usize, x: &SVector<S, 3>, u: &SVector<S, 2>) -> SVector<S, 4> {
        SVector::from([
            x[0].sin() - u[0] * 0.3,
            x[1] * x[2] + 0.1 * k as f64,
            (u[1] * 0.3).exp() + x[0] * u[1],
            (x[2] - 0.2) * u[0] * u[1],
        ])
    }
    fn g_terminal<S: Scalar>(x: &SVector<S, 3>) -> SVector<S, 4> {
        SVector::from([
            x[0] * x[0] - 1.0,
            (x[1] + x[2]).sin(),
            x[2] * x[0],
            S::from(0.0),
        ])
    }
}

impl Residual<3, 2, 4> for Nonlinear {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, 3>, u: &SVector<S, 2>) -> SVector<S, 4> {
        Self::g(k, x, u) - self.target.map(S::from)
    }
    fn terminal<S: Scalar>(&self, _k: usize, x: &SVector<S, 3>) -> SVector<S, 4> {
        Self::g_terminal(x) - self.terminal_target.map(S::from)
    }
}

/// Central-difference Jacobian (4 × n) of `r` at `z`, step 1e-6: error O(h²) + O(ε/h) ≈ 1e-10.
fn fd_jacobian(r: impl Fn(&DVector<f64>) -> SVector<f64, 4>, z: &DVector<f64>) -> DMatrix<f64> {
    let h = 1e-6;
    let mut jac = DMatrix::zeros(4, z.len());
    for j in 0..z.len() {
        let (mut zp, mut zm) = (z.clone(), z.clone());
        zp[j] += h;
        zm[j] -= h;
        let column = (r(&zp) - r(&zm)) / (2.0 * h);
        for i in 0..4 {
            jac[(i, j)] = column[i];
        }
    }
    jac
}

/// Central-difference gradient of `f` at `z`, step 1e-6: error O(h²) + O(ε|f|/h) ≈ 1e-9.
fn fd_gradient(f: impl Fn(&DVector<f64>) -> f64, z: &DVector<f64>) -> DVector<f64> {
    let h = 1e-6;
    DVector::from_fn(z.len(), |j, _| {
        let (mut zp, mut zm) = (z.clone(), z.clone());
        zp[j] += h;
        zm[j] -= h;
        (f(&zp) - f(&zm)) / (2.0 * h)
    })
}

fn residual_cost(rng: &mut Rng) -> ResidualCost<Nonlinear, 4> {
    let residual = Nonlinear {
        target: rng.vector(-0.5, 0.5),
        terminal_target: rng.vector(-0.5, 0.5),
    };
    ResidualCost::new(
        residual,
        SVector::from([1.0, 2.0, 0.5, 3.0]),
        SVector::from([4.0, 1.0, 2.0, 0.0]),
    )
}

// Truth: Gauss–Newton JᵀWJ with an FD Jacobian J of the residual; FD gradient of the cost.
#[test]
fn residual_cost_running_is_gauss_newton() {
    let mut rng = Rng(8);
    for _ in 0..16 {
        let cost = residual_cost(&mut rng);
        let k = (rng.uniform(0.0, 10.0)) as usize;
        let (x, u) = (rng.vector::<3>(-1.5, 1.5), rng.vector::<2>(-1.5, 1.5));
        let mut d = poisoned::<3, 2>();
        cost.running_derivatives(k, &x, &u, &mut d);

        let z = stack(&x, &u);
        let r = cost.residual.running(k, &x, &u);
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(cost.weights.as_slice()));
        let value: f64 = 0.5 * (0..4).map(|i| cost.weights[i] * r[i] * r[i]).sum::<f64>();
        assert_close("value", &[d.value], &[value], AD_TOL);

        let jac = fd_jacobian(
            |z| {
                let (x, u) = split::<3, 2>(z);
                cost.residual.running(k, &x, &u)
            },
            &z,
        );
        let gn = jac.transpose() * &w * &jac; // 5 × 5, rows/columns [x; u]
        let gn_xx = SMatrix::<f64, 3, 3>::from_fn(|i, j| gn[(i, j)]);
        let gn_uu = SMatrix::<f64, 2, 2>::from_fn(|i, j| gn[(3 + i, 3 + j)]);
        let gn_ux = SMatrix::<f64, 2, 3>::from_fn(|i, j| gn[(3 + i, j)]);
        assert_close("l_xx = JxᵀWJx", d.l_xx.as_slice(), gn_xx.as_slice(), FD_TOL);
        assert_close("l_uu = JuᵀWJu", d.l_uu.as_slice(), gn_uu.as_slice(), FD_TOL);
        assert_close("l_ux = JuᵀWJx", d.l_ux.as_slice(), gn_ux.as_slice(), FD_TOL);

        let grad = fd_gradient(
            |z| {
                let (x, u) = split::<3, 2>(z);
                cost.running::<f64>(k, &x, &u)
            },
            &z,
        );
        assert_close("l_x vs FD", d.l_x.as_slice(), &grad.as_slice()[..3], FD_TOL);
        assert_close("l_u vs FD", d.l_u.as_slice(), &grad.as_slice()[3..], FD_TOL);

        // The gradient is exact, so it also equals the AD default's.
        let mut ad = poisoned::<3, 2>();
        AdOnly(&cost).running_derivatives(k, &x, &u, &mut ad);
        assert_close("l_x vs AD", d.l_x.as_slice(), ad.l_x.as_slice(), AD_TOL);
        assert_close("l_u vs AD", d.l_u.as_slice(), ad.l_u.as_slice(), AD_TOL);
    }
}

// Truth: terminal Gauss–Newton l_xx = JᵀW_TJ with an FD Jacobian J; FD gradient of the cost.
#[test]
fn residual_cost_terminal_is_gauss_newton() {
    let mut rng = Rng(9);
    for _ in 0..16 {
        let cost = residual_cost(&mut rng);
        let x = rng.vector::<3>(-1.5, 1.5);
        let mut d = poisoned_terminal::<3>();
        Cost::<3, 2>::terminal_derivatives(&cost, 9, &x, &mut d);

        let z = DVector::from_column_slice(x.as_slice());
        let to_x = |z: &DVector<f64>| SVector::<f64, 3>::from_fn(|i, _| z[i]);
        let r = Residual::<3, 2, 4>::terminal(&cost.residual, 9, &x);
        let value: f64 = 0.5
            * (0..4)
                .map(|i| cost.terminal_weights[i] * r[i] * r[i])
                .sum::<f64>();
        assert_close("terminal value", &[d.value], &[value], AD_TOL);

        let jac = fd_jacobian(
            |z| Residual::<3, 2, 4>::terminal(&cost.residual, 9, &to_x(z)),
            &z,
        );
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(
            cost.terminal_weights.as_slice(),
        ));
        let gn = jac.transpose() * &w * &jac;
        assert_close(
            "terminal l_xx = JᵀWJ",
            d.l_xx.as_slice(),
            gn.as_slice(),
            FD_TOL,
        );

        let grad = fd_gradient(|z| Cost::<3, 2>::terminal::<f64>(&cost, 9, &to_x(z)), &z);
        assert_close(
            "terminal l_x vs FD",
            d.l_x.as_slice(),
            grad.as_slice(),
            FD_TOL,
        );
    }
}

// Truth: at r = 0 the dropped term Σwᵢrᵢ∇²rᵢ vanishes, so Gauss–Newton = exact (AD) Hessian.
#[test]
fn residual_gauss_newton_is_exact_at_zero_residual() {
    let mut rng = Rng(10);
    for _ in 0..8 {
        let (k, x, u) = (2, rng.vector::<3>(-1.5, 1.5), rng.vector::<2>(-1.5, 1.5));
        let mut cost = residual_cost(&mut rng);
        cost.residual.target = Nonlinear::g(k, &x, &u);
        cost.residual.terminal_target = Nonlinear::g_terminal(&x);

        let (mut gn, mut exact) = (poisoned::<3, 2>(), poisoned::<3, 2>());
        cost.running_derivatives(k, &x, &u, &mut gn);
        AdOnly(&cost).running_derivatives(k, &x, &u, &mut exact);
        assert_eq!(gn.value, 0.0);
        assert!(gn.l_x.amax() == 0.0 && gn.l_u.amax() == 0.0);
        assert_close(
            "zero-residual l_xx",
            gn.l_xx.as_slice(),
            exact.l_xx.as_slice(),
            AD_TOL,
        );
        assert_close(
            "zero-residual l_uu",
            gn.l_uu.as_slice(),
            exact.l_uu.as_slice(),
            AD_TOL,
        );
        assert_close(
            "zero-residual l_ux",
            gn.l_ux.as_slice(),
            exact.l_ux.as_slice(),
            AD_TOL,
        );

        let (mut gn_t, mut exact_t) = (poisoned_terminal::<3>(), poisoned_terminal::<3>());
        Cost::<3, 2>::terminal_derivatives(&cost, k, &x, &mut gn_t);
        Cost::<3, 2>::terminal_derivatives(&AdOnly(&cost), k, &x, &mut exact_t);
        assert_close(
            "zero-residual terminal l_xx",
            gn_t.l_xx.as_slice(),
            exact_t.l_xx.as_slice(),
            AD_TOL,
        );

        // Move off the zero set: the dropped curvature term is now visible.
        let x_off = x + SVector::from([0.4, -0.3, 0.5]);
        cost.running_derivatives(k, &x_off, &u, &mut gn);
        AdOnly(&cost).running_derivatives(k, &x_off, &u, &mut exact);
        assert!(max_relative_error(gn.l_xx.as_slice(), exact.l_xx.as_slice()) > 1e-3);
    }
}

/// Samples whose entries encode their index, so a wrong index cannot go unnoticed.
fn samples() -> Vec<SVector<f64, 2>> {
    (0..4)
        .map(|i| SVector::from([10.0 * i as f64 + 1.0, -(i as f64)]))
        .collect()
}

// Truth: the documented rule — samples[k − start_knot], clamped to the first and last sample.
#[test]
fn trajectory_reference_clamps_before_start_and_after_end() {
    let s = samples();
    let mut r = TrajectoryReference::new(s.clone());
    assert_eq!(r.start_knot, 0);
    let expected_at_start_0 = [s[0], s[1], s[2], s[3], s[3], s[3]];
    for (k, e) in expected_at_start_0.iter().enumerate() {
        assert_eq!(r.at(k), *e, "start 0, knot {k}");
    }
    assert_eq!(r.at(1_000_000), s[3]);

    r.start_knot = 2;
    let expected_at_start_2 = [s[0], s[0], s[0], s[1], s[2], s[3], s[3], s[3]];
    for (k, e) in expected_at_start_2.iter().enumerate() {
        assert_eq!(r.at(k), *e, "start 2, knot {k}");
    }

    r.start_knot = -2;
    let expected_at_start_minus_2 = [s[2], s[3], s[3]];
    for (k, e) in expected_at_start_minus_2.iter().enumerate() {
        assert_eq!(r.at(k), *e, "start −2, knot {k}");
    }

    r.start_knot = -100;
    assert_eq!(r.at(0), s[3]);
}

// Truth: receding horizon — after start_knot −= 1, knot k reads what knot k + 1 read before.
#[test]
fn trajectory_reference_start_knot_shift_advances_the_reference() {
    let mut r = TrajectoryReference::new(samples());
    for start in (-5..=5).rev() {
        r.start_knot = start;
        let before: Vec<_> = (0..12).map(|k| r.at(k)).collect();
        r.start_knot = start - 1;
        for k in 0..11 {
            assert_eq!(
                r.at(k),
                before[k + 1],
                "start {start} → {}, knot {k}",
                start - 1
            );
        }
    }
}

// Truth: the documented reading of an empty trajectory (zeros) and of a single sample (constant).
#[test]
fn trajectory_reference_degenerate_sample_lists() {
    let empty = TrajectoryReference::<3>::new(Vec::new());
    assert_eq!(empty.at(0), SVector::<f64, 3>::zeros());
    assert_eq!(empty.at(7), SVector::<f64, 3>::zeros());
    let single = TrajectoryReference::new(vec![SVector::from([2.5])]);
    for k in [0, 1, 50] {
        assert_eq!(single.at(k), SVector::from([2.5]));
    }
}

// Truth: the documented rules of a step (before while k < step_knot), a constant and a closure.
#[test]
fn step_constant_and_closure_references() {
    let (before, after) = (SVector::from([1.0, 2.0]), SVector::from([-3.0, 4.0]));
    let step = StepReference {
        before,
        after,
        step_knot: 5,
    };
    for k in 0..5 {
        assert_eq!(step.at(k), before);
    }
    for k in [5, 6, 100] {
        assert_eq!(step.at(k), after);
    }
    let immediate = StepReference {
        step_knot: 0,
        ..step
    };
    assert_eq!(immediate.at(0), after);

    let constant = SVector::from([0.5, -0.5]);
    assert_eq!(Reference::at(&constant, 42), constant);
    let ramp = |k: usize| SVector::from([k as f64, 2.0 * k as f64]);
    assert_eq!(Reference::at(&ramp, 3), SVector::from([3.0, 6.0]));
}

// Truth: a tracking cost and its gradient vanish on the reference, and it is positive off it.
#[test]
fn tracking_cost_vanishes_on_its_reference() {
    let mut rng = Rng(11);
    let cost = trajectory_tracking(&mut rng);
    for k in 0..12 {
        let (x_ref, u_ref) = (cost.state_reference.at(k), cost.control_reference.at(k));
        let d = check_running("on reference", &cost, k, &x_ref, &u_ref);
        assert_eq!(d.value, 0.0);
        assert!(d.l_x.amax() == 0.0 && d.l_u.amax() == 0.0);
        assert!(cost.running(k, &(x_ref + SVector::repeat(0.1)), &u_ref) > 0.0);
    }
    // The terminal reference is read at the knot it is given: at 15, past the end of the
    // samples (start 3 + 6 samples → last sample at knot 8), the last sample holds; at 5 it is
    // sample 2.
    let samples = &cost.state_reference.samples;
    let last = *samples.last().unwrap();
    assert_eq!(Cost::<NX, NU>::terminal(&cost, 15, &last), 0.0);
    assert!(Cost::<NX, NU>::terminal(&cost, 15, &samples[0]) > 0.0);
    assert_eq!(Cost::<NX, NU>::terminal(&cost, 5, &samples[2]), 0.0);
    assert!(Cost::<NX, NU>::terminal(&cost, 5, &last) > 0.0);
}
