//! `--compact auto`: the rule's choice per backend, tile size and layers (from the H100
//! figures of docs/bench/compact-*.json), and how a session resolves it.

use strata::backend::cpu::CpuBackend;
use strata::backend::{
    choose_compact, Accumulate, BackendKind, Compact, Pipeline, CPU_COMPACT_MIN_LAYERS,
    CUDA_COMPACT_MIN_TILE_PIXELS,
};
use strata::layered::{resolve, Launch};
use strata::scene::gpu::GpuScene;

#[test]
fn the_rule_per_backend_and_size() {
    let cuda = |pixels| choose_compact(BackendKind::Cuda, pixels, 4).0;
    // The measured sizes: 512x512 faster, 160x120 slower; whatever the layers.
    assert_eq!(cuda(512 * 512), Compact::On);
    assert_eq!(cuda(4096 * 4096), Compact::On);
    assert_eq!(cuda(160 * 120), Compact::Off);
    assert_eq!(cuda(CUDA_COMPACT_MIN_TILE_PIXELS - 1), Compact::Off);
    assert_eq!(
        choose_compact(BackendKind::Cuda, 160 * 120, 9).0,
        Compact::Off
    );
    // The CPU by layers: matte, sparse and mirrors (9) on, paper51 (4) off, any size.
    let cpu = |pixels, layers| choose_compact(BackendKind::Cpu, pixels, layers).0;
    assert_eq!(cpu(512 * 512, 9), Compact::On);
    assert_eq!(cpu(160 * 120, 9), Compact::On);
    assert_eq!(cpu(512 * 512, 4), Compact::Off);
    assert_eq!(cpu(512 * 512, CPU_COMPACT_MIN_LAYERS - 1), Compact::Off);
    // wgpu: off everywhere.
    for (pixels, layers) in [(160 * 120, 9), (512 * 512, 4), (4096 * 4096, 9)] {
        assert_eq!(
            choose_compact(BackendKind::Wgpu, pixels, layers).0,
            Compact::Off
        );
    }
    let (_, why) = choose_compact(BackendKind::Cuda, 160 * 120, 9);
    assert!(
        why.contains("19200 pixels") && why.contains("CUDA"),
        "{why}"
    );
}

fn scene(name: &str) -> GpuScene {
    let path = format!("{}/../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let s = strata::scene::load(std::path::Path::new(&path)).unwrap();
    GpuScene::new(&s, s.max_bounces)
}

fn launch(accumulate: Accumulate, compact: Compact) -> Launch {
    Launch {
        compact,
        accumulate,
        ..Launch::of(Pipeline::Split)
    }
}

#[test]
fn a_cpu_session_resolves_auto_by_the_traced_layers() {
    let b = CpuBackend::default();
    let auto = launch(Accumulate::Stack, Compact::Auto);
    let (c, why) = resolve(&b, &scene("matte"), auto).compact;
    assert_eq!(c, Compact::On);
    assert!(why.unwrap().contains("9 layers"));
    assert_eq!(resolve(&b, &scene("paper51"), auto).compact.0, Compact::Off);
    // Forward accumulation traces every pixel: auto is off there, with the reason.
    let forward = launch(Accumulate::Forward, Compact::Auto);
    let (c, why) = resolve(&b, &scene("matte"), forward).compact;
    assert_eq!(c, Compact::Off);
    assert!(why.unwrap().contains("forward"));
    // Asked, it is kept and no reason is given.
    let off = launch(Accumulate::Stack, Compact::Off);
    assert_eq!(
        resolve(&b, &scene("matte"), off).compact,
        (Compact::Off, None)
    );
}
