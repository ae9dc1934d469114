//! Eq. (1) of the screw-cable model in any scalar: with the parameters as values (for
//! identification), the dry friction, and the 4- and 5-state `ContinuousDynamics` forms.

use crate::effects::Effects;
use crate::screw_cable_parameter::{ScrewCableParameter, PARAMETER_COUNT};
use crate::smooth::{smooth_abs, smooth_relu, smooth_sign};
use nalgebra::{SMatrix, SVector};
use sinew_dynamics::{math::tanh, ContinuousDynamics, Linearization, Scalar};

use crate::screw_cable::{ScrewCableSea, WithParameters};

impl ScrewCableSea {
    /// Spring torque τ_s(δ) at the joint (N·m): k·δ, with the backlash, asymmetric-stiffness
    /// and hardening-spring effects when on.
    #[inline]
    pub fn spring_torque<S: Scalar>(&self, deflection: S) -> S {
        self.spring_torque_with(&|p| self.coefficient(p), deflection)
    }

    /// A parameter's value for the dynamics (0 for an effect that is off: never read then).
    #[inline(always)]
    fn coefficient(&self, parameter: ScrewCableParameter) -> f64 {
        self.parameter(parameter).unwrap_or(0.0)
    }

    /// ẋ of the 4-state form with every [`ScrewCableParameter`] taken from `values` (indexed
    /// by `parameter as usize`) instead of `self`: the same equations in the state's scalar
    /// type, so that dual numbers seeded on parameters give ∂ẋ/∂θ (identification). The
    /// structural numbers (effect switches, harmonics, smoothing widths, sign sharpness) and
    /// the external torque still come from `self`; entries of effects that are off are unused.
    ///
    /// ```
    /// use sinew_actuators::{ScrewCableParameter, ScrewCableSea, PARAMETER_COUNT};
    /// use sinew_dynamics::{num_dual::{Dual64, DualNum}, ContinuousDynamics, SVector};
    ///
    /// let sea = ScrewCableSea::paper();
    /// // Seed ∂/∂k: the joint acceleration's derivative is δ/J_L.
    /// let mut values = [Dual64::from(0.0); PARAMETER_COUNT];
    /// for p in ScrewCableParameter::ALL {
    ///     values[p as usize] = Dual64::from(sea.parameter(p).unwrap_or(0.0));
    /// }
    /// values[ScrewCableParameter::Stiffness as usize].eps = 1.0;
    /// let x = SVector::from([96.1 * 0.01, 0.0, 0.0, 0.0].map(Dual64::from));
    /// let xdot = sea.derivative_with_parameters(&values, &x, &SVector::from([Dual64::from(0.0)]));
    /// assert!((xdot[3].eps - 0.01 / 8.5e-4).abs() < 1e-9);
    /// ```
    #[inline]
    pub fn derivative_with_parameters<S: Scalar>(
        &self,
        values: &[S; PARAMETER_COUNT],
        x: &SVector<S, 4>,
        u: &SVector<S, 1>,
    ) -> SVector<S, 4> {
        let get = |p: ScrewCableParameter| values[p as usize];
        let (motor_acc, joint_acc) = self.accelerations(&get, &[x[0], x[1], x[2], x[3]], u[0]);
        SVector::from([x[1], motor_acc, x[3], joint_acc])
    }

    /// [`derivative_with_parameters`](Self::derivative_with_parameters) without the dry
    /// friction (motor and, with `load_coulomb_friction`, joint): the sliding part of a
    /// stick–slip step ([`FrictionLaw::StickSlip`](crate::FrictionLaw::StickSlip)); the friction follows from
    /// [`dry_friction_with_parameters`](Self::dry_friction_with_parameters).
    #[inline]
    pub fn sliding_derivative_with_parameters<S: Scalar>(
        &self,
        values: &[S; PARAMETER_COUNT],
        x: &SVector<S, 4>,
        u: &SVector<S, 1>,
    ) -> SVector<S, 4> {
        let get = |p: ScrewCableParameter| values[p as usize];
        let (motor_acc, joint_acc) =
            self.accelerations_of(&get, &[x[0], x[1], x[2], x[3]], u[0], false);
        SVector::from([x[1], motor_acc, x[3], joint_acc])
    }

