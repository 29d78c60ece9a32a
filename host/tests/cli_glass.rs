//! Scenes with glass through the binary (docs/spec.md, "Transmission"): the two sphere
//! keys' errors, each naming the sphere; the layered backends render the tree (the same
//! bits whole, by devices, by tiles), and what cannot (Algorithm 2, the fused and mega
//! pipelines, forward accumulation, work lists, the peers) refuses it, naming what works,
//! and writes nothing; the recursive reference renders the scenes of scenes/glass/, the
//! same bits every time; `strata info` says whether a scene has glass.

mod common;

use std::path::Path;
use std::process::Output;

use common::cli::{ok, p, stderr, strata};

const GLASS_SCENES: [&str; 3] = ["glass", "bubble", "diamond"];

/// A scene whose sphere[1] has the keys `keys` (one per line).
fn scene_with(dir: &Path, keys: &str) -> std::path::PathBuf {
    let text = format!(
        "[image]\nwidth = 8\nheight = 6\n\n[camera]\nposition = [0.0, 0.0, -5.0]\n\
         look_at = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nfov_y_deg = 40.0\n\n[render]\n\
         max_bounces = 2\n\n[[light]]\nposition = [2.0, 4.0, -4.0]\ncolor = [1.0, 1.0, 1.0]\n\n\
         [[sphere]]\ncenter = [0.0, -101.0, 0.0]\nradius = 100.0\ncolor = [0.5, 0.5, 0.5]\n\
         alpha = 0.0\n\n[[sphere]]\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n\
         color = [1.0, 1.0, 1.0]\n{keys}\n"
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Exit 1 with every one of `words` in the message, no panic, and no `out` written.
fn refused(o: &Output, words: &[&str], out: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "no {w:?} in: {err}");
    }
    assert!(!out.exists(), "{} was written", out.display());
}

#[test]
fn each_bad_key_is_an_error_naming_the_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let cases: [(&str, &str); 8] = [
        (
            "alpha = 0.0\ntransmission = 1.5",
            "s.toml: sphere[1].transmission = 1.5: must be in [0, 1]",
        ),
        (
            "alpha = 0.0\ntransmission = -0.25",
            "s.toml: sphere[1].transmission = -0.25: must be in [0, 1]",
        ),
        (
            "alpha = 0.0\ntransmission = nan",
            "s.toml: sphere[1].transmission = NaN: must be finite",
        ),
        (
            "alpha = 0.0\ntransmission = 0.5\nior = 0.0",
            "s.toml: sphere[1].ior = 0: must be > 0",
        ),
        (
            "alpha = 0.0\ntransmission = 0.5\nior = -1.5",
            "s.toml: sphere[1].ior = -1.5: must be > 0",
        ),
        (
            "alpha = 0.0\ntransmission = 0.5\nior = inf",
            "s.toml: sphere[1].ior = inf: must be finite",
        ),
        (
            "alpha = 0.0\nior = nan",
            "s.toml: sphere[1].ior = NaN: must be finite",
        ),
        (
            "alpha = 0.5\ntransmission = 0.75",
            "s.toml: sphere[1].transmission = 0.75: alpha + transmission must be <= 1, \
             and alpha = 0.5 makes it 1.25",
        ),
    ];
    for (keys, message) in cases {
        let scene = scene_with(dir.path(), keys);
        let o = strata(&[
            "render",
            p(&scene),
            "--algorithm",
            "recursive",
            "-o",
            p(&out),
        ]);
        refused(&o, &[message], &out);
        let o = strata(&["info", p(&scene)]);
        refused(&o, &[message], &out);
    }
    // At the limit: alpha + transmission = 1 and a tiny ior are scenes.
    for keys in [
        "alpha = 0.25\ntransmission = 0.75",
        "alpha = 0.0\ntransmission = 1.0\nior = 1e-3",
    ] {
        let scene = scene_with(dir.path(), keys);
        ok(&strata(&[
            "render",
            p(&scene),
            "--algorithm",
            "recursive",
            "-o",
            p(&out),
        ]));
        assert!(out.exists());
        std::fs::remove_file(&out).unwrap();
    }
}

/// Renders `args` (ending in `-o OUT`), and returns the image file's bytes.
fn rendered(args: &[&str], out: &Path) -> Vec<u8> {
    ok(&strata(args));
    let bytes = std::fs::read(out).unwrap();
    std::fs::remove_file(out).unwrap();
    bytes
}

