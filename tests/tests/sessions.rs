//! A backend keeps its render session between renders (layered::Session): a moved camera
//! or changed materials are uploaded into the same buffers (and a recorded CUDA frame is
//! replayed), a scene of another shape opens a new session. Every frame must be the image
//! a freshly opened backend gives, bit for bit, in floats and in 8 bits.

use glam::DVec3;
use strata::backend::{BackendKind, Layout, Pipeline};
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;
use strata_tests::scenes::field;

fn frames() -> Vec<Scene> {
    let a = field(64, 48, 3, 12, 2);
    let mut moved = a.clone();
    moved.camera.position += DVec3::new(0.4, 0.2, -0.3);
    let mut recoloured = moved.clone();
    recoloured.spheres[0].color = DVec3::new(0.9, 0.1, 0.2);
    recoloured.spheres[1].alpha = 0.0;
    recoloured.lights[0].position += DVec3::new(1.0, 0.0, 0.0);
    // Another shape (size, counts, bounces), then back to the first.
    let other = field(40, 30, 2, 5, 1);
    vec![a.clone(), moved, recoloured, a.clone(), other, a]
}

fn check(kind: BackendKind, layout: Layout, pipeline: Pipeline) {
    let mut kept = strata_tests::open(kind, layout);
    kept.set_pipeline(pipeline).unwrap();
    for (k, scene) in frames().iter().enumerate() {
        let gpu = GpuScene::new(scene, scene.max_bounces);
        let mut fresh = strata_tests::open(kind, layout);
        fresh.set_pipeline(pipeline).unwrap();
        let want = fresh.render(&gpu).unwrap();
        let got = kept.render(&gpu).unwrap();
        assert!(got == want, "frame {k}: the kept session's image differs");
        // The 8-bit read-back of the same session: the quantised floats, byte for byte.
        let (rgb8, _) = kept.render_rgb8_timed(&gpu).unwrap();
        assert!(rgb8 == want.to_rgb8(), "frame {k}: the 8-bit image differs");
    }
}

#[test]
fn cpu() {
    check(BackendKind::Cpu, Layout::Naive, Pipeline::Split);
    check(BackendKind::Cpu, Layout::Naive, Pipeline::Fused);
    check(BackendKind::Cpu, Layout::Bvh, Pipeline::Split);
}

#[test]
fn wgpu() {
    check(BackendKind::Wgpu, Layout::Naive, Pipeline::Split);
    check(BackendKind::Wgpu, Layout::Bvh, Pipeline::Split);
    for layout in [Layout::Naive, Layout::Hybrid, Layout::Bvh] {
        check(BackendKind::Wgpu, layout, Pipeline::Fused);
    }
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda() {
    for layout in [Layout::Naive, Layout::Hybrid, Layout::Bvh] {
        check(BackendKind::Cuda, layout, Pipeline::Split);
    }
    check(BackendKind::Cuda, Layout::Naive, Pipeline::Fused);
}

/// [`check`] with the bounces composited forward (`--accumulate forward`; mega always is).
fn check_forward(kind: BackendKind, layout: Layout, pipeline: Pipeline) {
    use strata::backend::Accumulate;
    let mut kept = strata_tests::open(kind, layout);
    kept.set_pipeline(pipeline).unwrap();
    kept.set_accumulate(Accumulate::Forward);
    for (k, scene) in frames().iter().enumerate() {
        let gpu = GpuScene::new(scene, scene.max_bounces);
        let mut fresh = strata_tests::open(kind, layout);
        fresh.set_pipeline(pipeline).unwrap();
        fresh.set_accumulate(Accumulate::Forward);
        let want = fresh.render(&gpu).unwrap();
        let got = kept.render(&gpu).unwrap();
        assert!(
            got == want,
            "{pipeline:?} frame {k}: the kept session's image differs"
        );
        let (rgb8, _) = kept.render_rgb8_timed(&gpu).unwrap();
        assert!(
            rgb8 == want.to_rgb8(),
            "{pipeline:?} frame {k}: the 8-bit image differs"
        );
        assert_eq!(kept.accumulate_chosen().unwrap().0, Accumulate::Forward);
    }
}

#[test]
fn cpu_forward() {
    for pipeline in [Pipeline::Split, Pipeline::Fused, Pipeline::Mega] {
        check_forward(BackendKind::Cpu, Layout::Naive, pipeline);
    }
    check_forward(BackendKind::Cpu, Layout::Bvh, Pipeline::Split);
}

#[test]
fn wgpu_forward() {
    for pipeline in [Pipeline::Split, Pipeline::Fused, Pipeline::Mega] {
        check_forward(BackendKind::Wgpu, Layout::Naive, pipeline);
    }
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda_forward() {
    for pipeline in [Pipeline::Split, Pipeline::Fused, Pipeline::Mega] {
        check_forward(BackendKind::Cuda, Layout::Naive, pipeline);
    }
    check_forward(BackendKind::Cuda, Layout::Bvh, Pipeline::Split);
}
