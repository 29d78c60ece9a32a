//! wgpu-specific checks (the shared ones run on wgpu through backend_test!): the tile split,
//! the incremental layout's batch loop, and clear errors where the adapter's limits are
//! passed. On a CPU-only machine these run on Mesa's lavapipe; without any adapter they
//! fail, naming the package to install.

use glam::DVec3;
use strata::backend::wgpu::WgpuBackend;
use strata::backend::{Layout, Pipeline};
use strata::image_io::Image;
use strata::scene::gpu::GpuScene;
use strata::scene::{Camera, Light, Scene, Sphere};
use strata_tests::scene_file;
use strata_wgpu::{Options, WgpuError};

/// A small scene that uses every feature: reflections over several bounces, specular
/// lobes, shadows, 35 lights (two words of shadow mask), a sphere seen from inside.
fn busy_scene() -> Scene {
    let mut spheres = vec![Sphere {
        center: DVec3::new(0.0, -1001.0, 0.0),
        radius: 1000.0,
        color: DVec3::new(0.6, 0.6, 0.6),
        alpha: 0.3,
        specular: 0.0,
        shininess: 32.0,
        transmission: 0.0,
        ior: 1.5,
    }];
    for i in 0..5 {
        for j in 0..4 {
            let k = (i * 4 + j) as f64;
            spheres.push(Sphere {
                center: DVec3::new(i as f64 * 1.1 - 2.2, (j as f64 * 0.7).sin(), j as f64 * 1.3),
                radius: 0.3 + 0.05 * (k % 3.0),
                color: DVec3::new(0.2 + 0.04 * k, 0.9 - 0.03 * k, 0.5),
                alpha: [0.0, 0.5, 0.9, 0.2][j],
                specular: [0.0, 0.8, 0.3, 1.5][i % 4],
                shininess: [32.0, 8.0, 100.0, 2.5][j],
                transmission: 0.0,
                ior: 1.5,
            });
        }
    }
    let lights = (0..35)
        .map(|k| Light {
            position: DVec3::new(
                (k as f64 * 0.9).cos() * 8.0,
                4.0 + (k % 5) as f64,
                -6.0 + k as f64 * 0.2,
            ),
            color: DVec3::splat(0.04),
        })
        .collect();
    Scene {
        width: 61,
        height: 37,
        camera: Camera {
            position: DVec3::new(0.5, 1.5, -6.0),
            look_at: DVec3::new(0.0, 0.0, 1.5),
            up: DVec3::Y,
            fov_y_deg: 55.0,
        },
        max_bounces: 4,
        background: DVec3::new(0.1, 0.2, 0.3),
        ambient: DVec3::splat(0.1),
        lights,
        spheres,
    }
}

fn open(layout: Layout, tweak: impl FnOnce(&mut Options)) -> WgpuBackend {
    let mut options = WgpuBackend::options(layout);
    tweak(&mut options);
    WgpuBackend::open(&options)
        .unwrap_or_else(|e| panic!("wgpu backend requested by this test but not available: {e}"))
}

fn render(b: &mut WgpuBackend, scene: &Scene) -> Result<Image, WgpuError> {
    strata::layered::render(b, &GpuScene::new(scene, scene.max_bounces))
}

/// A tile split (tiles of 37 pixels: pieces of rows; and of 3 rows) renders the very same
/// image as one tile: every stage is per pixel, so only the Params offsets change.
#[test]
fn tile_split_equals_unsplit() {
    let scene = busy_scene();
    for layout in Layout::PAPER {
        let whole = render(&mut open(layout, |_| {}), &scene).unwrap();
        for tile in [37, 3 * 61] {
            let split = render(
                &mut open(layout, |o| o.max_tile_pixels = Some(tile)),
                &scene,
            )
            .unwrap();
            assert!(
                whole == split,
                "{}: tiles of {tile} pixels differ from the unsplit render",
                layout.name()
            );
        }
        // The split the adapter's limits would force, by way of the memory budget: room
        // for about 500 pixels' buffers (partial rows of this 61-pixel-wide image).
        let mut b = open(layout, |o| o.memory_budget = 500 * 200);
        let scene_gpu = GpuScene::new(&scene, scene.max_bounces);
        let tile = b.engine().max_tile_pixels(
            scene_gpu.spheres.len(),
            scene_gpu.lights.len(),
            scene_gpu.params.mask_words,
            scene_gpu.traced_layers(),
        );
        let tile = tile.unwrap();
        assert!(
            tile < 61 * 37,
            "the budget did not split the image (tile {tile})"
        );
        let split = render(&mut b, &scene).unwrap();
        assert!(
            whole == split,
            "{}: budget-split render differs",
            layout.name()
        );
    }
}

