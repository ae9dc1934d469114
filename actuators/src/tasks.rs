//! Costs for the two tasks of the paper (§3): position control (the joint angle q tracks a
//! reference) and torque control (the spring torque tracks a reference), with effort and
//! terminal terms. Both have analytic derivatives.
//!
//! They work for any model whose output is a state component (position) or a linear function
//! of the state (torque: τ_s = cᵀx, e.g. c = [k/R, 0, −k, 0] for the screw-cable actuator).
//! The McKibben pair's joint torque is nonlinear in its state: [`McKibbenTorqueTracking`]
//! (derivatives by AD).

use nalgebra::{SMatrix, SVector};
use sinew_costs::{Cost, CostDerivatives, QuadraticCost, Reference, TerminalDerivatives};
use sinew_dynamics::Scalar;

/// Weights of a tracking task (units: cost per squared unit of the tracked quantity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskWeights<const NX: usize, const NU: usize> {
    /// Running weight w on (y − y_ref)².
    pub tracking: f64,
    /// Running weights on u_i² (per A² for a current).
    pub effort: SVector<f64, NU>,
    /// Terminal weight on (y_T − y_ref(T))².
    pub terminal_tracking: f64,
    /// Terminal weights on x_T,i² (typically the velocities, to arrive at rest).
    pub terminal_state: SVector<f64, NX>,
}

/// y = cᵀx tracks y_ref(k): l = w(cᵀx − y_ref(k))² + Σ w_u,i u_i²,
/// l_T = w_T(cᵀx_T − y_ref(k_T))² + Σ w_x,i x_T,i², at the absolute knots k (and k_T for the
/// final state) the solver passes (see [`Cost`]). No dt factor.
///
/// ```
/// use sinew_actuators::{tasks, ScrewCableSea};
/// use sinew_costs::Cost;
/// use sinew_dynamics::SVector;
///
/// let sea = ScrewCableSea::paper();
/// let task = tasks::position(&sea, SVector::from([0.5]));
/// // 0.1 rad short of the 0.5 rad reference, no current: w_q · 0.1².
/// let l = task.running(0, &SVector::from([0.0, 0.0, 0.4, 0.0]), &SVector::from([0.0]));
/// assert!((l - task.weights.tracking * 0.01).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct OutputTracking<const NX: usize, const NU: usize, R> {
    /// The output row c (output units per state unit).
    pub output: SVector<f64, NX>,
    /// The reference y_ref(k).
    pub reference: R,
    /// The weights.
    pub weights: TaskWeights<NX, NU>,
}

impl<const NX: usize, const NU: usize, R: Reference<1>> OutputTracking<NX, NU, R> {
    #[inline]
    fn error<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
        let mut y = S::from(-self.reference.at(k)[0]);
        for i in 0..NX {
            y += x[i] * self.output[i];
        }
        y
    }
}

impl<const NX: usize, const NU: usize, R: Reference<1>> Cost<NX, NU> for OutputTracking<NX, NU, R> {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, NX>, u: &SVector<S, NU>) -> S {
        let e = self.error(k, x);
        let mut l = e * e * self.weights.tracking;
        for i in 0..NU {
            l += u[i] * u[i] * self.weights.effort[i];
        }
        l
    }

    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, NX>) -> S {
        let e = self.error(k, x);
        let mut l = e * e * self.weights.terminal_tracking;
        for i in 0..NX {
            l += x[i] * x[i] * self.weights.terminal_state[i];
        }
        l
    }

    fn running_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        u: &SVector<f64, NU>,
        out: &mut CostDerivatives<NX, NU>,
    ) {
        let e = self.error(k, x);
        let w = self.weights.tracking;
        let effort = &self.weights.effort;
        // As `running` computes it, operation for operation: the solver takes it as l.
        let mut value = e * e * w;
        for i in 0..NU {
            value += u[i] * u[i] * effort[i];
        }
        out.value = value;
        out.l_x = self.output * (2.0 * w * e);
        out.l_u = u.component_mul(effort) * 2.0;
        out.l_xx = self.output * self.output.transpose() * (2.0 * w);
        out.l_uu = SMatrix::from_diagonal(&(effort * 2.0));
        out.l_ux = SMatrix::zeros();
    }

    fn terminal_derivatives(
        &self,
        k: usize,
        x: &SVector<f64, NX>,
        out: &mut TerminalDerivatives<NX>,
    ) {
        let e = self.error(k, x);
        let w = self.weights.terminal_tracking;
        let ws = &self.weights.terminal_state;
        let mut value = e * e * w;
        for i in 0..NX {
            value += x[i] * x[i] * ws[i];
        }
        out.value = value;
        out.l_x = self.output * (2.0 * w * e) + x.component_mul(ws) * 2.0;
        out.l_xx =
            self.output * self.output.transpose() * (2.0 * w) + SMatrix::from_diagonal(&(ws * 2.0));
    }
}

