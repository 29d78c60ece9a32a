//! Options that would not apply are refused alike by `render` and `bench`, in the
//! command-line spellings; `check`'s lines suggest no option it lacks, and it has a fused
//! row per wgpu layout; a run without XDG_RUNTIME_DIR prints no Mesa noise.

mod common;

use common::cli::strata;

use std::process::{Command, Output};

#[track_caller]
fn assert_refused(o: &Output, expected: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains(&format!("strata: error: {expected}")),
        "stderr: {err}"
    );
}

const SCENE: &str = "scenes/single.toml";

#[test]
fn layout_with_the_cpu_backend_is_refused_by_render_and_bench() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    let expected = "--layout hybrid applies to the GPU backends (cuda, wgpu): it stages \
                    spheres through workgroup memory; the cpu backend has the naive layout (its \
                    one sphere loop), bvh and auto";
    let o = strata(&[
        "render",
        SCENE,
        "-o",
        out,
        "--backend",
        "cpu",
        "--layout",
        "hybrid",
    ]);
    assert_refused(&o, expected);
    assert!(!std::path::Path::new(out).exists());
    let o = strata(&[
        "bench",
        SCENE,
        "--backend",
        "cpu",
        "--layout",
        "hybrid",
        "--renders",
        "1",
    ]);
    assert_refused(&o, expected);
}

#[test]
fn gpu_backend_with_a_cpu_only_algorithm_is_refused_by_render_and_bench() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let expected = "--algorithm recursive runs on the CPU only; --backend wgpu applies to \
                    --algorithm layered";
    let o = strata(&[
        "render",
        SCENE,
        "-o",
        out.to_str().unwrap(),
        "--algorithm",
        "recursive",
        "--backend",
        "wgpu",
    ]);
    assert_refused(&o, expected);
    let o = strata(&[
        "bench",
        SCENE,
        "--algorithm",
        "recursive",
        "--backend",
        "wgpu",
        "--renders",
        "1",
    ]);
    assert_refused(&o, expected);
    // A layout means nothing to the CPU-only algorithms either.
    let o = strata(&[
        "bench",
        SCENE,
        "--algorithm",
        "naive",
        "--layout",
        "incremental",
    ]);
    assert_refused(
        &o,
        "--layout incremental applies to --algorithm layered, not to --algorithm naive",
    );
}

/// The success line names the algorithm as the command line spells it.
#[test]
fn messages_use_command_line_spellings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = strata(&[
        "render",
        SCENE,
        "-o",
        out.to_str().unwrap(),
        "--algorithm",
        "recursive",
        "--backend",
        "cpu",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains(" recursive on cpu"), "{err}");
    assert!(!err.contains("Recursive"), "{err}");
}

/// `check` has no --backend, so its lines (a backend skipped, say) must not suggest one.
#[test]
fn check_suggests_no_option_it_lacks() {
    let o = strata(&["check", SCENE]);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{text}");
    assert!(!text.contains("--backend"), "{text}");
    assert!(!text.contains("Cuda") && !text.contains("Wgpu"), "{text}");
}

