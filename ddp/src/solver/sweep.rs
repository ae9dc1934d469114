//! The backward pass's recursion from knot to knot: what it carries (V_x, V_xx, the gap
//! gradient, the expected reduction) and one knot's step, gain and value update.
//!
//! Most passes are Gauss–Newton with box bounds at most, and at most knots the Newton step is
//! inside the box: those knots take a lean path with no call in it, so that no value is
//! spilled around one. A knot whose step needs the box-QP finishes in a separate cold
//! function, and full DDP or general linear constraints take the general path for the whole
//! pass. On CPUs with AVX2 the lean path is compiled for it, and a knot of four states and one
//! control is `avx`'s kernel; the results are the baseline's bit for bit.

use nalgebra::{SMatrix, SVector};
use sinew_costs::CostDerivatives;
use sinew_dynamics::{Dynamics, Linearization, SecondOrder};

#[cfg(target_arch = "x86_64")]
use super::avx;
use super::expansion::{columns, dot, expand_control, value_update, ControlExpansion};
use super::newton::interior_newton_step;
use crate::error::non_finite;
use crate::linear_qp::LinearQp;
use crate::{solve_box_qp, BoxQpOptions, ControlBounds, Quantity, SolveError};

/// What every knot of one backward pass reads: the options hoisted out of the loop, the
/// problem's dynamics and bounds, and the stage QP of general linear constraints.
pub(super) struct PassSetup<'a, D, const NX: usize, const NU: usize> {
    pub(super) dynamics: &'a D,
    pub(super) bounds: &'a ControlBounds<NU>,
    pub(super) box_qp: &'a BoxQpOptions,
    pub(super) linear_qp: &'a mut Option<LinearQp<NU>>,
    /// λ.
    pub(super) lambda: f64,
    pub(super) full_ddp: bool,
    /// λ goes into V'_xx inside Q_uu and Q_ux instead of onto Q_uu.
    pub(super) state_regularization: bool,
    pub(super) bounded: bool,
    /// A carried tick's gap is open: the gap gradient is taken along.
    pub(super) gap: bool,
}

/// One stretch of knots whose derivatives are contiguous in the solver's buffers (the
/// receding-horizon ring splits the horizon into at most two): entry i of every slice is knot
/// `first_knot + i`.
pub(super) struct KnotRun<'a, const NX: usize, const NU: usize> {
    pub(super) first_knot: usize,
    pub(super) linearizations: &'a [Linearization<NX, NU>],
    pub(super) cost_derivatives: &'a [CostDerivatives<NX, NU>],
    pub(super) x: &'a [SVector<f64, NX>],
    pub(super) u: &'a [SVector<f64, NU>],
    pub(super) feedforward: &'a mut [SVector<f64, NU>],
    pub(super) gains: &'a mut [SMatrix<f64, NU, NX>],
}

/// What the pass carries from knot k + 1 to knot k.
pub(super) struct Sweep<const NX: usize, const NU: usize> {
    /// V_x of knot k + 1.
    pub(super) v_x: SVector<f64, NX>,
    /// V_xx of knot k + 1.
    pub(super) v_xx: SMatrix<f64, NX, NX>,
    /// The gap gradient of knot k + 1 (see `KnotZeroValue`), zero while no gap is open.
    pub(super) hold_v_x: SVector<f64, NX>,
    /// Σ k·Q_u and Σ ½k·Q_uu k over the knots so far.
    pub(super) expected: [f64; 2],
    /// max |k_i| / (|u_i| + 1) over the knots so far.
    pub(super) gradient_norm: f64,
    /// The step of knot k + 1 (the previous pass's last step at k = T − 1): the box-QP's
    /// warm start.
    pub(super) warm: SVector<f64, NU>,
}

/// One knot's inputs to the backward pass.
struct Knot<'a, const NX: usize, const NU: usize> {
    k: usize,
    lin: &'a Linearization<NX, NU>,
    c: &'a CostDerivatives<NX, NU>,
    x: &'a SVector<f64, NX>,
    u: &'a SVector<f64, NU>,
}