/// The cost of the paper's own C++ DDP code (its Romeo actuator problem), on the screw-cable
/// state x = [θm, θ̇m, q, q̇]: ½(x − x_d)ᵀQ(x − x_d) + ½R·u² on every knot and
/// ½(x − x_d)ᵀQ(x − x_d) at the end, Q weighting the joint angle (1 per rad²) and the joint
/// velocity (0.01 per (rad/s)²), R = 1e-4 per A², x_d the joint at `target` rad (the motor
/// unweighted). Written without the constant ½x_dᵀQx_d.
///
/// ```
/// use sinew_actuators::tasks;
/// use sinew_costs::Cost;
/// use sinew_dynamics::SVector;
///
/// let cost = tasks::paper_code_regulation(1.0);
/// // At the target with no current only the dropped constant ½·1·1² is missing.
/// let l: f64 = cost.running(0, &SVector::from([0.0, 0.0, 1.0, 0.0]), &SVector::from([0.0]));
/// assert!((l + 0.5).abs() < 1e-15);
/// ```
pub fn paper_code_regulation(target: f64) -> QuadraticCost<4, 1> {
    let q = SMatrix::<f64, 4, 4>::from_diagonal(&SVector::from([0.0, 0.0, 1.0, 0.01]));
    let linear = -(q * SVector::from([0.0, 0.0, target, 0.0]));
    QuadraticCost::new(q, SMatrix::from([[1e-4]]))
        .with_linear(linear, SVector::zeros())
        .with_terminal(q, linear)
}

/// Position control of the screw-cable actuator: q = `x[2]` tracks `reference` (rad) with
/// w_q = 1e4 /rad², w_i = 1e-3 /A², terminal w_qT = 1e4 and w_v on q̇² and (θ̇m/R)² = 1e2
/// (the weights of the anchors' problem B).
pub fn position<R: Reference<1>>(
    sea: &crate::ScrewCableSea,
    reference: R,
) -> OutputTracking<4, 1, R> {
    let r = sea.parameters.reduction;
    OutputTracking {
        output: SVector::from([0.0, 0.0, 1.0, 0.0]),
        reference,
        weights: TaskWeights {
            tracking: 1e4,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1e4,
            terminal_state: SVector::from([0.0, 1e2 / (r * r), 0.0, 1e2]),
        },
    }
}

/// Torque control of the screw-cable actuator (paper §3): the spring torque
/// τ_s = k(θm/R − q) tracks `reference` (N·m) with w_τ = 1 /(N·m)², w_i = 1e-3 /A², terminal
/// w_τT = 1 and 1e-2 on the velocities. (Linear in x; with the spring effects on, this is
/// the nominal-stiffness torque.)
pub fn torque<R: Reference<1>>(
    sea: &crate::ScrewCableSea,
    reference: R,
) -> OutputTracking<4, 1, R> {
    let p = &sea.parameters;
    OutputTracking {
        output: sea.spring_torque_row(),
        reference,
        weights: TaskWeights {
            tracking: 1.0,
            effort: SVector::from([1e-3]),
            terminal_tracking: 1.0,
            terminal_state: SVector::from([0.0, 1e-2 / (p.reduction * p.reduction), 0.0, 1e-2]),
        },
    }
}

/// Torque control of the McKibben pair: its joint torque τ(x) = R(F₁(P₁, θ) − F₂(P₂, θ))
/// (N·m; Tondu–Lopez forces, nonlinear in θ and the pressures) tracks `reference` (N·m):
/// l = w(τ(x) − τ_ref(k))² + Σ w_u,i u_i², l_T = w_T(τ(x_T) − τ_ref(k_T))² + Σ w_x,i x_T,i²
/// (absolute knots, see [`Cost`]).
/// Derivatives by forward-mode AD (the [`Cost`] defaults).
///
/// ```
/// use sinew_actuators::{tasks::McKibbenTorqueTracking, McKibbenPair};
/// use sinew_costs::Cost;
/// use sinew_dynamics::SVector;
///
/// let pair = McKibbenPair::preset();
/// let task = McKibbenTorqueTracking::new(pair, SVector::from([2.0]));
/// let x = SVector::from([1.9, 0.0, 0.25e6, 0.15e6]);
/// let error = pair.joint_torque(&x) - 2.0;
/// let l = task.running(0, &x, &SVector::zeros());
/// assert!((l - task.weights.tracking * error * error).abs() < 1e-9);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct McKibbenTorqueTracking<R> {
    /// The pair whose joint torque is tracked.
    pub pair: crate::McKibbenPair,
    /// The torque reference τ_ref(k) (N·m).
    pub reference: R,
    /// The weights (tracking per (N·m)², effort per Pa², terminal state per squared state unit).
    pub weights: TaskWeights<4, 2>,
}

impl<R: Reference<1>> McKibbenTorqueTracking<R> {
    /// The task with w = w_T = 1e2 per (N·m)², 1e-12 per Pa² on each pressure reference
    /// (10⁵ Pa costs as much as a 0.01 N·m error) and 1 per (rad/s)² on the final θ̇.
    pub fn new(pair: crate::McKibbenPair, reference: R) -> Self {
        Self {
            pair,
            reference,
            weights: TaskWeights {
                tracking: 1e2,
                effort: SVector::from([1e-12, 1e-12]),
                terminal_tracking: 1e2,
                terminal_state: SVector::from([0.0, 1.0, 0.0, 0.0]),
            },
        }
    }

    #[inline]
    fn error<S: Scalar>(&self, k: usize, x: &SVector<S, 4>) -> S {
        self.pair.joint_torque(x) - self.reference.at(k)[0]
    }
}

impl<R: Reference<1>> Cost<4, 2> for McKibbenTorqueTracking<R> {
    fn running<S: Scalar>(&self, k: usize, x: &SVector<S, 4>, u: &SVector<S, 2>) -> S {
        let e = self.error(k, x);
        e * e * self.weights.tracking
            + u[0] * u[0] * self.weights.effort[0]
            + u[1] * u[1] * self.weights.effort[1]
    }

    fn terminal<S: Scalar>(&self, k: usize, x: &SVector<S, 4>) -> S {
        let e = self.error(k, x);
        let mut l = e * e * self.weights.terminal_tracking;
        for i in 0..4 {
            l += x[i] * x[i] * self.weights.terminal_state[i];
        }
        l
    }
}