/// The incremental and hybrid layouts with a cache of 1 and 7 spheres (21 in the scene:
/// many batches, a partial last one; a prefix and a rest) equal the naive layout exactly:
/// the same spheres are folded in the same order.
#[test]
fn small_workgroup_caches_equal_naive() {
    let scene = busy_scene();
    let naive = render(&mut open(Layout::Naive, |_| {}), &scene).unwrap();
    for layout in [Layout::Incremental, Layout::Hybrid] {
        for cache in [1, 7] {
            let mut b = open(layout, |o| o.max_shared_spheres = Some(cache));
            let image = render(&mut b, &scene).unwrap();
            assert!(
                image == naive,
                "{} with a cache of {cache} differs from naive",
                layout.name()
            );
        }
    }
}

/// A memory budget smaller than one pixel's buffers: a clear error, not a panic.
#[test]
fn budget_below_one_pixel_is_a_clear_error() {
    let scene = busy_scene();
    let err = render(&mut open(Layout::Naive, |o| o.memory_budget = 100), &scene).unwrap_err();
    assert!(
        matches!(err, WgpuError::TileTooSmall { .. }),
        "expected TileTooSmall, got {err}"
    );
    eprintln!("as expected: {err}");
}

/// A scene whose sphere buffer passes the adapter's storage binding limit is refused with
/// the buffer, its size and the limit named, before any buffer is created.
#[test]
fn sphere_buffer_over_the_limit_is_a_clear_error() {
    let b = open(Layout::Naive, |_| {});
    let limit = b.engine().limits().max_storage_buffer_binding_size;
    // Only the count is looked at, so no such list is allocated.
    let spheres = (limit / 48 + 1) as usize;
    let e = b.engine().max_tile_pixels(spheres, 1, 1, 2).unwrap_err();
    assert!(
        matches!(
            e,
            WgpuError::BufferTooLarge {
                buffer: "spheres",
                ..
            }
        ),
        "expected BufferTooLarge for spheres, got {e}"
    );
    eprintln!("as expected: {e}");
}

/// A device lost mid-session (here destroyed, as a driver reset would) gives an error
/// naming the loss at the next render, not a panic.
#[test]
fn lost_device_is_a_clear_error() {
    let scene = busy_scene();
    let mut b = open(Layout::Naive, |_| {});
    render(&mut b, &scene).unwrap();
    b.engine().destroy_device_for_test();
    let err = render(&mut b, &scene).unwrap_err();
    assert!(
        matches!(err, WgpuError::DeviceLost { .. }),
        "expected DeviceLost, got {err}"
    );
    eprintln!("as expected: {err}");
}

/// Backend::device_time after a render, from timestamp queries (where the adapter has
/// them) and from the wall-time fallback; the description says which was used.
#[test]
fn device_time_is_reported() {
    use strata::backend::Backend;
    let scene = busy_scene();
    for timestamps in [true, false] {
        let mut b = open(Layout::Naive, |o| o.timestamps = timestamps);
        assert!(b.device_time().is_none(), "device time before any render");
        render(&mut b, &scene).unwrap();
        let t = b.device_time().expect("device time after a render");
        eprintln!("{} -> {t:?}", b.describe());
        assert!(
            t > std::time::Duration::ZERO,
            "{}: zero device time",
            b.describe()
        );
        let stages = b.stage_times();
        eprintln!("per stage: {stages:?}");
        if timestamps && !b.describe().contains("wall time") {
            let sum: std::time::Duration = stages.iter().map(|(_, d)| *d).sum();
            assert_eq!(sum, t, "the stages' times add up to the device time");
            for stage in [
                "camera",
                "intersect",
                "shadows",
                "lighting",
                "reflect",
                "lerp",
            ] {
                assert!(stages.iter().any(|(l, _)| *l == stage), "{stage} not timed");
            }
        }
        if !timestamps {
            assert!(b.describe().contains("wall time"), "{}", b.describe());
            assert!(stages.is_empty(), "per-stage times without timestamps");
        }
    }
}

