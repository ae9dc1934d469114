//! Frame profiles: which quantity of a model travels in which slot of the Sinew protocol's
//! frames. The frames have fixed slots (a knot carries one feedforward u*, four planned states
//! x* and four gains K; a state frame four `f32` values and one `i16` input), and the wire
//! format does not change with the model: a [`FrameProfile`] says what the slots mean for one
//! model, and the board ([`crate::node::Node`]) and the host ([`crate::CanBackend`]) read and
//! write the slots through the same profile.
//!
//! `no_std`: a board firmware maps its frames with the same profile as the host.

use core::fmt;

use nalgebra::{SMatrix, SVector};

use crate::protocol::{KnotFrame, StateFrame};

/// The number of state slots in a knot frame (x* and K) and of value slots in a state frame.
pub const SLOTS: usize = 4;

/// Where a state frame's value slot comes from on the board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// Sensor channel `n` of the board's sample, as read (e.g. an encoder).
    Sensor(usize),
    /// The board's estimate x̂ of the slot's state.
    Estimate,
}

/// One value slot of a state frame: the state it reports and where the board takes it from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReportSlot {
    /// The state index i the slot reports (the host reads x̂ᵢ from it).
    pub state: usize,
    /// Sensor channel or estimate.
    pub source: Source,
}

/// Why a [`FrameProfile`] is not a valid layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileError {
    /// The model has more states than a frame has slots.
    TooManyStates {
        /// The model's state count NX.
        states: usize,
    },
    /// A slot names a state index ≥ NX.
    StateOutOfRange {
        /// The slot (0–3).
        slot: usize,
        /// The offending state index.
        state: usize,
    },
    /// A state is carried by no knot slot or by two.
    KnotCoverage {
        /// The state index.
        state: usize,
        /// How many knot slots carry it.
        slots: usize,
    },
    /// A state is reported by no state-frame slot or by two.
    ReportCoverage {
        /// The state index.
        state: usize,
        /// How many state-frame slots report it.
        slots: usize,
    },
    /// A state-frame slot reads a sensor channel the board's sample does not have.
    SensorOutOfRange {
        /// The slot (0–3).
        slot: usize,
        /// The channel it names.
        channel: usize,
        /// The board's sensor channel count NY.
        channels: usize,
    },
}

impl fmt::Display for ProfileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooManyStates { states } => {
                write!(f, "{states} states do not fit the frames' {SLOTS} slots")
            }
            Self::StateOutOfRange { slot, state } => {
                write!(
                    f,
                    "slot {slot} names state {state}, past the model's states"
                )
            }
            Self::KnotCoverage { state, slots } => {
                write!(f, "state {state} is in {slots} knot slots, expected 1")
            }
            Self::ReportCoverage { state, slots } => {
                write!(
                    f,
                    "state {state} is reported by {slots} state-frame slots, expected 1"
                )
            }
            Self::SensorOutOfRange {
                slot,
                channel,
                channels,
            } => write!(
                f,
                "state-frame slot {slot} reads sensor channel {channel}, the board has {channels}"
            ),
        }
    }
}

impl core::error::Error for ProfileError {}

/// The frame layout of one model with `NX` states (≤ 4) and one input: which state each knot
/// slot carries (x* and the gain column K), and what each state-frame slot reports.
///
/// The protocol's field names are those of the two-mass profile ([`FrameProfile::two_mass`]:
/// `motor_angle`, `joint_angle`, `motor_velocity`, `joint_velocity`, `current_ma`); under
/// another profile they are slots 0–3 and the input in thousandths of its unit (mA for a
/// current). Unused slots travel as 0.
///
/// ```
/// use nalgebra::SVector;
/// use sinew_can::profile::{FrameProfile, ReportSlot, Source};
///
/// // A joint-only model x = [q (rad), q̇ (rad/s)] read by one encoder.
/// let joint = FrameProfile::joint();
/// assert_eq!(joint.knot_slots(), [None, None, Some(0), Some(1)]);
/// assert_eq!(joint.report_slots()[1], Some(ReportSlot { state: 0, source: Source::Sensor(0) }));
/// // The host's estimate from a state frame's slots.
/// assert_eq!(joint.estimate_from_slots([0.0, 0.3, 0.0, -1.5]), SVector::from([0.3, -1.5]));
/// // A layout that forgets a state is refused.
/// assert!(FrameProfile::<2>::new([Some(0), None, None, None], joint.report_slots()).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameProfile<const NX: usize> {
    knot: [Option<usize>; SLOTS],
    report: [Option<ReportSlot>; SLOTS],
}