/// A stage policy: the step k and the gain K.
type Policy<const NX: usize, const NU: usize> = (SVector<f64, NU>, SMatrix<f64, NU, NX>);

impl<const NX: usize, const NU: usize> Sweep<NX, NU> {
    /// The value model and the expected reduction are finite. A non-finite Newton step or
    /// gain of the lean path is not tested at its knot: it makes V_xx (a gain), V_x and the
    /// expected reduction (a step) non-finite from there on, which this tests once.
    pub(super) fn value_finite(&self) -> bool {
        self.v_xx
            .iter()
            .chain(self.v_x.iter())
            .chain(self.expected.iter())
            .all(|v| v.is_finite())
    }

    /// The knots of `run`, last first, their policy into the run's buffers: the lean path
    /// when `setup` has neither full DDP nor general linear constraints, else the general
    /// one. False when Q_uu is not positive definite, a stage QP fails or a step or gain is
    /// not finite.
    pub(super) fn run<D: Dynamics<NX, NU>>(
        &mut self,
        setup: &mut PassSetup<'_, D, NX, NU>,
        run: KnotRun<'_, NX, NU>,
    ) -> Result<bool, SolveError> {
        if setup.full_ddp || setup.linear_qp.is_some() {
            return self.run_knots::<D, true, false>(setup, run);
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, which is all `run_lean_avx` requires.
            return Ok(unsafe { self.run_lean_avx(setup, run) });
        }
        self.run_knots::<D, false, false>(setup, run)
    }

