//! `strata render --tile I/N` and `strata assemble` end to end on the CPU backend: the
//! assembled tiles are the one-job render bit for bit, and every way a set of tiles can be
//! wrong (missing, duplicated, of another scene or settings, truncated, corrupted) is
//! refused with a message naming the tile, a non-zero exit and no output file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::cli::{ok, p, root, strata};

const SCENE: &str = "scenes/mirrors.toml";
/// scenes/mirrors.toml's height.
const HEIGHT: u32 = 120;

/// Exit 1, a `strata: error:` naming `cause`, no panic, `out` not created.
fn assert_fails(o: &Output, cause: &str, out: &Path) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    assert!(!out.exists(), "{} was left behind", out.display());
}

/// Renders tiles 0..n of `scene` into `dir` as t<i>.pfm; returns their paths.
fn render_tiles(scene: &str, n: u32, dir: &Path, extra: &[&str]) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let out = dir.join(format!("t{i}.pfm"));
            let tile = format!("{i}/{n}");
            let mut args = vec!["render", scene, "--backend", "cpu", "--tile", &tile];
            args.extend_from_slice(&["-o", p(&out)]);
            args.extend_from_slice(extra);
            ok(&strata(&args));
            out
        })
        .collect()
}

fn assemble(tiles: &[PathBuf], out: &Path) -> Output {
    let mut args = vec!["assemble"];
    args.extend(tiles.iter().map(|t| p(t)));
    args.extend_from_slice(&["-o", p(out)]);
    strata(&args)
}

/// The one-job render's PFM.
fn whole(dir: &Path) -> Vec<u8> {
    let out = dir.join("whole.pfm");
    ok(&strata(&[
        "render",
        SCENE,
        "--backend",
        "cpu",
        "-o",
        p(&out),
    ]));
    std::fs::read(out).unwrap()
}

#[test]
fn assembled_tiles_are_the_one_job_render_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let expect = whole(dir.path());
    for n in [1, 2, 3, 7, 64, HEIGHT] {
        let tiles_dir = dir.path().join(format!("n{n}"));
        std::fs::create_dir(&tiles_dir).unwrap();
        let tiles = render_tiles(SCENE, n, &tiles_dir, &[]);
        let out = tiles_dir.join("out.pfm");
        ok(&assemble(&tiles, &out));
        assert!(
            std::fs::read(&out).unwrap() == expect,
            "{n} tiles assembled differ from the one-job render"
        );
    }
}

#[test]
fn more_tiles_than_rows_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.pfm");
    let tile = format!("0/{}", HEIGHT + 1);
    let o = strata(&[
        "render",
        SCENE,
        "--backend",
        "cpu",
        "--tile",
        &tile,
        "-o",
        p(&out),
    ]);
    assert_fails(&o, "rows high; at most 120", &out);
}

#[test]
fn bad_tile_syntax_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.pfm");
    for bad in ["3/2", "0/0", "a/b", "1", "-1/2", "2/2"] {
        let o = strata(&["render", SCENE, &format!("--tile={bad}"), "-o", p(&out)]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "--tile {bad} accepted");
        assert!(err.contains("--tile"), "--tile {bad}: {err}");
        assert!(!err.contains("panicked"), "--tile {bad}: {err}");
        assert!(!out.exists());
    }
    // A tile is floats: a PNG tile is refused before any render.
    let png = dir.path().join("t.png");
    let o = strata(&["render", SCENE, "--tile", "0/2", "-o", p(&png)]);
    assert_fails(&o, "name a .pfm file", &png);
    // The floats are the tile itself; the CPU-only algorithms render no bands.
    let pfm = dir.path().join("f.pfm");
    let o = strata(&[
        "render",
        SCENE,
        "--tile",
        "0/2",
        "-o",
        p(&out),
        "--float-out",
        p(&pfm),
    ]);
    assert_fails(&o, "--float-out applies to `strata assemble`", &out);
    assert!(!pfm.exists());
    let o = strata(&[
        "render",
        SCENE,
        "--tile",
        "0/2",
        "-o",
        p(&out),
        "--algorithm",
        "naive",
    ]);
    assert_fails(&o, "--tile renders with --algorithm layered only", &out);
}

