//! The output guard through the real binary (host/src/outputs.rs): no command writes over
//! one of its inputs (directly, through a symbolic link or a hard link), every output path
//! is checked before the work, a tile and its sidecar are written together or not at all,
//! a second writer of the same outputs is refused, and stale temporaries are swept.
//! Interruption by signals: tests/cli_signals.rs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::cli::{p, root, strata};

/// Exit 1, a `strata: error:` naming every one of `causes`, no panic.
fn assert_refused(o: &Output, causes: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(err.contains("strata: error:"), "{err}");
    for cause in causes {
        assert!(err.contains(cause), "expected {cause:?} in: {err}");
    }
    assert!(!err.contains("panicked"), "panicked: {err}");
}

/// The names in `dir` that strata's temporaries and locks would have.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with(".strata-") || n.ends_with(".strata-lock"))
        .collect()
}

/// scenes/single.toml copied to `dir/name`; returns its path and bytes.
fn scene_at(dir: &Path, name: &str) -> (PathBuf, Vec<u8>) {
    let bytes = std::fs::read(root().join("scenes/single.toml")).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, &bytes).unwrap();
    (path, bytes)
}

#[test]
fn export_refuses_its_own_scene() {
    let dir = tempfile::tempdir().unwrap();
    let (s, bytes) = scene_at(dir.path(), "s.toml");
    let o = strata(&["export", p(&s), "-o", p(&s)]);
    assert_refused(&o, &[&format!("is the input {}", s.display())]);
    assert_eq!(std::fs::read(&s).unwrap(), bytes);
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn bench_json_refuses_its_scene_directly_and_through_links() {
    let dir = tempfile::tempdir().unwrap();
    let (s, bytes) = scene_at(dir.path(), "s.toml");
    let link = dir.path().join("l.json");
    std::os::unix::fs::symlink(&s, &link).unwrap();
    let hard = dir.path().join("h.json");
    std::fs::hard_link(&s, &hard).unwrap();
    for out in [&s, &link, &hard] {
        let o = strata(&[
            "bench",
            p(&s),
            "--backend",
            "cpu",
            "--renders",
            "2",
            "--json",
            p(out),
        ]);
        assert_refused(&o, &[p(out), &format!("is the input {}", s.display())]);
        // Refused before any row was measured.
        assert!(
            o.stdout.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stdout)
        );
        assert_eq!(std::fs::read(&s).unwrap(), bytes);
    }
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn bench_report_refuses_a_page_that_is_its_scene() {
    let dir = tempfile::tempdir().unwrap();
    // A scene named like the report's page, in the report's folder.
    let (s, bytes) = scene_at(dir.path(), "benchmarks.md");
    let o = strata(&[
        "bench",
        p(&s),
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--report",
        p(dir.path()),
    ]);
    assert_refused(&o, &["is the input"]);
    assert!(o.stdout.is_empty());
    assert_eq!(std::fs::read(&s).unwrap(), bytes);
}

#[test]
fn bench_and_stress_check_the_json_path_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nodir/x.json");
    let o = strata(&[
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--renders",
        "1",
        "--json",
        p(&missing),
    ]);
    assert_refused(&o, &["nodir", "cannot write into directory"]);
    assert!(o.stdout.is_empty(), "bench ran before failing");
    let o = strata(&[
        "stress",
        "--backend",
        "cpu",
        "--only",
        "walls_b64",
        "--json",
        p(&missing),
    ]);
    assert_refused(&o, &["nodir", "cannot write into directory"]);
    assert!(o.stdout.is_empty(), "stress ran before failing");
}

#[test]
fn stress_json_refuses_a_scene_of_its_suite() {
    let dir = tempfile::tempdir().unwrap();
    let gen = strata(&["stress", "--generate", p(dir.path())]);
    assert!(gen.status.success());
    let scene = dir.path().join("walls_b64.toml");
    let bytes = std::fs::read(&scene).unwrap();
    let o = strata(&[
        "stress",
        p(dir.path()),
        "--backend",
        "cpu",
        "--only",
        "walls_b64",
        "--json",
        p(&scene),
    ]);
    assert_refused(&o, &["is the input"]);
    assert_eq!(std::fs::read(&scene).unwrap(), bytes);
}

#[test]
fn stress_runs_its_built_in_suite_from_any_directory() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("rows.json");
    let o = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args([
            "stress",
            "--backend",
            "cpu",
            "--only",
            "walls_b16",
            "--precision",
            "f64",
            "--intersect",
            "robust",
            "--json",
            "rows.json",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("walls_b16"), "{stdout}");
    let rows: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert!(!rows.as_array().unwrap().is_empty());
}

