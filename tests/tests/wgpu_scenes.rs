//! wgpu (every layout) against the layered CPU backend on every scene of scenes/, paper51
//! among them. (Against the recursive f64 reference, wgpu runs in scene_files.rs through
//! the wgpu arms of backend_test!.)
//!
//! Both run the same f32 formulas (kernels-ptx's stages, transcribed to WGSL); only the
//! compilers' rounding and fusing differ, so the images agree far more closely than
//! either does with f64. Tolerance: at least 99.9% of pixels within 1/255, every pixel
//! finite (a grazing ray could still flip a pixel to another sphere). Measured on
//! lavapipe: 100% within 1/255 on every scene, max 6.3e-6 on paper51, 1.3e-5 on specular.

use strata::backend::cpu::CpuBackend;
use strata::backend::wgpu::WgpuBackend;
use strata::backend::Layout;
use strata::metrics::Comparison;
use strata::scene::gpu::GpuScene;
use strata_tests::scene_files;

#[test]
fn every_layout_matches_the_cpu_on_every_scene() {
    let mut backends: Vec<_> = Layout::PAPER
        .iter()
        .map(|&layout| {
            WgpuBackend::open(&WgpuBackend::options(layout)).unwrap_or_else(|e| {
                panic!("wgpu backend requested by this test but not available: {e}")
            })
        })
        .collect();
    let mut failures = Vec::new();
    for path in scene_files() {
        let scene = strata::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let gpu_scene = GpuScene::new(&scene, scene.max_bounces);
        let cpu = strata::layered::render(&mut CpuBackend::default(), &gpu_scene).unwrap();
        for (layout, b) in Layout::PAPER.iter().zip(&mut backends) {
            let what = format!("{}, wgpu {} vs layered cpu", path.display(), layout.name());
            let image =
                strata::layered::render(b, &gpu_scene).unwrap_or_else(|e| panic!("{what}: {e}"));
            let cmp = Comparison::new(&image, &cpu).unwrap();
            eprintln!("{what}: {cmp}");
            if !(cmp.max_abs.is_finite() && cmp.within_1 >= 0.999) {
                failures.push(format!("{what}: {cmp}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "outside tolerance:\n{}",
        failures.join("\n")
    );
}
