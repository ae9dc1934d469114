//! Bench-log reading: each bad-file case gives its precise error (file, line, column), and a
//! good file round-trips.

use std::path::PathBuf;

use sinew_identify::{BenchLog, LogError};

/// A valid log text: a comment, the header (with an extra column), `n` samples at 1 kHz.
fn text(n: usize) -> String {
    let mut text = String::from("# Romeo bench, run 1\nt,current,theta_m,q,tau_ext,temperature\n");
    for k in 0..n {
        let t = k as f64 * 1e-3;
        text += &format!(
            "{t},{},{},{},0.5,31.0\n",
            0.1 * k as f64,
            0.01 * k as f64,
            1e-4 * k as f64
        );
    }
    text
}

/// Replaces field `column` (0-based) of the line numbered `line` (1-based).
fn with_field(text: &str, line: usize, column: usize, value: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == line {
                let mut fields: Vec<&str> = l.split(',').collect();
                fields[column] = value;
                fields.join(",")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-identify-logs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_good_file_reads_with_comments_extra_columns_and_tau_ext() {
    let path = write("good.csv", &text(50));
    let log = BenchLog::from_csv_file(&path).unwrap();
    assert_eq!(log.len(), 50);
    assert_eq!(log.source, path);
    assert_eq!(log.current[10], 1.0);
    assert_eq!(log.tau_ext.as_ref().unwrap()[3], 0.5);
    // Round trip through the writer, exactly.
    let again = BenchLog::from_csv_str(&log.to_csv_string()).unwrap();
    assert_eq!(again.t, log.t);
    assert_eq!(again.q, log.q);
    assert_eq!(again.tau_ext, log.tau_ext);
}

#[test]
fn a_missing_column_is_named_with_the_header_line() {
    let bad = text(30).replace("theta_m", "theta_motor");
    let path = write("missing.csv", &bad);
    let error = BenchLog::from_csv_file(&path).unwrap_err();
    assert_eq!(
        error,
        LogError::MissingColumn {
            file: path.clone(),
            line: 2,
            column: "theta_m"
        }
    );
    let message = error.to_string();
    assert!(
        message.contains("missing.csv")
            && message.contains("line 2")
            && message.contains("`theta_m`")
    );
}

#[test]
fn non_increasing_time_names_line_and_column() {
    // Sample 10 (line 13: comment, header, then samples 0.. on lines 3..) goes back in time.
    let bad = with_field(&text(30), 13, 0, "0.005");
    let path = write("time.csv", &bad);
    assert_eq!(
        BenchLog::from_csv_file(&path).unwrap_err(),
        LogError::NonIncreasingTime {
            file: path,
            line: 13,
            column_index: 1,
            t: 0.005,
            previous: 9.0 * 1e-3
        }
    );
}

#[test]
fn nan_names_line_and_column() {
    let bad = with_field(&text(30), 7, 3, "NaN");
    let path = write("nan.csv", &bad);
    let error = BenchLog::from_csv_file(&path).unwrap_err();
    assert!(
        matches!(&error, LogError::NotFinite { file, line: 7, column: "q", column_index: 4, value } if file == &path && value.is_nan()),
        "{error:?}"
    );
    assert!(error.to_string().contains("line 7, column 4 (`q`)"));
}

#[test]
fn text_in_a_number_names_line_column_and_text() {
    let bad = with_field(&text(30), 20, 1, "1.2A");
    let path = write("text.csv", &bad);
    assert_eq!(
        BenchLog::from_csv_file(&path).unwrap_err(),
        LogError::NotANumber {
            file: path,
            line: 20,
            column: "current",
            column_index: 2,
            text: "1.2A".into()
        }
    );
    // tau_ext is read and checked too.
    let bad = with_field(&text(30), 9, 4, "heavy");
    assert!(matches!(
        BenchLog::from_csv_str(&bad).unwrap_err(),
        LogError::NotANumber {
            line: 9,
            column: "tau_ext",
            column_index: 5,
            ..
        }
    ));
}

#[test]
fn too_short_a_file_says_how_many_samples() {
    let path = write("short.csv", &text(5));
    assert_eq!(
        BenchLog::from_csv_file(&path).unwrap_err(),
        LogError::TooShort {
            file: path,
            found: 5
        }
    );
}

#[test]
fn a_ragged_row_and_irregular_sampling_name_their_line() {
    let mut lines: Vec<String> = text(30).lines().map(String::from).collect();
    lines[11] = "0.009,0.9,0.09".into(); // line 12: three fields of six
    let error = BenchLog::from_csv_str(&(lines.join("\n") + "\n")).unwrap_err();
    assert!(
        matches!(error, LogError::Malformed { line: 12, .. }),
        "{error:?}"
    );

    let bad = with_field(&text(30), 15, 0, "0.0125"); // sample 12 of a 1 ms log, 0.5 ms late
    assert!(matches!(
        BenchLog::from_csv_str(&bad).unwrap_err(),
        LogError::IrregularSampling {
            line: 15,
            column_index: 1,
            ..
        }
    ));
}

#[test]
fn an_unreadable_file_is_named() {
    let path = PathBuf::from("/nonexistent/bench.csv");
    let error = BenchLog::from_csv_file(&path).unwrap_err();
    assert!(matches!(&error, LogError::Io { file, .. } if file == &path));
}

#[test]
fn columns_in_memory_are_checked_like_a_file() {
    let t: Vec<f64> = (0..30).map(|k| k as f64 * 1e-3).collect();
    let mut q = vec![0.0; 30];
    q[4] = f64::INFINITY;
    let error =
        BenchLog::from_columns(t.clone(), vec![0.0; 30], vec![0.0; 30], q, None).unwrap_err();
    assert!(
        matches!(
            error,
            LogError::NotFinite {
                line: 6,
                column: "q",
                ..
            }
        ),
        "{error:?}"
    );
    let error =
        BenchLog::from_columns(t, vec![0.0; 29], vec![0.0; 30], vec![0.0; 30], None).unwrap_err();
    assert!(matches!(
        error,
        LogError::LengthMismatch {
            column: "current",
            found: 29,
            ..
        }
    ));
}
