//! Every backend and layout against the CPU layered backend and the recursive f64
//! reference on code-built scenes (tolerance as host/tests/layered_vs_reference.rs: at
//! least 99.9% of pixels within 1/255; silhouette and shadow-edge pixels may flip in f32).

use strata::reference::recursive;
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;
use strata_tests::scenes::field;
use strata_tests::{assert_close, backend_test, cpu_render};

fn check(backend: &mut strata::backend::AnyBackend, name: &str, scene: &Scene) {
    let image = backend
        .render(&GpuScene::new(scene, scene.max_bounces))
        .unwrap();
    let what = format!("{} on {name}", backend.describe());
    assert_close(
        &format!("{what} vs cpu"),
        &image,
        &cpu_render(scene),
        0.999,
        f64::MAX,
    );
    let reference = recursive::render(scene, scene.max_bounces);
    assert_close(
        &format!("{what} vs recursive"),
        &image,
        &reference,
        0.999,
        f64::MAX,
    );
}

backend_test!(field_four_bounces, |backend| {
    check(backend, "field b4", &field(128, 96, 4, 24, 3));
});

backend_test!(field_no_bounce, |backend| {
    check(backend, "field b0", &field(96, 64, 0, 12, 2));
});

// More than 32 lights: two shadow-mask words per pixel.
backend_test!(field_forty_lights, |backend| {
    check(backend, "field 40 lights", &field(64, 48, 2, 10, 40));
});

// More spheres than one incremental batch of 48 KB holds (1024): several batches, and a
// hybrid prefix in shared memory with the rest from global memory.
backend_test!(field_many_spheres, |backend| {
    check(backend, "field 1100 spheres", &field(48, 32, 2, 1100, 2));
});

// A tile that is not a multiple of the block size, and rows shorter than a block.
backend_test!(odd_sizes, |backend| {
    check(backend, "field 37x23", &field(37, 23, 3, 8, 2));
    check(backend, "field 1x1", &field(1, 1, 3, 8, 2));
});

/// The shadow stage of the paper's shared-memory layouts (spheres in shared batches, or a
/// shared prefix and the rest from global memory) gives naive's masks: the any-hit answer
/// does not depend on where or in what groups the spheres are tested. Their intersect is
/// exact too (ties to the lower index, the hit rebuilt from the global list), so the whole
/// image must be naive's bit for bit, over every pixel and over work lists.
#[cfg(feature = "cuda")]
mod cuda_shadows {
    use strata::backend::cuda::{CudaBackend, CudaOptions};
    use strata::backend::{AnyBackend, Compact, Layout};
    use strata::scene::gpu::GpuScene;
    use strata::scene::Scene;
    use strata_tests::same_bits;
    use strata_tests::scenes::random_spheres;

    fn open(layout: Layout, shared_spheres: Option<u32>) -> AnyBackend {
        let opts = CudaOptions {
            shared_spheres,
            ..CudaOptions::default()
        };
        AnyBackend::from_cuda(CudaBackend::open(layout, opts).expect("this test needs a CUDA GPU"))
    }

    fn paper51() -> Scene {
        strata_tests::scene_file("paper51.toml", 192, 192)
    }

    /// `scene` on incremental and hybrid, with the default shared size and with `small`
    /// spheres per batch / prefix (several batches, a partial last one), compacted and
    /// not: each image equals naive's (uncompacted) bit for bit.
    fn check(name: &str, scene: &Scene, small: u32) {
        let g = GpuScene::new(scene, scene.max_bounces);
        let naive = open(Layout::Naive, None).render(&g).unwrap();
        for layout in [Layout::Incremental, Layout::Hybrid] {
            for forced in [None, Some(small)] {
                let mut b = open(layout, forced);
                for compact in [Compact::Off, Compact::On] {
                    b.set_compact(compact);
                    let img = b.render(&g).unwrap_or_else(|e| panic!("{name}: {e}"));
                    assert!(
                        same_bits(&img, &naive),
                        "{name}: {} with {forced:?} shared spheres, compact {}, differs from naive",
                        layout.name(),
                        compact.name()
                    );
                }
            }
        }
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn paper51_shadow_layouts_equal_naive() {
        check("paper51", &paper51(), 7);
    }

    // More spheres than one small batch many times over, and two mask words per pixel.
    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn many_spheres_shadow_layouts_equal_naive() {
        check("300 spheres", &random_spheres(96, 72, 3, 300, 3), 64);
        check("40 lights", &random_spheres(64, 48, 2, 300, 40), 50);
    }
}
