//! Excitation signals for identification experiments (docs/reference.md §5: multisines or chirps up to
//! about twice the mode, speed plateaus in both directions).

use serde::{Deserialize, Serialize};

/// An excitation signal s(t), in the unit of what it drives (rad for a position reference,
/// N·m for an external torque).
///
/// ```
/// use sinew_identify::Excitation;
///
/// let chirp = Excitation::Chirp { amplitude: 0.2, start_frequency: 0.5, end_frequency: 20.0, duration: 10.0 };
/// assert_eq!(chirp.value(0.0), 0.0);
/// assert!((0..1000).all(|k| chirp.value(k as f64 * 0.01).abs() <= 0.2));
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Excitation {
    /// Nothing: s = 0.
    Zero,
    /// Linear chirp a·sin(2π(f₀t + (f₁ − f₀)t²/(2T))) from f₀ to f₁ (Hz) over T (s), then
    /// repeated.
    Chirp {
        /// Amplitude a.
        amplitude: f64,
        /// f₀ (Hz).
        start_frequency: f64,
        /// f₁ (Hz).
        end_frequency: f64,
        /// Sweep duration T (s), > 0.
        duration: f64,
    },
    /// Multisine Σ_k (a/√K)·sin(2πf_k t + φ_k) with Schroeder phases φ_k = −πk(k−1)/K (low crest
    /// factor); its RMS is that of one sine of amplitude a.
    Multisine {
        /// a.
        amplitude: f64,
        /// The K frequencies f_k (Hz).
        frequencies: Vec<f64>,
    },
    /// Pseudo-random binary sequence ±a from a maximum-length shift register of `order` bits
    /// (period 2^order − 1 bits), one bit every `bit_period` s.
    Prbs {
        /// a.
        amplitude: f64,
        /// Bit duration (s), > 0.
        bit_period: f64,
        /// Register length, 3 ≤ order ≤ 16.
        order: u32,
    },
    /// A position reference moving at each speed v (unit/s) for `plateau` s forward and then
    /// `plateau` s back, for each speed in turn (constant-speed plateaus in both directions,
    /// which separate Coulomb from viscous friction), then repeated.
    SpeedPlateaus {
        /// The speeds (unit/s).
        speeds: Vec<f64>,
        /// The duration of each constant-speed segment (s), > 0.
        plateau: f64,
    },
    /// The sum of several signals.
    Sum(Vec<Excitation>),
}

/// Feedback taps of maximum-length Fibonacci LFSRs (bit positions, 1-based), orders 3–16.
const PRBS_TAPS: [(u32, u32); 14] = [
    (3, 2),
    (4, 3),
    (5, 3),
    (6, 5),
    (7, 6),
    (8, 6), // with 5 and 4, see `prbs_period`
    (9, 5),
    (10, 7),
    (11, 9),
    (12, 6), // with 4 and 1
    (13, 4), // with 3 and 1
    (14, 5), // with 3 and 1
    (15, 14),
    (16, 15), // with 13 and 4
];

/// One period (2^order − 1 bits) of the maximum-length sequence of `order` (3–16, clamped),
/// from a Fibonacci shift register seeded with all ones.
pub fn prbs_period(order: u32) -> Vec<bool> {
    let order = order.clamp(3, 16);
    let tap = PRBS_TAPS[(order - 3) as usize].1;
    // Orders whose primitive polynomial needs four taps.
    let extra: &[u32] = match order {
        8 => &[5, 4],
        12 => &[4, 1],
        13 => &[3, 1],
        14 => &[3, 1],
        16 => &[13, 4],
        _ => &[],
    };
    let period = (1usize << order) - 1;
    let mask = (1u32 << order) - 1;
    let mut state = mask;
    let mut bits = Vec::with_capacity(period);
    for _ in 0..period {
        bits.push(state & 1 == 1);
        let mut feedback = ((state >> (order - 1)) ^ (state >> (tap - 1))) & 1;
        for &t in extra {
            feedback ^= (state >> (t - 1)) & 1;
        }
        state = ((state << 1) | feedback) & mask;
    }
    bits
}

impl Excitation {
    /// s at the `count` sample times k·`period` (s): [`value`](Self::value) at each, with the
    /// PRBS register run once instead of per sample.
    pub fn sample(&self, period: f64, count: usize) -> Vec<f64> {
        match self {
            Self::Prbs {
                amplitude,
                bit_period,
                order,
            } => {
                let bits = prbs_period(*order);
                (0..count)
                    .map(|k| {
                        let index = (k as f64 * period / bit_period).floor() as usize % bits.len();
                        if bits[index] {
                            *amplitude
                        } else {
                            -amplitude
                        }
                    })
                    .collect()
            }
            Self::Sum(parts) => {
                let mut total = vec![0.0; count];
                for part in parts {
                    for (sum, v) in total.iter_mut().zip(part.sample(period, count)) {
                        *sum += v;
                    }
                }
                total
            }
            _ => (0..count).map(|k| self.value(k as f64 * period)).collect(),
        }
    }

    /// s(t) at time `t` (s). (For a PRBS this regenerates the register's period: use
    /// [`sample`](Self::sample) for many samples.)
    pub fn value(&self, t: f64) -> f64 {
        use std::f64::consts::PI;
        match self {
            Self::Zero => 0.0,
            Self::Chirp {
                amplitude,
                start_frequency,
                end_frequency,
                duration,
            } => {
                let tau = t.rem_euclid(*duration);
                let phase = start_frequency * tau
                    + (end_frequency - start_frequency) * tau * tau / (2.0 * duration);
                amplitude * (2.0 * PI * phase).sin()
            }
            Self::Multisine {
                amplitude,
                frequencies,
            } => {
                let count = frequencies.len().max(1) as f64;
                let a = amplitude / count.sqrt();
                frequencies
                    .iter()
                    .enumerate()
                    .map(|(i, f)| {
                        let k = (i + 1) as f64;
                        let phase = -PI * k * (k - 1.0) / count;
                        a * (2.0 * PI * f * t + phase).sin()
                    })
                    .sum()
            }
            Self::Prbs {
                amplitude,
                bit_period,
                order,
            } => {
                let bits = prbs_period(*order);
                let index = (t / bit_period).floor().max(0.0) as usize % bits.len();
                if bits[index] {
                    *amplitude
                } else {
                    -amplitude
                }
            }
            Self::SpeedPlateaus { speeds, plateau } => {
                if speeds.is_empty() {
                    return 0.0;
                }
                let cycle = 2.0 * plateau * speeds.len() as f64;
                let tau = t.rem_euclid(cycle);
                let segment = (tau / (2.0 * plateau)).floor() as usize;
                let speed = speeds[segment.min(speeds.len() - 1)];
                let within = tau - 2.0 * plateau * segment as f64;
                // Out for `plateau` s, back for `plateau` s: a triangle of height v·plateau.
                if within < *plateau {
                    speed * within
                } else {
                    speed * (2.0 * plateau - within)
                }
            }
            Self::Sum(parts) => parts.iter().map(|p| p.value(t)).sum(),
        }
    }

    /// Logarithmically spaced multisine frequencies from `low` to `high` (Hz), `count` of them.
    pub fn log_frequencies(low: f64, high: f64, count: usize) -> Vec<f64> {
        if count < 2 {
            return vec![low];
        }
        (0..count)
            .map(|i| low * (high / low).powf(i as f64 / (count - 1) as f64))
            .collect()
    }
}
