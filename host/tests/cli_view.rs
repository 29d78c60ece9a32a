//! `strata view` without a window: the headless loop (`--frames N --record DIR`) renders
//! frame 0 bit for bit as `strata render` does and orbits after it; `--no-write` times the
//! loop and writes nothing; no display, a bad size or a missing mode is refused with a
//! message naming the cause, never a panic. The window itself is driven under Xvfb by
//! ci/view.sh.
#![cfg(feature = "view")]

use std::process::Command;

mod common;
use common::cli::{ok, p, root, strata};

fn refused(o: &std::process::Output, cause: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(err.contains(cause), "expected {cause:?} in: {err}");
    assert!(!err.contains("panicked"), "panicked: {err}");
}

fn view_with_display(display: Option<&str>, wayland: Option<&str>) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_strata"));
    c.args(["view", "scenes/mirrors.toml", "--backend", "cpu"])
        .current_dir(root())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY");
    if let Some(d) = display {
        c.env("DISPLAY", d);
    }
    if let Some(w) = wayland {
        c.env("WAYLAND_DISPLAY", w);
    }
    c.output().unwrap()
}

#[test]
fn no_display_is_refused_by_name() {
    refused(
        &view_with_display(None, None),
        "neither DISPLAY nor WAYLAND_DISPLAY is set",
    );
    refused(
        &view_with_display(Some(""), Some("")),
        "neither DISPLAY nor WAYLAND_DISPLAY is set",
    );
    refused(
        &view_with_display(None, Some("wayland-0")),
        "DISPLAY is not",
    );
}

#[test]
fn a_display_that_cannot_be_opened_is_refused_by_name() {
    // A display number no X server listens on.
    refused(
        &view_with_display(Some(":7391"), None),
        "cannot open the display \":7391\"",
    );
}

#[test]
fn frames_need_a_mode_and_sizes_are_checked() {
    let o = strata(&["view", "scenes/mirrors.toml", "--frames", "2"]);
    refused(&o, "--record DIR");
    let o = strata(&[
        "view",
        "scenes/mirrors.toml",
        "--size",
        "0x5",
        "--frames",
        "2",
        "--no-write",
    ]);
    assert_eq!(o.status.code(), Some(2), "clap refuses it");
    assert!(String::from_utf8_lossy(&o.stderr).contains("positive whole number"));
}

#[test]
fn recorded_frames_start_at_the_scene_camera_and_orbit() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let o = strata(&[
        "view",
        "scenes/mirrors.toml",
        "--backend",
        "cpu",
        "--frames",
        "4",
        "--record",
        p(&rec),
    ]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("4 frames 160x120") && out.contains("fps"),
        "{out}"
    );
    let names: Vec<_> = (0..4)
        .map(|i| rec.join(format!("frame_{i:04}.png")))
        .collect();
    for n in &names {
        assert!(n.is_file(), "{} missing", n.display());
    }
    let still = dir.path().join("still.png");
    ok(&strata(&[
        "render",
        "scenes/mirrors.toml",
        "--backend",
        "cpu",
        "-o",
        p(&still),
    ]));
    // Frame 0 is the scene's camera: the same bytes as the still render.
    ok(&strata(&[
        "compare",
        p(&names[0]),
        p(&still),
        "--max-abs",
        "0",
    ]));
    // Half an orbit later the camera looks from the other side.
    let o = strata(&[
        "compare",
        p(&names[2]),
        p(&still),
        "--clamp",
        "--min-within",
        "0.9",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "frame 2 should differ: {}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn no_write_times_the_loop_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args([
            "view",
            root().join("scenes/mirrors.toml").to_str().unwrap(),
            "--backend",
            "cpu",
            "--frames",
            "3",
            "--no-write",
            "--size",
            "64x48",
            "--bounces",
            "2",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("3 frames 64x48, 2 bounces, rendered on") && out.contains("fps"),
        "{out}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
    );
}
