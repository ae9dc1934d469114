//! Smoothed derivatives of sampled signals (Savitzky–Golay), for the velocities that
//! re-initialise fit windows and feed the torque estimators.

/// The first derivative of uniformly sampled `values` (period `dt`, s) by a Savitzky–Golay
/// filter: a least-squares quadratic over 2·`half_width` + 1 samples, whose slope at the centre
/// is Σ j·y_{k+j} / (dt·Σ j²). Near the ends the window shrinks symmetrically (one-sided
/// differences at the very first and last sample). Unit: the unit of `values` per second.
///
/// ```
/// use sinew_identify::smoothed_derivative;
///
/// // Exact on a quadratic, even near the ends.
/// let dt = 0.01;
/// let y: Vec<f64> = (0..50).map(|k| { let t = k as f64 * dt; 3.0 * t * t - t }).collect();
/// let dy = smoothed_derivative(&y, dt, 5);
/// for (k, d) in dy.iter().enumerate().skip(1).take(48) {
///     assert!((d - (6.0 * k as f64 * dt - 1.0)).abs() < 1e-9);
/// }
/// ```
pub fn smoothed_derivative(values: &[f64], dt: f64, half_width: usize) -> Vec<f64> {
    let n = values.len();
    let mut out = vec![0.0; n];
    if n < 2 {
        return out;
    }
    for (k, slot) in out.iter_mut().enumerate() {
        let m = half_width.min(k).min(n - 1 - k);
        *slot = if m == 0 {
            if k == 0 {
                (values[1] - values[0]) / dt
            } else {
                (values[k] - values[k - 1]) / dt
            }
        } else {
            let mut num = 0.0;
            for j in 1..=m {
                num += j as f64 * (values[k + j] - values[k - j]);
            }
            // Σ_{j=−m}^{m} j² = m(m+1)(2m+1)/3.
            let denominator = (m * (m + 1) * (2 * m + 1)) as f64 / 3.0;
            num / (dt * denominator)
        };
    }
    out
}
