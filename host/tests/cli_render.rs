//! `strata render` end to end: the files it writes, and how it fails on bad input
//! (a message naming the cause, exit code 1, no panic, no output file left behind).

use std::path::Path;
use std::process::{Command, Output};

fn strata(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap()
}

/// `strata render SCENE -o OUT EXTRA...`
fn render(scene: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", scene, "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    strata(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Fails like a user would want: exit 1, one `strata: error:` line naming `cause`,
/// no panic, and `out` not created.
fn assert_fails(o: &Output, cause: &str, out: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert!(!out.exists(), "{} was left behind", out.display());
}

#[test]
fn renders_png_and_pfm_that_agree_with_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (png, pfm, refpfm) = (
        dir.path().join("a.png"),
        dir.path().join("a.pfm"),
        dir.path().join("r.pfm"),
    );
    let o = render(
        "scenes/single.toml",
        &png,
        &["--float-out", pfm.to_str().unwrap(), "--backend", "cpu"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let r = render(
        "scenes/single.toml",
        &dir.path().join("r.png"),
        &[
            "--float-out",
            refpfm.to_str().unwrap(),
            "--algorithm",
            "recursive",
        ],
    );
    assert!(r.status.success(), "{}", stderr(&r));
    let a = strata::image_io::read(&pfm).unwrap();
    let b = strata::image_io::read(&refpfm).unwrap();
    let cmp = strata::metrics::Comparison::new(&a, &b).unwrap();
    assert!(cmp.within_1 >= 0.999, "{cmp}");
    let png = strata::image_io::read(&png).unwrap();
    assert_eq!((png.width, png.height), (a.width, a.height));
}

#[test]
fn missing_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = render("scenes/does-not-exist.toml", &out, &[]);
    assert_fails(&o, "scenes/does-not-exist.toml", &out);
}

#[test]
fn invalid_scene_names_key_and_rule() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/single.toml"
    ))
    .unwrap();
    let bad = text.replacen("radius = ", "radius = -", 1);
    assert_ne!(bad, text);
    std::fs::write(&scene, bad).unwrap();
    let out = dir.path().join("x.png");
    let o = render(scene.to_str().unwrap(), &out, &[]);
    assert_fails(&o, "sphere[0].radius", &out);
}

#[test]
fn bounces_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = render("scenes/single.toml", &out, &["--bounces", "1025"]);
    assert_fails(&o, "--bounces 1025: must be in 0..=1024", &out);
}

#[test]
fn cpu_only_algorithm_refuses_a_gpu_backend() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = render(
        "scenes/single.toml",
        &out,
        &["--algorithm", "recursive", "--backend", "cuda"],
    );
    assert_fails(&o, "runs on the CPU only", &out);
}

#[test]
fn unwritable_output_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no-such-dir").join("x.png");
    let o = render("scenes/single.toml", &out, &["--backend", "cpu"]);
    assert_fails(&o, "no-such-dir", &out);
}

#[test]
fn failed_render_keeps_the_previous_good_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    std::fs::write(&out, b"previous good file").unwrap();
    let o = render("scenes/single.toml", &out, &["--bounces", "5000"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous good file");
}