impl FrameProfile<4> {
    /// The two-mass actuators (screw-cable SEA, stiff SEA), x = [θm (rad), θ̇m (rad/s), q (rad),
    /// q̇ (rad/s)], input the motor current (A), sensors the encoders [θm, q]: knot slots in
    /// state order; the state frame carries the θm encoder, the q encoder, then the θ̇m and q̇
    /// estimates.
    pub const fn two_mass() -> Self {
        Self {
            knot: [Some(0), Some(1), Some(2), Some(3)],
            report: [
                Some(ReportSlot {
                    state: 0,
                    source: Source::Sensor(0),
                }),
                Some(ReportSlot {
                    state: 2,
                    source: Source::Sensor(1),
                }),
                Some(ReportSlot {
                    state: 1,
                    source: Source::Estimate,
                }),
                Some(ReportSlot {
                    state: 3,
                    source: Source::Estimate,
                }),
            ],
        }
    }
}

impl FrameProfile<2> {
    /// A joint-only model, x = [q (rad), q̇ (rad/s)], one input, one joint encoder (q): the
    /// joint slots of the two-mass layout (knot slots 2, 3; state-frame `joint_angle` from the
    /// encoder, `joint_velocity` from the estimate); the motor slots travel as 0.
    pub const fn joint() -> Self {
        Self {
            knot: [None, None, Some(0), Some(1)],
            report: [
                None,
                Some(ReportSlot {
                    state: 0,
                    source: Source::Sensor(0),
                }),
                None,
                Some(ReportSlot {
                    state: 1,
                    source: Source::Estimate,
                }),
            ],
        }
    }
}

impl<const NX: usize> FrameProfile<NX> {
    /// A profile from its slots: `knot[j]` the state in knot slot j (x*ⱼ and Kⱼ), `report[j]`
    /// what state-frame slot j reports. Every state must be in exactly one knot slot and be
    /// reported by exactly one state-frame slot.
    pub fn new(
        knot: [Option<usize>; SLOTS],
        report: [Option<ReportSlot>; SLOTS],
    ) -> Result<Self, ProfileError> {
        if NX > SLOTS {
            return Err(ProfileError::TooManyStates { states: NX });
        }
        for (slot, state) in knot
            .iter()
            .enumerate()
            .filter_map(|(j, s)| s.map(|s| (j, s)))
            .chain(
                report
                    .iter()
                    .enumerate()
                    .filter_map(|(j, r)| r.map(|r| (j, r.state))),
            )
        {
            if state >= NX {
                return Err(ProfileError::StateOutOfRange { slot, state });
            }
        }
        for state in 0..NX {
            let slots = knot.iter().filter(|s| **s == Some(state)).count();
            if slots != 1 {
                return Err(ProfileError::KnotCoverage { state, slots });
            }
            let slots = report
                .iter()
                .filter(|r| r.is_some_and(|r| r.state == state))
                .count();
            if slots != 1 {
                return Err(ProfileError::ReportCoverage { state, slots });
            }
        }
        Ok(Self { knot, report })
    }

    /// The state carried by each knot slot.
    pub fn knot_slots(&self) -> [Option<usize>; SLOTS] {
        self.knot
    }

    /// What each state-frame slot reports.
    pub fn report_slots(&self) -> [Option<ReportSlot>; SLOTS] {
        self.report
    }

    /// Checks that the sensor channels named fit a board sample of `channels` channels.
    pub fn check_sensors(&self, channels: usize) -> Result<(), ProfileError> {
        for (slot, r) in self.report.iter().enumerate() {
            if let Some(ReportSlot {
                source: Source::Sensor(channel),
                ..
            }) = r
            {
                if *channel >= channels {
                    return Err(ProfileError::SensorOutOfRange {
                        slot,
                        channel: *channel,
                        channels,
                    });
                }
            }
        }
        Ok(())
    }

    /// A vector's knot slots (state units; unused slots 0).
    pub fn to_knot_slots(&self, x: &SVector<f64, NX>) -> [f32; SLOTS] {
        self.knot.map(|s| s.map_or(0.0, |i| x[i] as f32))
    }

    /// A knot's planned state x* from its slots.
    pub fn state_from_knot(&self, knot: &KnotFrame) -> SVector<f64, NX> {
        self.read_knot_slots(&knot.state)
    }

