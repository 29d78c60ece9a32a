//! The bvh layout on CUDA: the same image as the naive layout (bit for bit: the PTX has
//! no contracted arithmetic, and both layouts call the same sphere test), and SPD's
//! sphereflake at sizes 1 to 3 against the f64 reference; sizes 4 to 6, chaotic in f32,
//! by the conditioned criterion (host/src/conditioning.rs). The stackless walk
//! (STRATA_CUDA_BVH_WALK=stackless) against the stack walk, bit for bit.

/// A walk that is neither `stack` nor `stackless` is refused by name before any driver
/// call (so this runs without a GPU too).
#[cfg(feature = "cuda")]
#[test]
fn a_bad_walk_is_refused_by_name() {
    use strata::backend::cuda::{CudaBackend, CudaOptions};
    use strata::backend::Layout;
    let opts = CudaOptions {
        bvh_walk: Err("stackles".into()),
        ..CudaOptions::default()
    };
    let e = CudaBackend::open(Layout::Bvh, opts)
        .err()
        .expect("a bad walk opens no backend");
    let text = e.to_string();
    assert!(
        text.contains("STRATA_CUDA_BVH_WALK") && text.contains("stackles"),
        "{text}"
    );
}

#[cfg(feature = "cuda")]
mod gpu {
    use strata::backend::cuda::{CudaBackend, CudaOptions};
    use strata::backend::{AnyBackend, Compact, Layout};
    use strata::conditioning::{judge, Rule, Sensitivity, CHECK_ULPS};
    use strata::metrics::Comparison;
    use strata::reference::recursive;
    use strata::scene::gpu::GpuScene;
    use strata::scene::{balls, random, Scene};
    use strata_kernels::registry::Walk;
    use strata_tests::scenes::field;

    fn cuda(layout: Layout) -> CudaBackend {
        CudaBackend::open(layout, CudaOptions::default()).expect("this test needs a CUDA GPU")
    }

    fn small(mut s: Scene, side: u32) -> Scene {
        s.width = side;
        s.height = side;
        s
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn bvh_equals_naive_on_cuda() {
        for (name, scene) in [
            ("field b5", field(160, 120, 5, 40, 3)),
            ("field 1100 spheres", field(64, 48, 2, 1100, 2)),
            ("balls 3", small(balls::generate(3, false), 96)),
            ("balls 2 + floor", small(balls::generate(2, true), 96)),
            ("random 5000", small(random::generate(5000, 3), 96)),
        ] {
            let g = GpuScene::new(&scene, scene.max_bounces);
            let naive = strata::layered::render(&mut cuda(Layout::Naive), &g).unwrap();
            let tree = strata::layered::render(&mut cuda(Layout::Bvh), &g).unwrap();
            let c = Comparison::new(&tree, &naive).unwrap();
            eprintln!("{name}: bvh vs naive: {c}");
            assert!(c.max_abs == 0.0, "{name}: bvh vs naive: {c}");
        }
    }

    /// The bvh layout on CUDA with `walk`, as `render` opens it but for the walk.
    fn walking(walk: Walk) -> AnyBackend {
        let opts = CudaOptions {
            bvh_walk: Ok(walk),
            ..CudaOptions::default()
        };
        AnyBackend::open_cuda_with(Layout::Bvh, opts).expect("this test needs a CUDA GPU")
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn stackless_walk_equals_the_stack_walk_on_cuda() {
        let mut stack = walking(Walk::Stack);
        let mut stackless = walking(Walk::Stackless);
        assert!(
            stackless.describe().contains("stackless"),
            "{}",
            stackless.describe()
        );
        let mut scenes: Vec<(String, Scene)> = (1..=4)
            .map(|n| (format!("balls {n}"), small(balls::generate(n, false), 96)))
            .collect();
        scenes.push((
            "balls 2 + floor".into(),
            small(balls::generate(2, true), 96),
        ));
        scenes.push(("random 5000".into(), small(random::generate(5000, 3), 96)));
        scenes.push(("field b5".into(), field(160, 120, 5, 40, 3)));
        for (name, scene) in scenes {
            let g = GpuScene::new(&scene, scene.max_bounces);
            let naive = strata::layered::render(&mut cuda(Layout::Naive), &g).unwrap();
            // Every pixel, then the work lists' kernels (`_listed`).
            for compact in [Compact::Off, Compact::On] {
                stack.set_compact(compact);
                stackless.set_compact(compact);
                let a = stack.render(&g).unwrap();
                let b = stackless.render(&g).unwrap();
                let c = Comparison::new(&b, &a).unwrap();
                eprintln!("{name} {compact:?}: stackless vs stack: {c}");
                assert!(
                    c.max_abs == 0.0,
                    "{name} {compact:?}: stackless vs stack: {c}"
                );
                let c = Comparison::new(&b, &naive).unwrap();
                assert!(
                    c.max_abs == 0.0,
                    "{name} {compact:?}: stackless vs naive: {c}"
                );
            }
        }
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn sphereflake_sizes_1_to_3_match_the_reference() {
        // Size 4 and up fall below 99.9% in f32 on the CPU too, bvh or not (docs/bvh.md);
        // they are judged by the conditioned criterion below.
        for size in 1..=3 {
            let scene = small(balls::generate(size, false), 128);
            let g = GpuScene::new(&scene, scene.max_bounces);
            let image = strata::layered::render(&mut cuda(Layout::Bvh), &g).unwrap();
            let reference = recursive::render(&scene, scene.max_bounces);
            let c = Comparison::new(&image, &reference).unwrap();
            eprintln!("balls {size}: cuda bvh vs reference: {c}");
            assert!(c.within_1 >= 0.999, "balls {size}: {c}");
        }
    }

    #[test]
    #[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
    fn sphereflake_sizes_4_to_6_pass_the_conditioned_criterion() {
        for size in 4..=6 {
            let scene = small(balls::generate(size, false), 128);
            let b = scene.max_bounces;
            let g = GpuScene::new(&scene, b);
            let image = strata::layered::render(&mut cuda(Layout::Bvh), &g).unwrap();
            let reference = recursive::render(&scene, b);
            let s = Sensitivity::of(&scene, b, &reference, CHECK_ULPS).unwrap();
            let j = judge(&image, &reference, &s, &Rule::check(0.999)).unwrap();
            eprintln!("balls {size}: cuda bvh, conditioned: {j:?}");
            assert!(j.passes, "balls {size}: {j:?}");
        }
    }
}
