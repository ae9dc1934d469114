//! A simulated MIT motor on a bus: [`MitNode`] takes frames from a [`Transport`], runs the
//! motor's impedance loop and answers every frame with a reply (and the optional output-encoder
//! frame), either in lock-step (each command runs the motor for one command period of
//! simulated time before the reply: reproducible whatever the speed of either side) or against
//! the wall clock.

use std::time::{Duration, Instant};

use sinew_dynamics::ContinuousDynamics;
use sinew_executor::{BackendError, ExternalTorqueInput};

use super::{MitMessage, MitMotor};
use crate::error::TransportError;
use crate::transport::Transport;

/// Why a node stopped.
#[derive(Debug, thiserror::Error)]
pub enum MitNodeError {
    /// The link failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The plant diverged.
    #[error(transparent)]
    Plant(#[from] BackendError),
    /// The command period is not positive and finite.
    #[error("command period {0} s must be finite and > 0")]
    Period(f64),
}

/// How long a node waits for the host's first command at least (a host may spend seconds
/// setting up its MPC and its first plan before it commands).
pub const FIRST_FRAME_WAIT: Duration = Duration::from_secs(30);

/// A simulated MIT motor behind a transport.
///
/// ```
/// use std::time::Duration;
/// use sinew_actuators::StiffSea;
/// use sinew_can::mit::{decode_reply, model, MitMotor, MitMotorConfig, MitNode, ENTER_MOTOR_MODE};
/// use sinew_can::{protocol::Frame, InProcess, Transport};
/// use sinew_executor::{SimBackend, SimConfig};
///
/// let plant = StiffSea::preset();
/// let p = plant.parameters;
/// let limits = model("sinew-stiff-sea").unwrap().limits;
/// let config = MitMotorConfig::new(1, limits, p.reduction, p.torque_constant, p.current_limit);
/// let motor = MitMotor::new(config, SimBackend::new(plant, SimConfig::default())).unwrap();
/// let (mut host, mut bus) = InProcess::pair();
/// let board = std::thread::spawn(move || {
///     let mut node = MitNode::new(motor, 2e-4).unwrap();
///     node.run_lockstep(&mut bus, Duration::from_millis(100)).unwrap();
///     node.motor().counters()
/// });
/// host.send(&Frame::new(1, &ENTER_MOTOR_MODE).unwrap()).unwrap();
/// let reply = host.receive(Duration::from_secs(1)).unwrap().unwrap();
/// assert_eq!(reply.id(), 0);
/// assert_eq!(decode_reply(&limits, reply.data()).unwrap().motor_id, 1);
/// drop(host);
/// assert_eq!(board.join().unwrap().received, 1);
/// ```
pub struct MitNode<M> {
    motor: MitMotor<M>,
    period_s: f64,
}

impl<M: ContinuousDynamics<4, 1> + ExternalTorqueInput> MitNode<M> {
    /// A node for `motor`; in lock-step each command runs it for `period_s` (s).
    pub fn new(motor: MitMotor<M>, period_s: f64) -> Result<Self, MitNodeError> {
        if !(period_s.is_finite() && period_s > 0.0) {
            return Err(MitNodeError::Period(period_s));
        }
        Ok(Self { motor, period_s })
    }

    /// The motor.
    pub fn motor(&self) -> &MitMotor<M> {
        &self.motor
    }

    /// Sends the reply and, if the motor has one, the output-encoder frame.
    fn answer<T: Transport + ?Sized>(&mut self, link: &mut T) -> Result<(), MitNodeError> {
        let reply = self.motor.reply();
        link.send(&reply)?;
        if let Some(encoder) = self.motor.joint_encoder_frame()? {
            link.send(&encoder)?;
        }
        Ok(())
    }

    /// Lock-step: every command runs the motor for the command period, then is answered; mode
    /// frames are answered at once. Returns when no frame came for `idle` (wall time; before
    /// the first command, for [`FIRST_FRAME_WAIT`] at least) or the host's end of an in-process
    /// link closed.
    pub fn run_lockstep<T: Transport + ?Sized>(
        &mut self,
        link: &mut T,
        idle: Duration,
    ) -> Result<(), MitNodeError> {
        let mut wait = idle.max(FIRST_FRAME_WAIT);
        loop {
            let frame = match link.receive(wait) {
                Ok(Some(frame)) => frame,
                Ok(None) | Err(TransportError::Closed) => return Ok(()),
                Err(e) => return Err(e.into()),
            };
            match self.motor.receive(&frame) {
                None => continue,
                Some(MitMessage::Command(_)) => {
                    wait = idle;
                    self.motor.advance(self.period_s)?
                }
                Some(_) => {}
            }
            self.answer(link)?;
        }
    }

    /// Real time: the motor's clock follows the wall clock (its loop catching up between
    /// frames), every frame is answered at once, the watchdog counts wall time. Returns when no
    /// frame came for `idle` (before the first command, for [`FIRST_FRAME_WAIT`] at least) or
    /// the link closed, the motor advanced to that moment.
    pub fn run_realtime<T: Transport + ?Sized>(
        &mut self,
        link: &mut T,
        idle: Duration,
    ) -> Result<(), MitNodeError> {
        let start = Instant::now();
        let origin = self.motor.time();
        let mut heard = Instant::now();
        let mut limit = idle.max(FIRST_FRAME_WAIT);
        let slice = Duration::from_secs_f64(self.period_s.min(1e-3) / 2.0);
        loop {
            self.motor
                .advance_to(origin + start.elapsed().as_secs_f64())?;
            match link.receive(slice) {
                Ok(Some(frame)) => {
                    heard = Instant::now();
                    self.motor
                        .advance_to(origin + start.elapsed().as_secs_f64())?;
                    match self.motor.receive(&frame) {
                        None => {}
                        Some(message) => {
                            if let MitMessage::Command(_) = message {
                                limit = idle;
                            }
                            self.answer(link)?;
                        }
                    }
                }
                Ok(None) => {}
                Err(TransportError::Closed) => break,
                Err(e) => return Err(e.into()),
            }
            if heard.elapsed() > limit {
                break;
            }
        }
        // The silence (or the close) came after the last advance: bring the motor up to now.
        self.motor
            .advance_to(origin + start.elapsed().as_secs_f64())?;
        Ok(())
    }
}