    /// The 5-state form of
    /// [`sliding_derivative_with_parameters`](Self::sliding_derivative_with_parameters).
    #[inline]
    pub fn sliding_derivative_with_parameters5<S: Scalar>(
        &self,
        values: &[S; PARAMETER_COUNT],
        x: &SVector<S, 5>,
        u: &SVector<S, 1>,
    ) -> SVector<S, 5> {
        let get = |p: ScrewCableParameter| values[p as usize];
        self.derivative5_of(&get, x, u, false)
    }

    /// The dry-friction budgets (N·m, ≥ 0) at the state's angles and velocities: the motor
    /// side's level (C_f plus the position-dependent, Stribeck and load-dependent terms of the
    /// switched-on effects) and the joint side's (`load_coulomb_friction`, else 0). The
    /// friction opposes the motion with at most this size.
    #[inline]
    pub fn dry_friction_with_parameters<S: Scalar>(
        &self,
        values: &[S; PARAMETER_COUNT],
        x: &[S; 4],
    ) -> (S, S) {
        use ScrewCableParameter as Q;
        let get = |p: ScrewCableParameter| values[p as usize];
        let inverse_reduction = get(Q::Reduction).recip();
        let spring = self.spring_torque_with(&get, x[0] * inverse_reduction - x[2]);
        let motor = self.motor_dry_level(&get, x[0], x[1], spring, inverse_reduction);
        let joint = if self.effects.load_coulomb_friction.is_some() {
            get(Q::LoadCoulomb)
        } else {
            S::from(0.0)
        };
        let zero = S::from(0.0);
        (
            if motor.re() > 0.0 { motor } else { zero },
            if joint.re() > 0.0 { joint } else { zero },
        )
    }

    /// The 5-state form (x₅ = motor current, see `ContinuousDynamics<5, 1>`) of
    /// [`derivative_with_parameters`](Self::derivative_with_parameters).
    #[inline]
    pub fn derivative_with_parameters5<S: Scalar>(
        &self,
        values: &[S; PARAMETER_COUNT],
        x: &SVector<S, 5>,
        u: &SVector<S, 1>,
    ) -> SVector<S, 5> {
        let get = |p: ScrewCableParameter| values[p as usize];
        self.derivative5(&get, x, u)
    }

    /// τ_s(δ) with the parameters read through `get` (P: f64, or the state's scalar).
    #[inline(always)]
    fn spring_torque_with<S, P>(&self, get: &impl Fn(ScrewCableParameter) -> P, deflection: S) -> S
    where
        P: Scalar,
        S: WithParameters<P>,
    {
        use ScrewCableParameter as Q;
        let e = &self.effects;
        let delta = match &e.backlash {
            Some(b) => {
                // The smooth dead zone of `smooth::smooth_dead_zone`, with β in P.
                let half_width = get(Q::BacklashHalfWidth);
                smooth_relu(deflection - half_width, b.smoothing)
                    - smooth_relu(-deflection - half_width, b.smoothing)
            }
            None => deflection,
        };
        let mut torque = delta * get(Q::Stiffness);
        if e.asymmetric_stiffness.is_some() {
            // Smoothing of |δ| over 1e-5 rad: far below any deflection the encoders resolve.
            torque += smooth_abs(delta, 1e5) * (get(Q::StiffnessDifference) * 0.5);
        }
        if e.hardening_spring.is_some() {
            torque += delta * delta * delta * get(Q::CubicStiffness);
        }
        torque
    }

