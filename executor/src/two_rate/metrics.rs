//! What the two-rate examples report: step-response figures and MPC tick times.

use crate::RunStats;

/// The MPC tick compute times of a run (µs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickTimes {
    /// Mean (µs).
    pub mean: f64,
    /// 99th percentile (µs).
    pub p99: f64,
}

/// Mean and 99th percentile of the MPC tick compute times; `None` for a run without ticks.
pub fn tick_times_us(stats: &RunStats) -> Option<TickTimes> {
    if stats.mpc_compute_s.is_empty() {
        return None;
    }
    let mut ticks: Vec<f64> = stats.mpc_compute_s.iter().map(|s| s * 1e6).collect();
    ticks.sort_by(f64::total_cmp);
    let mean = ticks.iter().sum::<f64>() / ticks.len() as f64;
    Some(TickTimes {
        mean,
        p99: ticks[((ticks.len() as f64 * 0.99) as usize).min(ticks.len() - 1)],
    })
}

/// Tick times for a printed summary: `  123 µs (p99   150 µs)`, or `no MPC ticks`.
pub fn format_tick_times(ticks: Option<TickTimes>) -> String {
    ticks.map_or_else(
        || "no MPC ticks".to_string(),
        |t| format!("{:5.0} µs (p99 {:5.0} µs)", t.mean, t.p99),
    )
}

/// Step-response figures of a signal y(t) stepping from 0 to a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// 10–90 % rise time (s); `None` if y never reaches 90 % of the target.
    pub rise_time_s: Option<f64>,
    /// Time after the step from which y stays within 2 % of the target (s); `None` if it is
    /// still outside that band at the end of the run.
    pub settling_time_s: Option<f64>,
    /// Peak overshoot (% of the step).
    pub overshoot_pct: f64,
    /// Mean |y − target| over the last 10 % of the run (units of y).
    pub steady_state_error: f64,
    /// ∫|y − target| dt after the step (units of y · s).
    pub integrated_abs_error: f64,
}

/// The step-response figures of y sampled at `time` (s, uniform), stepping from 0 to
/// `target` at `step_time` (s).
pub fn step_metrics(time: &[f64], y: &[f64], target: f64, step_time: f64) -> StepMetrics {
    let after: Vec<(f64, f64)> = time
        .iter()
        .zip(y)
        .filter(|(t, _)| **t >= step_time)
        .map(|(t, y)| (*t, *y))
        .collect();
    let first = |level: f64| {
        after
            .iter()
            .find(|(_, y)| *y >= level * target)
            .map(|(t, _)| *t)
    };
    let band = 0.02 * target.abs();
    let settling = after
        .iter()
        .rposition(|(_, y)| (y - target).abs() > band)
        .map_or(Some(0.0), |i| after.get(i + 1).map(|p| p.0 - step_time));
    let peak = after
        .iter()
        .map(|(_, y)| *y)
        .fold(f64::NEG_INFINITY, f64::max);
    let tail = &after[after.len() * 9 / 10..];
    let dt = if time.len() > 1 {
        time[1] - time[0]
    } else {
        0.0
    };
    StepMetrics {
        rise_time_s: first(0.9).zip(first(0.1)).map(|(t90, t10)| t90 - t10),
        settling_time_s: settling,
        overshoot_pct: 100.0 * ((peak - target) / target).max(0.0),
        steady_state_error: tail.iter().map(|(_, y)| (y - target).abs()).sum::<f64>()
            / tail.len() as f64,
        integrated_abs_error: after
            .iter()
            .map(|(_, y)| (y - target).abs() * dt)
            .sum::<f64>(),
    }
}

/// A time for a printed summary: `0.123 s`, or `not reached` when there is none.
pub fn format_time(t: Option<f64>) -> String {
    t.map_or_else(|| "not reached".to_string(), |t| format!("{t:.3} s"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = A(1 − e^{−(t − t₀)/τ}): rise time τ ln 9, 2 % settling τ ln 50, no overshoot,
    /// ∫|y − A| = Aτ.
    #[test]
    fn a_first_order_step_has_its_textbook_figures() {
        let (tau, amplitude, t0, dt) = (0.05, 0.5, 0.1, 1e-5);
        let time: Vec<f64> = (0..200_000).map(|i| i as f64 * dt).collect();
        let y: Vec<f64> = time
            .iter()
            .map(|t| {
                if *t < t0 {
                    0.0
                } else {
                    amplitude * (1.0 - (-(t - t0) / tau).exp())
                }
            })
            .collect();
        let m = step_metrics(&time, &y, amplitude, t0);
        let close = |a: f64, b: f64| (a - b).abs() < 2.0 * dt;
        assert!(close(m.rise_time_s.unwrap(), tau * 9f64.ln()), "{m:?}");
        assert!(close(m.settling_time_s.unwrap(), tau * 50f64.ln()), "{m:?}");
        assert_eq!(m.overshoot_pct, 0.0);
        // The rectangle rule's error is about dt/(2τ) = 1e-4 relative.
        assert!((m.integrated_abs_error - amplitude * tau).abs() < 3e-4 * amplitude * tau);
        assert!(m.steady_state_error < 1e-12);
    }

    #[test]
    fn tick_times_of_shuffled_ticks_print_and_none_without_ticks() {
        // 2, 4, …, 400 µs, shuffled: mean 201 µs; 99 % of 200 ticks is index 198 of the
        // sorted times, 398 µs.
        let stats = RunStats {
            mpc_compute_s: (1..=200)
                .map(|i| 2.0 * ((i * 37) % 200 + 1) as f64 * 1e-6)
                .collect(),
            ..RunStats::default()
        };
        let t = tick_times_us(&stats).expect("200 ticks");
        assert!((t.mean - 201.0).abs() < 1e-9, "{t:?}");
        assert!((t.p99 - 398.0).abs() < 1e-9, "{t:?}");
        assert_eq!(format_tick_times(Some(t)), "  201 µs (p99   398 µs)");
        assert_eq!(tick_times_us(&RunStats::default()), None);
        assert_eq!(format_tick_times(None), "no MPC ticks");
    }

    #[test]
    fn a_signal_that_never_settles_says_so() {
        let time: Vec<f64> = (0..100).map(|i| i as f64 * 1e-2).collect();
        let y: Vec<f64> = time.iter().map(|t| 0.5 * t).collect();
        let m = step_metrics(&time, &y, 1.0, 0.0);
        assert_eq!(m.settling_time_s, None);
        assert_eq!(m.rise_time_s, None);
        assert_eq!(format_time(m.settling_time_s), "not reached");
    }

    #[test]
    fn tick_times_are_mean_and_99th_percentile() {
        let stats = RunStats {
            mpc_compute_s: (1..=100).map(|i| i as f64 * 1e-6).collect(),
            mpc_errors: 0,
            superseded_policies: 0,
            safe_commands: 0,
            deadline_misses: 0,
        };
        let t = tick_times_us(&stats).expect("100 ticks");
        assert!(
            (t.mean - 50.5).abs() < 1e-9 && (t.p99 - 100.0).abs() < 1e-9,
            "{t:?}"
        );
    }
}