    /// The lean path compiled for AVX2: three-operand instructions, broadcasts and 256-bit
    /// registers instead of the SSE2 baseline's register copies and spills, and for NX = 4,
    /// NU = 1 the kernel of `avx`. No fused multiply-add: the results are the baseline's,
    /// bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_lean_avx<D: Dynamics<NX, NU>>(
        &mut self,
        setup: &mut PassSetup<'_, D, NX, NU>,
        run: KnotRun<'_, NX, NU>,
    ) -> bool {
        // The lean path returns no error.
        self.run_knots::<D, false, true>(setup, run)
            .unwrap_or(false)
    }

    /// [`run`](Self::run) with the path fixed at compile time.
    #[inline(always)]
    fn run_knots<D: Dynamics<NX, NU>, const GENERAL: bool, const AVX: bool>(
        &mut self,
        setup: &mut PassSetup<'_, D, NX, NU>,
        run: KnotRun<'_, NX, NU>,
    ) -> Result<bool, SolveError> {
        let n = run.linearizations.len();
        let (cost_derivatives, x, u) = (&run.cost_derivatives[..n], &run.x[..n], &run.u[..n]);
        let (feedforward, gains) = (&mut run.feedforward[..n], &mut run.gains[..n]);
        for i in (0..n).rev() {
            let knot = Knot {
                k: run.first_knot + i,
                lin: &run.linearizations[i],
                c: &cost_derivatives[i],
                x: &x[i],
                u: &u[i],
            };
            let (step, gain) = (&mut feedforward[i], &mut gains[i]);
            let done = if GENERAL {
                self.general_knot(setup, knot, step, gain)?
            } else {
                self.lean_knot::<D, AVX>(setup, knot, step, gain)
            };
            if !done {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// One knot, Gauss–Newton, box bounds at most: (9)–(17) with the Newton step when it is
    /// inside the box, else [`box_qp_knot`](Self::box_qp_knot). A non-finite Newton step or
    /// gain is not tested here: it makes V_xx (a gain), V_x and the expected reduction (a
    /// step) non-finite, which the end of the pass tests.
    #[inline(always)]
    fn lean_knot<D: Dynamics<NX, NU>, const AVX: bool>(
        &mut self,
        setup: &PassSetup<'_, D, NX, NU>,
        knot: Knot<'_, NX, NU>,
        step: &mut SVector<f64, NU>,
        gain: &mut SMatrix<f64, NU, NX>,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if AVX && !setup.state_regularization {
            let inputs = avx::LeanInputs {
                c: knot.c,
                lin: knot.lin,
                u: knot.u,
                v_x: &self.v_x,
                v_xx: &self.v_xx,
                hold_v_x: &self.hold_v_x,
                lambda: setup.lambda,
                bounds: setup.bounded.then_some(setup.bounds),
                gap: setup.gap,
            };
            // SAFETY: AVX is set on the path `run_lean_avx` takes, after testing for AVX2.
            if let Some(done) = unsafe { avx::lean_knot(inputs) } {
                self.v_x = done.v_x;
                self.v_xx = done.v_xx;
                self.hold_v_x = done.hold_v_x;
                self.expected[0] += done.expected[0];
                self.expected[1] += done.expected[1];
                self.take_policy(&knot, done.step, done.gain, step, gain);
                return true;
            }
        }
        let q = expand_control(knot.c, knot.lin, &self.v_x, &self.v_xx);
        let (q_uu_reg, q_ux_reg) = regularized(setup, knot.lin, &q);
        match interior_newton_step(
            setup.bounded,
            &q_uu_reg,
            &q.q_u,
            &q_ux_reg,
            knot.u,
            setup.bounds,
        ) {
            Some(policy) => {
                self.finish(setup.gap, &knot, &q, policy, step, gain);
                true
            }
            None => self.box_qp_knot(setup, knot, step, gain),
        }
    }

    /// A lean knot whose Newton step is not inside the box, or whose Q_uu is not positive
    /// definite: the box-QP's step (14) and the value update. Q is formed again here, so that
    /// the lean path holds none of it in memory for this rare call. False when the pass fails
    /// here.
    #[cold]
    #[inline(never)]
    fn box_qp_knot<D: Dynamics<NX, NU>>(
        &mut self,
        setup: &PassSetup<'_, D, NX, NU>,
        knot: Knot<'_, NX, NU>,
        step: &mut SVector<f64, NU>,
        gain: &mut SMatrix<f64, NU, NX>,
    ) -> bool {
        let q = expand_control(knot.c, knot.lin, &self.v_x, &self.v_xx);
        let (q_uu_reg, q_ux_reg) = regularized(setup, knot.lin, &q);
        if !setup.bounded || !qp_inputs_finite(&q_uu_reg, &q.q_u, &q_ux_reg) {
            return false;
        }
        let Some(policy) = self.box_qp_step(setup, knot.u, &q_uu_reg, &q.q_u, &q_ux_reg) else {
            return false;
        };
        self.finish(setup.gap, &knot, &q, policy, step, gain);
        true
    }

    /// The box-QP's step within [u_lo − u, u_hi − u], warm-started at knot k + 1's, and its
    /// gain on the free controls; `None` when the QP fails or its result is not finite.
    fn box_qp_step<D>(
        &self,
        setup: &PassSetup<'_, D, NX, NU>,
        u: &SVector<f64, NU>,
        q_uu_reg: &SMatrix<f64, NU, NU>,
        q_u: &SVector<f64, NU>,
        q_ux_reg: &SMatrix<f64, NU, NX>,
    ) -> Option<Policy<NX, NU>> {
        let bounds = setup.bounds;
        let qp = solve_box_qp(
            q_uu_reg,
            q_u,
            &(bounds.lower - u),
            &(bounds.upper - u),
            &self.warm,
            setup.box_qp,
        );
        if !qp.status.is_success() {
            return None;
        }
        let policy = (qp.x, qp.free_solve(q_ux_reg));
        policy_finite(&policy).then_some(policy)
    }

    /// One knot with every option: full DDP's second-order terms, the stage QP of general
    /// linear constraints; the step and gain tested finite at the knot.
    #[inline(always)]
    fn general_knot<D: Dynamics<NX, NU>>(
        &mut self,
        setup: &mut PassSetup<'_, D, NX, NU>,
        knot: Knot<'_, NX, NU>,
        step: &mut SVector<f64, NU>,
        gain: &mut SMatrix<f64, NU, NX>,
    ) -> Result<bool, SolveError> {
        let full;
        let c = if setup.full_ddp {
            // The tensor contractions V'_x·f_xx, V'_x·f_ux, V'_x·f_uu of (11)–(13), added to
            // the cost's Hessians (symmetrised: the expansion reads them so).
            let mut second_order = SecondOrder::<NX, NU>::default();
            setup
                .dynamics
                .contract_second_order(knot.x, knot.u, &self.v_x, &mut second_order);
            if !second_order.is_finite() {
                return Err(non_finite(
                    knot.k,
                    Quantity::DynamicsSecondOrder,
                    "backward pass",
                ));
            }
            let c = knot.c;
            full = CostDerivatives {
                l_xx: c.l_xx + (second_order.xx + second_order.xx.transpose()) * 0.5,
                l_ux: c.l_ux + second_order.ux,
                l_uu: c.l_uu + (second_order.uu + second_order.uu.transpose()) * 0.5,
                ..*c
            };
            &full
        } else {
            knot.c
        };
        let q = expand_control(c, knot.lin, &self.v_x, &self.v_xx);
        let (q_uu_reg, q_ux_reg) = regularized(setup, knot.lin, &q);
        let policy = if let Some(qp) = setup.linear_qp {
            if !qp_inputs_finite(&q_uu_reg, &q.q_u, &q_ux_reg) {
                return Ok(false);
            }
            qp.solve(&q_uu_reg, &q.q_u, &q_ux_reg, knot.u)
        } else {
            match interior_newton_step(
                setup.bounded,
                &q_uu_reg,
                &q.q_u,
                &q_ux_reg,
                knot.u,
                setup.bounds,
            ) {
                Some(policy) => Some(policy),
                None if setup.bounded && qp_inputs_finite(&q_uu_reg, &q.q_u, &q_ux_reg) => {
                    self.box_qp_step(setup, knot.u, &q_uu_reg, &q.q_u, &q_ux_reg)
                }
                None => None,
            }
        };
        // V_x feeds the next knot's contraction: test here, not at the end of the pass.
        let Some(policy) = policy.filter(policy_finite) else {
            return Ok(false);
        };
        let knot = Knot { c, ..knot };
        self.finish(setup.gap, &knot, &q, policy, step, gain);
        Ok(true)
    }

    /// A knot's policy taken: the gap gradient, (11) and (15)–(17) in the form that stays
    /// exact when the step is clamped (Tassa 2014), the gradient norm, and the policy into
    /// `step`, `gain`.
    #[inline(always)]
    fn finish(
        &mut self,
        gap: bool,
        knot: &Knot<'_, NX, NU>,
        q: &ControlExpansion<NX, NU>,
        (knot_step, knot_gain): Policy<NX, NU>,
        step: &mut SVector<f64, NU>,
        gain: &mut SMatrix<f64, NU, NX>,
    ) {
        if gap {
            self.hold_v_x = hold_gradient(knot.c, knot.lin, &knot_gain, &self.hold_v_x);
        }
        value_update(
            knot.c,
            knot.lin,
            q,
            &knot_step,
            &knot_gain,
            &mut self.expected,
            &mut self.v_x,
            &mut self.v_xx,
        );
        self.take_policy(knot, knot_step, knot_gain, step, gain);
    }

    /// The gradient norm and the policy into `step`, `gain`.
    #[inline(always)]
    fn take_policy(
        &mut self,
        knot: &Knot<'_, NX, NU>,
        knot_step: SVector<f64, NU>,
        knot_gain: SMatrix<f64, NU, NX>,
        step: &mut SVector<f64, NU>,
        gain: &mut SMatrix<f64, NU, NX>,
    ) {
        for (s, u) in knot_step.iter().zip(knot.u.iter()) {
            // NaN compares false: a non-finite step fails the pass at its end instead.
            let relative = s.abs() / (u.abs() + 1.0);
            if relative > self.gradient_norm {
                self.gradient_norm = relative;
            }
        }
        self.warm = knot_step;
        *step = knot_step;
        *gain = knot_gain;
    }
}

/// Q_uu and Q_ux with λ: λI onto Q_uu, or (state regularisation) λ·f_uᵀf_u onto Q_uu and
/// λ·f_uᵀf_x onto Q_ux. Q_uu stays exactly symmetric.
#[inline(always)]
fn regularized<D, const NX: usize, const NU: usize>(
    setup: &PassSetup<'_, D, NX, NU>,
    lin: &Linearization<NX, NU>,
    q: &ControlExpansion<NX, NU>,
) -> (SMatrix<f64, NU, NU>, SMatrix<f64, NU, NX>) {
    let (mut q_uu, mut q_ux) = (q.q_uu, q.q_ux);
    if setup.state_regularization {
        let (f_x, f_u) = (columns(&lin.f_x), columns(&lin.f_u));
        for a in 0..NU {
            for b in 0..NU {
                q_uu[(a, b)] += setup.lambda * dot(&f_u[a], &f_u[b]);
            }
            for j in 0..NX {
                q_ux[(a, j)] += setup.lambda * dot(&f_u[a], &f_x[j]);
            }
        }
    } else {
        for a in 0..NU {
            q_uu[(a, a)] += setup.lambda;
        }
    }
    (q_uu, q_ux)
}

/// Every input of a stage QP is finite: a non-finite entry carried from an earlier knot's
/// untested Newton step ends the pass before a QP sees it.
fn qp_inputs_finite<const NX: usize, const NU: usize>(
    q_uu: &SMatrix<f64, NU, NU>,
    q_u: &SVector<f64, NU>,
    q_ux: &SMatrix<f64, NU, NX>,
) -> bool {
    q_uu.iter()
        .chain(q_u.iter())
        .chain(q_ux.iter())
        .all(|v| v.is_finite())
}

/// Every entry of the step and the gain is finite.
fn policy_finite<const NX: usize, const NU: usize>((step, gain): &Policy<NX, NU>) -> bool {
    step.iter().chain(gain.iter()).all(|v| v.is_finite())
}

/// The gap gradient one knot earlier: l_x + f_xᵀ·next + Kᵀ(l_u + f_uᵀ·next).
#[inline(always)]
fn hold_gradient<const NX: usize, const NU: usize>(
    c: &CostDerivatives<NX, NU>,
    lin: &Linearization<NX, NU>,
    gain: &SMatrix<f64, NU, NX>,
    next: &SVector<f64, NX>,
) -> SVector<f64, NX> {
    let (f_x, f_u, next) = (columns(&lin.f_x), columns(&lin.f_u), &columns(next)[0]);
    let control: [f64; NU] = std::array::from_fn(|a| c.l_u[a] + dot(&f_u[a], next));
    SVector::from_fn(|i, _| {
        let mut g = c.l_x[i] + dot(&f_x[i], next);
        for (a, control) in control.iter().enumerate() {
            g += gain[(a, i)] * control;
        }
        g
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::expansion::tests::numbers;
    use sinew_dynamics::models::LinearDynamics;

    /// A horizon of random knots: stable-ish linearisations, convex costs, a trajectory.
    struct Knots<const NX: usize, const NU: usize> {
        linearizations: Vec<Linearization<NX, NU>>,
        cost_derivatives: Vec<CostDerivatives<NX, NU>>,
        x: Vec<SVector<f64, NX>>,
        u: Vec<SVector<f64, NU>>,
        terminal: SMatrix<f64, NX, NX>,
        terminal_gradient: SVector<f64, NX>,
    }

    fn knots<const NX: usize, const NU: usize>(seed: u64, t: usize) -> Knots<NX, NU> {
        let mut r = numbers(seed);
        let mut linearizations = Vec::new();
        let mut cost_derivatives = Vec::new();
        for _ in 0..t {
            linearizations.push(Linearization {
                f: SVector::from_fn(|_, _| r()),
                f_x: SMatrix::identity() + SMatrix::from_fn(|_, _| 0.1 * r()),
                f_u: SMatrix::from_fn(|_, _| r()),
            });
            let a = SMatrix::<f64, NX, NX>::from_fn(|_, _| r());
            let b = SMatrix::<f64, NU, NU>::from_fn(|_, _| r());
            cost_derivatives.push(CostDerivatives {
                value: r(),
                l_x: SVector::from_fn(|_, _| r()),
                l_u: SVector::from_fn(|_, _| r()),
                l_xx: a * a.transpose() + SMatrix::identity(),
                l_uu: b * b.transpose() + SMatrix::identity() * 0.1,
                l_ux: SMatrix::from_fn(|_, _| 0.1 * r()),
            });
        }
        let a = SMatrix::<f64, NX, NX>::from_fn(|_, _| r());
        Knots {
            linearizations,
            cost_derivatives,
            x: (0..t).map(|_| SVector::from_fn(|_, _| r())).collect(),
            u: (0..t).map(|_| SVector::from_fn(|_, _| r())).collect(),
            terminal: a * a.transpose() + SMatrix::identity(),
            terminal_gradient: SVector::from_fn(|_, _| r()),
        }
    }

    /// What a sweep leaves: the carried state and the policy.
    type Outcome<const NX: usize, const NU: usize> = (
        bool,
        Sweep<NX, NU>,
        Vec<SVector<f64, NU>>,
        Vec<SMatrix<f64, NU, NX>>,
    );

    /// The knots swept with bounds ±`limit` and λ, in runs split at `split` (the ring's two
    /// stretches), on the lean path compiled for the baseline or (`avx`) for AVX2.
    fn sweep<const NX: usize, const NU: usize>(
        knots: &Knots<NX, NU>,
        limit: f64,
        lambda: f64,
        split: usize,
        avx: bool,
    ) -> Outcome<NX, NU> {
        let t = knots.u.len();
        let dynamics = LinearDynamics::new(SMatrix::zeros(), SMatrix::zeros(), SVector::zeros());
        let bounds = ControlBounds::symmetric(SVector::repeat(limit));
        let box_qp = BoxQpOptions::default();
        let mut linear_qp = None;
        let mut setup = PassSetup {
            dynamics: &dynamics,
            bounds: &bounds,
            box_qp: &box_qp,
            linear_qp: &mut linear_qp,
            lambda,
            full_ddp: false,
            state_regularization: false,
            bounded: bounds.is_active(),
            gap: true,
        };
        let mut sweep = Sweep {
            v_x: knots.terminal_gradient,
            v_xx: knots.terminal,
            hold_v_x: knots.terminal_gradient,
            expected: [0.0; 2],
            gradient_norm: 0.0,
            warm: SVector::zeros(),
        };
        let mut feedforward = vec![SVector::zeros(); t];
        let mut gains = vec![SMatrix::zeros(); t];
        let (ff_early, ff_late) = feedforward.split_at_mut(split);
        let (gains_early, gains_late) = gains.split_at_mut(split);
        let run = |first: usize, feedforward, gains| KnotRun {
            first_knot: first,
            linearizations: &knots.linearizations[first..first + ff_len(&feedforward)],
            cost_derivatives: &knots.cost_derivatives[first..first + ff_len(&feedforward)],
            x: &knots.x[first..first + ff_len(&feedforward)],
            u: &knots.u[first..first + ff_len(&feedforward)],
            feedforward,
            gains,
        };
        let mut done = true;
        for run in [
            run(split, ff_late, gains_late),
            run(0, ff_early, gains_early),
        ] {
            done &= if avx {
                #[cfg(target_arch = "x86_64")]
                {
                    // SAFETY: the callers test for AVX2 first.
                    unsafe { sweep.run_lean_avx(&mut setup, run) }
                }
                #[cfg(not(target_arch = "x86_64"))]
                unreachable!("AVX2 on x86-64 only")
            } else {
                sweep.run_knots::<_, false, false>(&mut setup, run).unwrap()
            };
        }
        (done, sweep, feedforward, gains)
    }

    fn ff_len<T>(slice: &&mut [T]) -> usize {
        slice.len()
    }

    /// The lean path's result, bit for bit, whatever the ring's split and whether the CPU's
    /// AVX2 build runs it: for NX = 4 with one control and NX = 3 with two, with the box
    /// tight enough that some knots go through the box-QP.
    fn same_bits<const NX: usize, const NU: usize>(seed: u64) {
        let knots = knots::<NX, NU>(seed, 30);
        for limit in [f64::INFINITY, 0.3] {
            let (done, base, feedforward, gains) = sweep(&knots, limit, 1e-6, 30, false);
            assert!(done && base.value_finite());
            let clamped = feedforward
                .iter()
                .flat_map(|k| k.iter())
                .filter(|k| k.abs() >= 0.3 - 1e-12)
                .count();
            assert!(limit.is_infinite() || clamped > 0, "no knot hit the box");
            let mut variants = vec![sweep(&knots, limit, 1e-6, 11, false)];
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") {
                variants.push(sweep(&knots, limit, 1e-6, 30, true));
                variants.push(sweep(&knots, limit, 1e-6, 7, true));
            }
            for (done, other, other_feedforward, other_gains) in variants {
                assert!(done);
                assert_eq!(other.v_x, base.v_x);
                assert_eq!(other.v_xx, base.v_xx);
                assert_eq!(other.hold_v_x, base.hold_v_x);
                assert_eq!(other.expected, base.expected);
                assert_eq!(other.gradient_norm, base.gradient_norm);
                assert_eq!(other_feedforward, feedforward);
                assert_eq!(other_gains, gains);
            }
        }
    }

    #[test]
    fn lean_path_is_the_same_on_every_build_and_split() {
        for seed in 1..6 {
            same_bits::<4, 1>(seed);
            same_bits::<3, 2>(seed);
        }
    }

    /// Without bounds the sweep is the Riccati recursion: against nalgebra's products and
    /// inverses (λ on Q_uu), knot by knot from the last.
    #[test]
    fn unbounded_sweep_is_the_riccati_recursion() {
        let knots = knots::<4, 2>(3, 20);
        let lambda = 0.01;
        let (done, swept, feedforward, gains) = sweep(&knots, f64::INFINITY, lambda, 20, false);
        assert!(done);
        let (mut v_x, mut v_xx) = (knots.terminal_gradient, knots.terminal);
        for k in (0..20).rev() {
            let (lin, c) = (&knots.linearizations[k], &knots.cost_derivatives[k]);
            let (f_x, f_u) = (lin.f_x, lin.f_u);
            let q_x = c.l_x + f_x.transpose() * v_x;
            let q_u = c.l_u + f_u.transpose() * v_x;
            let q_xx = c.l_xx + f_x.transpose() * v_xx * f_x;
            let q_ux = c.l_ux + f_u.transpose() * v_xx * f_x;
            let q_uu = c.l_uu + f_u.transpose() * v_xx * f_u;
            let inverse = (q_uu + SMatrix::<f64, 2, 2>::identity() * lambda)
                .try_inverse()
                .unwrap();
            let (step, gain) = (-inverse * q_u, -inverse * q_ux);
            let scale = step.amax().max(1.0);
            assert!((feedforward[k] - step).amax() <= 1e-10 * scale, "knot {k}");
            assert!((gains[k] - gain).amax() <= 1e-10 * gain.amax().max(1.0));
            let k_t = gain.transpose();
            v_x = q_x + k_t * q_uu * step + k_t * q_u + q_ux.transpose() * step;
            v_xx = q_xx + k_t * q_uu * gain + k_t * q_ux + q_ux.transpose() * gain;
            v_xx = (v_xx + v_xx.transpose()) * 0.5;
        }
        assert!((swept.v_xx - v_xx).amax() <= 1e-9 * v_xx.amax());
        assert!((swept.v_x - v_x).amax() <= 1e-9 * v_x.amax().max(1.0));
    }

    /// A Newton step that overflows is not tested at its knot but leaves the value model
    /// non-finite, which fails the pass at its end (knot 0) or at the next knot, whose Q_uu
    /// is then not finite.
    #[test]
    fn overflowing_step_fails_the_pass() {
        for knot in [0, 6] {
            let mut knots = knots::<4, 1>(5, 10);
            knots.linearizations[knot].f_u = SMatrix::zeros();
            knots.cost_derivatives[knot].l_uu = SMatrix::from([[1e-300]]);
            knots.cost_derivatives[knot].l_u = SVector::from([1e300]);
            let (done, swept, feedforward, _) = sweep(&knots, f64::INFINITY, 0.0, 10, false);
            assert!(feedforward[knot][0].is_infinite());
            assert!(!(done && swept.value_finite()), "knot {knot}");
            // Knot 0 has no knot after it: the end of the pass tests it.
            assert_eq!(done, knot == 0);
        }
    }
}