    /// The motor-side dry-friction level (N·m) at motor angle and velocity and spring torque
    /// `spring`, the parameters read through `get`.
    #[inline(always)]
    fn motor_dry_level<S, P>(
        &self,
        get: &impl Fn(ScrewCableParameter) -> P,
        motor_angle: S,
        motor_velocity: S,
        spring: S,
        inverse_reduction: P,
    ) -> S
    where
        P: Scalar,
        S: WithParameters<P>,
    {
        use ScrewCableParameter as Q;
        let e = &self.effects;
        let mut dry = S::from(get(Q::CoulombFriction));
        if let Some(f) = &e.position_dependent_friction {
            let screw_angle = motor_angle * (f.harmonic as f64 / f.screw_ratio);
            let (sin, cos) = screw_angle.sin_cos();
            dry += sin * get(Q::PositionFrictionSin) + cos * get(Q::PositionFrictionCos);
        }
        if e.stribeck_friction.is_some() {
            let ratio = motor_velocity / get(Q::StribeckVelocity);
            dry += (-(ratio * ratio)).exp() * get(Q::StictionExcess);
        }
        if e.load_dependent_friction.is_some() {
            // |τ_s| smoothed over ~1 mN·m (sharpness 1e3 per N·m), the order of k times the
            // 1e-5 rad used for |δ| in `spring_torque`. Not the sign sharpness: that is in s/rad,
            // for velocities, and at c = 1 it made |τ_s| 24 % low at 1 N·m.
            dry += smooth_abs(spring, 1e3)
                * (get(Q::LoadFrictionCoefficient) * inverse_reduction.abs());
        }
        dry
    }

    /// Motor and joint accelerations (rad/s²) for a motor current `current` (A), the
    /// parameters read through `get`: `self`'s own f64 values for simulation and control (the
    /// arithmetic is then exactly that of f64 coefficients), dual numbers for identification.
    #[inline(always)]
    fn accelerations<S, P>(
        &self,
        get: &impl Fn(ScrewCableParameter) -> P,
        x: &[S; 4],
        current: S,
    ) -> (S, S)
    where
        P: Scalar,
        S: WithParameters<P>,
    {
        self.accelerations_of(get, x, current, true)
    }

    /// [`accelerations`](Self::accelerations), with the dry friction (smooth sign) or without.
    #[inline(always)]
    fn accelerations_of<S, P>(
        &self,
        get: &impl Fn(ScrewCableParameter) -> P,
        x: &[S; 4],
        current: S,
        with_dry_friction: bool,
    ) -> (S, S)
    where
        P: Scalar,
        S: WithParameters<P>,
    {
        use ScrewCableParameter as Q;
        let p = &self.parameters;
        let e = &self.effects;
        let [motor_angle, motor_velocity, joint_angle, joint_velocity] = *x;
        let inverse_reduction = get(Q::Reduction).recip();
        let spring = self.spring_torque_with(get, motor_angle * inverse_reduction - joint_angle);
        let mut motor_torque = current * (get(Q::Efficiency) * get(Q::TorqueConstant))
            - spring * inverse_reduction
            - motor_velocity * get(Q::MotorDamping);
        if with_dry_friction {
            // Dry friction level on the motor side (N·m), signed by the direction of motion.
            let dry =
                self.motor_dry_level(get, motor_angle, motor_velocity, spring, inverse_reduction);
            motor_torque -= dry * smooth_sign(motor_velocity, p.sign_sharpness);
        }
        if let Some(c) = &e.cogging_torque {
            motor_torque += (motor_angle * c.cycles_per_revolution as f64 + get(Q::CoggingPhase))
                .sin()
                * get(Q::CoggingAmplitude);
        }

        let mut joint_torque = spring - joint_velocity * get(Q::LoadDamping) + self.external_torque;
        if with_dry_friction && e.load_coulomb_friction.is_some() {
            joint_torque -= smooth_sign(joint_velocity, p.sign_sharpness * p.reduction.abs())
                * get(Q::LoadCoulomb);
        }
        (
            motor_torque / get(Q::MotorInertia),
            joint_torque / get(Q::LoadInertia),
        )
    }

