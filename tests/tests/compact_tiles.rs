//! `--compact on` over many tiles: every tile empties and refills the same work lists.
//! The tile plans are shrunk through the backends' environment limits, read when a
//! backend opens, so this binary sets them once for all its tests (its own process).

use std::sync::Once;

use strata::backend::{AnyBackend, BackendKind, Compact, Layout};
use strata::scene::gpu::GpuScene;
use strata_tests::scenes::field;

fn shrink_tiles() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // A few thousand pixels a tile for a 96x80 scene of 6 bounces with its lists.
        std::env::set_var("STRATA_CPU_MEMORY_LIMIT", "1200000");
        std::env::set_var("STRATA_CUDA_MEMORY_LIMIT", "700000");
        std::env::set_var("STRATA_WGPU_MAX_TILE_PIXELS", "1500");
    });
}

fn check(kind: BackendKind, layout: Layout) {
    shrink_tiles();
    let scene = field(96, 80, 6, 16, 2);
    let gpu = GpuScene::new(&scene, scene.max_bounces);
    let mut b: AnyBackend = strata_tests::open(kind, layout);
    let want = b.render(&gpu).unwrap();
    b.set_compact(Compact::On);
    let steps = std::cell::Cell::new(0);
    let (got, _) = b
        .render_progress(&gpu, &|_, total| steps.set(total))
        .unwrap();
    // One tile is layers + 1 steps: more means the lists served several tiles.
    let layers = gpu.traced_layers() as u64;
    assert!(
        steps.get() > 2 * (layers + 1),
        "{} steps: the tile plan was not split",
        steps.get()
    );
    assert!(
        strata_tests::same_bits(&got, &want),
        "the compacted image over {} steps differs",
        steps.get()
    );
}

#[test]
fn cpu() {
    check(BackendKind::Cpu, Layout::Naive);
}

#[test]
fn wgpu() {
    check(BackendKind::Wgpu, Layout::Naive);
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda() {
    check(BackendKind::Cuda, Layout::Hybrid);
}
