//! The two-mass screw-nut-cable plant of the independent bench, with dry friction as
//! stick–slip and at most one hidden effect, advanced by semi-implicit (symplectic) Euler.
//!
//! The equations (docs/independent_bench.md):
//!
//! ```text
//! J_M ω̇m = μK_T i − τ_s/R − d_M ωm + τ_cog(θm) − F_m        θ̇m = ωm
//! J_L ω̇q = τ_s − d_L ωq + τ_ext − F_q                         q̇  = ωq
//! τ_s = spring(δ),  δ = θm/R − q
//! ```
//!
//! F_m, F_q are the dry-friction forces: each is the torque that would stop its body within
//! the step, clipped to that body's friction budget (the budget depends on the effect:
//! position along the screw, speed, transmitted load).

use super::effect::HiddenEffect;
use super::parameters::PlantParameters;

/// The plant's state: angles (rad), velocities (rad/s) and the current in the windings (A).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// θm (rad).
    pub motor_angle: f64,
    /// ωm (rad/s).
    pub motor_velocity: f64,
    /// q (rad).
    pub joint_angle: f64,
    /// ωq (rad/s).
    pub joint_velocity: f64,
    /// Winding current (A): equals the command unless the current loop lags.
    pub current: f64,
}

/// The dry-friction force (N·m) that, applied over a step of `h` s to a body of inertia
/// `inertia` moving at `velocity` under the other torques `drive`, stops it, clipped to
/// ±`budget`: stiction when the stopping torque is within the budget, sliding friction of
/// the budget's size against the motion otherwise.
pub fn stick_slip_friction(inertia: f64, velocity: f64, drive: f64, budget: f64, h: f64) -> f64 {
    let stopping = drive + inertia * velocity / h;
    stopping.clamp(-budget, budget)
}

/// The plant: parameters, hidden effect, state.
#[derive(Clone, Debug)]
pub struct Plant {
    /// Parameters.
    pub parameters: PlantParameters,
    /// The effect hidden in it.
    pub effect: HiddenEffect,
    /// State.
    pub state: PlantState,
}

impl Plant {
    /// At rest at the origin.
    pub fn new(parameters: PlantParameters, effect: HiddenEffect) -> Self {
        Self {
            parameters,
            effect,
            state: PlantState::default(),
        }
    }

    /// Spring torque at the joint (N·m) for deflection δ (rad).
    pub fn spring_torque(&self, deflection: f64) -> f64 {
        let k = self.parameters.stiffness;
        match self.effect {
            HiddenEffect::AsymmetricStiffness { difference } => {
                if deflection >= 0.0 {
                    (k + 0.5 * difference) * deflection
                } else {
                    (k - 0.5 * difference) * deflection
                }
            }
            HiddenEffect::HardeningSpring { cubic } => k * deflection + cubic * deflection.powi(3),
            HiddenEffect::Backlash { half_width } => {
                if deflection > half_width {
                    k * (deflection - half_width)
                } else if deflection < -half_width {
                    k * (deflection + half_width)
                } else {
                    0.0
                }
            }
            _ => k * deflection,
        }
    }

    /// The motor-side friction budget (N·m, ≥ 0) at this state and spring torque.
    fn motor_friction_budget(&self, spring: f64) -> f64 {
        let p = &self.parameters;
        let s = &self.state;
        let level = match self.effect {
            HiddenEffect::PositionDependentFriction {
                harmonic,
                sin_amplitude,
                cos_amplitude,
            } => {
                let phase = harmonic as f64 * s.motor_angle;
                p.coulomb_friction + sin_amplitude * phase.sin() + cos_amplitude * phase.cos()
            }
            HiddenEffect::Stribeck {
                static_friction,
                velocity,
            } => {
                let r = s.motor_velocity / velocity;
                p.coulomb_friction + (static_friction - p.coulomb_friction) * (-r * r).exp()
            }
            HiddenEffect::LoadDependentFriction { coefficient } => {
                p.coulomb_friction + coefficient * spring.abs() / p.reduction.abs()
            }
            _ => p.coulomb_friction,
        };
        level.max(0.0)
    }