    /// A knot's gain row K (input units per state unit) from its slots.
    pub fn gain_from_knot(&self, knot: &KnotFrame) -> SMatrix<f64, 1, NX> {
        self.read_knot_slots(&knot.gain).transpose()
    }

    fn read_knot_slots(&self, slots: &[f32; SLOTS]) -> SVector<f64, NX> {
        let mut x = SVector::zeros();
        for (j, s) in self.knot.iter().enumerate() {
            if let Some(i) = s {
                x[*i] = slots[j] as f64;
            }
        }
        x
    }

    /// The board's state-frame slots from its sensor channels `y` and estimate `x_hat`;
    /// unused slots and non-finite values travel as 0.
    pub fn report<const NY: usize>(
        &self,
        y: &SVector<f64, NY>,
        x_hat: &SVector<f64, NX>,
    ) -> [f32; SLOTS] {
        self.report.map(|r| {
            let v = match r {
                None => 0.0,
                Some(ReportSlot {
                    source: Source::Sensor(c),
                    ..
                }) => y.get(c).copied().unwrap_or(0.0),
                Some(ReportSlot {
                    state,
                    source: Source::Estimate,
                }) => x_hat[state],
            };
            if v.is_finite() {
                v as f32
            } else {
                0.0
            }
        })
    }

    /// The host's estimate x̂ from a state frame's slots (state units).
    pub fn estimate_from_slots(&self, slots: [f64; SLOTS]) -> SVector<f64, NX> {
        let mut x = SVector::zeros();
        for (j, r) in self.report.iter().enumerate() {
            if let Some(r) = r {
                x[r.state] = slots[j];
            }
        }
        x
    }
}

/// A state frame's four value slots, in slot order (state units of the profile).
pub fn state_frame_slots(frame: &StateFrame) -> [f64; SLOTS] {
    [
        frame.motor_angle as f64,
        frame.joint_angle as f64,
        frame.motor_velocity as f64,
        frame.joint_velocity as f64,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_profiles_are_valid_layouts() {
        let two = FrameProfile::two_mass();
        assert_eq!(FrameProfile::new(two.knot, two.report), Ok(two));
        assert_eq!(two.check_sensors(2), Ok(()));
        let joint = FrameProfile::joint();
        assert_eq!(FrameProfile::new(joint.knot, joint.report), Ok(joint));
        assert_eq!(joint.check_sensors(1), Ok(()));
        assert_eq!(
            joint.check_sensors(0),
            Err(ProfileError::SensorOutOfRange {
                slot: 1,
                channel: 0,
                channels: 0
            })
        );
    }

    #[test]
    fn invalid_layouts_name_the_state_and_slot() {
        let report = FrameProfile::two_mass().report;
        assert_eq!(
            FrameProfile::<4>::new([Some(0), Some(1), Some(1), Some(3)], report),
            Err(ProfileError::KnotCoverage { state: 1, slots: 2 })
        );
        assert_eq!(
            FrameProfile::<4>::new([Some(0), Some(1), Some(2), Some(4)], report),
            Err(ProfileError::StateOutOfRange { slot: 3, state: 4 })
        );
        let mut short = report;
        short[3] = None;
        assert_eq!(
            FrameProfile::<4>::new([Some(0), Some(1), Some(2), Some(3)], short),
            Err(ProfileError::ReportCoverage { state: 3, slots: 0 })
        );
        assert_eq!(
            FrameProfile::<5>::new([None; 4], [None; 4]),
            Err(ProfileError::TooManyStates { states: 5 })
        );
    }

    #[test]
    fn slots_round_trip_through_the_profile() {
        let two = FrameProfile::two_mass();
        let x = SVector::from([1.0, 2.0, 0.01, 0.02]);
        let slots = two.to_knot_slots(&x);
        assert_eq!(slots, [1.0, 2.0, 0.01, 0.02]);
        // The board reports encoders from y, velocities from x̂; the host reads x̂ back.
        let y = SVector::from([1.0, 0.01]);
        let report = two.report(&y, &x).map(|v| v as f64);
        let back = two.estimate_from_slots(report);
        assert!((back - x).abs().max() < 1e-6);
        let joint = FrameProfile::joint();
        let xj = SVector::from([0.3, -1.5]);
        assert_eq!(joint.to_knot_slots(&xj), [0.0, 0.0, 0.3, -1.5]);
        assert_eq!(
            joint.report(&SVector::from([0.25]), &xj),
            [0.0, 0.25, 0.0, -1.5]
        );
    }
}
