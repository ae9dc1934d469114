//! Explicit Euler and RK4, each with its chain rule through its stages for models with an
//! analytic Jacobian (semi-implicit Euler is in `semi_implicit`).

use nalgebra::{SMatrix, SVector};

use crate::continuous::{ContinuousDynamics, Integrator};
use crate::lanes::{set_tangent, Lanes};
use crate::{Linearization, Scalar};

/// Explicit (forward) Euler: x⁺ = x + dt·f(x, u). First order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExplicitEuler;

impl Integrator for ExplicitEuler {
    #[inline]
    fn integrate<M, S, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
        dt: f64,
    ) -> SVector<S, NX>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
        S: Scalar,
    {
        let xdot = model.derivative(x, u);
        x + xdot * S::from(dt)
    }

    fn linearize<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        let mut c = Linearization::default();
        if !model.jacobian(x, u, &mut c) {
            return false;
        }
        out.f = x + c.f * dt;
        out.f_x = SMatrix::identity() + c.f_x * dt;
        out.f_u = c.f_u * dt;
        true
    }
}

/// Classic fourth-order Runge–Kutta.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rk4;

impl Integrator for Rk4 {
    #[inline]
    fn integrate<M, S, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<S, NX>,
        u: &SVector<S, NU>,
        dt: f64,
    ) -> SVector<S, NX>
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
        S: Scalar,
    {
        let h = S::from(dt);
        let half = S::from(0.5 * dt);
        let k1 = model.derivative(x, u);
        let k2 = model.derivative(&(x + k1 * half), u);
        let k3 = model.derivative(&(x + k2 * half), u);
        let k4 = model.derivative(&(x + k3 * h), u);
        x + (k1 + (k2 + k3) * S::from(2.0) + k4) * (h * (1.0 / 6.0))
    }

    fn linearize<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        // Stage j: k_j = ẋ(x + c_j·dt·k_{j−1}), dk_j/dx = A_j·(I + c_j·dt·dk_{j−1}/dx),
        // dk_j/du = A_j·c_j·dt·dk_{j−1}/du + B_j; the step is x + dt/6·(k₁ + 2k₂ + 2k₃ + k₄).
        // The stages' states and Jacobians first, then the tangents two columns at a time,
        // with the products by the entries of A_j that the model declares structural zeros
        // left out (the same sums: they add only zeros).
        let mut stages = [Linearization::<NX, NU>::default(); 4];
        if !model.jacobian(x, u, &mut stages[0]) {
            return false;
        }
        let mut sum = stages[0].f;
        for (stage, (offset, weight)) in STAGES.into_iter().enumerate() {
            let state = x + stages[stage].f * (offset * dt);
            if !model.jacobian(&state, u, &mut stages[stage + 1]) {
                return false;
            }
            sum += stages[stage + 1].f * weight;
        }
        out.f = x + sum * (dt / 6.0);

        let nonzeros = model.jacobian_nonzeros();
        let sixth = Lanes::splat(dt / 6.0);
        for pair in 0..(NX + NU).div_ceil(2) {
            let columns = [2 * pair, 2 * pair + 1];
            // [I | 0]'s rows, −0 (the identity of addition, which folds away) in a column of
            // ∂x/∂u.
            let start: [Lanes; NX] = std::array::from_fn(|i| {
                Lanes::new(columns.map(|column| match column {
                    c if c == i => 1.0,
                    c if c < NX => 0.0,
                    _ => -0.0,
                }))
            });
            // dk₁ = [A₁ | B₁].
            let mut k: [Lanes; NX] = std::array::from_fn(|i| {
                Lanes::new(columns.map(|column| jacobian_entry(&stages[0], &nonzeros, i, column)))
            });
            let mut sum = k;
            for (stage, (offset, weight)) in STAGES.into_iter().enumerate() {
                let c = &stages[stage + 1];
                let a = Lanes::splat(offset * dt);
                let y: [Lanes; NX] = std::array::from_fn(|l| start[l].plus(k[l].times(a)));
                k = std::array::from_fn(|i| {
                    // The sum starts with the first kept product, as a dense product's sum
                    // does (its other terms add only zeros).
                    let mut d: Option<Lanes> = None;
                    for (l, &kept) in nonzeros[i].iter().enumerate() {
                        if kept {
                            let product = Lanes::splat(c.f_x[(i, l)]).times(y[l]);
                            d = Some(d.map_or(product, |d| d.plus(product)));
                        }
                    }
                    let d = d.unwrap_or(Lanes::splat(0.0));
                    d.plus(Lanes::new(columns.map(|column| input_entry(c, i, column))))
                });
                let weight = Lanes::splat(weight);
                sum = std::array::from_fn(|i| sum[i].plus(k[i].times(weight)));
            }
            for (i, (start, sum)) in start.iter().zip(&sum).enumerate() {
                let lanes = start.plus(sum.times(sixth));
                for (&column, value) in columns.iter().zip(lanes.get()) {
                    set_tangent(out, i, column, value);
                }
            }
        }
        true
    }
}

/// RK4's stages after the first: the offset of each one's state, c_j (in steps), and the
/// weight of its rate in the step.
const STAGES: [(f64, f64); 3] = [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)];

/// Entry (row, column) of [A | B] from `c`: 0 at a structural zero of A (`nonzeros`) and past
/// the last column.
#[inline(always)]
fn jacobian_entry<const NX: usize, const NU: usize>(
    c: &Linearization<NX, NU>,
    nonzeros: &[[bool; NX]; NX],
    row: usize,
    column: usize,
) -> f64 {
    match column {
        column if column < NX && nonzeros[row][column] => c.f_x[(row, column)],
        column if column < NX => 0.0,
        column => input_entry(c, row, column),
    }
}

/// Entry (row, column − NX) of B from `c` for a column of ∂x/∂u, else −0 (the identity of
/// addition: adding it folds away).
#[inline(always)]
fn input_entry<const NX: usize, const NU: usize>(
    c: &Linearization<NX, NU>,
    row: usize,
    column: usize,
) -> f64 {
    if (NX..NX + NU).contains(&column) {
        c.f_u[(row, column - NX)]
    } else {
        -0.0
    }
}
