//! Bad input to the named-column logs: every error names the file and the line, column or
//! key, and nothing panics.

use std::path::Path;

use sinew_identify::model::{BuiltinModel, Parametric};
use sinew_identify::named_log::{ColumnMap, NamedLog, NamedLogError, SignalLog, MIN_NAMED_SAMPLES};
use sinew_identify::servo::ServoPendulum;

const HEADER: &str =
    "# motor = xl330\n# mass = 0.49  # kg\n# length = 0.1\n# kp = 100\n# vin = 7.4  # V\n";

fn body(samples: usize) -> String {
    let mut s = String::from("t,goal_position,position,torque_enable\n");
    for k in 0..samples {
        s += &format!(
            "{},{},{},1\n",
            0.005 * k as f64 + 0.0007 * (k % 3) as f64,
            0.1,
            0.0
        );
    }
    s
}

fn bind(text: &str, columns: &[String]) -> Result<SignalLog, NamedLogError> {
    let model = ServoPendulum::nominal();
    let map = ColumnMap::parse(columns, model.signals())?;
    SignalLog::from_named(
        &NamedLog::parse(Path::new("bench.csv"), text)?,
        model.signals(),
        model.constants(),
        &map,
    )
}

#[test]
fn a_good_log_with_irregular_steps_reads() {
    let log = bind(&format!("{HEADER}{}", body(20)), &[]).unwrap();
    assert_eq!(log.t.len(), 20);
    assert_eq!(log.constants, vec![100.0, 7.4, 0.49, 0.1]);
    assert_eq!(log.u[3], vec![0.1, 1.0]);
}

#[test]
fn a_missing_column_names_file_line_and_column() {
    let text = format!("{HEADER}{}", body(20)).replace("torque_enable", "enable");
    let e = bind(&text, &[]).unwrap_err();
    assert!(
        matches!(&e, NamedLogError::MissingColumn { line: 6, column, .. } if column == "torque_enable")
    );
    let message = e.to_string();
    assert!(
        message.contains("bench.csv:6") && message.contains("`torque_enable`"),
        "{message}"
    );
    // The column map fixes it.
    let log = bind(&text, &["torque_enable=enable".to_string()]).unwrap();
    assert_eq!(log.u[0][1], 1.0);
}

#[test]
fn a_missing_header_constant_names_file_and_key() {
    let text = format!("{HEADER}{}", body(20)).replace("# vin = 7.4  # V\n", "");
    let e = bind(&text, &[]).unwrap_err();
    assert!(matches!(&e, NamedLogError::MissingConstant { key, .. } if key == "vin"));
    assert!(e.to_string().contains("bench.csv") && e.to_string().contains("`vin`"));
}

#[test]
fn a_bad_constant_and_a_bad_value_name_their_line() {
    let text = format!("{HEADER}{}", body(20)).replace("kp = 100", "kp = fast");
    let e = bind(&text, &[]).unwrap_err();
    assert!(
        matches!(&e, NamedLogError::BadConstant { line: 4, key, .. } if key == "kp"),
        "{e}"
    );
    let text = format!("{HEADER}{}", body(20)).replacen(",0.1,0,1\n", ",0.1,nan,1\n", 1);
    let e = bind(&text, &[]).unwrap_err();
    assert!(
        matches!(&e, NamedLogError::BadValue { line: 7, column, .. } if column == "position"),
        "{e}"
    );
}

#[test]
fn a_log_too_short_says_how_short() {
    let e = bind(&format!("{HEADER}{}", body(MIN_NAMED_SAMPLES - 1)), &[]).unwrap_err();
    assert!(
        matches!(e, NamedLogError::TooShort { samples, minimum, .. } if samples == MIN_NAMED_SAMPLES - 1 && minimum == MIN_NAMED_SAMPLES)
    );
}

#[test]
fn time_going_back_and_ragged_lines_are_errors() {
    let mut text = format!("{HEADER}{}", body(20));
    text += "0.001,0.1,0,1\n";
    let e = bind(&text, &[]).unwrap_err();
    assert!(
        matches!(e, NamedLogError::TimeNotIncreasing { line: 27, .. }),
        "{e}"
    );
    let text = format!("{HEADER}{}0.2,0.1\n", body(20));
    let e = bind(&text, &[]).unwrap_err();
    assert!(
        matches!(
            e,
            NamedLogError::FieldCount {
                line: 27,
                expected: 4,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_bad_column_map_and_an_unknown_model_are_errors() {
    let e = bind(&format!("{HEADER}{}", body(20)), &["speed=vel".to_string()]).unwrap_err();
    assert!(e.to_string().contains("no signal `speed`"), "{e}");
    let e = BuiltinModel::from_name("servo_pendulum").unwrap_err();
    assert!(e.to_string().contains("`servo_pendulum`") && e.to_string().contains("servo-pendulum"));
}

#[test]
fn a_missing_file_is_an_error() {
    let model = ServoPendulum::nominal();
    let e = SignalLog::read(
        Path::new("/nonexistent/log.csv"),
        model.signals(),
        model.constants(),
        &ColumnMap::default(),
    )
    .unwrap_err();
    assert!(matches!(e, NamedLogError::Io { .. }));
}
