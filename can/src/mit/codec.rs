//! Packing and unpacking of the MIT frames (`no_std`): the bit layout and the fixed-point
//! maps of the module documentation.

use core::fmt;

/// Bits of each command field: p_des, v_des, kp, kd, τ_ff.
pub const COMMAND_BITS: [u32; 5] = [16, 12, 12, 12, 12];

/// The command frame's length (bytes).
pub const COMMAND_LEN: usize = 8;

/// The reply frame's length (bytes).
pub const REPLY_LEN: usize = 6;

/// The frame that puts the motor in motor mode (it starts tracking commands).
pub const ENTER_MOTOR_MODE: [u8; 8] = special(0xFC);

/// The frame that takes the motor out of motor mode (zero torque, commands ignored).
pub const EXIT_MOTOR_MODE: [u8; 8] = special(0xFD);

/// The frame that makes the present position the motor's zero.
pub const SET_ZERO: [u8; 8] = special(0xFE);

const fn special(last: u8) -> [u8; 8] {
    [0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, last]
}

/// One field's range [min, max] (the field's physical unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lowest value (raw 0).
    pub min: f32,
    /// Highest value (raw 2^bits − 1).
    pub max: f32,
    /// Width of the field (bits).
    pub bits: u32,
}

impl Range {
    /// [min, max] on `bits` bits.
    pub const fn new(min: f32, max: f32, bits: u32) -> Self {
        Self { min, max, bits }
    }

    /// The largest raw value, 2^bits − 1.
    pub const fn max_raw(&self) -> u32 {
        (1 << self.bits) - 1
    }

    /// The quantisation step (max − min)/(2^bits − 1).
    pub fn step(&self) -> f32 {
        (self.max - self.min) / self.max_raw() as f32
    }

    /// x saturated to [min, max] (NaN → min) and whether it had to be.
    pub fn saturate(&self, x: f32) -> (f32, bool) {
        if x.is_nan() || x < self.min {
            (self.min, true)
        } else if x > self.max {
            (self.max, true)
        } else {
            (x, false)
        }
    }

    /// The firmware's `float_to_uint` after saturation: trunc((x − min)·(2^bits − 1)/span),
    /// in single precision, and whether x was saturated.
    pub fn to_raw(&self, x: f32) -> (u32, bool) {
        let (x, saturated) = self.saturate(x);
        let span = self.max - self.min;
        let raw = ((x - self.min) * self.max_raw() as f32 / span) as u32;
        (raw.min(self.max_raw()), saturated)
    }

    /// The firmware's `uint_to_float`: raw·span/(2^bits − 1) + min, in single precision.
    pub fn from_raw(&self, raw: u32) -> f32 {
        let span = self.max - self.min;
        // Clamped: with ranges that are not exact in binary the last raw value could
        // otherwise land one ulp outside [min, max].
        (raw.min(self.max_raw()) as f32 * span / self.max_raw() as f32 + self.min)
            .max(self.min)
            .min(self.max)
    }

    fn is_valid(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min < self.max
    }
}

/// A motor model's ranges for the five command fields (SI units, output side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Position p (rad), 16 bits.
    pub position: Range,
    /// Velocity v (rad/s), 12 bits.
    pub velocity: Range,
    /// Position gain kp (N·m/rad), 12 bits.
    pub kp: Range,
    /// Velocity gain kd (N·m·s/rad), 12 bits.
    pub kd: Range,
    /// Torque τ (N·m), 12 bits.
    pub torque: Range,
}

/// Why [`Limits::new`] refused ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitsError {
    /// The field (`position`, `velocity`, `kp`, `kd`, `torque`).
    pub field: &'static str,
    /// Its min.
    pub min: f32,
    /// Its max.
    pub max: f32,
}

impl fmt::Display for LimitsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "range of `{}` [{}, {}] must be finite with min < max",
            self.field, self.min, self.max
        )
    }
}

impl core::error::Error for LimitsError {}

