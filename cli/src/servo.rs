//! The `sinew evaluate` and `sinew diagnose --model servo-pendulum` commands as library
//! calls: named-column logs in, `evaluation.json` or `params.toml` + `report.json` +
//! `report.md` + SVG figures (measured vs simulated q per log) out.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use sinew::identify::generic_diagnose::{CandidateTrial, ModelDiagnoseError, ModelVerdict};
use sinew::identify::generic_fit::{evaluate_model, simulate, GenericFitError, LogScore};
use sinew::identify::model::Parametric;
use sinew::identify::named_log::{ColumnMap, NamedLogError, SignalLog};
use sinew::identify::servo::diagnose::{diagnose_servo, ServoDiagnoseOptions, ServoDiagnosis};
use sinew::identify::servo::{ServoParams, ServoParamsError, ServoPendulum, FRICTION_LAW};
use sinew::identify::StepTiming;

use crate::report::{self, ReportError, Series, XAxis};

/// Why a servo command failed.
#[derive(Debug, thiserror::Error)]
pub enum ServoRunError {
    /// A log could not be read.
    #[error(transparent)]
    Log(#[from] NamedLogError),
    /// The parameter file could not be read.
    #[error(transparent)]
    Params(#[from] ServoParamsError),
    /// A simulation failed.
    #[error(transparent)]
    Fit(#[from] GenericFitError),
    /// The workflow failed.
    #[error(transparent)]
    Diagnose(#[from] ModelDiagnoseError),
    /// An output could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
}

/// Reads logs for the servo-pendulum model, with `signal=column` overrides.
pub fn read_servo_logs(
    files: &[PathBuf],
    columns: &[String],
) -> Result<Vec<SignalLog>, ServoRunError> {
    let model = ServoPendulum::nominal();
    let map = ColumnMap::parse(columns, model.signals())?;
    Ok(files
        .iter()
        .map(|f| SignalLog::read(f, model.signals(), model.constants(), &map))
        .collect::<Result<_, _>>()?)
}

/// One log of `evaluation.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogEvaluation {
    /// The log's file name.
    pub file: String,
    /// Mean over samples of |q_sim − q_log| (rad).
    pub mae_rad: f64,
    /// Root mean square of q_sim − q_log (rad).
    pub rmse_rad: f64,
}

/// `evaluation.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvaluationSummary {
    /// Per log.
    pub logs: Vec<LogEvaluation>,
    /// Mean of the logs' MAE (rad).
    pub mean_mae_rad: f64,
    /// The friction law simulated.
    pub friction_law: &'static str,
}

fn summary(scores: &[LogScore]) -> EvaluationSummary {
    EvaluationSummary {
        logs: scores
            .iter()
            .map(|s| LogEvaluation {
                file: s.file.clone(),
                mae_rad: s.mae,
                rmse_rad: s.rmse,
            })
            .collect(),
        mean_mae_rad: sinew::identify::generic_fit::mean_mae(scores),
        friction_law: FRICTION_LAW,
    }
}

/// Draws measured vs simulated q of each log (one SVG per log, with a CSV of the curves).
fn overlays(
    dir: &Path,
    models: &[(&str, &ServoParams)],
    logs: &[SignalLog],
) -> Result<Vec<PathBuf>, ServoRunError> {
    let mut figures = Vec::new();
    for log in logs {
        let measured: Vec<(f64, f64)> = log.t.iter().zip(&log.y).map(|(&t, y)| (t, y[0])).collect();
        let mut simulated = Vec::new();
        for (_, params) in models {
            let y = simulate(&params.model, &params.theta, log)?;
            simulated.push(
                log.t
                    .iter()
                    .zip(&y)
                    .map(|(&t, y)| (t, y[0]))
                    .collect::<Vec<_>>(),
            );
        }
        let stem = log.file_name().trim_end_matches(".csv").to_string();
        let path = dir.join(format!("q_{stem}.svg"));
        let mut series = vec![Series {
            name: "measured q",
            points: &measured,
        }];
        for ((name, _), points) in models.iter().zip(&simulated) {
            series.push(Series { name, points });
        }
        report::line_plot(
            &path,
            &format!("{stem}: measured vs simulated q (closed loop from the first sample)"),
            "t (s)",
            "q (rad)",
            XAxis::Linear,
            &series,
        )?;
        let rows: Vec<Vec<f64>> = (0..log.t.len())
            .map(|k| {
                let mut row = vec![log.t[k], log.y[k][0]];
                row.extend(simulated.iter().map(|s| s[k].1));
                row
            })
            .collect();
        let mut header = vec!["t", "q_measured"];
        header.extend(models.iter().map(|(n, _)| *n));
        report::write_csv(&dir.join(format!("q_{stem}.csv")), &header, &rows)?;
        figures.push(path);
    }
    Ok(figures)
}

/// `sinew evaluate`: simulates each log closed-loop from its first sample and writes
/// `evaluation.json` and one overlay figure per log into `dir`.
pub fn evaluate_to_dir(
    params: &ServoParams,
    logs: &[SignalLog],
    dir: &Path,
) -> Result<EvaluationSummary, ServoRunError> {
    let scores = evaluate_model(&params.model, &params.theta, logs)?;
    let summary = summary(&scores);
    report::create_dir(dir)?;
    report::write_json(&dir.join("evaluation.json"), &summary)?;
    overlays(dir, &[("simulated q", params)], logs)?;
    Ok(summary)
}

/// A parameter in `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NamedValue {
    /// Name.
    pub name: &'static str,
    /// Value.
    pub value: f64,
    /// Unit.
    pub unit: &'static str,
    /// The effect it belongs to.
    pub effect: &'static str,
}

fn named(params: &ServoParams) -> Vec<NamedValue> {
    params
        .model
        .parameters()
        .iter()
        .zip(&params.theta)
        .map(|(i, &v)| NamedValue {
            name: i.name,
            value: v,
            unit: i.unit,
            effect: i.effect,
        })
        .collect()
}

/// One log in `report.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PerLog {
    /// File name.
    pub file: String,
    /// Nominal model fitted on all logs: MAE (rad).
    pub nominal_mae_rad: f64,
    /// Final model fitted on all logs: MAE (rad).
    pub final_mae_rad: f64,
    /// Nominal RMSE (rad).
    pub nominal_rmse_rad: f64,
    /// Final RMSE (rad).
    pub final_rmse_rad: f64,
}