#[test]
fn a_missing_or_duplicated_tile_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let tiles = render_tiles(SCENE, 4, dir.path(), &[]);
    let out = dir.path().join("out.png");

    let o = assemble(
        &[tiles[0].clone(), tiles[1].clone(), tiles[3].clone()],
        &out,
    );
    assert_fails(&o, "tile 2 of 4 missing", &out);

    // The same tile under another name (its sidecar copied with it).
    let copy = dir.path().join("copy.pfm");
    std::fs::copy(&tiles[1], &copy).unwrap();
    std::fs::copy(
        dir.path().join("t1.pfm.json"),
        dir.path().join("copy.pfm.json"),
    )
    .unwrap();
    let mut twice = tiles.clone();
    twice.push(copy);
    let o = assemble(&twice, &out);
    assert_fails(&o, "tile 1/4 is given twice", &out);

    let o = assemble(&tiles[..3], &out);
    assert_fails(&o, "tile 3 of 4 missing", &out);
}

#[test]
fn a_tile_of_another_scene_or_settings_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let tiles = render_tiles(SCENE, 3, dir.path(), &[]);
    let out = dir.path().join("out.png");

    // Another scene: the same file with the background changed.
    let other_dir = dir.path().join("other");
    std::fs::create_dir(&other_dir).unwrap();
    let text = std::fs::read_to_string(root().join(SCENE))
        .unwrap()
        .replacen("background = [0.05,", "background = [0.07,", 1);
    let other_scene = other_dir.join("other.toml");
    std::fs::write(&other_scene, text).unwrap();
    let other = render_tiles(p(&other_scene), 3, &other_dir, &[]);
    let o = assemble(
        &[tiles[0].clone(), other[1].clone(), tiles[2].clone()],
        &out,
    );
    assert_fails(&o, "is of another scene than", &out);

    // The same scene with other settings.
    let bounces_dir = dir.path().join("bounces");
    std::fs::create_dir(&bounces_dir).unwrap();
    let other = render_tiles(SCENE, 3, &bounces_dir, &["--bounces", "2"]);
    let o = assemble(
        &[tiles[0].clone(), tiles[1].clone(), other[2].clone()],
        &out,
    );
    assert_fails(&o, "was rendered with other settings than", &out);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("Settings {"));

    // Another split of the same render.
    let split_dir = dir.path().join("split");
    std::fs::create_dir(&split_dir).unwrap();
    let other = render_tiles(SCENE, 2, &split_dir, &[]);
    let o = assemble(&[tiles[0].clone(), other[1].clone()], &out);
    assert_fails(&o, "is one of 2 tiles", &out);
}

#[test]
fn a_truncated_corrupted_or_bare_tile_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let tiles = render_tiles(SCENE, 3, dir.path(), &[]);
    let out = dir.path().join("out.png");
    let good = std::fs::read(&tiles[1]).unwrap();

    std::fs::write(&tiles[1], &good[..good.len() - 7]).unwrap();
    let o = assemble(&tiles, &out);
    assert_fails(&o, "truncated", &out);
    assert!(String::from_utf8_lossy(&o.stderr).contains("t1.pfm"));

    let mut flipped = good.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x40;
    std::fs::write(&tiles[1], &flipped).unwrap();
    let o = assemble(&tiles, &out);
    assert_fails(&o, "corrupted", &out);

    std::fs::write(&tiles[1], &good).unwrap();
    std::fs::remove_file(dir.path().join("t2.pfm.json")).unwrap();
    let o = assemble(&tiles, &out);
    assert_fails(&o, "cannot read its sidecar", &out);
}

/// docs/jobs.md's shell loop, as written there, with the strata under test first on PATH.
#[test]
fn the_documented_shell_loop_renders_the_one_job_image() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join(SCENE), dir.path().join("scene.toml")).unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_strata")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let script = "set -e\n\
        for i in $(seq 0 7); do strata render scene.toml --backend cpu --tile $i/8 -o t$i.pfm; done\n\
        strata assemble t*.pfm -o out.png --float-out out.pfm\n";
    let o = Command::new("sh")
        .arg("-c")
        .arg(script)
        .env("PATH", path)
        .current_dir(dir.path())
        .output()
        .unwrap();
    ok(&o);
    let expect = whole(dir.path());
    assert!(std::fs::read(dir.path().join("out.pfm")).unwrap() == expect);
    assert!(dir.path().join("out.png").exists());
}

/// Tiles whose bounce cut-off traced other layers (`--tolerance`) do not join.
#[test]
fn tiles_cut_differently_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    let deep = ["--bounces", "100"];
    let cut = render_tiles(SCENE, 2, dir.path(), &deep);
    let exact_dir = dir.path().join("exact");
    std::fs::create_dir(&exact_dir).unwrap();
    let exact = render_tiles(
        SCENE,
        2,
        &exact_dir,
        &["--bounces", "100", "--tolerance", "0"],
    );
    ok(&assemble(&cut, &out));
    std::fs::remove_file(&out).unwrap();
    let o = assemble(&[cut[0].clone(), exact[1].clone()], &out);
    assert_fails(&o, "was rendered with other settings than", &out);
}