#[test]
fn the_layered_backends_render_glass_and_what_cannot_refuses_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.pfm");
    let o_ = p(&out);
    let scene = "scenes/glass/bubble.toml";
    let what = "scenes/glass/bubble.toml: sphere[1] has transmission";
    // The tree on the CPU: the same bits by default, by --devices and by tiles (the
    // tree's bands are per pixel), and --pipeline auto says it took split.
    let o = strata(&["render", scene, "--backend", "cpu", "-o", o_]);
    ok(&o);
    assert!(
        stderr(&o).contains("--pipeline auto: split (a scene with glass"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("the tree traced"), "{}", stderr(&o));
    let whole = std::fs::read(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    let devices = rendered(
        &[
            "render",
            scene,
            "--backend",
            "cpu",
            "--devices",
            "all",
            "-o",
            o_,
        ],
        &out,
    );
    assert!(devices == whole, "--devices all differs from one render");
    for t in ["0/2", "1/2"] {
        let tile = dir.path().join(format!("t{}.pfm", &t[..1]));
        ok(&strata(&[
            "render",
            scene,
            "--backend",
            "cpu",
            "--tile",
            t,
            "-o",
            p(&tile),
        ]));
    }
    let joined = dir.path().join("joined.pfm");
    ok(&strata(&[
        "assemble",
        p(&dir.path().join("t0.pfm")),
        p(&dir.path().join("t1.pfm")),
        "-o",
        p(&joined),
    ]));
    assert!(
        std::fs::read(&joined).unwrap() == whole,
        "assembled tiles differ"
    );
    // What does not trace the tree is refused, naming what does.
    let launch = ["does not trace the tree", "--pipeline split"];
    for (args, named) in [
        (vec!["--pipeline", "fused"], "--pipeline fused"),
        (vec!["--pipeline", "mega"], "--pipeline mega"),
        (vec!["--accumulate", "forward"], "--accumulate forward"),
        (vec!["--compact", "on"], "--compact on"),
    ] {
        let mut all = vec!["render", scene, "--backend", "cpu"];
        all.extend(args);
        all.extend(["-o", o_]);
        refused(&strata(&all), &[what, named, launch[0], launch[1]], &out);
    }
    let o = strata(&["render", scene, "--algorithm", "naive", "-o", o_]);
    refused(
        &o,
        &[
            what,
            "--algorithm naive: Algorithm 2 follows one ray per pixel",
            "--algorithm layered (the default) or recursive",
        ],
        &out,
    );
    let json = dir.path().join("b.json");
    let o = strata(&[
        "bench",
        scene,
        "--backend",
        "cpu",
        "--pipeline",
        "fused",
        "--json",
        p(&json),
    ]);
    refused(
        &o,
        &[what, "--pipeline fused does not trace the tree"],
        &json,
    );
    let o = strata(&["bench", scene, "--algorithm", "naive", "--json", p(&json)]);
    refused(&o, &["--algorithm naive: Algorithm 2"], &json);
    let o = strata(&[
        "bench",
        scene,
        "--algorithm",
        "recursive",
        "--peer",
        "x=true",
        "--json",
        p(&json),
    ]);
    refused(&o, &[what, "strata bench --peer times the peers"], &json);
    let txt = dir.path().join("s.txt");
    let o = strata(&["export", scene, "-o", p(&txt)]);
    refused(
        &o,
        &[what, "strata export writes the scene for the peers"],
        &txt,
    );
}

#[test]
fn the_recursive_reference_renders_glass_the_same_every_time() {
    let dir = tempfile::tempdir().unwrap();
    for name in GLASS_SCENES {
        let scene = format!("scenes/glass/{name}.toml");
        let [a, b] = ["a", "b"].map(|k| dir.path().join(format!("{name}_{k}.pfm")));
        for out in [&a, &b] {
            ok(&strata(&[
                "render",
                &scene,
                "--algorithm",
                "recursive",
                "-o",
                p(out),
            ]));
        }
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{name}"
        );
    }
    // bench times the reference on glass (its only row there).
    let json = dir.path().join("b.json");
    let o = strata(&[
        "bench",
        "scenes/glass/bubble.toml",
        "--algorithm",
        "recursive",
        "--renders",
        "1",
        "--warmup",
        "0",
        "--json",
        p(&json),
    ]);
    ok(&o);
    assert!(json.exists());
}

#[test]
fn info_says_whether_the_scene_has_glass() {
    let text = |scene: &str| String::from_utf8(strata(&["info", scene]).stdout).unwrap();
    let glass = text("scenes/glass/bubble.toml");
    assert!(
        glass.contains(
            "glass               yes: 2 spheres with transmission > 0 (the first sphere[1]), \
             ior 0.6666666666666666 ..= 1.5"
        ),
        "{glass}"
    );
    assert!(
        glass.contains("traced by the layered backends a depth at a time"),
        "{glass}"
    );
    // The plan: the tree's widest depth and its branch cut, and the bound of both cuts.
    assert!(
        glass.contains("plan tree           yes: at most 2^d rays a pixel at depth d (256 at the deepest of 9 depths); branches of path weight <= "),
        "{glass}"
    );
    assert!(glass.contains("(the tree's cut branches "), "{glass}");
    let opaque = text("scenes/single.toml");
    assert!(
        opaque.contains("glass               no (no sphere with transmission > 0)"),
        "{opaque}"
    );
    assert!(!opaque.contains("plan tree"), "{opaque}");
}

#[cfg(feature = "view")]
#[test]
fn the_viewer_renders_glass() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    ok(&strata(&[
        "view",
        "scenes/glass/glass.toml",
        "--backend",
        "cpu",
        "--frames",
        "1",
        "--record",
        p(&rec),
    ]));
    assert!(rec.join("frame_0000.png").exists());
}
