//! Semi-implicit Euler, and its chain rule through the stages for models with an analytic
//! Jacobian: at each step the state and the stages' tangent maps, then the tangents two
//! columns at a time, in registers from the first step to the last.

use nalgebra::SVector;

use crate::continuous::{ContinuousDynamics, Integrator};
use crate::lanes::{set_tangent, tangent, Lanes};
use crate::{Linearization, Scalar};

/// True when every component that is not a velocity has its rate in the state
/// ([`ContinuousDynamics::velocity_of`]).
#[inline(always)]
fn reads_all_rates<M, const NX: usize, const NU: usize>(model: &M) -> bool
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    (0..NX).all(|i| model.is_velocity(i) || model.velocity_of(i).is_some())
}

/// True for a component whose rate stage 2 takes from the model: neither a velocity nor one
/// whose rate is a state component.
#[inline(always)]
fn rate_from_model<M, const NX: usize, const NU: usize>(model: &M, i: usize) -> bool
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    !model.is_velocity(i) && model.velocity_of(i).is_none()
}

/// Semi-implicit (symplectic) Euler: velocities first, v⁺ = v + dt·a(x, u), then the other
/// components with the new velocities, p⁺ = p + dt·f_p(x with v⁺, u). First order, but it keeps
/// the energy of an undamped oscillator bounded where explicit Euler makes it grow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SemiImplicitEuler;

impl Integrator for SemiImplicitEuler {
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
        let dt = S::from(dt);
        let xdot = model.derivative(x, u);
        let mut with_new_velocities = *x;
        for i in 0..NX {
            if model.is_velocity(i) {
                with_new_velocities[i] = x[i] + xdot[i] * dt;
            }
        }
        // The rates that are not state velocities need the model at the new velocities.
        let xdot_new = if reads_all_rates(model) {
            with_new_velocities
        } else {
            model.derivative(&with_new_velocities, u)
        };
        let mut next = with_new_velocities;
        for i in 0..NX {
            if !model.is_velocity(i) {
                let rate = match model.velocity_of(i) {
                    Some(j) => with_new_velocities[j],
                    None => xdot_new[i],
                };
                next[i] = x[i] + rate * dt;
            }
        }
        next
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
        self.linearize_steps(model, x, u, dt, 1, out)
    }

    /// The tangents through the two stages. Stage 1 moves the velocity rows,
    /// x' = x + dt·P_v·ẋ(x): M' = M + dt·P_v·(A₁M + B₁); stage 2 the others with the new
    /// velocities, x⁺ = x' + dt·P_p·ẋ(x'): M⁺ = M' + dt·P_p·(A₂M' + B₂). A step costs one
    /// product per tangent entry and entry of A on the moved rows that the model's
    /// [`jacobian_nonzeros`](ContinuousDynamics::jacobian_nonzeros) keeps, where the Jacobian
    /// of the step and a chain product cost about twice as many.
    #[inline]
    fn propagate<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        u: &SVector<f64, NU>,
        dt: f64,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        semi_implicit_steps(model, u, dt, 1, false, out)
    }

    /// The steps in one loop around one inlined copy of the step, so that the model's
    /// coefficients and switches are read and checked once (hoisted out of the loop), with
    /// the tangents in registers two columns at a time.
    fn linearize_steps<M, const NX: usize, const NU: usize>(
        &self,
        model: &M,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        dt: f64,
        steps: usize,
        out: &mut Linearization<NX, NU>,
    ) -> bool
    where
        M: ContinuousDynamics<NX, NU> + ?Sized,
    {
        out.f = *x;
        semi_implicit_steps(model, u, dt, steps.max(1), true, out)
    }
}

/// Turns `c`'s ∂ẋ/∂x and ∂ẋ/∂u on rows `rows` into the tangent map of the explicit stage
/// x' = x + dt·ẋ(x) on those rows: I + dt·A (the entries `nonzeros` keeps; the diagonal is 1
/// where A's is a structural zero, and not stored) and dt·B. Once per stage, not once per
/// tangent column.
#[inline(always)]
fn scale_stage<const NX: usize, const NU: usize>(
    c: &mut Linearization<NX, NU>,
    nonzeros: &[[bool; NX]; NX],
    dt: f64,
    rows: impl Fn(usize) -> bool,
) {
    for (i, kept) in nonzeros.iter().enumerate() {
        if !rows(i) {
            continue;
        }
        for (l, &kept) in kept.iter().enumerate() {
            if kept {
                let scaled = dt * c.f_x[(i, l)];
                c.f_x[(i, l)] = if i == l { 1.0 + scaled } else { scaled };
            }
        }
        for j in 0..NU {
            c.f_u[(i, j)] *= dt;
        }
    }
}

