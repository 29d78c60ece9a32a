//! CUDA-only behaviour: the three layouts agree with each other, several shared-memory
//! batches, the out-of-memory error, and what happens without a GPU (that one runs
//! everywhere).

use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::scene::gpu::GpuScene;
use strata_tests::scenes::field;

#[cfg(feature = "cuda")]
mod gpu {
    use super::*;
    use strata::backend::cuda::{CudaBackend, CudaOptions};
    use strata::backend::Backend;
    use strata::metrics::Comparison;

    fn cuda(layout: Layout, opts: CudaOptions) -> CudaBackend {
        CudaBackend::open(layout, opts).expect("this test needs a CUDA GPU")
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn layouts_agree() {
        for (name, scene) in [
            ("field b5", field(160, 120, 5, 40, 3)),
            ("field 1100 spheres", field(64, 48, 2, 1100, 2)),
        ] {
            let g = GpuScene::new(&scene, scene.max_bounces);
            let images: Vec<_> = Layout::PAPER
                .iter()
                .map(|&l| {
                    let mut b = cuda(l, CudaOptions::default());
                    strata::layered::render(&mut b, &g).unwrap()
                })
                .collect();
            for (l, img) in Layout::PAPER.iter().zip(&images).skip(1) {
                let c = Comparison::new(img, &images[0]).unwrap();
                eprintln!("{name}: {} vs naive: {c}", l.name());
                assert_eq!(c.within_1, 1.0, "{name}: {} vs naive: {c}", l.name());
                assert!(c.max_abs <= 1e-5, "{name}: {} vs naive: {c}", l.name());
            }
        }
    }

    /// Past 65,535 spheres (where lavapipe's loop limit cut the wgpu shaders short):
    /// CUDA's launches are 1-D over pixels and its sphere loops u32-indexed, so every
    /// layout should equal the CPU backend here too.
    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn scenes_past_65535_spheres_equal_the_cpu() {
        for n in [70_000, 200_000] {
            let scene = strata_tests::scenes::random_spheres(12, 10, 1, n, 2);
            let reference = strata_tests::cpu_render(&scene);
            let g = GpuScene::new(&scene, scene.max_bounces);
            for layout in Layout::PAPER {
                let img =
                    strata::layered::render(&mut cuda(layout, CudaOptions::default()), &g).unwrap();
                strata_tests::assert_close(
                    &format!("{n} spheres, {}", layout.name()),
                    &img,
                    &reference,
                    1.0,
                    // Every pixel within 1/255: the lost spheres the limit caused change a third
                    // of them or more; a GPU's fused multiply-adds and its own sum order (CUDA,
                    // NVIDIA's Vulkan) differ from the CPU backend's rounding, not by that much.
                    1.0 / 255.0,
                );
            }
        }
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn small_batches_match_naive() {
        // 3-sphere batches / a 3-sphere prefix over 25 spheres: partial last batch, ties
        // across batch boundaries resolved in index order.
        let scene = field(96, 64, 3, 24, 2);
        let g = GpuScene::new(&scene, scene.max_bounces);
        let naive =
            strata::layered::render(&mut cuda(Layout::Naive, CudaOptions::default()), &g).unwrap();
        for layout in [Layout::Incremental, Layout::Hybrid] {
            for forced in [1, 3, 7, 24, 25, 1000] {
                let opts = CudaOptions {
                    shared_spheres: Some(forced),
                    ..CudaOptions::default()
                };
                let img = strata::layered::render(&mut cuda(layout, opts), &g).unwrap();
                let c = Comparison::new(&img, &naive).unwrap();
                assert!(
                    c.within_1 == 1.0 && c.max_abs <= 1e-5,
                    "{} with {forced} shared spheres vs naive: {c}",
                    layout.name()
                );
            }
        }
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn tiles_match_one_tile() {
        // A memory cap of ~10 rows: 4 tiles of whole rows, the last one partial, each with
        // its own launches and read-back, against the same image in one tile.
        let scene = field(100, 37, 3, 12, 2);
        let g = GpuScene::new(&scene, scene.max_bounces);
        for layout in Layout::PAPER {
            let one =
                strata::layered::render(&mut cuda(layout, CudaOptions::default()), &g).unwrap();
            let mut capped = cuda(
                layout,
                CudaOptions {
                    memory_limit: Some(150_000),
                    ..CudaOptions::default()
                },
            );
            let tile = capped.max_tile_pixels(&g, g.traced_layers()).unwrap();
            assert!((100..37 * 100 / 3).contains(&tile), "tile of {tile} pixels");
            let tiled = strata::layered::render(&mut capped, &g).unwrap();
            let c = Comparison::new(&tiled, &one).unwrap();
            eprintln!("{}: tiles of {tile} pixels vs one tile: {c}", layout.name());
            assert_eq!(c.max_abs, 0.0, "{}: {c}", layout.name());
        }
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn out_of_memory_is_a_clear_error_before_any_launch() {
        // 16384 x 16384 at 1024 bounces: 16 KB of layers per pixel, 4.4 TB in all. With
        // the device's real memory it is rendered in tiles of whole rows; with a 64 MiB
        // cap not even one row (16384 pixels x 16.5 KB) fits, and open-to-error must
        // state the bytes needed and available without launching anything.
        let scene = field(16384, 16384, 1024, 4, 1);
        let g = GpuScene::new(&scene, scene.max_bounces);
        let b = cuda(Layout::Naive, CudaOptions::default());
        let tile = b.max_tile_pixels(&g, g.traced_layers()).unwrap();
        eprintln!("uncapped: tiles of {tile} pixels");
        assert!((16384..16384 * 16384).contains(&tile), "{tile}");

        let mut capped = cuda(
            Layout::Naive,
            CudaOptions {
                memory_limit: Some(64 << 20),
                ..CudaOptions::default()
            },
        );
        let err = strata::layered::render(&mut capped, &g)
            .unwrap_err()
            .to_string();
        eprintln!("{err}");
        assert!(err.contains("not enough device memory"), "{err}");
        assert!(err.contains("1025 layers of a 16384x16384 image"), "{err}");
        assert!(err.contains("bytes are available"), "{err}");
        assert!(err.contains(&format!("{} bytes", 64u64 << 20)), "{err}");
        assert_eq!(capped.device_time(), None, "something was launched");
    }
}

/// Runs in CI (no GPU there): asking for CUDA gives a clear error, never a panic; with a
/// GPU it opens. `auto` always opens something.
#[test]
fn cuda_without_gpu_is_an_error_not_a_panic() {
    match AnyBackend::open(BackendKind::Cuda, Layout::Naive) {
        Ok(b) => eprintln!("a GPU is present: {}", b.describe()),
        Err(e) => {
            let msg = e.to_string();
            eprintln!("no GPU: {msg}");
            assert!(msg.contains("cuda"), "{msg}");
        }
    }
    let mut auto = AnyBackend::open(BackendKind::Auto, Layout::Naive).unwrap();
    eprintln!("auto: {}", auto.describe());
    let scene = field(8, 6, 1, 3, 1);
    let img = auto.render(&GpuScene::new(&scene, 1)).unwrap();
    assert_eq!((img.width, img.height), (8, 6));
}