/// Past 65,535 spheres (llvmpipe's loop limit per shader invocation, which split every
/// scene of 65,536 or more spheres short, silently), and past 65,535 lights x spheres in
/// shadows (3,000 spheres, 30 lights): wgpu equals the CPU backend to f32 rounding (the
/// drivers' pow and sqrt), in every layout, with lights and a bounce.
#[test]
fn scenes_past_65535_spheres_equal_the_cpu() {
    for (n, lights) in [(70_000, 2), (200_000, 2), (3_000, 30)] {
        let scene = strata_tests::scenes::random_spheres(12, 10, 1, n, lights);
        let cpu = strata_tests::cpu_render(&scene);
        for layout in Layout::PAPER {
            let image = render(&mut open(layout, |_| {}), &scene).unwrap();
            strata_tests::assert_close(
                &format!("{n} spheres, {}", layout.name()),
                &image,
                &cpu,
                1.0,
                // Every pixel within 1/255: the lost spheres the limit caused change a third
                // of them or more; a GPU's fused multiply-adds and its own sum order (CUDA,
                // NVIDIA's Vulkan) differ from the CPU backend's rounding, not by that much.
                1.0 / 255.0,
            );
        }
    }
}

/// The sphere split forced small on any adapter (ranges of a few hundred spheres; a
/// cache of 7 for many batches and a prefix per range): the image is the unsplit one.
#[test]
fn forced_sphere_split_equals_unsplit() {
    let scene = strata_tests::scenes::random_spheres(16, 12, 2, 3_000, 3);
    for layout in Layout::PAPER {
        let whole = render(&mut open(layout, |_| {}), &scene).unwrap();
        for cache in [None, Some(7)] {
            let mut b = open(layout, |o| {
                o.max_loop_iterations = Some(1_000);
                o.max_shared_spheres = cache;
            });
            assert!(b.engine().describe().contains("loops bounded at 1000"));
            let split = render(&mut b, &scene).unwrap();
            assert!(
                whole == split,
                "{} (cache {cache:?}): the split render differs",
                layout.name()
            );
        }
    }
}

/// More lights than a bounded loop can light: refused before any work, naming the bound.
#[test]
fn lights_past_the_loop_budget_are_a_clear_error() {
    let mut scene = strata_tests::scenes::random_spheres(4, 4, 0, 10, 0);
    scene.lights = (0..400)
        .map(|k| Light {
            position: DVec3::new(k as f64, 10.0, -10.0),
            color: DVec3::splat(0.001),
        })
        .collect();
    let err = render(
        &mut open(Layout::Naive, |o| o.max_loop_iterations = Some(1_000)),
        &scene,
    )
    .unwrap_err();
    assert!(
        matches!(err, WgpuError::LoopBudget { lights: 400, .. }),
        "expected LoopBudget, got {err}"
    );
    eprintln!("as expected: {err}");
}

/// A megakernel whose one invocation would loop past a bounded driver's budget (its
/// sphere loops cannot be split into ranges): refused before any work, naming the
/// pipeline; the split pipeline renders the same scene.
#[test]
fn mega_past_the_loop_budget_is_a_clear_error() {
    let scene = strata_tests::scenes::random_spheres(4, 4, 40, 10, 2);
    let mut b = open(Layout::Naive, |o| o.max_loop_iterations = Some(1_000));
    let err = render_pipeline(&mut b, &scene, Pipeline::Mega).expect_err("past the budget");
    assert!(
        matches!(
            err,
            WgpuError::PipelineLoopBudget {
                pipeline: "mega",
                budget: 1_000,
                ..
            }
        ),
        "expected PipelineLoopBudget, got {err}"
    );
    assert!(err.to_string().contains("--pipeline mega"), "{err}");
    render(&mut b, &scene).unwrap();
}

