//! `--precision f32|f64|auto` on every backend: the f64 sphere test renders the stress
//! suite's radius-1e4 walls as the f64 reference does where f32 cannot; a session that
//! switches precision between frames renders each frame in its own; and `auto` chooses
//! f64 for the walls and the scenes far from the origin, not for paper51, the small
//! scenes or the scaled ones.

use strata::backend::Precision;
use strata::reference::recursive;
use strata::scene::precision::{Need, Term};
use strata::scene::{self, gpu::GpuScene};
use strata::stress::{criteria, suite};
use strata_tests::backend_test;

fn case_scene(name: &str) -> scene::Scene {
    let case = suite::cases()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no stress case {name}"));
    scene::parse(&suite::file_text(&case), name).unwrap()
}

fn scene_file(name: &str) -> scene::Scene {
    let path = format!("{}/../scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    scene::load(std::path::Path::new(&path)).unwrap()
}

/// walls_b16 in `precision` on `b`, within 1/255 of the f64 reference.
fn walls_within(b: &mut strata::backend::AnyBackend, precision: Precision) -> f64 {
    let walls = case_scene("walls_b16");
    let reference = recursive::render(&walls, walls.max_bounces);
    let gpu = precision.apply(&walls, GpuScene::new(&walls, walls.max_bounces));
    criteria::within_1(&b.render(&gpu).unwrap(), &reference)
}

backend_test!(f64_renders_the_walls, |b| {
    // f32 first, then f64 and f32 again on the same backend: its kept session must
    // follow the precision of each frame.
    let f32_before = walls_within(b, Precision::F32);
    let f64 = walls_within(b, Precision::F64);
    let auto = walls_within(b, Precision::Auto);
    let f32_after = walls_within(b, Precision::F32);
    eprintln!("walls_b16 within 1/255: f32 {f32_before}, f64 {f64}, auto {auto}");
    assert!(
        f32_before < 0.99,
        "f32 no longer fails on the walls: {f32_before}"
    );
    assert!(f64 >= 0.999, "f64: {f64}");
    assert_eq!(auto, f64, "auto chose f32 for the walls");
    assert_eq!(f32_after, f32_before, "the session kept the f64 pipelines");
});

#[test]
fn bvh_layout_renders_the_walls_in_f64() {
    use strata::backend::{BackendKind, Layout};
    for kind in [BackendKind::Cpu, BackendKind::Wgpu] {
        let mut b = strata_tests::open(kind, Layout::Bvh);
        let f64 = walls_within(&mut b, Precision::F64);
        assert!(f64 >= 0.999, "{kind:?} bvh f64: {f64}");
    }
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda_bvh_layout_renders_the_walls_in_f64() {
    use strata::backend::{BackendKind, Layout};
    let mut b = strata_tests::open(BackendKind::Cuda, Layout::Bvh);
    let f64 = walls_within(&mut b, Precision::F64);
    assert!(f64 >= 0.999, "cuda bvh f64: {f64}");
}

#[test]
fn auto_takes_f64_for_the_walls_only() {
    for name in ["walls_b16", "walls_b64", "walls_b256"] {
        let s = case_scene(name);
        let need = Need::of(&s, s.max_bounces);
        assert!(need.wants_f64(), "{name}: {}", need.describe());
        assert_eq!(Precision::Auto.resolve(&s, s.max_bounces), Precision::F64);
    }
    // The same walls without their bounces still need it: one hit is off by more than
    // SPEC's offset.
    let s = case_scene("walls_b16");
    assert!(Need::of(&s, 0).wants_f64());
    for name in [
        "paper51.toml",
        "single.toml",
        "specular.toml",
        "inside.toml",
        "mirrors.toml",
        "no_lights.toml",
    ] {
        let s = scene_file(name);
        let need = Need::of(&s, s.max_bounces);
        assert!(!need.wants_f64(), "{name}: {}", need.describe());
        assert_eq!(Precision::Auto.resolve(&s, s.max_bounces), Precision::F32);
    }
    for name in [
        "scaled_1e15",
        "scaled_1e-15",
        "four_mirrors",
        "translated_1e3",
    ] {
        let s = case_scene(name);
        assert!(!Need::of(&s, s.max_bounces).wants_f64(), "{name}");
    }
    // Far from the origin the f32 points rays start from are off by more than an 8-bit
    // level of the spheres' radii: the point term takes f64 (which renders them closer
    // to the reference: docs/stability.md), the root term alone would not.
    for name in ["translated_5e4", "translated_1e6", "far_small_1e5"] {
        let s = case_scene(name);
        let need = Need::of(&s, s.max_bounces);
        assert!(need.wants_f64(), "{name}: {}", need.describe());
        assert_eq!(need.term, Term::Point, "{name}: {}", need.describe());
    }
}
