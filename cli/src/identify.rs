//! The `sinew simulate` and `sinew identify` commands as library calls: a synthetic bench log
//! from a model, and a fit written as `params.toml`, `report.json`, `overlay.csv` and the
//! Fig. 6-style overlay figures.

use std::path::{Path, PathBuf};

use sinew::actuators::{ParameterError, ScrewCableParameter, ScrewCableSea};
use sinew::identify::{
    default_free_parameters, fit, predict, BenchLog, Fit, FitError, FitOptions, LogError, Windows,
};

use crate::report::{self, ReportError, Series, XAxis};

/// Why an identification run failed; each variant carries the named cause.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The log is unusable.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The start model or a parameter name is unusable.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The fit failed.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// An output could not be written.
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A `--free` name is not a parameter of the model.
    #[error("unknown parameter `{name}` (expected one of: {expected})")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The model's parameter names.
        expected: String,
    },
}

/// Parses comma-separated parameter names (empty: the defaults of
/// [`default_free_parameters`]).
pub fn parse_free(
    model: &ScrewCableSea,
    names: &[String],
) -> Result<Vec<ScrewCableParameter>, IdentifyError> {
    if names.is_empty() {
        return Ok(default_free_parameters(model));
    }
    names
        .iter()
        .map(|name| {
            ScrewCableParameter::from_name(name).ok_or_else(|| IdentifyError::UnknownParameter {
                name: name.clone(),
                expected: model
                    .available_parameters()
                    .iter()
                    .map(|p| p.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
        })
        .collect()
}

/// What [`identify_to_dir`] wrote.
#[derive(Debug)]
pub struct IdentifyOutput {
    /// The fit.
    pub fit: Fit,
    /// `params.toml`, loadable by `ScrewCableSea::from_toml_file`.
    pub params: PathBuf,
    /// `report.json`.
    pub report: PathBuf,
    /// The overlay figures (SVG) and data (CSV).
    pub figures: Vec<PathBuf>,
}

/// Fits `start` to `log` and writes `params.toml`, `report.json`, `overlay.csv`,
/// `overlay_q.svg` and `overlay_theta_m.svg` (measured vs simulated, window by window, over
/// the first `overlay_seconds` of the log) into `dir`.
pub fn identify_to_dir(
    start: &ScrewCableSea,
    log: &BenchLog,
    free: &[ScrewCableParameter],
    options: &FitOptions,
    dir: &Path,
    overlay_seconds: f64,
) -> Result<IdentifyOutput, IdentifyError> {
    let result = fit(start, log, free, options)?;
    report::create_dir(dir)?;
    let params = dir.join("params.toml");
    let header = format!(
        "# Identified by `sinew identify` from {} ({} samples).\n",
        log.source.display(),
        log.len()
    );
    std::fs::write(&params, header + &result.model.to_toml()).map_err(|e| ReportError::Io {
        path: params.clone(),
        reason: e.to_string(),
    })?;
    let report_path = dir.join("report.json");
    report::write_json(&report_path, &result.report)?;

    // The overlay, Fig. 6: each window simulated from its start, against the measurement.
    let windows = Windows::from_options(log, options);
    let traces = predict(
        &result.model,
        log,
        &windows,
        result.report.signal_weights,
        result.report.substeps,
    );
    let reduction = result.model.parameters.reduction;
    let t0 = log.t[0];
    let mut rows = Vec::new();
    let (mut q_measured, mut q_simulated, mut m_measured, mut m_simulated) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for trace in &traces {
        let window = &trace.window;
        for &(k, theta, q) in &trace.samples {
            let t = log.t[k];
            rows.push(vec![
                t,
                log.q[k],
                q,
                log.theta_m[k],
                theta,
                if window.heldout { 1.0 } else { 0.0 },
            ]);
            if t - t0 <= overlay_seconds {
                q_measured.push((t, log.q[k]));
                q_simulated.push((t, q));
                m_measured.push((t, log.theta_m[k] / reduction));
                m_simulated.push((t, theta / reduction));
            }
        }
    }
    let csv = dir.join("overlay.csv");
    report::write_csv(
        &csv,
        &[
            "t",
            "q_measured",
            "q_simulated",
            "theta_m_measured",
            "theta_m_simulated",
            "heldout",
        ],
        &rows,
    )?;
    let q_svg = dir.join("overlay_q.svg");
    report::line_plot(
        &q_svg,
        "Joint angle: measured and simulated (each window from its measured start)",
        "t (s)",
        "q (rad)",
        XAxis::Linear,
        &[
            Series {
                name: "measured",
                points: &q_measured,
            },
            Series {
                name: "identified model",
                points: &q_simulated,
            },
        ],
    )?;
    let m_svg = dir.join("overlay_theta_m.svg");
    report::line_plot(
        &m_svg,
        "Motor angle / R: measured and simulated",
        "t (s)",
        "θm / R (rad)",
        XAxis::Linear,
        &[
            Series {
                name: "measured",
                points: &m_measured,
            },
            Series {
                name: "identified model",
                points: &m_simulated,
            },
        ],
    )?;
    Ok(IdentifyOutput {
        fit: result,
        params,
        report: report_path,
        figures: vec![csv, q_svg, m_svg],
    })
}
