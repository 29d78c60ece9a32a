//! wgpu (every layout) against the recursive f64 reference (Algorithm 1) and the layered
//! CPU backend on paper51 and every scene of scenes/, one test per scene.
//!
//! Tolerance, as host/tests/layered_vs_reference.rs states it for the CPU: at least 99.9%
//! of pixels within 1/255 of the reference (every channel, linear, unclamped), no
//! non-finite pixel; the max difference is printed, not bounded, since a pixel whose ray
//! grazes a silhouette may flip to another sphere in f32. Against the layered CPU backend
//! (the same f32 formulas, only the compilers' rounding and fusing differ) the same
//! fraction is required.

use std::path::{Path, PathBuf};

use strata::backend::cpu::CpuBackend;
use strata::backend::wgpu::WgpuBackend;
use strata::backend::Layout;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::gpu::GpuScene;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

fn check(comparison: &Comparison, what: &str) {
    eprintln!("{what}: {comparison}");
    assert!(
        comparison.max_abs.is_finite(),
        "{what}: non-finite pixel: {comparison}"
    );
    assert!(
        comparison.within_1 >= 0.999,
        "{what}: fewer than 99.9% of pixels within 1/255: {comparison}"
    );
}

fn scene_against_reference(file: &str) {
    let path = scenes_dir().join(file);
    let scene = strata::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let gpu_scene = GpuScene::new(&scene, scene.max_bounces);
    let reference = recursive::render(&scene, scene.max_bounces);
    let cpu = strata::layered::render(&mut CpuBackend, &gpu_scene).unwrap();
    for layout in Layout::ALL {
        let mut b = WgpuBackend::open(&WgpuBackend::options(layout)).unwrap_or_else(|e| {
            panic!("wgpu backend requested by this test but not available: {e}")
        });
        let image = strata::layered::render(&mut b, &gpu_scene)
            .unwrap_or_else(|e| panic!("{file}, wgpu {}: {e}", layout.name()));
        let what = format!(
            "{file} ({}x{}), wgpu {}",
            scene.width,
            scene.height,
            layout.name()
        );
        check(
            &Comparison::new(&image, &reference).unwrap(),
            &format!("{what} vs recursive f64"),
        );
        check(
            &Comparison::new(&image, &cpu).unwrap(),
            &format!("{what} vs layered cpu"),
        );
    }
}

/// Every scene file has a test below (a new scene without one fails here).
#[test]
fn every_scene_is_covered() {
    let mut files: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    files.sort();
    assert_eq!(
        files, COVERED,
        "scenes/ and the tests of tests/tests/wgpu_scenes.rs differ"
    );
}

macro_rules! scene_tests {
    ($($name:ident: $file:literal),* $(,)?) => {
        const COVERED: &[&str] = &[$($file),*];
        $(
            #[test]
            fn $name() {
                scene_against_reference($file);
            }
        )*
    };
}

// Sorted by file name.
scene_tests! {
    inside: "inside.toml",
    mirrors: "mirrors.toml",
    no_lights: "no_lights.toml",
    paper51: "paper51.toml",
    single: "single.toml",
    specular: "specular.toml",
}
