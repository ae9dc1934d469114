//! The [`Effect`] trait every effect of the screw-cable library implements, and what it
//! states: the balance of eq. (1) an effect enters and the residual plot that reveals it.

use sinew_actuators::{Effects, ScrewCableParameter, ScrewCableSea};

use crate::diagnose::options::DiagnoseOptions;
use crate::diagnose::trial::Trial;

/// Where an effect enters the screw-cable equations (eq. (1)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Balance {
    /// The motor's dry-friction budget (N·m).
    MotorFriction,
    /// The joint's dry-friction budget (N·m).
    JointFriction,
    /// The motor torque (N·m).
    MotorTorque,
    /// The spring torque τ_s(δ) (N·m).
    Spring,
    /// The winding current (A): the actuation.
    Current,
}

/// The signal a residual plot of an effect is drawn against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum RevealingSignal {
    /// θm times this factor, modulo 2π (rad).
    MotorPhase(f64),
    /// θ̇m (rad/s).
    MotorVelocity,
    /// q̇ (rad/s).
    JointVelocity,
    /// |k·δ| with this k (N·m).
    SpringTorque(f64),
    /// di/dt (A/s).
    CurrentRate,
    /// δ = θm/R − q (rad).
    Deflection,
}

/// The residual a plot of an effect shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RevealingResidual {
    /// The motor equation's torque residual (N·m).
    Motor,
    /// The load equation's torque residual (N·m).
    Load,
    /// The motor residual times sgn(θ̇m) (N·m): a friction budget's change.
    MotorAgainstMotion,
}

/// How a residual plot reveals an effect: axis labels and what is plotted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Revealing {
    /// The x axis, in words with unit.
    pub(crate) signal: &'static str,
    /// The y axis, in words with unit.
    pub(crate) residual: &'static str,
    /// The x values.
    pub(crate) x: RevealingSignal,
    /// The y values.
    pub(crate) y: RevealingResidual,
}

/// One effect of the screw-cable library.
pub(crate) trait Effect {
    /// Its name ([`Effects::NAMES`]; `[effects.NAME]` in parameter files).
    const NAME: &'static str;
    /// The balance it enters.
    const ENTERS: Balance;
    /// The eq. (1) parameters it trades off against: a nominal fit absorbs part of a missing
    /// effect into them (a Stribeck bump into C_f, a current lag into J_M and d_M), so its
    /// start values are profiled with them refitted.
    const PARTNERS: &'static [ScrewCableParameter];
    /// Its amplitude fields, which must be distinct from zero.
    const AMPLITUDES: &'static [&'static str];
    /// Its shape parameters, held at each trial's grid value while the trial is profiled.
    const SHAPES: &'static [ScrewCableParameter] = &[];
    /// How many of the screening's best shapes are profiled at least (more when the
    /// screening does not separate them: every shape within half of the best one's
    /// explained fraction is).
    const PROFILED_SHAPES: usize = 3;
    /// Whether it is switched on in `effects`.
    fn is_on(effects: &Effects) -> bool;
    /// Switches it off.
    fn switch_off(effects: &mut Effects);
    /// Its shape grid on top of `model`: one trial per shape, each with unit-amplitude
    /// columns for the equation-error regression.
    fn trials(model: &ScrewCableSea, options: &DiagnoseOptions) -> Vec<Trial>;
    /// Why its fitted size is beyond physical range (`None`: within).
    fn out_of_range(model: &ScrewCableSea) -> Option<String>;
    /// Its structural numbers (not fitted: harmonic, cycles, smoothing) for the report.
    fn structure(_effects: &Effects, _put: &mut dyn FnMut(&'static str, f64)) {}
    /// The residual plot that reveals it in `model` (`nominal`: the user's model).
    fn revealing(model: &ScrewCableSea, nominal: &ScrewCableSea) -> Revealing;
}
