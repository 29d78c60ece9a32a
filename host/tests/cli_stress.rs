//! `strata stress` through the real binary: a criterion that fails with no documented
//! limit makes the exit non-zero and shows FAIL; the same scene where it holds passes;
//! a documented limit turns the failure into `limit`; --json writes the rows.

use std::path::Path;
use std::process::{Command, Output};

use strata::stress::suite;

fn strata(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .output()
        .expect("runs strata")
}

/// `far_small_4.1e3` written into `dir`, with its limit lines kept or dropped.
fn write_far_small(dir: &Path, keep_limits: bool) {
    let mut case = suite::cases()
        .into_iter()
        .find(|c| c.name == "far_small_4.1e3")
        .unwrap();
    if !keep_limits {
        case.limits.clear();
    }
    std::fs::write(dir.join("far.toml"), suite::file_text(&case)).unwrap();
}

#[test]
fn undocumented_failure_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    write_far_small(dir.path(), false);
    let d = dir.path().to_str().unwrap();
    let out = strata(&["stress", d, "--backend", "cpu", "--intersect", "textbook"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !out.status.success(),
        "textbook on a far sphere must fail:\n{stdout}"
    );
    assert!(stdout.contains("FAIL"), "{stdout}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("failed"));

    let out = strata(&["stress", d, "--backend", "cpu", "--intersect", "robust"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "robust passes:\n{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
}

#[test]
fn documented_limit_is_marked_and_json_written() {
    let dir = tempfile::tempdir().unwrap();
    write_far_small(dir.path(), true);
    let json = dir.path().join("rows.json");
    let out = strata(&[
        "stress",
        dir.path().to_str().unwrap(),
        "--backend",
        "cpu",
        "--intersect",
        "textbook",
        "--precision",
        "f32",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("limit"), "{stdout}");
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(rows.len(), 4, "one row per criterion");
    assert!(rows.iter().any(|r| r["status"] == "limit"));
    assert!(rows
        .iter()
        .all(|r| r["backend"] == "cpu" && r["intersect"] == "textbook" && r["precision"] == "f32"));
}

#[test]
fn unknown_criterion_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        "# criterion: sharpness >= 1\n[image]\nwidth = 4\nheight = 4\n",
    )
    .unwrap();
    let out = strata(&["stress", dir.path().to_str().unwrap(), "--backend", "cpu"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown measure"), "{err}");
}

/// `strata render --intersect`: textbook renders a different image of a far sphere than
/// robust does, and the CPU-only algorithms refuse the option rather than ignore it.
#[test]
fn render_intersect_option() {
    let dir = tempfile::tempdir().unwrap();
    write_far_small(dir.path(), true);
    let scene = dir.path().join("far.toml");
    let png = |mode: &str| {
        let out = dir.path().join(format!("{mode}.png"));
        let o = strata(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--intersect",
            mode,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(out).unwrap()
    };
    assert_ne!(png("robust"), png("textbook"));

    let out = dir.path().join("rec.png");
    let o = strata(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--algorithm",
        "recursive",
        "--intersect",
        "textbook",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("--intersect textbook applies to --algorithm layered"));
    assert!(!out.exists());
}

/// The walls' limits are f32's: with `--precision auto` (which chooses f64 for them)
/// every criterion passes outright, and in f32 they are marked `limit`.
#[test]
fn walls_pass_with_precision_auto() {
    let dir = tempfile::tempdir().unwrap();
    let case = suite::cases()
        .into_iter()
        .find(|c| c.name == "walls_b16")
        .unwrap();
    std::fs::write(dir.path().join("walls.toml"), suite::file_text(&case)).unwrap();
    let d = dir.path().to_str().unwrap();
    let out = strata(&["stress", d, "--backend", "cpu", "--precision", "auto"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains("auto=f64"), "{stdout}");
    let rows = stdout.lines().filter(|l| l.starts_with("walls")).count();
    let passed = stdout
        .lines()
        .filter(|l| l.starts_with("walls") && l.contains(" pass "))
        .count();
    assert!(rows > 0 && passed == rows, "{stdout}");
    let out = strata(&["stress", d, "--backend", "cpu", "--precision", "f32"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(stdout.contains(" limit "), "{stdout}");
}