/// Entry (row, column) of a stage's tangent map ([`scale_stage`]) on [∂x/∂x₀ | ∂x/∂u] for
/// a row it moves: 1 on a diagonal it does not store, 0 past the last column.
#[inline(always)]
fn stage_entry<const NX: usize, const NU: usize>(
    stage: &Linearization<NX, NU>,
    nonzeros: &[[bool; NX]; NX],
    row: usize,
    column: usize,
) -> f64 {
    if column < NX {
        match (nonzeros[row][column], row == column) {
            (true, _) => stage.f_x[(row, column)],
            (false, true) => 1.0,
            (false, false) => 0.0,
        }
    } else if column < NX + NU {
        stage.f_u[(row, column - NX)]
    } else {
        0.0
    }
}

/// Rows `rows` of the tangent columns `columns` after one explicit stage with the tangent map
/// `stage` ([`scale_stage`]): row i of (I + dt·A)·M + dt·[0 | B], the others unchanged. From
/// the identity (`from_identity`: the tangents of no step) that is the map's own row, without
/// products.
#[inline(always)]
fn advance_rows<const NX: usize, const NU: usize>(
    stage: &Linearization<NX, NU>,
    nonzeros: &[[bool; NX]; NX],
    columns: [usize; 2],
    rows: impl Fn(usize) -> bool,
    from_identity: bool,
    m: &mut [Lanes; NX],
) {
    let before = *m;
    for i in 0..NX {
        if !rows(i) {
            continue;
        }
        if from_identity {
            m[i] = Lanes::new(columns.map(|column| stage_entry(stage, nonzeros, i, column)));
            continue;
        }
        let mut next = if nonzeros[i][i] {
            Lanes::splat(stage.f_x[(i, i)]).times(before[i])
        } else {
            before[i]
        };
        for l in 0..NX {
            if l != i && nonzeros[i][l] {
                next = next.plus(Lanes::splat(stage.f_x[(i, l)]).times(before[l]));
            }
        }
        // −0, the identity of addition, in a column of ∂x/∂x₀: the sum folds away there.
        m[i] = next.plus(Lanes::new(columns.map(|column| {
            if (NX..NX + NU).contains(&column) {
                stage.f_u[(i, column - NX)]
            } else {
                -0.0
            }
        })));
    }
}

/// The tangents as lanes, pair p (columns 2p and 2p + 1 of [∂x/∂x₀ | ∂x/∂u]) row by row: in
/// `low[p]` for p < NX, else in `high[p − NX]` (there are at most NX + NU pairs).
struct TangentLanes<const NX: usize, const NU: usize> {
    low: [[Lanes; NX]; NX],
    high: [[Lanes; NX]; NU],
}

impl<const NX: usize, const NU: usize> TangentLanes<NX, NU> {
    /// The number of pairs: ⌈(NX + NU)/2⌉.
    const PAIRS: usize = (NX + NU).div_ceil(2);

    /// The lanes of `t`, or those of no step (I, 0) when `from_identity`.
    #[inline(always)]
    fn new(t: &Linearization<NX, NU>, from_identity: bool) -> Self {
        let mut lanes = Self {
            low: [[Lanes::splat(0.0); NX]; NX],
            high: [[Lanes::splat(0.0); NX]; NU],
        };
        for pair in 0..Self::PAIRS {
            let columns = [2 * pair, 2 * pair + 1];
            *lanes.pair(pair) = std::array::from_fn(|i| {
                Lanes::new(columns.map(|column| match from_identity {
                    true if column == i => 1.0,
                    true => 0.0,
                    false => tangent(t, i, column),
                }))
            });
        }
        lanes
    }