/// `scene` rendered by `b` with `pipeline`, in one session of its own.
fn render_pipeline(
    b: &mut WgpuBackend,
    scene: &Scene,
    pipeline: Pipeline,
) -> Result<Vec<[f32; 3]>, WgpuError> {
    let gpu = GpuScene::new(scene, scene.max_bounces);
    let launch = strata::layered::Launch::of(pipeline);
    let mut session = strata::layered::Session::open(b, &gpu, launch).unwrap();
    let mut out = vec![[0.0f32; 3]; (scene.width * scene.height) as usize];
    session.render(
        b,
        &gpu,
        strata::layered::Pixels::Float(&mut out),
        &|_, _| {},
    )?;
    Ok(out)
}

/// [`render_pipeline`]'s image as the bits of every channel of every pixel.
fn render_bits(b: &mut WgpuBackend, scene: &Scene, pipeline: Pipeline) -> Vec<u32> {
    let out = render_pipeline(b, scene, pipeline).unwrap_or_else(|e| panic!("{pipeline:?}: {e}"));
    out.iter().flatten().map(|c| c.to_bits()).collect()
}

/// The fused pipeline (one dispatch per bounce: bounce_fused.wgsl) gives the split
/// pipeline's image bit for bit in every layout: bounce.wgsl is the split stages'
/// arithmetic in their order, only the hit and the shadow bits stay in registers. On
/// paper51, on scenes without lights, without highlights (the SPECULAR = false
/// pipelines) and with mirrors, with workgroup caches smaller than the scene (many
/// batches; a prefix and a rest) and in tiles of pieces of rows.
#[test]
fn fused_equals_split_bit_for_bit() {
    let busy = busy_scene();
    let mut dark = busy.clone();
    dark.lights.clear();
    let mut dull = busy.clone();
    dull.spheres.iter_mut().for_each(|s| s.specular = 0.0);
    let scenes = [
        ("busy", busy),
        ("no lights", dark),
        ("no highlights", dull),
        ("paper51", scene_file("paper51.toml", 64, 64)),
        ("mirrors", scene_file("mirrors.toml", 80, 60)),
        ("no_lights.toml", scene_file("no_lights.toml", 48, 48)),
    ];
    type Tweak = fn(&mut Options);
    let tweaks: [(&str, Tweak); 3] = [
        ("", |_| {}),
        (", cache of 7", |o| o.max_shared_spheres = Some(7)),
        (", tiles of 37", |o| o.max_tile_pixels = Some(37)),
    ];
    for layout in Layout::ALL {
        for (what, tweak) in tweaks {
            let mut b = open(layout, tweak);
            for (name, scene) in &scenes {
                let split = render_bits(&mut b, scene, Pipeline::Split);
                let fused = render_bits(&mut b, scene, Pipeline::Fused);
                let differ = strata_tests::differing(&split, &fused);
                assert!(
                    differ == 0,
                    "{name}, {}{what}: {differ} of {} channels of the fused image differ \
                     from the split one",
                    layout.name(),
                    split.len()
                );
            }
        }
    }
}

/// A fused bounce whose one invocation would loop past a bounded driver's budget (its
/// sphere loops cannot be split into ranges): refused before any work, naming the
/// pipeline; the split pipeline renders the same scene.
#[test]
fn fused_past_the_loop_budget_is_a_clear_error() {
    let scene = strata_tests::scenes::random_spheres(4, 4, 2, 40, 30);
    for layout in Layout::PAPER {
        let mut b = open(layout, |o| o.max_loop_iterations = Some(1_000));
        let err = render_pipeline(&mut b, &scene, Pipeline::Fused).expect_err("past the budget");
        assert!(
            matches!(
                err,
                WgpuError::PipelineLoopBudget {
                    pipeline: "fused",
                    budget: 1_000,
                    ..
                }
            ),
            "{}: expected PipelineLoopBudget, got {err}",
            layout.name()
        );
        assert!(err.to_string().contains("--pipeline fused"), "{err}");
        render(&mut b, &scene).unwrap();
    }
}