    /// The 5-state derivative with the parameters read through `get`.
    #[inline(always)]
    fn derivative5<S, P>(
        &self,
        get: &impl Fn(ScrewCableParameter) -> P,
        x: &SVector<S, 5>,
        u: &SVector<S, 1>,
    ) -> SVector<S, 5>
    where
        P: Scalar,
        S: WithParameters<P>,
    {
        self.derivative5_of(get, x, u, true)
    }

    /// [`derivative5`](Self::derivative5), with the dry friction or without.
    #[inline(always)]
    fn derivative5_of<S, P>(
        &self,
        get: &impl Fn(ScrewCableParameter) -> P,
        x: &SVector<S, 5>,
        u: &SVector<S, 1>,
        with_dry_friction: bool,
    ) -> SVector<S, 5>
    where
        P: Scalar,
        S: WithParameters<P>,
    {
        let (motor_acc, joint_acc) =
            self.accelerations_of(get, &[x[0], x[1], x[2], x[3]], x[4], with_dry_friction);
        let current_rate = match self.effects.current_lag {
            Some(_) => (u[0] - x[4]) / get(ScrewCableParameter::CurrentTimeConstant),
            // With the effect off, i tracks u with a 1 µs time constant.
            None => (u[0] - x[4]) * 1e6,
        };
        SVector::from([x[1], motor_acc, x[3], joint_acc, current_rate])
    }
}

impl ScrewCableSea {
    /// True when no effect changes the 4-state form's eq. (1) (`current_lag` adds the 5th state
    /// only). Field by field, not by comparing whole `Effects` values (which copies and compares
    /// every parameter of every effect, on each of the MPC's 800 model calls per tick). No
    /// `..`: a new effect must be placed here.
    #[inline(always)]
    fn eq1_only(&self) -> bool {
        matches!(
            self.effects,
            Effects {
                position_dependent_friction: None,
                stribeck_friction: None,
                load_coulomb_friction: None,
                load_dependent_friction: None,
                cogging_torque: None,
                asymmetric_stiffness: None,
                hardening_spring: None,
                backlash: None,
                current_lag: _,
            }
        )
    }

    /// Eq. (1) alone: the motor and joint accelerations (rad/s²) at x for a current `current`
    /// (A), and the smooth sign tanh(c·θ̇m). The general form with every effect off, except
    /// that the torques are multiplied by the reciprocal inertias (1/J_M, 1/J_L in 1/(kg·m²))
    /// instead of divided by the inertias and the Coulomb term is subtracted last as
    /// (C_f/J_M)·tanh: the values agree with the general form's to rounding. A sub-step's
    /// acceleration is on the rollouts' dependency chain from one velocity to the next, where
    /// a division's latency is several multiplications'; the reciprocals depend on the
    /// parameters only and leave the loops.
    #[inline(always)]
    fn eq1_accelerations<S: Scalar>(&self, x: &[S; 4], current: S) -> (S, S, S) {
        let p = &self.parameters;
        let [motor_angle, motor_velocity, joint_angle, joint_velocity] = *x;
        let inverse_reduction = p.reduction.recip();
        let (inverse_motor_inertia, inverse_load_inertia) =
            (p.motor_inertia.recip(), p.load_inertia.recip());
        let spring = (motor_angle * inverse_reduction - joint_angle) * p.stiffness;
        let direction = tanh(motor_velocity * p.sign_sharpness);
        let other_motor_torque = current * (p.efficiency * p.torque_constant)
            - spring * inverse_reduction
            - motor_velocity * p.motor_damping;
        // The smooth sign comes last on the chain: one product and one difference after it.
        let motor_acc = other_motor_torque * inverse_motor_inertia
            - direction * (p.coulomb_friction * inverse_motor_inertia);
        let joint_torque = spring - joint_velocity * p.load_damping + self.external_torque;
        (motor_acc, joint_torque * inverse_load_inertia, direction)
    }
}

impl ScrewCableSea {
    /// The general form's accelerations with `self`'s coefficients. Not inlined: inlined, the
    /// set-up of its effects would be hoisted into the loops of callers that take
    /// [`eq1_accelerations`](Self::eq1_accelerations) (the rollouts' sub-steps).
    #[inline(never)]
    fn accelerations_with_effects<S: Scalar>(&self, x: &[S; 4], current: S) -> (S, S) {
        self.accelerations(&|p| self.coefficient(p), x, current)
    }
}