impl Limits {
    /// The ranges [min, max] of p (rad), v (rad/s), kp (N·m/rad), kd (N·m·s/rad), τ (N·m);
    /// each must be finite with min < max.
    pub fn new(
        position: (f32, f32),
        velocity: (f32, f32),
        kp: (f32, f32),
        kd: (f32, f32),
        torque: (f32, f32),
    ) -> Result<Self, LimitsError> {
        let limits = Self {
            position: Range::new(position.0, position.1, COMMAND_BITS[0]),
            velocity: Range::new(velocity.0, velocity.1, COMMAND_BITS[1]),
            kp: Range::new(kp.0, kp.1, COMMAND_BITS[2]),
            kd: Range::new(kd.0, kd.1, COMMAND_BITS[3]),
            torque: Range::new(torque.0, torque.1, COMMAND_BITS[4]),
        };
        for (field, r) in limits.fields() {
            if !r.is_valid() {
                return Err(LimitsError {
                    field,
                    min: r.min,
                    max: r.max,
                });
            }
        }
        Ok(limits)
    }

    /// The usual shape: p ∈ ±p_max, v ∈ ±v_max, kp ∈ [0, kp_max], kd ∈ [0, kd_max],
    /// τ ∈ ±t_max (all positive and finite, else the ranges are invalid: use
    /// [`Limits::new`] to have them checked).
    pub const fn symmetric(p_max: f32, v_max: f32, kp_max: f32, kd_max: f32, t_max: f32) -> Self {
        Self {
            position: Range::new(-p_max, p_max, COMMAND_BITS[0]),
            velocity: Range::new(-v_max, v_max, COMMAND_BITS[1]),
            kp: Range::new(0.0, kp_max, COMMAND_BITS[2]),
            kd: Range::new(0.0, kd_max, COMMAND_BITS[3]),
            torque: Range::new(-t_max, t_max, COMMAND_BITS[4]),
        }
    }

    /// The fields by name, in frame order.
    pub fn fields(&self) -> [(&'static str, Range); 5] {
        [
            ("position", self.position),
            ("velocity", self.velocity),
            ("kp", self.kp),
            ("kd", self.kd),
            ("torque", self.torque),
        ]
    }

    /// The reply's torque range: ±max(|τ_min|, |τ_max|) on 12 bits (the firmware packs the
    /// reply with −T_MAX … T_MAX).
    pub fn reply_torque(&self) -> Range {
        let t = self.torque.max.abs().max(self.torque.min.abs());
        Range::new(-t, t, 12)
    }
}

/// An impedance command (SI units, output side of the motor's gearbox).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Desired position p_des (rad).
    pub position: f32,
    /// Desired velocity v_des (rad/s).
    pub velocity: f32,
    /// Position gain kp (N·m/rad).
    pub kp: f32,
    /// Velocity gain kd (N·m·s/rad).
    pub kd: f32,
    /// Feedforward torque τ_ff (N·m).
    pub torque: f32,
}

impl Command {
    /// The torque this command asks for at position `p` (rad) and velocity `v` (rad/s):
    /// kp·(p_des − p) + kd·(v_des − v) + τ_ff (N·m).
    pub fn torque_at(&self, p: f32, v: f32) -> f32 {
        self.kp * (self.position - p) + self.kd * (self.velocity - v) + self.torque
    }
}

/// A reply: what the motor measured (SI units, output side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reply {
    /// The motor's CAN id (byte 0).
    pub motor_id: u8,
    /// Position p (rad).
    pub position: f32,
    /// Velocity v (rad/s).
    pub velocity: f32,
    /// Torque τ (N·m), from the measured current.
    pub torque: f32,
}

/// Which fields an encoder saturated to their range (a NaN counts as saturated).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    /// Position.
    pub position: bool,
    /// Velocity.
    pub velocity: bool,
    /// kp (command only).
    pub kp: bool,
    /// kd (command only).
    pub kd: bool,
    /// Torque.
    pub torque: bool,
}

