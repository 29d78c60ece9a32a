//! `--accumulate` and `--pipeline mega` on the command line: mega with the stack is
//! refused naming both; `auto` says what it chose and why; `bench` names the accumulation
//! in its rows.

mod common;

use common::cli::{stderr, strata_env as strata};

use std::path::Path;

/// The deep mirror room of scenes/extra at `size` pixels square, written into `dir`.
pub fn deep_scene(dir: &Path, size: u32) -> String {
    let text = include_str!("../../scenes/extra/deep_256_b1000.toml")
        .replace("width = 256", &format!("width = {size}"))
        .replace("height = 256", &format!("height = {size}"));
    let path = dir.join("deep.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn mega_with_stack_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let args = [
        "render",
        "scenes/single.toml",
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--pipeline",
        "mega",
        "--accumulate",
        "stack",
    ];
    let o = strata(&args, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("strata: error: --pipeline mega cannot use --accumulate stack"),
        "{err}"
    );
    assert!(!out.exists(), "no image is written");
}

#[test]
fn auto_says_what_it_chose() {
    let dir = tempfile::tempdir().unwrap();
    let scene = deep_scene(dir.path(), 32);
    let out = dir.path().join("x.png");
    let args = [
        "render",
        &scene,
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--accumulate",
        "auto",
        "--tolerance",
        "0",
    ];
    // Unbounded memory: the 1001-layer stack of 32x32 pixels fits whole.
    let o = strata(&args, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--accumulate auto: stack (the stack of 1001 layers fits)"));
    // 4 MB: the stack (16 MB) would split the image into tiles; forward fits whole.
    let o = strata(&args, &[("STRATA_CPU_MEMORY_LIMIT", "4000000")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("--accumulate auto: forward (the stack of 1001 layers would split"),
        "{err}"
    );
}

#[test]
fn bench_rows_name_the_accumulation() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let args = [
        "bench",
        "scenes/single.toml",
        "--backend",
        "cpu",
        "--pipeline",
        "split",
        "--pipeline",
        "mega",
        "--accumulate",
        "stack",
        "--accumulate",
        "forward",
        "--renders",
        "1",
        "--reference-renders",
        "1",
        "--json",
        json.to_str().unwrap(),
    ];
    let o = strata(&args, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&json).unwrap();
    for name in [
        "\"cpu/split/f32/b1\"",
        "\"cpu/split/forward/f32/b1\"",
        "\"cpu/mega/forward/f32/b1\"",
    ] {
        assert!(text.contains(name), "{name} missing from {text}");
    }
    assert!(!text.contains("cpu/mega/f32"), "mega is never a stack row");
}

/// `render --tile` records the accumulation: a forward tile assembles with forward tiles
/// into the one-job forward image, bit for bit, and is refused beside a stack tile.
#[test]
fn tiles_record_the_accumulation() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let tile = |i: &str, out: &str, acc: &str| {
        let args = [
            "render",
            "scenes/mirrors.toml",
            "--backend",
            "cpu",
            "--accumulate",
            acc,
            "--tile",
            i,
            "-o",
            out,
        ];
        let o = strata(&args, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    tile("0/2", &p("f0.pfm"), "forward");
    tile("1/2", &p("f1.pfm"), "forward");
    tile("1/2", &p("s1.pfm"), "stack");
    let whole = p("whole.pfm");
    let args = [
        "render",
        "scenes/mirrors.toml",
        "--backend",
        "cpu",
        "--accumulate",
        "forward",
        "-o",
        &whole,
    ];
    assert!(strata(&args, &[]).status.success());
    let joined = p("joined.pfm");
    let o = strata(
        &["assemble", &p("f0.pfm"), &p("f1.pfm"), "-o", &joined],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&joined).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    let mixed = p("mixed.pfm");
    let o = strata(&["assemble", &p("f0.pfm"), &p("s1.pfm"), "-o", &mixed], &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not tiles of one render"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn compact_with_forward_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    for extra in [["--accumulate", "forward"], ["--pipeline", "mega"]] {
        let mut args = vec![
            "render",
            "scenes/single.toml",
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--compact",
            "on",
        ];
        args.extend(extra);
        let o = strata(&args, &[]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("--compact on applies to --accumulate stack only"),
            "{}",
            stderr(&o)
        );
        assert!(!out.exists());
    }
}
