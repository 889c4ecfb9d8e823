//! A user's error is a message and exit code 1, whatever `RUST_BACKTRACE`
//! says: no backtrace after it.

use std::process::Command;

#[test]
fn an_error_prints_its_message_and_no_backtrace_under_rust_backtrace() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-trial.csv");
    for setting in ["1", "full", "0"] {
        let output = Command::new(env!("CARGO_BIN_EXE_knee"))
            .arg("evaluate")
            .arg(&missing)
            .env("RUST_BACKTRACE", setting)
            .env("RUST_LIB_BACKTRACE", setting)
            .output()
            .expect("knee runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(1), "{stderr}");
        assert!(stderr.starts_with("Error: "), "{stderr}");
        assert!(stderr.contains("no-such-trial.csv"), "{stderr}");
        assert!(!stderr.to_lowercase().contains("backtrace"), "{stderr}");
        assert!(stderr.lines().count() <= 4, "{stderr}");
    }
}
