//! The `sinew diagnose` command as a library call: the discrepancy workflow
//! ([`sinew::identify::diagnose`]) written as `report.json`, `report.md` and SVG figures —
//! the residual before and after against time, against the signal that reveals each added
//! effect, and measured vs simulated before and after.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use sinew::actuators::ScrewCableSea;
use sinew::identify::{
    diagnose, predict, BenchLog, DiagnoseError, DiagnoseOptions, Diagnosis, Verdict, Windows,
};

use crate::report::{self, ReportError, Series, XAxis};

/// Why a diagnosis run failed.
#[derive(Debug, thiserror::Error)]
pub enum DiagnoseRunError {
    /// The workflow failed.
    #[error(transparent)]
    Diagnose(#[from] DiagnoseError),
    /// An output could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// What [`diagnose_to_dir`] wrote.
#[derive(Debug)]
pub struct DiagnoseOutput {
    /// The diagnosis.
    pub diagnosis: Diagnosis,
    /// `report.json`.
    pub report: PathBuf,
    /// `report.md`.
    pub markdown: PathBuf,
    /// The SVG figures.
    pub figures: Vec<PathBuf>,
}

/// Mean of y in `bins` equal bins of x (empty bins skipped): a readable residual-vs-signal
/// curve from thousands of points.
fn binned(points: &[(f64, f64)], bins: usize) -> Vec<(f64, f64)> {
    let finite: Vec<_> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(x, _)| {
            (lo.min(x), hi.max(x))
        });
    if finite.is_empty() || hi <= lo {
        return finite;
    }
    let mut sums = vec![(0.0, 0.0, 0usize); bins];
    for (x, y) in finite {
        let i = (((x - lo) / (hi - lo)) * bins as f64).min(bins as f64 - 1.0) as usize;
        sums[i].0 += x;
        sums[i].1 += y;
        sums[i].2 += 1;
    }
    sums.into_iter()
        .filter(|s| s.2 > 0)
        .map(|(x, y, n)| (x / n as f64, y / n as f64))
        .collect()
}

/// Runs [`diagnose`] and writes `report.json`, `report.md`, `residual_q.svg`,
/// `residual_theta_m.svg`, `overlay_q.svg` and one `revealing_<effect>.svg` per added effect
/// into `dir` (the time plots over the first `plot_seconds` of the log).
pub fn diagnose_to_dir(
    nominal: &ScrewCableSea,
    log: &BenchLog,
    options: &DiagnoseOptions,
    dir: &Path,
    plot_seconds: f64,
) -> Result<DiagnoseOutput, DiagnoseRunError> {
    let diagnosis = diagnose(log, nominal, options)?;
    report::create_dir(dir)?;
    let report_path = dir.join("report.json");
    report::write_json(&report_path, &diagnosis.report)?;

    let windows = Windows::from_options(log, &options.fit);
    let nominal_substeps =
        sinew::identify::stable_substeps_for_log(&diagnosis.nominal, log, options.fit.substeps);
    let before = predict(
        &diagnosis.nominal,
        log,
        &windows,
        diagnosis.weights,
        nominal_substeps,
    );
    let after = predict(
        &diagnosis.final_model,
        log,
        &windows,
        diagnosis.weights,
        diagnosis.substeps,
    );
    let t0 = log.t[0];
    let mut figures = Vec::new();
    let series_of = |traces: &[sinew::identify::WindowTrace], signal: usize| {
        let (mut residual, mut simulated) = (Vec::new(), Vec::new());
        for trace in traces {
            for &(k, theta, q) in &trace.samples {
                if log.t[k] - t0 > plot_seconds {
                    continue;
                }
                let (sim, measured) = if signal == 0 {
                    (q, log.q[k])
                } else {
                    (theta, log.theta_m[k])
                };
                residual.push((log.t[k], sim - measured));
                simulated.push((log.t[k], sim));
            }
        }
        (residual, simulated)
    };
    for (signal, name, unit) in [(0, "q", "q"), (1, "theta_m", "θm")] {
        let (r_before, _) = series_of(&before, signal);
        let (r_after, _) = series_of(&after, signal);
        let path = dir.join(format!("residual_{name}.svg"));
        report::line_plot(
            &path,
            &format!("Output error of {unit}, before and after the added effects"),
            "t (s)",
            &format!("simulated − measured {unit} (rad)"),
            XAxis::Linear,
            &[
                Series {
                    name: "nominal model",
                    points: &r_before,
                },
                Series {
                    name: "final model",
                    points: &r_after,
                },
            ],
        )?;
        figures.push(path);
    }
    {
        let (_, s_before) = series_of(&before, 0);
        let (_, s_after) = series_of(&after, 0);
        let measured: Vec<(f64, f64)> = s_before
            .iter()
            .map(|&(t, _)| {
                let k = ((t - t0) / log.sample_period()).round() as usize;
                (t, log.q[k.min(log.len() - 1)])
            })
            .collect();
        let path = dir.join("overlay_q.svg");
        report::line_plot(
            &path,
            "Joint angle: measured, nominal and final model (each window from its start)",
            "t (s)",
            "q (rad)",
            XAxis::Linear,
            &[
                Series {
                    name: "measured",
                    points: &measured,
                },
                Series {
                    name: "nominal model",
                    points: &s_before,
                },
                Series {
                    name: "final model",
                    points: &s_after,
                },
            ],
        )?;
        figures.push(path);
    }
    for plot in &diagnosis.revealing {
        let path = dir.join(format!("revealing_{}.svg", plot.effect));
        let (b, a) = (binned(&plot.before, 60), binned(&plot.after, 60));
        report::line_plot(
            &path,
            &format!("{}: equation-error residual (bin means)", plot.effect),
            plot.signal,
            plot.residual,
            XAxis::Linear,
            &[
                Series {
                    name: "nominal model",
                    points: &b,
                },
                Series {
                    name: "final model",
                    points: &a,
                },
            ],
        )?;
        figures.push(path);
    }

    let markdown = dir.join("report.md");
    std::fs::write(&markdown, markdown_text(&diagnosis, log, &figures)).map_err(|e| {
        ReportError::Io {
            path: markdown.clone(),
            reason: e.to_string(),
        }
    })?;
    Ok(DiagnoseOutput {
        diagnosis,
        report: report_path,
        markdown,
        figures,
    })
}

/// The verdict in words.
pub fn verdict_text(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::EffectsFound => {
            "effects_found: the added effects bring the held-out error to the noise floor"
        }
        Verdict::NoMissingEffect => {
            "no_missing_effect: the nominal model's held-out error sits at the noise floor"
        }
        Verdict::Unexplained => {
            "unexplained: a structured residual remains that no candidate of the library explains"
        }
    }
}