impl ContinuousDynamics<4, 1> for ScrewCableSea {
    /// Always inlined: where a caller's heuristics keep it a call (the rollouts' sub-steps once
    /// `Discretized::step` is inlined and unrolled), each sub-step passes the state through
    /// memory, tests the effects and recomputes the reciprocals, on the dependency chain.
    #[inline(always)]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let x4 = [x[0], x[1], x[2], x[3]];
        let (motor_acc, joint_acc) = if self.eq1_only() {
            // The MPC's model: none of the general form's effect branches and coefficients.
            let (motor_acc, joint_acc, _) = self.eq1_accelerations(&x4, u[0]);
            (motor_acc, joint_acc)
        } else {
            self.accelerations_with_effects(&x4, u[0])
        };
        SVector::from([x[1], motor_acc, x[3], joint_acc])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1 || index == 3
    }

    /// θ̇m is the rate of θm, q̇ that of q.
    #[inline]
    fn velocity_of(&self, index: usize) -> Option<usize> {
        match index {
            0 => Some(1),
            2 => Some(3),
            _ => None,
        }
    }

    /// Eq. (1)'s Jacobian: θ̈m reads θm, θ̇m and q; q̈ reads θm, q and q̇.
    #[inline]
    fn jacobian_nonzeros(&self) -> [[bool; 4]; 4] {
        [
            [false, true, false, false],
            [true, true, true, false],
            [false, false, false, true],
            [true, false, true, true],
        ]
    }

    /// Analytic for eq. (1) alone (the MPC's model: several times cheaper than AD through an
    /// integrator). With any effect on (other than `current_lag`, which only the 5-state form
    /// has), false: AD differentiates the effects.
    #[inline(always)]
    fn jacobian(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 1>,
        out: &mut Linearization<4, 1>,
    ) -> bool {
        if !self.eq1_only() {
            return false;
        }
        let p = &self.parameters;
        let (k, inv_r) = (p.stiffness, p.reduction.recip());
        let (inv_jm, inv_jl) = (p.motor_inertia.recip(), p.load_inertia.recip());
        let [motor_velocity, joint_velocity] = [x[1], x[3]];
        let (motor_acc, joint_acc, direction) =
            self.eq1_accelerations(&[x[0], x[1], x[2], x[3]], u[0]);
        // d tanh(c·v)/dv = c·(1 − tanh²): the smoothed Coulomb friction's local damping.
        let friction_damping =
            p.coulomb_friction * p.sign_sharpness * (1.0 - direction * direction);
        // `derivative`'s own accelerations, so that f is bit for bit the rollout's ẋ.
        out.f = SVector::from([motor_velocity, motor_acc, joint_velocity, joint_acc]);
        let (k_m, k_l) = (k * inv_r * inv_jm, k * inv_jl);
        #[rustfmt::skip]
        let f_x = SMatrix::<f64, 4, 4>::new(
            0.0, 1.0, 0.0, 0.0,
            -k_m * inv_r, -(p.motor_damping + friction_damping) * inv_jm, k_m, 0.0,
            0.0, 0.0, 0.0, 1.0,
            k_l * inv_r, 0.0, -k_l, -p.load_damping * inv_jl,
        );
        out.f_x = f_x;
        out.f_u = SVector::from([0.0, p.efficiency * p.torque_constant * inv_jm, 0.0, 0.0]);
        true
    }
}

impl ContinuousDynamics<5, 1> for ScrewCableSea {
    /// x = [θm, θ̇m, q, q̇, i]: the current follows the command through the `current_lag`
    /// first-order loop (with the effect off, i tracks u with a 1 µs time constant).
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 5>, u: &SVector<S, 1>) -> SVector<S, 5> {
        self.derivative5(&|p| self.coefficient(p), x, u)
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1 || index == 3
    }
}