#[test]
fn tile_sidecar_that_is_the_scene_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (s, bytes) = scene_at(dir.path(), "x.pfm.json");
    let tile = dir.path().join("x.pfm");
    let o = strata(&[
        "render",
        p(&s),
        "--backend",
        "cpu",
        "--tile",
        "0/2",
        "-o",
        p(&tile),
    ]);
    assert_refused(&o, &["is the input"]);
    assert_eq!(std::fs::read(&s).unwrap(), bytes);
    assert!(!tile.exists(), "the tile was written without its sidecar");
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn a_tile_is_not_written_when_its_sidecar_cannot_be() {
    let dir = tempfile::tempdir().unwrap();
    let tile = dir.path().join("t0.pfm");
    // The sidecar's name is taken by a directory: the second file of the pair fails.
    std::fs::create_dir(dir.path().join("t0.pfm.json")).unwrap();
    let args = [
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--tile",
        "0/2",
        "-o",
        p(&tile),
    ];
    let o = strata(&args);
    assert_refused(&o, &["t0.pfm.json", "is a directory"]);
    assert!(!tile.exists(), "a tile without its sidecar was left");
    assert!(leftovers(dir.path()).is_empty());

    // A tile that was there before stays as it was.
    std::fs::write(&tile, b"the old tile").unwrap();
    let o = strata(&args);
    assert_refused(&o, &["is a directory"]);
    assert_eq!(std::fs::read(&tile).unwrap(), b"the old tile");
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn assemble_refuses_to_write_over_a_tile() {
    let dir = tempfile::tempdir().unwrap();
    let tiles: Vec<PathBuf> = (0..2)
        .map(|i| {
            let t = dir.path().join(format!("t{i}.pfm"));
            let tile = format!("{i}/2");
            let o = strata(&[
                "render",
                "scenes/single.toml",
                "--backend",
                "cpu",
                "--tile",
                &tile,
                "-o",
                p(&t),
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            t
        })
        .collect();
    let bytes = std::fs::read(&tiles[1]).unwrap();
    let out = dir.path().join("out.png");
    let o = strata(&[
        "assemble",
        p(&tiles[0]),
        p(&tiles[1]),
        "-o",
        p(&out),
        "--float-out",
        p(&tiles[1]),
    ]);
    assert_refused(&o, &["is the input"]);
    assert_eq!(std::fs::read(&tiles[1]).unwrap(), bytes);
    assert!(!out.exists());
}

#[test]
fn frames_check_every_frame_before_the_first() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("scenes/single.toml")).unwrap();
    let keys = "\n[[camera.key]]\nframe = 0\nposition = [0.0, 0.0, -5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[camera.key]]\nframe = 1\nposition = [1.0, 0.0, -5.0]\nlook_at = [0.0, 0.0, 0.0]\n";
    // The scene is named like frame 1's output.
    let scene = dir.path().join("s1.png");
    std::fs::write(&scene, format!("{text}{keys}")).unwrap();
    let bytes = std::fs::read(&scene).unwrap();
    let pattern = dir.path().join("s%d.png");
    let o = strata(&[
        "render",
        p(&scene),
        "--backend",
        "cpu",
        "--frames",
        "0..1",
        "-o",
        p(&pattern),
    ]);
    assert_refused(&o, &["s1.png", "is the input"]);
    assert!(!dir.path().join("s0.png").exists(), "frame 0 was written");
    assert_eq!(std::fs::read(&scene).unwrap(), bytes);
}

#[test]
fn scene_refuses_a_name_that_is_not_toml() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.png");
    let o = strata(&["scene", "balls", "--size", "1", "-o", p(&out)]);
    assert_refused(&o, &["b.png", "name a .toml file"]);
    assert!(!out.exists());
    let out = dir.path().join("r.toml");
    let o = strata(&["scene", "random", "--spheres", "1", "-o", p(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains(": 1 sphere, "), "{err}");
    let help = strata(&["scene", "balls", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("The scene file to write"), "{help}");
}

/// A writer killed by SIGKILL leaves its output lock; the lock dies with the process, so
/// the next writer takes the file over (and removes it when done). A live writer's lock
/// refuses a second one: tests/cli_signals.rs, with a real render holding it (a lock held
/// by this test process would leak, for a moment, into every child another test spawns).
#[test]
fn a_dead_writers_lock_does_not_block() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("s.png");
    let pfm = dir.path().join("s.pfm");
    std::fs::write(dir.path().join(".s.pfm.strata-lock"), b"").unwrap();
    let o = strata(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "-o",
        p(&png),
        "--float-out",
        p(&pfm),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(png.exists() && pfm.exists());
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn stale_temporaries_are_swept_and_live_ones_kept() {
    let dir = tempfile::tempdir().unwrap();
    let hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    let stale = dir.path().join(".strata-AbC123.tmp");
    std::fs::File::create(&stale)
        .unwrap()
        .set_modified(hour_ago)
        .unwrap();
    // One a live writer holds (locked), and a file of another tool.
    let live = dir.path().join(".strata-LiVe12.tmp");
    let held = std::fs::File::create(&live).unwrap();
    held.set_modified(hour_ago).unwrap();
    held.try_lock().unwrap();
    let other = dir.path().join(".strata-notes.txt");
    std::fs::write(&other, b"not ours").unwrap();
    let out = dir.path().join("out.png");
    let o = strata(&[
        "render",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "-o",
        p(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!stale.exists(), "the stale temporary was not removed");
    assert!(
        live.exists(),
        "a temporary its writer still holds was removed"
    );
    assert!(other.exists());
}
