//! A kernel fault on the GPU is reported as an error naming the kernel, and the process
//! goes on (no panic, buffers dropped) after it. Its own test binary: a fault leaves the
//! CUDA context unusable for the rest of the process, which must not fail other tests.

#[cfg(feature = "cuda")]
mod gpu {
    use strata::backend::cuda::{CudaBackend, CudaOptions};
    use strata::backend::Layout;
    use strata::scene::gpu::GpuScene;
    use strata_tests::scenes::field;

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn kernel_fault_names_its_kernel() {
        let scene = field(64, 48, 1, 4, 1);
        let mut g = GpuScene::new(&scene, scene.max_bounces);
        // Params that claim far more spheres than the buffer holds: the intersect kernel
        // reads gigabytes past the end of a few-sphere allocation and faults.
        g.params.num_spheres = u32::MAX / 64;
        let mut b = CudaBackend::open(
            Layout::Naive,
            CudaOptions {
                sync: true,
                ..CudaOptions::default()
            },
        )
        .expect("this test needs a CUDA GPU");
        let err = strata::layered::render(&mut b, &g)
            .expect_err("a render reading past its sphere buffer must fail")
            .to_string();
        eprintln!("{err}");
        assert!(
            err.contains("kernel `intersect_naive` failed while running"),
            "{err}"
        );
        drop(b);
    }
}