    /// Advances the plant by `h` s under current command `command` (A) and external joint
    /// torque `external` (N·m).
    pub fn step(&mut self, command: f64, external: f64, h: f64) {
        let p = self.parameters;
        let current = match self.effect {
            HiddenEffect::CurrentLag { time_constant } => {
                // Exact for a command held over the step.
                let decay = (-h / time_constant).exp();
                command + (self.state.current - command) * decay
            }
            _ => command,
        };
        self.state.current = current;
        let s = self.state;
        let deflection = s.motor_angle / p.reduction - s.joint_angle;
        let spring = self.spring_torque(deflection);
        let cogging = match self.effect {
            HiddenEffect::Cogging {
                amplitude,
                cycles,
                phase,
            } => amplitude * (cycles as f64 * s.motor_angle + phase).sin(),
            _ => 0.0,
        };
        let motor_drive =
            p.torque_gain * current - spring / p.reduction - p.motor_damping * s.motor_velocity
                + cogging;
        let motor_friction = stick_slip_friction(
            p.motor_inertia,
            s.motor_velocity,
            motor_drive,
            self.motor_friction_budget(spring),
            h,
        );
        let joint_drive = spring - p.load_damping * s.joint_velocity + external;
        let joint_budget = match self.effect {
            HiddenEffect::LoadCoulombFriction { friction } => friction,
            _ => 0.0,
        };
        let joint_friction = stick_slip_friction(
            p.load_inertia,
            s.joint_velocity,
            joint_drive,
            joint_budget,
            h,
        );
        // Symplectic Euler: new velocities, then positions with them.
        let motor_velocity =
            s.motor_velocity + h * (motor_drive - motor_friction) / p.motor_inertia;
        let joint_velocity = s.joint_velocity + h * (joint_drive - joint_friction) / p.load_inertia;
        self.state.motor_velocity = motor_velocity;
        self.state.joint_velocity = joint_velocity;
        self.state.motor_angle += h * motor_velocity;
        self.state.joint_angle += h * joint_velocity;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parameters() -> PlantParameters {
        PlantParameters {
            motor_inertia: 1.4e-5,
            load_inertia: 8.5e-4,
            stiffness: 588.0,
            reduction: 96.1,
            motor_damping: 3e-3,
            load_damping: 0.278,
            coulomb_friction: 0.1,
            torque_gain: 0.047,
            current_limit: 10.0,
        }
    }

    #[test]
    fn a_current_below_the_friction_budget_never_moves_the_motor() {
        let mut plant = Plant::new(parameters(), HiddenEffect::None);
        // 0.09 N·m of drive against 0.1 N·m of dry friction: stiction holds it.
        for _ in 0..20_000 {
            plant.step(0.09 / 0.047, 0.0, 5e-5);
        }
        assert_eq!(plant.state.motor_velocity, 0.0);
        assert_eq!(plant.state.motor_angle, 0.0);
    }

    #[test]
    fn sliding_friction_is_the_budget_against_the_motion() {
        // No spring deflection (load moves with the motor is not needed for one step): the
        // acceleration of one step is (drive − C_f)/J_M.
        let mut plant = Plant::new(parameters(), HiddenEffect::None);
        plant.state.motor_velocity = 10.0;
        plant.state.joint_velocity = 10.0 / 96.1;
        let h = 5e-5;
        plant.step(0.0, 0.0, h);
        let p = parameters();
        let expected = 10.0 + h * (-p.motor_damping * 10.0 - p.coulomb_friction) / p.motor_inertia;
        assert!((plant.state.motor_velocity - expected).abs() < 1e-12);
    }

    #[test]
    fn the_energy_of_a_free_oscillation_decays_at_the_viscous_rate() {
        // Frictionless load mode (motor held by huge inertia): ω² = k/J_L; the envelope of q
        // decays as exp(−d_L t / (2 J_L)). Checks the integrator against the analytic rate.
        let mut p = parameters();
        p.motor_inertia = 1e6;
        p.coulomb_friction = 0.0;
        p.load_damping = 0.01;
        let mut plant = Plant::new(p, HiddenEffect::None);
        plant.state.joint_angle = 1e-3;
        let h = 5e-5;
        let t_end = 0.05;
        let steps = (t_end / h) as usize;
        let energy = |s: &PlantState| {
            0.5 * p.load_inertia * s.joint_velocity.powi(2)
                + 0.5 * p.stiffness * s.joint_angle.powi(2)
        };
        let e0 = energy(&plant.state);
        let (mut tail, mut expected) = (0.0, 0.0);
        let period =
            (2.0 * std::f64::consts::PI * (p.load_inertia / p.stiffness).sqrt() / h) as usize;
        for n in 0..steps {
            plant.step(0.0, 0.0, h);
            if n >= steps - period {
                let t = (n + 1) as f64 * h;
                tail += energy(&plant.state) / period as f64;
                expected += e0 * (-p.load_damping * t / p.load_inertia).exp() / period as f64;
            }
        }
        assert!((tail / expected - 1.0).abs() < 0.03, "{tail} vs {expected}");
    }
}
