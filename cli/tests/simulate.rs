//! `knee simulate`: a model run natively from an input file, and its
//! refusals naming the file, row, column or variable.

use std::process::Command;

fn knee(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_knee"))
        .args(args)
        .output()
        .expect("the knee binary runs")
}

fn scratch(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("knee-simulate-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_knee_is_run_from_its_inputs_one_row_per_point() {
    let input = scratch(
        "still.csv",
        "time,theta1,theta2\n0,0.1,-0.2\n0.02,0.1,-0.2\n",
    );
    let out = knee(&[
        "simulate",
        "TransfemoralKnee",
        "--input",
        input.to_str().unwrap(),
        "--step",
        "0.01",
        "--outputs",
        "tau2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert_eq!(lines[0], "time,tau2");
    // The leg held still: the same torque at every point.
    let torque = |line: &str| line.split(',').nth(1).unwrap().to_owned();
    assert!(
        lines[1..].iter().all(|l| torque(l) == torque(lines[1])),
        "{text}"
    );
    std::fs::remove_dir_all(input.parent().unwrap()).ok();
}

#[test]
fn a_bad_cell_and_an_unknown_input_are_refused_by_name() {
    let bad = scratch("bad.csv", "time,theta1\n0,0.1\n0.01,n/a\n");
    let out = knee(&[
        "simulate",
        "TransfemoralLeg",
        "--input",
        bad.to_str().unwrap(),
        "--step",
        "0.01",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("bad.csv: row 3, column theta1: \"n/a\""),
        "{err}"
    );
    let unknown = scratch("unknown.csv", "time,tau2\n0,1\n");
    let out = knee(&[
        "simulate",
        "TransfemoralKnee",
        "--input",
        unknown.to_str().unwrap(),
        "--step",
        "0.01",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("\"tau2\" is no input of the model; its inputs are theta1"),
        "{err}"
    );
    let out = knee(&[
        "simulate",
        "TransfemoralLeg",
        "--step",
        "0.01",
        "--stop",
        "0.1",
        "--set",
        "beta3=1",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no variable \"beta3\"") && err.contains("beta2"),
        "{err}"
    );
    std::fs::remove_dir_all(bad.parent().unwrap()).ok();
    std::fs::remove_dir_all(unknown.parent().unwrap()).ok();
}