/// `check` judges wgpu's fused pipeline in every layout against that layout's split image
/// and the reference (wgpu must open: lavapipe where there is no GPU).
#[test]
fn check_has_a_fused_row_per_wgpu_layout() {
    let o = strata(&["check", SCENE, "--require-wgpu"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (label, against) in [
        ("wgpu fused", "wgpu split"),
        ("wgpu incremental fused", "wgpu incremental split"),
        ("wgpu hybrid fused", "wgpu hybrid split"),
        ("wgpu bvh fused", "wgpu bvh split"),
    ] {
        for what in [against, "reference"] {
            let line = out
                .lines()
                .find(|l| l.trim_start().starts_with(&format!("{label} ")) && l.contains(what))
                .unwrap_or_else(|| panic!("no row {label} vs {what}: {out}"));
            assert!(line.contains("PASS"), "{line}");
        }
    }
}

/// Mesa's "XDG_RUNTIME_DIR is invalid or not set" (printed per wgpu adapter opened) does
/// not reach the user when the variable is unset or relative: `devices` opens every
/// adapter.
#[test]
fn no_xdg_runtime_dir_noise() {
    for value in [None, Some("relative/dir")] {
        let mut c = Command::new(env!("CARGO_BIN_EXE_strata"));
        c.arg("devices");
        match value {
            None => c.env_remove("XDG_RUNTIME_DIR"),
            Some(v) => c.env("XDG_RUNTIME_DIR", v),
        };
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(
            !err.contains("XDG_RUNTIME_DIR"),
            "XDG_RUNTIME_DIR={value:?}: {err}"
        );
    }
}

#[test]
fn compact_with_a_cpu_only_algorithm_is_refused_by_render_and_bench() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    let expected = "--compact on applies to --algorithm layered only";
    let o = strata(&[
        "render",
        SCENE,
        "-o",
        out,
        "--algorithm",
        "recursive",
        "--compact",
        "on",
    ]);
    assert_refused(&o, expected);
    assert!(!std::path::Path::new(out).exists());
    let o = strata(&[
        "bench",
        SCENE,
        "--algorithm",
        "naive",
        "--compact",
        "on",
        "--renders",
        "1",
    ]);
    assert_refused(&o, expected);
}

#[test]
fn compact_auto_in_bench_is_refused() {
    let o = strata(&["bench", SCENE, "--compact", "auto", "--renders", "1"]);
    assert_refused(&o, "--compact auto means nothing to bench: name off or on");
}

#[test]
fn precision_with_a_cpu_only_algorithm_or_auto_in_bench_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    let o = strata(&[
        "render",
        SCENE,
        "-o",
        out,
        "--algorithm",
        "recursive",
        "--precision",
        "f64",
    ]);
    assert_refused(&o, "--precision f64 applies to --algorithm layered only");
    assert!(!std::path::Path::new(out).exists());
    let o = strata(&[
        "bench",
        SCENE,
        "--backend",
        "cpu",
        "--precision",
        "auto",
        "--renders",
        "1",
    ]);
    assert_refused(
        &o,
        "--precision auto means nothing to bench: name f32 or f64",
    );
}

/// `bench --layout auto` would name its rows "auto" while opening some layout: refused,
/// as the other autos are. `render --layout` lists every layout and auto.
#[test]
fn layout_auto_in_bench_is_refused_and_render_lists_every_layout() {
    let o = strata(&[
        "bench",
        SCENE,
        "--backend",
        "wgpu",
        "--layout",
        "auto",
        "--renders",
        "1",
    ]);
    assert_refused(
        &o,
        "--layout auto means nothing to bench: name naive, incremental, hybrid or bvh",
    );
    let o = strata(&["render", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    for name in ["naive", "incremental", "hybrid", "bvh", "auto"] {
        assert!(
            help.contains(&format!("{name}:")),
            "--layout {name}: {help}"
        );
    }
}

/// `bench --pipeline auto` would name its rows "auto" while timing split or fused:
/// refused, as the other autos are.
#[test]
fn pipeline_auto_in_bench_is_refused() {
    let o = strata(&[
        "bench",
        SCENE,
        "--backend",
        "cpu",
        "--pipeline",
        "auto",
        "--renders",
        "1",
    ]);
    assert_refused(
        &o,
        "--pipeline auto means nothing to bench: name split, fused or mega",
    );
}

/// The bvh layout tests with the robust roots alone: `--intersect textbook` refuses it
/// when named, and takes naive (saying so) where auto would have taken bvh (paper51's 51
/// spheres on the CPU), so the textbook form is never left out unsaid.
#[test]
fn intersect_textbook_refuses_the_bvh_layout_and_auto_takes_naive() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.png");
    let out = out.to_str().unwrap();
    let base = [
        "render",
        "scenes/paper51.toml",
        "--backend",
        "cpu",
        "--intersect",
        "textbook",
    ];
    let mut bvh = base.to_vec();
    bvh.extend(["--layout", "bvh", "-o", out]);
    assert_refused(
        &strata(&bvh),
        "--intersect textbook applies to the paper's layouts (naive, incremental, hybrid)",
    );
    let mut auto = base.to_vec();
    auto.extend(["-o", out]);
    let o = strata(&auto);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("--layout auto: naive (--intersect textbook: the bvh layout tests with the robust roots only)"),
        "{err}"
    );
    assert!(
        err.contains("on cpu (layered, f32, 2 threads)") || !err.contains("bvh,"),
        "{err}"
    );
}