impl Saturation {
    /// True if any field was saturated.
    pub fn any(&self) -> bool {
        self.position || self.velocity || self.kp || self.kd || self.torque
    }
}

/// What a host → motor frame says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MitMessage {
    /// An impedance command.
    Command(Command),
    /// `FF … FC`: enter motor mode.
    EnterMotorMode,
    /// `FF … FD`: exit motor mode.
    ExitMotorMode,
    /// `FF … FE`: set the present position as zero.
    SetZero,
}

/// Why bytes are not an MIT frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MitDecodeError {
    /// A command must be 8 bytes, a reply 6.
    Length {
        /// Expected length (bytes).
        expected: usize,
        /// Length received (bytes).
        got: usize,
    },
}

impl fmt::Display for MitDecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Length { expected, got } => {
                write!(f, "MIT frame of {got} bytes, expected {expected}")
            }
        }
    }
}

impl core::error::Error for MitDecodeError {}

/// The 8 command bytes for `command` under `limits`, and which fields were saturated.
pub fn encode_command(limits: &Limits, command: &Command) -> ([u8; 8], Saturation) {
    let (p, sp) = limits.position.to_raw(command.position);
    let (v, sv) = limits.velocity.to_raw(command.velocity);
    let (kp, skp) = limits.kp.to_raw(command.kp);
    let (kd, skd) = limits.kd.to_raw(command.kd);
    let (t, st) = limits.torque.to_raw(command.torque);
    let bytes = [
        (p >> 8) as u8,
        (p & 0xFF) as u8,
        (v >> 4) as u8,
        (((v & 0xF) << 4) | (kp >> 8)) as u8,
        (kp & 0xFF) as u8,
        (kd >> 4) as u8,
        (((kd & 0xF) << 4) | (t >> 8)) as u8,
        (t & 0xFF) as u8,
    ];
    let saturation = Saturation {
        position: sp,
        velocity: sv,
        kp: skp,
        kd: skd,
        torque: st,
    };
    (bytes, saturation)
}

/// The five raw fields of command bytes (p, v, kp, kd, τ).
pub fn command_fields(bytes: &[u8; 8]) -> [u32; 5] {
    let b = bytes.map(u32::from);
    [
        (b[0] << 8) | b[1],
        (b[2] << 4) | (b[3] >> 4),
        ((b[3] & 0xF) << 8) | b[4],
        (b[5] << 4) | (b[6] >> 4),
        ((b[6] & 0xF) << 8) | b[7],
    ]
}

/// Reads a host → motor frame: one of the three special frames, else a command (as the
/// firmware does: the special patterns win).
pub fn decode_command(limits: &Limits, bytes: &[u8]) -> Result<MitMessage, MitDecodeError> {
    let bytes: &[u8; 8] = bytes.try_into().map_err(|_| MitDecodeError::Length {
        expected: COMMAND_LEN,
        got: bytes.len(),
    })?;
    match *bytes {
        ENTER_MOTOR_MODE => return Ok(MitMessage::EnterMotorMode),
        EXIT_MOTOR_MODE => return Ok(MitMessage::ExitMotorMode),
        SET_ZERO => return Ok(MitMessage::SetZero),
        _ => {}
    }
    let [p, v, kp, kd, t] = command_fields(bytes);
    Ok(MitMessage::Command(Command {
        position: limits.position.from_raw(p),
        velocity: limits.velocity.from_raw(v),
        kp: limits.kp.from_raw(kp),
        kd: limits.kd.from_raw(kd),
        torque: limits.torque.from_raw(t),
    }))
}

/// The 6 reply bytes for `reply` under `limits`, and which fields were saturated.
pub fn encode_reply(limits: &Limits, reply: &Reply) -> ([u8; 6], Saturation) {
    let (p, sp) = limits.position.to_raw(reply.position);
    let (v, sv) = limits.velocity.to_raw(reply.velocity);
    let (t, st) = limits.reply_torque().to_raw(reply.torque);
    let bytes = [
        reply.motor_id,
        (p >> 8) as u8,
        (p & 0xFF) as u8,
        (v >> 4) as u8,
        (((v & 0xF) << 4) | (t >> 8)) as u8,
        (t & 0xFF) as u8,
    ];
    let saturation = Saturation {
        position: sp,
        velocity: sv,
        torque: st,
        ..Saturation::default()
    };
    (bytes, saturation)
}

