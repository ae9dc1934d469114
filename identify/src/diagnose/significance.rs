//! The significance test of an effect's amplitude: a Wald test on the refit's cluster-robust
//! standard errors, at a family-wise level over every shape the step screened. The shape of
//! an effect is picked from a grid and the effect from the library, so on a log with no
//! missing effect the best of them is the largest of many null estimates; the per-test
//! critical value is Bonferroni's for that many hypotheses.

/// The two-sided critical value |estimate| / standard error (–) at family-wise level
/// `level` (–, in (0, 1)) over `hypotheses` tests (Bonferroni): the standard normal quantile
/// of 1 − level / (2·hypotheses).
pub(crate) fn critical_value(level: f64, hypotheses: usize) -> f64 {
    normal_quantile(1.0 - level / (2.0 * hypotheses.max(1) as f64))
}

/// The standard normal quantile of `p` (–, in (0, 1)): Acklam's rational approximation
/// (relative error < 1.2e-9), `p` clamped to (1e-300, 1 − 1e-16).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.024_25 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.024_25 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against tabulated standard normal quantiles.
    #[test]
    fn quantiles_match_the_tables() {
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_985),
            (0.995, 2.575_829_304),
            (0.999_5, 3.290_526_731),
            (0.01, -2.326_347_874),
            (1.0 - 1e-7, 5.199_337_582),
        ] {
            assert!(
                (normal_quantile(p) - z).abs() < 1e-7,
                "{p}: {}",
                normal_quantile(p)
            );
        }
    }

    /// One test at 5 % is the familiar 1.96; 59 of them at 5 % family-wise need 3.337.
    #[test]
    fn bonferroni_raises_the_critical_value() {
        assert!((critical_value(0.05, 1) - 1.959_963_985).abs() < 1e-7);
        let z = critical_value(0.05, 59);
        assert!((z - 3.336_810_32).abs() < 1e-6, "{z}");
    }
}