/// `report.json` of `sinew diagnose --model servo-pendulum`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ServoReport {
    /// `servo-pendulum`.
    pub model: &'static str,
    /// The friction law of the fits and simulations.
    pub friction_law: &'static str,
    /// The verdict.
    pub verdict: ModelVerdict,
    /// The kept effects, in the order they were added.
    pub effects: Vec<String>,
    /// Cross-validated (held-out by log) mean MAE of the nominal model (rad).
    pub nominal_heldout_mae_rad: f64,
    /// The same for the final model (rad).
    pub final_heldout_mae_rad: f64,
    /// Quarter of the encoder step: the MAE of quantisation alone (rad).
    pub quantisation_floor_rad: f64,
    /// Per-log scores of the models fitted on all logs.
    pub per_log: Vec<PerLog>,
    /// Every candidate tried.
    pub candidates: Vec<CandidateTrial>,
    /// Coulomb + viscous fitted on all logs.
    pub nominal_parameters: Vec<NamedValue>,
    /// The final model.
    pub final_parameters: Vec<NamedValue>,
    /// Time of each step (s).
    pub timings: Vec<StepTiming>,
    /// Total time (s).
    pub total_seconds: f64,
}

fn report_of(d: &ServoDiagnosis, total_seconds: f64) -> ServoReport {
    ServoReport {
        model: sinew::identify::servo::SERVO_PENDULUM,
        friction_law: FRICTION_LAW,
        verdict: d.verdict,
        effects: d.effects.iter().map(|e| e.name().to_string()).collect(),
        nominal_heldout_mae_rad: d.nominal_heldout_mae_rad,
        final_heldout_mae_rad: d.final_heldout_mae_rad,
        quantisation_floor_rad: d.quantisation_floor_rad,
        per_log: d
            .nominal_per_log
            .iter()
            .zip(&d.final_per_log)
            .map(|(n, f)| PerLog {
                file: n.file.clone(),
                nominal_mae_rad: n.mae,
                final_mae_rad: f.mae,
                nominal_rmse_rad: n.rmse,
                final_rmse_rad: f.rmse,
            })
            .collect(),
        candidates: d.candidates.clone(),
        nominal_parameters: named(&d.nominal),
        final_parameters: named(&d.final_model),
        timings: d.timings.clone(),
        total_seconds,
    }
}

