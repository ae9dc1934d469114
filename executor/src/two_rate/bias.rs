//! Reproducible parameter bias: the plant a controller is tried on differs from its nominal
//! model by seeded, uniform factors.

use sinew_actuators::{McKibbenPair, McKibbenParameters, ScrewCableSea, StiffSea};

/// Uniform factors in [1 − `fraction`, 1 + `fraction`] from a seeded stream (a 64-bit LCG:
/// the same seed gives the same plant on every machine).
#[derive(Clone, Debug)]
pub struct Bias {
    state: u64,
    fraction: f64,
}

impl Bias {
    /// A stream seeded with `seed`, factors within ±`fraction` (e.g. 0.5 for ±50 %).
    pub fn new(seed: u64, fraction: f64) -> Self {
        Self {
            state: seed,
            fraction,
        }
    }

    /// The next factor.
    pub fn next_factor(&mut self) -> f64 {
        self.state = self
            .state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.state >> 11) as f64 / (1u64 << 53) as f64;
        1.0 + self.fraction * (2.0 * unit - 1.0)
    }

    fn apply(&mut self, values: &mut [&mut f64]) {
        for value in values {
            **value *= self.next_factor();
        }
    }
}

/// The screw-cable plant with inertias, stiffness, frictions and K_T each biased (R is a
/// design value and stays).
pub fn biased_screw_cable(nominal: &ScrewCableSea, bias: &mut Bias) -> ScrewCableSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    bias.apply(&mut [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ]);
    m
}

/// The stiff-SEA plant biased the same way.
pub fn biased_stiff_sea(nominal: &StiffSea, bias: &mut Bias) -> StiffSea {
    let mut m = *nominal;
    let p = &mut m.parameters;
    bias.apply(&mut [
        &mut p.motor_inertia,
        &mut p.load_inertia,
        &mut p.stiffness,
        &mut p.spring_damping,
        &mut p.motor_damping,
        &mut p.load_damping,
        &mut p.coulomb_friction,
        &mut p.torque_constant,
    ]);
    m
}

/// The McKibben plant with its force scale (muscle radius r₀), link mass and length (inertia,
/// gravity), joint friction and both pressure time constants each biased; the braid and pulley
/// geometry (l₀, α₀, k, R) are design values and stay.
pub fn biased_mckibben(nominal: &McKibbenPair, bias: &mut Bias) -> McKibbenPair {
    let mut p: McKibbenParameters = *nominal.parameters();
    bias.apply(&mut [
        &mut p.rest_radius,
        &mut p.link_mass,
        &mut p.link_length,
        &mut p.viscous_friction,
        &mut p.agonist_time_constant,
        &mut p.antagonist_time_constant,
    ]);
    McKibbenPair::new(p).expect("biased parameters stay in range")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_are_uniform_within_the_fraction_and_reproducible() {
        let mut a = Bias::new(7, 0.5);
        let factors: Vec<f64> = (0..20_000).map(|_| a.next_factor()).collect();
        assert!(factors.iter().all(|f| (0.5..=1.5).contains(f)));
        // A uniform law on [0.5, 1.5]: mean 1, variance 1/12, each quarter a quarter of it.
        let n = factors.len() as f64;
        let mean = factors.iter().sum::<f64>() / n;
        let var = factors.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n;
        assert!((mean - 1.0).abs() < 0.01, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.003, "variance {var}");
        let low = factors.iter().filter(|f| **f < 0.75).count() as f64 / n;
        assert!((low - 0.25).abs() < 0.015, "P(f < 0.75) = {low}");
        let mut b = Bias::new(7, 0.5);
        assert_eq!(b.next_factor(), factors[0]);
    }

    #[test]
    fn the_reduction_stays_and_the_rest_moves() {
        let nominal = ScrewCableSea::paper();
        let biased = biased_screw_cable(&nominal, &mut Bias::new(3, 0.5));
        let (n, b) = (nominal.parameters, biased.parameters);
        assert_eq!(n.reduction, b.reduction);
        assert_ne!(n.stiffness, b.stiffness);
        assert!((b.stiffness / n.stiffness - 1.0).abs() <= 0.5);
    }
}