    /// Pair `pair`'s rows.
    #[inline(always)]
    fn pair(&mut self, pair: usize) -> &mut [Lanes; NX] {
        if pair < NX {
            &mut self.low[pair]
        } else {
            &mut self.high[pair - NX]
        }
    }

    /// Writes the lanes into `t`'s f_x and f_u.
    #[inline(always)]
    fn write(mut self, t: &mut Linearization<NX, NU>) {
        for pair in 0..Self::PAIRS {
            let columns = [2 * pair, 2 * pair + 1];
            for (i, lanes) in self.pair(pair).iter().enumerate() {
                for (&column, value) in columns.iter().zip(lanes.get()) {
                    set_tangent(t, i, column, value);
                }
            }
        }
    }
}

/// `steps` semi-implicit Euler steps of `out` (state and tangents, see
/// [`Integrator::propagate`]); `from_identity` when the tangents on entry are those of no step
/// (I, 0), which then are not read and make the first stage's products trivial. Returns false
/// (leaving `out` unspecified) when the model has no analytic Jacobian.
#[inline(always)]
fn semi_implicit_steps<M, const NX: usize, const NU: usize>(
    model: &M,
    u: &SVector<f64, NU>,
    dt: f64,
    steps: usize,
    from_identity: bool,
    out: &mut Linearization<NX, NU>,
) -> bool
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    let mut lanes = TangentLanes::new(out, from_identity);
    let mut x = out.f;
    let done = semi_implicit_step(model, u, dt, from_identity, &mut x, &mut lanes)
        && (1..steps).all(|_| semi_implicit_step(model, u, dt, false, &mut x, &mut lanes));
    if done {
        out.f = x;
        lanes.write(out);
    }
    done
}

/// One semi-implicit Euler step of the state `x` and the tangents `lanes`: the state and each
/// stage's tangent map ([`scale_stage`]), then the tangents a pair of columns at a time.
#[inline(always)]
fn semi_implicit_step<M, const NX: usize, const NU: usize>(
    model: &M,
    u: &SVector<f64, NU>,
    dt: f64,
    from_identity: bool,
    x: &mut SVector<f64, NX>,
    lanes: &mut TangentLanes<NX, NU>,
) -> bool
where
    M: ContinuousDynamics<NX, NU> + ?Sized,
{
    let all_rates = reads_all_rates(model);
    let nonzeros = model.jacobian_nonzeros();
    let velocity = |i: usize| model.is_velocity(i);
    let from_model = |i: usize| rate_from_model(model, i);
    // Stage 1, velocity rows: v' = v + dt·a(x).
    let mut first = Linearization::default();
    if !model.jacobian(x, u, &mut first) {
        return false;
    }
    for i in 0..NX {
        if velocity(i) {
            x[i] += first.f[i] * dt;
        }
    }
    scale_stage(&mut first, &nonzeros, dt, velocity);
    // Stage 2, the other rows from the state with the new velocities: p⁺ = p + dt·f_p(x').
    // Its map is unused when every rate that is not a velocity is in the state.
    let mid = *x;
    let mut second = Linearization::default();
    if !all_rates {
        if !model.jacobian(&mid, u, &mut second) {
            return false;
        }
        for i in 0..NX {
            if from_model(i) {
                x[i] = mid[i] + second.f[i] * dt;
            }
        }
        scale_stage(&mut second, &nonzeros, dt, from_model);
    }
    for i in 0..NX {
        if let (false, Some(j)) = (model.is_velocity(i), model.velocity_of(i)) {
            x[i] = mid[i] + mid[j] * dt;
        }
    }

    let dt_lanes = Lanes::splat(dt);
    for pair in 0..TangentLanes::<NX, NU>::PAIRS {
        let columns = [2 * pair, 2 * pair + 1];
        let m = lanes.pair(pair);
        advance_rows(&first, &nonzeros, columns, velocity, from_identity, m);
        let mid = *m;
        if !all_rates {
            advance_rows(&second, &nonzeros, columns, from_model, false, m);
        }
        // A rate that is a velocity x_j moves its row by dt times row j (A₂'s row is e_j).
        for i in 0..NX {
            if let (false, Some(j)) = (model.is_velocity(i), model.velocity_of(i)) {
                m[i] = mid[i].plus(mid[j].times(dt_lanes));
            }
        }
    }
    true
}
