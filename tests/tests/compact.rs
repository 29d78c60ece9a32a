//! `--compact on` traces only the live rays: the bounces after the first run over work
//! lists built on the device and the unwind lerps each layer over its own list. Its image
//! must be the uncompacted one bit for bit, on every backend and layout, on scenes where
//! most rays die (sparse, mostly matte) and where few do (paper51, mirrors), frame after
//! frame of one session (a CUDA frame recorded once is replayed), in floats and 8 bits.

use strata::backend::{AnyBackend, Compact, Pipeline};
use strata::image_io::Image;
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;
use strata_tests::scenes::{field, random_spheres};
use strata_tests::{backend_test, same_bits, scene_file};

/// The scenes: most rays die (sparse, matte, random mostly-matte spheres) or few do
/// (paper51, mirrors, the mirror-floored field); one without highlights.
pub fn scenes() -> Vec<(&'static str, Scene)> {
    // No highlight anywhere: the kernels specialised without the specular term.
    let mut dull = scene_file("matte.toml", 96, 80);
    dull.spheres.iter_mut().for_each(|s| s.specular = 0.0);
    vec![
        ("matte, no highlights", dull),
        ("sparse", scene_file("sparse.toml", 96, 80)),
        ("matte", scene_file("matte.toml", 96, 80)),
        ("paper51", scene_file("paper51.toml", 96, 96)),
        ("mirrors", scene_file("mirrors.toml", 160, 120)),
        ("field", field(72, 56, 5, 14, 2)),
        ("random matte", random_spheres(64, 48, 4, 60, 2)),
    ]
}

/// Every scene rendered with and without compaction on `b`, with `pipeline`: twice each
/// (the second frame reuses the session: lists emptied, a recorded frame replayed), then
/// with the camera moved in the same session (other pixels live at each bounce, over
/// layers that still hold the first view's texels), and the 8-bit read-back of the
/// compacted session.
pub fn check(b: &mut AnyBackend, pipeline: Pipeline) {
    b.set_pipeline(pipeline).unwrap();
    for (name, scene) in scenes() {
        let mut moved = scene.clone();
        moved.camera.position += glam::DVec3::new(0.7, 0.4, 0.5);
        moved.camera.look_at += glam::DVec3::new(-0.5, 0.3, 0.0);
        let frames = [&scene, &scene, &moved].map(|s| GpuScene::new(s, s.max_bounces));
        b.set_compact(Compact::On);
        let got: Vec<Image> = frames
            .iter()
            .map(|g| b.render(g).unwrap_or_else(|e| panic!("{name}: {e}")))
            .collect();
        let (rgb8, _) = b.render_rgb8_timed(&frames[0]).unwrap();
        b.set_compact(Compact::Off);
        for (frame, (g, got)) in frames.iter().zip(&got).enumerate() {
            let want = b.render(g).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                same_bits(got, &want),
                "{name}, frame {frame}: the compacted image differs ({})",
                b.describe()
            );
            if frame == 0 {
                assert!(rgb8 == want.to_rgb8(), "{name}: the 8-bit image differs");
            }
        }
    }
}

backend_test!(compacted_image_is_bit_identical, |b| {
    check(b, Pipeline::Split);
});

#[test]
fn cpu_fused_and_bvh() {
    use strata::backend::{BackendKind, Layout};
    check(
        &mut strata_tests::open(BackendKind::Cpu, Layout::Naive),
        Pipeline::Fused,
    );
    check(
        &mut strata_tests::open(BackendKind::Cpu, Layout::Bvh),
        Pipeline::Split,
    );
}

/// wgpu's fused bounce over work lists: naive, the workgroup layouts (whose barriers
/// threads past a list's count still reach) and the hierarchy.
#[test]
fn wgpu_fused() {
    use strata::backend::{BackendKind, Layout};
    for layout in [
        Layout::Naive,
        Layout::Incremental,
        Layout::Hybrid,
        Layout::Bvh,
    ] {
        check(
            &mut strata_tests::open(BackendKind::Wgpu, layout),
            Pipeline::Fused,
        );
    }
}

#[test]
fn wgpu_bvh() {
    use strata::backend::{BackendKind, Layout};
    check(
        &mut strata_tests::open(BackendKind::Wgpu, Layout::Bvh),
        Pipeline::Split,
    );
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda_fused_and_bvh() {
    use strata::backend::{BackendKind, Layout};
    check(
        &mut strata_tests::open(BackendKind::Cuda, Layout::Naive),
        Pipeline::Fused,
    );
    check(
        &mut strata_tests::open(BackendKind::Cuda, Layout::Bvh),
        Pipeline::Split,
    );
}

// `--compact auto` on each backend: what the session takes (CUDA on for matte's 512x512
// tile, off for mirrors' 160x120; the CPU on for both, 9 layers each; wgpu off) and the
// image of `--compact off`, bit for bit. On the GPU machine this also checks that the
// CUDA tile planned for 512x512 with the work lists is whole.
backend_test!(compact_auto_follows_the_rule, |b| {
    use strata::backend::BackendKind;
    for (name, on_cuda) in [("matte.toml", true), ("mirrors.toml", false)] {
        let scene = match name {
            "matte.toml" => scene_file(name, 512, 512),
            _ => scene_file(name, 160, 120),
        };
        let g = GpuScene::new(&scene, scene.max_bounces);
        b.set_compact(Compact::Auto);
        let got = b.render(&g).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (chosen, why) = b.compact_chosen().unwrap();
        let want = match b.kind() {
            BackendKind::Cuda if on_cuda => Compact::On,
            BackendKind::Cpu => Compact::On,
            _ => Compact::Off,
        };
        assert_eq!(chosen, want, "{name} on {}: {why:?}", b.describe());
        assert!(why.is_some(), "{name}: auto gives its reason");
        b.set_compact(Compact::Off);
        let off = b.render(&g).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(same_bits(&got, &off), "{name}: auto's image differs");
    }
});