/// The three raw fields of reply bytes (p, v, τ).
pub fn reply_fields(bytes: &[u8; 6]) -> [u32; 3] {
    let b = bytes.map(u32::from);
    [
        (b[1] << 8) | b[2],
        (b[3] << 4) | (b[4] >> 4),
        ((b[4] & 0xF) << 8) | b[5],
    ]
}

/// Reads a reply frame.
pub fn decode_reply(limits: &Limits, bytes: &[u8]) -> Result<Reply, MitDecodeError> {
    let bytes: &[u8; 6] = bytes.try_into().map_err(|_| MitDecodeError::Length {
        expected: REPLY_LEN,
        got: bytes.len(),
    })?;
    let [p, v, t] = reply_fields(bytes);
    Ok(Reply {
        motor_id: bytes[0],
        position: limits.position.from_raw(p),
        velocity: limits.velocity.from_raw(v),
        torque: limits.reply_torque().from_raw(t),
    })
}

/// The fuzz target's body: decodes arbitrary bytes as a command (8 bytes) or a reply (6
/// bytes) under `limits` and checks what the decoder promises, panicking if it breaks:
/// every value finite and inside its range, and re-encoding the decoded values gives each raw
/// field back or one below (truncation). Returns whether the bytes decoded.
pub fn check_decoder(limits: &Limits, bytes: &[u8]) -> bool {
    let inside = |r: &Range, x: f32| x.is_finite() && x >= r.min && x <= r.max;
    let close = |a: u32, b: u32| a == b || a + 1 == b;
    if let Ok(message) = decode_command(limits, bytes) {
        let original: &[u8; 8] = bytes.try_into().expect("a command is 8 bytes");
        match message {
            MitMessage::Command(c) => {
                for (r, x) in [
                    (limits.position, c.position),
                    (limits.velocity, c.velocity),
                    (limits.kp, c.kp),
                    (limits.kd, c.kd),
                    (limits.torque, c.torque),
                ] {
                    assert!(inside(&r, x), "decoded {x} outside [{}, {}]", r.min, r.max);
                }
                let (again, saturation) = encode_command(limits, &c);
                assert!(!saturation.any(), "a decoded command saturates: {c:?}");
                let (a, b) = (command_fields(&again), command_fields(original));
                assert!(
                    a.iter().zip(&b).all(|(a, b)| close(*a, *b)),
                    "re-encoded {a:?}, received {b:?}"
                );
            }
            special => {
                let again = match special {
                    MitMessage::EnterMotorMode => ENTER_MOTOR_MODE,
                    MitMessage::ExitMotorMode => EXIT_MOTOR_MODE,
                    _ => SET_ZERO,
                };
                assert_eq!(&again, original);
            }
        }
        return true;
    }
    if let Ok(reply) = decode_reply(limits, bytes) {
        let original: &[u8; 6] = bytes.try_into().expect("a reply is 6 bytes");
        for (r, x) in [
            (limits.position, reply.position),
            (limits.velocity, reply.velocity),
            (limits.reply_torque(), reply.torque),
        ] {
            assert!(inside(&r, x), "decoded {x} outside [{}, {}]", r.min, r.max);
        }
        let (again, saturation) = encode_reply(limits, &reply);
        assert!(!saturation.any(), "a decoded reply saturates: {reply:?}");
        assert_eq!(again[0], original[0]);
        let (a, b) = (reply_fields(&again), reply_fields(original));
        assert!(
            a.iter().zip(&b).all(|(a, b)| close(*a, *b)),
            "re-encoded {a:?}, received {b:?}"
        );
        return true;
    }
    false
}
