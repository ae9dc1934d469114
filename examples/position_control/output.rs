//! What the example writes: a line and `<run>.csv` per run, `position.svg`, `current.svg`
//! and `summary.json`.

use sinew::executor::two_rate::{self, TickTimes, HORIZON, MPC_DT};
use sinew_cli::report::{self, ReportError, Series, XAxis};

use super::options::{Actuator, Args};
use super::runs::{RunSummary, Trace, STEP_TIME};

/// Prints the runs' figures and writes their files to `--out`.
pub fn write(args: &Args, results: &[(RunSummary, Trace)]) -> Result<(), ReportError> {
    let (offset, unit, mpc_dt, iterations) = match args.actuator {
        Actuator::Mckibben => (
            two_rate::MCKIBBEN_REST_ANGLE,
            "Pa",
            two_rate::MCKIBBEN_MPC_DT,
            two_rate::MCKIBBEN_MPC_ITERATIONS,
        ),
        _ if args.deflection_limit.is_some() || args.speed_limit.is_some() => {
            (0.0, "A", MPC_DT, two_rate::MPC_CONSTRAINED_ITERATIONS)
        }
        _ => (0.0, "A", MPC_DT, two_rate::MPC_ITERATIONS),
    };

    report::create_dir(&args.out)?;
    println!(
        "{:?} actuator, step {offset} → {} rad at t = {STEP_TIME} s, plant bias up to ±{:.0} % (seed {}):",
        args.actuator,
        offset + args.step,
        100.0 * args.bias,
        args.seed
    );
    for (s, trace) in results {
        let ticks = s
            .mpc_tick_us_mean
            .zip(s.mpc_tick_us_p99)
            .map(|(mean, p99)| TickTimes { mean, p99 });
        let peak = match (s.peak_current_a, s.peak_pressure_mpa) {
            (Some(i), _) => format!("{i:5.2} A"),
            (None, Some(p)) => format!("{p:5.3} MPa"),
            (None, None) => String::new(),
        };
        println!(
            "  {:13} rise {:>11}  settle {:>11}  overshoot {:5.1} %  steady error {:.2e} rad  IAE {:.4} rad·s  peak {peak}  MPC tick {}",
            s.name, two_rate::format_time(s.rise_time_s), two_rate::format_time(s.settling_time_s), s.overshoot_pct, s.steady_state_error_rad, s.integrated_abs_error_rad_s, two_rate::format_tick_times(ticks)
        );
        if let (Some(d), Some(w)) = (s.max_spring_deflection_rad, s.max_motor_speed_rad_s) {
            println!(
                "  {:13} max spring deflection {d:.3e} rad  max motor speed {w:.1} rad/s",
                ""
            );
        }
        let rows: Vec<Vec<f64>> = (0..trace.time.len())
            .map(|k| {
                let mut row = vec![
                    trace.time[k],
                    trace.q[k],
                    trace.q_hat[k],
                    offset
                        + if trace.time[k] >= STEP_TIME {
                            args.step
                        } else {
                            0.0
                        },
                    trace.current[k],
                ];
                if let Some(p2) = trace.current2.get(k) {
                    row.push(*p2);
                }
                row
            })
            .collect();
        let header: &[&str] = if trace.current2.is_empty() {
            &["t", "q", "q_hat", "q_ref", "current"]
        } else {
            &["t", "q", "q_hat", "q_ref", "current", "current2"]
        };
        report::write_csv(&args.out.join(format!("{}.csv", s.name)), header, &rows)?;
    }
    let curves = |pick: fn(&Trace) -> &Vec<f64>| -> Vec<Vec<(f64, f64)>> {
        results
            .iter()
            .map(|(_, tr)| {
                tr.time
                    .iter()
                    .copied()
                    .zip(pick(tr).iter().copied())
                    .collect()
            })
            .collect()
    };
    let (q_curves, i_curves) = (curves(|t| &t.q), curves(|t| &t.current));
    let reference: Vec<(f64, f64)> = results[0]
        .1
        .time
        .iter()
        .map(|&t| (t, offset + if t >= STEP_TIME { args.step } else { 0.0 }))
        .collect();
    let series = |c: &'_ [Vec<(f64, f64)>]| -> Vec<(String, Vec<(f64, f64)>)> {
        results
            .iter()
            .zip(c)
            .map(|((s, _), c)| (s.name.clone(), c.clone()))
            .collect()
    };
    let mut q_series = series(&q_curves);
    q_series.push(("reference".into(), reference));
    for (file, title, unit, curves) in [
        (
            "position.svg",
            "Position step (true joint angle)",
            "q (rad)",
            q_series,
        ),
        (
            "current.svg",
            if unit == "A" {
                "Motor current"
            } else {
                "Agonist pressure reference P1_ref"
            },
            if unit == "A" { "i (A)" } else { "P1_ref (Pa)" },
            series(&i_curves),
        ),
    ] {
        let s: Vec<Series<'_>> = curves
            .iter()
            .map(|(n, c)| Series { name: n, points: c })
            .collect();
        report::line_plot(
            &args.out.join(file),
            title,
            "t (s)",
            unit,
            XAxis::Linear,
            &s,
        )?;
    }
    let runs: Vec<&RunSummary> = results.iter().map(|(s, _)| s).collect();
    report::write_json(
        &args.out.join("summary.json"),
        &serde_json::json!({
            "actuator": format!("{:?}", args.actuator),
            "step_rad": args.step,
            "start_rad": offset,
            "bias": args.bias,
            "seed": args.seed,
            "mpc": {"rate_hz": 1.0 / mpc_dt, "horizon_knots": HORIZON, "dt_s": mpc_dt, "iterations_per_update": iterations, "offset_free": args.offset_free},
            "feedback_rate_hz": 5000,
            "runs": runs,
        }),
    )?;
    println!("wrote {}", args.out.display());
    Ok(())
}
