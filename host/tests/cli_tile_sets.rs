//! `strata render --tile A..B/N` and `--tile I,J,K/N`: one process renders many tiles, each
//! named by -o's `%d`/`%0Nd` and written with its sidecar as a one-tile run writes it; the
//! sidecar's scene hash keeps tiles of another scene or option set out of `assemble`.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::cli::{ok, p, root, strata};

const SCENE: &str = "scenes/mirrors.toml";

/// Exit 1, a `strata: error:` naming `cause`, no panic.
fn assert_fails(o: &Output, cause: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    err
}

fn render(scene: &str, tile: &str, out: &Path, extra: &[&str]) -> Output {
    let args = [
        "render",
        scene,
        "--backend",
        "cpu",
        "--tile",
        tile,
        "-o",
        p(out),
    ];
    strata(&[&args[..], extra].concat())
}

fn assemble(tiles: &[PathBuf], out: &Path) -> Output {
    let mut args = vec!["assemble"];
    args.extend(tiles.iter().map(|t| p(t)));
    args.extend_from_slice(&["-o", p(out)]);
    strata(&args)
}

fn whole(scene: &str, dir: &Path) -> Vec<u8> {
    let out = dir.join("whole.pfm");
    ok(&strata(&[
        "render",
        scene,
        "--backend",
        "cpu",
        "-o",
        p(&out),
    ]));
    std::fs::read(out).unwrap()
}

/// Files (not directories) in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn ranges_and_lists_render_many_tiles_that_assemble_to_the_one_job_image() {
    let dir = tempfile::tempdir().unwrap();
    let expect = whole(SCENE, dir.path());
    let tiles = dir.path().join("tiles");
    std::fs::create_dir(&tiles).unwrap();
    let pattern = tiles.join("t%04d.pfm");
    // A range, a list, one index through the pattern, one index named as it is.
    let log = ok(&render(SCENE, "0..3/8", &pattern, &[]));
    assert!(log.contains("tiles 0..3/8 in one session"), "{log}");
    ok(&render(SCENE, "6,4/8", &pattern, &[]));
    ok(&render(SCENE, "5/8", &pattern, &[]));
    ok(&render(SCENE, "7/8", &tiles.join("t0007.pfm"), &[]));
    let mut expect_names = Vec::new();
    for i in 0..8 {
        expect_names.push(format!("t{i:04}.pfm"));
        expect_names.push(format!("t{i:04}.pfm.json"));
    }
    expect_names.sort();
    assert_eq!(listing(&tiles), expect_names);

    let files: Vec<PathBuf> = (0..8).map(|i| tiles.join(format!("t{i:04}.pfm"))).collect();
    let out = dir.path().join("out.pfm");
    ok(&assemble(&files, &out));
    assert!(std::fs::read(&out).unwrap() == expect, "assembled differs");

    // Every sidecar carries the same scene hash.
    let hashes: Vec<String> = files
        .iter()
        .map(|f| {
            let json = std::fs::read_to_string(format!("{}.json", f.display())).unwrap();
            let v: serde_json::Value = serde_json::from_str(&json).unwrap();
            v["scene_hash"].as_str().unwrap().to_string()
        })
        .collect();
    assert!(
        hashes[0].starts_with("crc32:") && hashes[0].len() == 14,
        "{hashes:?}"
    );
    assert!(hashes.iter().all(|h| *h == hashes[0]), "{hashes:?}");
}

#[test]
fn many_tiles_need_a_pattern_and_bad_sets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("t.pfm");
    let o = render(SCENE, "0..1/4", &plain, &[]);
    assert_fails(&o, "name their files with one %d or %0Nd in -o");
    let o = render(SCENE, "0,2/4", &dir.path().join("t%x.pfm"), &[]);
    assert_fails(&o, "name each tile's file with one %d or %0Nd");
    let pattern = dir.path().join("t%d.pfm");
    for (bad, why) in [
        ("3..1/8", "runs backwards"),
        ("1,1/4", "tile 1 is listed twice"),
        ("0..2,2/4", "tile 2 is listed twice"),
        ("0..8/8", "tile 8 is not in 0..8"),
        ("0,x/8", "\"x\" is not a count"),
    ] {
        let o = strata(&["render", SCENE, &format!("--tile={bad}"), "-o", p(&pattern)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "--tile {bad} accepted");
        assert!(
            err.contains("--tile") && err.contains(why),
            "--tile {bad}: {err}"
        );
        assert!(!err.contains("panicked"), "--tile {bad}: {err}");
    }
    // A PNG name among the tiles is refused before any tile is rendered.
    let o = render(SCENE, "0..1/4", &dir.path().join("t%d.png"), &[]);
    assert_fails(&o, "name a .pfm file");
    // With --frames, -o's %d is the frame's: one tile a run.
    let o = render(SCENE, "0..1/4", &pattern, &["--frames", "0..0"]);
    assert_fails(&o, "give one tile");
    assert!(listing(dir.path()).is_empty(), "{:?}", listing(dir.path()));
}

/// The scene hash is of the scene as loaded: a comment does not split a render, a changed
/// value of the same file size does, and the refusal names both tiles.
#[test]
fn the_scene_hash_refuses_tiles_of_another_scene() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join(SCENE)).unwrap();
    let expect = whole(SCENE, dir.path());
    let base = dir.path().join("base_%d.pfm");
    ok(&render(SCENE, "0..2/3", &base, &[]));
    let base: Vec<PathBuf> = (0..3)
        .map(|i| dir.path().join(format!("base_{i}.pfm")))
        .collect();

    let commented = dir.path().join("commented.toml");
    std::fs::write(&commented, format!("# the same scene\n{text}")).unwrap();
    let c = dir.path().join("c_%d.pfm");
    ok(&render(p(&commented), "1/3", &c, &[]));
    let out = dir.path().join("out.pfm");
    let mixed = [base[0].clone(), dir.path().join("c_1.pfm"), base[2].clone()];
    ok(&assemble(&mixed, &out));
    assert!(std::fs::read(&out).unwrap() == expect);
    std::fs::remove_file(&out).unwrap();

    // One digit of the background changed: the same bytes long, another scene.
    let changed = text.replacen("background = [0.05,", "background = [0.06,", 1);
    assert!(changed != text && changed.len() == text.len());
    let other = dir.path().join("other.toml");
    std::fs::write(&other, &changed).unwrap();
    let o = dir.path().join("o_%d.pfm");
    ok(&render(p(&other), "1/3", &o, &[]));
    let mixed = [base[0].clone(), dir.path().join("o_1.pfm"), base[2].clone()];
    let err = assert_fails(&assemble(&mixed, &out), "is of another scene than");
    assert!(
        err.contains("o_1.pfm") && err.contains("base_0.pfm"),
        "the message names both tiles: {err}"
    );
    assert!(!out.exists());
}