fn markdown_text(diagnosis: &Diagnosis, log: &BenchLog, figures: &[PathBuf]) -> String {
    let r = &diagnosis.report;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Discrepancy diagnosis of `{}`\n",
        log.source.display()
    );
    let _ = writeln!(md, "**Verdict:** {}\n", verdict_text(r.verdict));
    let _ = writeln!(
        md,
        "| held-out RMSE | nominal | its noise floor | final | its noise floor |\n|---|---|---|---|---|\n| q (rad) | {:.3e} | {:.3e} | {:.3e} | {:.3e} |\n| θm (rad) | {:.3e} | {:.3e} | {:.3e} | {:.3e} |\n",
        r.rmse_before.q, r.nominal_noise_floor.q, r.rmse_after.q, r.noise_floor.q,
        r.rmse_before.theta_m, r.nominal_noise_floor.theta_m, r.rmse_after.theta_m, r.noise_floor.theta_m
    );
    let _ = writeln!(md, "## Effects added (in order)\n");
    if r.effects.is_empty() {
        let _ = writeln!(md, "None.\n");
    }
    for e in &r.effects {
        let _ = writeln!(
            md,
            "- **{}** ({}): ΔBIC {:.1}, held-out q RMSE {:.3e} → {:.3e} rad; parameters {:?}",
            e.name,
            e.evidence.shape,
            e.evidence.criterion_gain,
            e.evidence.heldout_rmse_before.q,
            e.evidence.heldout_rmse_after.q,
            e.parameters
        );
    }
    let _ = writeln!(
        md,
        "\n## Where the nominal model disagrees\n\nSignal furthest above its noise floor: `{}`; equation the final model corrected most: `{}` (equation-error RMS motor {:.3e} → {:.3e} N·m, load {:.3e} → {:.3e} N·m).\n",
        r.localisation.signal,
        r.localisation.equation,
        r.localisation.equation_rms_before[0],
        r.localisation.equation_rms_after[0],
        r.localisation.equation_rms_before[1],
        r.localisation.equation_rms_after[1]
    );
    let _ = writeln!(
        md,
        "| condition | bin | samples | q RMSE before | q RMSE after |\n|---|---|---|---|---|"
    );
    for c in &r.localisation.conditions {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3e} | {:.3e} |",
            c.condition,
            c.bin.replace('|', "\\|"),
            c.samples,
            c.rmse_before.q,
            c.rmse_after.q
        );
    }
    let _ = writeln!(md, "\n## Candidates\n\n| step | effect | shape | ΔBIC | held-out gain | verdict |\n|---|---|---|---|---|---|");
    for c in &r.candidates {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.1} | {:.1} % | {} |",
            c.step,
            c.name,
            c.shape,
            c.criterion_gain,
            100.0 * c.heldout_improvement,
            if c.accepted {
                "added".to_string()
            } else {
                c.rejection
                    .clone()
                    .unwrap_or_else(|| "passed, not best".into())
            }
        );
    }
    let _ = writeln!(md, "\n## Figures\n");
    for f in figures {
        if let Some(name) = f.file_name().and_then(|n| n.to_str()) {
            let _ = writeln!(md, "![{name}]({name})\n");
        }
    }
    md
}
