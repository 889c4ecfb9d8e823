//! `knee evaluate` end to end: the one-pass reading of plain files against
//! the general reading that irregular files take, and what an error leaves.

use std::path::Path;
use std::process::Command;

fn knee(args: &[&Path]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_knee"))
        .arg("evaluate")
        .args(args)
        .output()
        .expect("knee runs")
}

/// The files in a directory.
fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = (std::fs::read_dir(dir).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Winter's gait cycle as a kinematics CSV with β2, F1 and F2 columns,
/// repeated to several chunks of the one-pass reader (over 4 MiB).
fn kinematics_text() -> String {
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("winter.csv");
    let winter = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/WinterTableA1.txt");
    let status = Command::new(env!("CARGO_BIN_EXE_knee"))
        .arg("inputs")
        .arg(winter)
        .arg("-o")
        .arg(&inputs)
        .status()
        .expect("knee runs");
    assert!(status.success());
    let text = std::fs::read_to_string(&inputs).unwrap();
    let mut lines = text.lines();
    let mut out = format!("{},beta2,F1,F2\n", lines.next().unwrap());
    let rows: Vec<&str> = lines.collect();
    for k in 0..300 {
        for (i, row) in rows.iter().enumerate() {
            out += &format!(
                "{row},{},{},{}\n",
                0.1 + 0.001 * k as f64,
                i as f64 * 1.5,
                400.0 - i as f64
            );
        }
    }
    out
}

/// The same rows give the same bytes whether the file is read in one
/// pass (plain) or by the csv crate (one field quoted).
#[test]
fn plain_and_irregular_files_give_the_same_output() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let text = kinematics_text();
    assert!(text.len() > 5 << 20, "{} bytes", text.len());
    let plain = dir.join("plain.csv");
    std::fs::write(&plain, &text).unwrap();
    // A quoted number: the csv crate reads it as the number.
    let at = text.rfind("\n").unwrap();
    let last_row_start = text[..at].rfind('\n').unwrap() + 1;
    let first_comma = last_row_start + text[last_row_start..].find(',').unwrap();
    let quoted_text = format!(
        "{}\"{}\"{}",
        &text[..last_row_start],
        &text[last_row_start..first_comma],
        &text[first_comma..]
    );
    let quoted = dir.join("quoted.csv");
    std::fs::write(&quoted, quoted_text).unwrap();
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    assert!(knee(&[&plain, Path::new("-o"), &a]).status.success());
    assert!(knee(&[&quoted, Path::new("-o"), &b]).status.success());
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert_eq!(
        a.iter().filter(|&&c| c == b'\n').count(),
        text.lines().count()
    );
    assert!(a == b, "the two readings differ");
}

/// A non-finite input far into the file is reported with its file and
/// line, and the output file that was there is left as it was, with no
/// temporary file beside it.
#[test]
fn an_error_names_its_line_and_leaves_the_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let text = kinematics_text();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let bad = lines.len() - 10;
    let fields: Vec<&str> = lines[bad].split(',').collect();
    let beta2 = fields.len() - 3;
    lines[bad] = (fields.iter().enumerate())
        .map(|(j, f)| if j == beta2 { "nan" } else { f })
        .collect::<Vec<_>>()
        .join(",");
    let input = dir.join("bad.csv");
    std::fs::write(&input, lines.join("\n") + "\n").unwrap();
    let output = dir.join("out.csv");
    std::fs::write(&output, "what was there\n").unwrap();
    let run = knee(&[&input, Path::new("-o"), &output]);
    assert!(!run.status.success());
    let message = String::from_utf8_lossy(&run.stderr);
    let place = format!("{}:{}", input.display(), bad + 1);
    assert!(
        message.contains(&place) && message.contains("beta2 = NaN"),
        "{message}"
    );
    assert_eq!(
        std::fs::read_to_string(&output).unwrap(),
        "what was there\n"
    );
    assert_eq!(files(dir), ["bad.csv", "out.csv"]);
}

/// An output file that was there is replaced with the results and keeps
/// its permissions; a new one is made as `File::create` makes it; the same
/// bytes go to standard output.
#[test]
fn the_output_replaces_the_file_that_was_there() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let input = dir.join("in.csv");
    std::fs::write(&input, kinematics_text()).unwrap();
    let (existing, new) = (dir.join("existing.csv"), dir.join("new.csv"));
    std::fs::write(&existing, "what was there\n").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&existing, std::fs::Permissions::from_mode(0o640)).unwrap();
    }
    assert!(knee(&[&input, Path::new("-o"), &existing]).status.success());
    assert!(knee(&[&input, Path::new("-o"), &new]).status.success());
    let stdout = knee(&[&input]);
    assert!(stdout.status.success());
    let results = std::fs::read(&new).unwrap();
    assert!(results.starts_with(b"time,tau1,"));
    assert!(std::fs::read(&existing).unwrap() == results);
    assert!(stdout.stdout == results);
    assert_eq!(files(dir), ["existing.csv", "in.csv", "new.csv"]);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&existing), 0o640);
        let plain_file = dir.join("made by File::create");
        std::fs::File::create(&plain_file).unwrap();
        assert_eq!(mode(&new), mode(&plain_file));
    }
}
