//! Deterministic signals of the independent bench: Gaussian noise (xorshift64* and the
//! Marsaglia polar method) and random-phase multisines.

/// Standard normal samples from a seed (xorshift64*, Marsaglia's polar method).
#[derive(Clone, Debug)]
pub struct Normal {
    state: u64,
    spare: Option<f64>,
}

impl Normal {
    /// A stream from `seed` (any value, 0 included).
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed.wrapping_mul(0x2545_F491_4F6C_DD1D) | 1,
            spare: None,
        }
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// One N(0, 1) sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let factor = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * factor);
                return u * factor;
            }
        }
    }
}

/// Σ a·sin(2π f_j t + φ_j) over log-spaced f_j with random phases; RMS = `peak`/2.5, so the
/// peak is about `peak`.
#[derive(Clone, Debug)]
pub struct Multisine {
    components: Vec<(f64, f64)>,
    amplitude: f64,
}

impl Multisine {
    /// `count` frequencies log-spaced from `low` to `high` (Hz), phases from `seed`.
    pub fn new(low: f64, high: f64, count: usize, peak: f64, seed: u64) -> Self {
        let mut rng = Normal::new(seed);
        let components = (0..count)
            .map(|j| {
                let fraction = if count > 1 {
                    j as f64 / (count - 1) as f64
                } else {
                    0.0
                };
                let frequency = low * (high / low).powf(fraction);
                (frequency, std::f64::consts::TAU * rng.uniform())
            })
            .collect();
        Self {
            components,
            amplitude: peak / 2.5 * (2.0 / count.max(1) as f64).sqrt(),
        }
    }

    /// The value at t (s).
    pub fn value(&self, t: f64) -> f64 {
        self.components
            .iter()
            .map(|&(f, phase)| (std::f64::consts::TAU * f * t + phase).sin())
            .sum::<f64>()
            * self.amplitude
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_samples_have_zero_mean_and_unit_variance() {
        let mut rng = Normal::new(9);
        let n = 200_000;
        let samples: Vec<f64> = (0..n).map(|_| rng.sample()).collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let variance = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.01 && (variance - 1.0).abs() < 0.01,
            "{mean} {variance}"
        );
    }

    #[test]
    fn a_multisine_has_the_rms_it_promises() {
        let m = Multisine::new(2.0, 300.0, 24, 1.0, 4);
        let n = 100_000;
        let rms = ((0..n)
            .map(|k| m.value(k as f64 * 1e-4).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 0.4).abs() < 0.02, "{rms}");
    }
}