fn markdown(r: &ServoReport, figures: &[PathBuf]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# sinew diagnose: {}\n", r.model);
    let _ = writeln!(
        s,
        "Verdict: **{}**; effects kept: {}.\n",
        serde_json::to_value(r.verdict)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default(),
        if r.effects.is_empty() {
            "none".to_string()
        } else {
            r.effects.join(", ")
        }
    );
    let _ = writeln!(s, "Friction law: {}.\n", r.friction_law);
    let _ = writeln!(
        s,
        "Held-out mean MAE (cross-validation by log): nominal {:.2} mrad → final {:.2} mrad (quantisation floor {:.2} mrad). Total time {:.2} s.\n",
        1e3 * r.nominal_heldout_mae_rad,
        1e3 * r.final_heldout_mae_rad,
        1e3 * r.quantisation_floor_rad,
        r.total_seconds
    );
    let _ = writeln!(s, "| round | candidate | held-out MAE (mrad) | gain | kept | note |\n|---|---|---|---|---|---|");
    for c in &r.candidates {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:+.1} % | {} | {} |",
            c.round,
            c.effect.name(),
            1e3 * c.heldout_mae_rad,
            100.0 * c.gain,
            if c.kept { "yes" } else { "" },
            c.implausible.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(
        s,
        "\n| log | nominal MAE (mrad) | final MAE (mrad) |\n|---|---|---|"
    );
    for l in &r.per_log {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.2} |",
            l.file,
            1e3 * l.nominal_mae_rad,
            1e3 * l.final_mae_rad
        );
    }
    let _ = writeln!(
        s,
        "\n| parameter | value | unit | effect |\n|---|---|---|---|"
    );
    for p in &r.final_parameters {
        let _ = writeln!(
            s,
            "| {} | {:.5e} | {} | {} |",
            p.name, p.value, p.unit, p.effect
        );
    }
    let _ = writeln!(s, "\n| step | seconds |\n|---|---|");
    for t in &r.timings {
        let _ = writeln!(s, "| {} | {:.2} |", t.step, t.seconds);
    }
    s.push('\n');
    for f in figures {
        if let Some(name) = f.file_name() {
            let _ = writeln!(s, "![{0}]({0})\n", name.to_string_lossy());
        }
    }
    s
}

/// What [`servo_diagnose_to_dir`] wrote.
#[derive(Debug)]
pub struct ServoDiagnoseOutput {
    /// The report.
    pub report: ServoReport,
    /// `params.toml`.
    pub params: PathBuf,
    /// `report.json`.
    pub json: PathBuf,
    /// `report.md`.
    pub markdown: PathBuf,
    /// The figures.
    pub figures: Vec<PathBuf>,
}

/// `sinew diagnose --model servo-pendulum`: runs the workflow on `logs` and writes
/// `params.toml` (the final model), `nominal_params.toml` (Coulomb + viscous fitted on the
/// same logs, for comparison), `report.json`, `report.md` and one SVG (and CSV) per log.
pub fn servo_diagnose_to_dir(
    logs: &[SignalLog],
    options: &ServoDiagnoseOptions,
    dir: &Path,
) -> Result<ServoDiagnoseOutput, ServoRunError> {
    let start = Instant::now();
    let diagnosis = diagnose_servo(logs, options)?;
    let total = start.elapsed().as_secs_f64();
    let report = report_of(&diagnosis, total);
    report::create_dir(dir)?;
    let params = dir.join("params.toml");
    std::fs::write(&params, diagnosis.final_model.to_toml()).map_err(|e| ReportError::Io {
        path: params.clone(),
        reason: e.to_string(),
    })?;
    let nominal = dir.join("nominal_params.toml");
    std::fs::write(&nominal, diagnosis.nominal.to_toml()).map_err(|e| ReportError::Io {
        path: nominal.clone(),
        reason: e.to_string(),
    })?;
    let json = dir.join("report.json");
    report::write_json(&json, &report)?;
    let figures = overlays(
        dir,
        &[
            ("nominal (Coulomb + viscous)", &diagnosis.nominal),
            ("final model", &diagnosis.final_model),
        ],
        logs,
    )?;
    let md = dir.join("report.md");
    std::fs::write(&md, markdown(&report, &figures)).map_err(|e| ReportError::Io {
        path: md.clone(),
        reason: e.to_string(),
    })?;
    Ok(ServoDiagnoseOutput {
        report,
        params,
        json,
        markdown: md,
        figures,
    })
}

/// Reads a servo-pendulum `params.toml`.
pub fn read_servo_params(path: &Path) -> Result<ServoParams, ServoRunError> {
    Ok(ServoParams::read(path)?)
}
