//! Forward accumulation (`--accumulate forward`) and the megakernel (`--pipeline mega`)
//! against the layer stack and the f64 reference, on every backend; and the memory of a
//! forward session, which must not grow with the bounces.
//!
//! Forward and stack are the same sum in another order (kernels-ptx/src/stages/
//! accumulate.rs), so they agree to rounding, which grows with the number of layers
//! summed: measured on the CPU and lavapipe, at most 1.2e-7 apart on the scenes of
//! scenes/ and 1.2e-5 after 1000 bounces, where a pixel's 1/255 is 3.9e-3. The bound
//! below (4 f32 epsilons per layer, at least 8 layers' worth) leaves room for a GPU's own
//! rounding and still fails at a real difference (a lost or doubled layer moves pixels by
//! far more).

use strata::backend::{Accumulate, AnyBackend, BackendKind, Layout, Pipeline};
use strata::image_io::Image;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::{self, gpu::GpuScene, Scene};
use strata_tests::{backend_test, scene_files};

/// Forward and stack apart by at most this on any pixel of a scene of `layers` layers.
fn rounding(layers: u32) -> f64 {
    layers.max(8) as f64 * 4.0 * f32::EPSILON as f64
}

/// The closed mirror room of scenes/extra/deep_256_b1000.toml, `size` pixels square:
/// no ray leaves it, so every bounce is traced for every pixel.
fn deep(size: u32, bounces: u32) -> Scene {
    let text = include_str!("../../scenes/extra/deep_256_b1000.toml");
    let mut s = scene::parse(text, "deep_256_b1000.toml").unwrap();
    s.width = size;
    s.height = size;
    s.max_bounces = bounces;
    s
}

fn render(b: &mut AnyBackend, gpu: &GpuScene, pipeline: Pipeline, acc: Accumulate) -> Image {
    b.set_pipeline(pipeline).unwrap();
    b.set_accumulate(acc);
    let image = b.render(gpu).unwrap();
    b.set_pipeline(Pipeline::Split).unwrap();
    b.set_accumulate(Accumulate::Stack);
    image
}

/// Forward, the fused pipeline composited forward and the megakernel within rounding of
/// the stack, all within 1/255 of the reference on >= 99.9% of the pixels.
fn agree(b: &mut AnyBackend, name: &str, s: &Scene, reference: &Image) -> Vec<String> {
    let gpu = GpuScene::new(s, s.max_bounces);
    let stack = render(b, &gpu, Pipeline::Split, Accumulate::Stack);
    let forward = render(b, &gpu, Pipeline::Split, Accumulate::Forward);
    let mega = render(b, &gpu, Pipeline::Mega, Accumulate::Forward);
    let fused = render(b, &gpu, Pipeline::Fused, Accumulate::Forward);
    let runs = vec![
        ("forward", forward),
        ("mega", mega),
        ("fused forward", fused),
    ];
    let mut failures = Vec::new();
    let bound = rounding(gpu.traced_layers());
    let to_stack = |image: &Image| Comparison::new(image, &stack).unwrap();
    let to_ref = |image: &Image| Comparison::new(image, reference).unwrap();
    let r = to_ref(&stack);
    eprintln!("{}: {name}: stack vs reference: {r}", b.describe());
    if !(r.max_abs.is_finite() && r.within_1 >= 0.999) {
        failures.push(format!("{name}: stack vs reference: {r}"));
    }
    for (what, image) in &runs {
        let (d, r) = (to_stack(image), to_ref(image));
        eprintln!(
            "{}: {name}: {what} vs stack: {d}; vs reference: {r}",
            b.describe()
        );
        if d.max_abs.is_nan() || d.max_abs > bound {
            failures.push(format!("{name}: {what} vs stack: {d}"));
        }
        if !(r.max_abs.is_finite() && r.within_1 >= 0.999) {
            failures.push(format!("{name}: {what} vs reference: {r}"));
        }
    }
    failures
}

/// The reference of `name`, rendered once per test binary (the backends' arms share it).
fn reference(name: &str, s: &Scene) -> Image {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<String, Image>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(img) = cache.lock().unwrap().get(name) {
        return img.clone();
    }
    let img = recursive::render(s, s.max_bounces);
    cache.lock().unwrap().insert(name.to_owned(), img.clone());
    img
}

backend_test!(forward_agrees_with_stack_and_reference, |backend| {
    let mut failures = Vec::new();
    for path in scene_files() {
        let s = scene::load(&path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        failures.extend(agree(backend, &name, &s, &reference(&name, &s)));
    }
    // Deep: 1000 bounces in the closed room, small enough for a 1001-layer stack.
    let (name, s) = ("deep 24x24 b1000", deep(24, 1000));
    failures.extend(agree(backend, name, &s, &reference(name, &s)));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
});

backend_test!(mega_with_stack_is_refused_and_auto_resolves, |backend| {
    let err = strata::backend::check_modes(Pipeline::Mega, Accumulate::Stack).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("--pipeline mega") && msg.contains("--accumulate stack"),
        "{msg}"
    );
    // A small scene's stack fits whole on every backend: auto takes the stack, and says
    // why; the image is the stack's bit for bit.
    let s = deep(16, 4);
    let gpu = GpuScene::new(&s, s.max_bounces);
    let stack = render(backend, &gpu, Pipeline::Split, Accumulate::Stack);
    backend.set_accumulate(Accumulate::Auto);
    let auto = backend.render(&gpu).unwrap();
    let (chosen, why) = backend.accumulate_chosen().unwrap();
    assert_eq!(chosen, Accumulate::Stack);
    assert!(why.is_some_and(|w| w.contains("fits")));
    assert!(auto == stack);
});

/// The bytes a CPU session allocates for `bounces` bounces of the deep room, composited as
/// `acc`: what the session's frame, layers and image hold (their allocations, counted).
fn session_bytes(acc: Accumulate, pipeline: Pipeline, bounces: u32) -> u64 {
    let mut b = strata_tests::open(BackendKind::Cpu, Layout::Naive);
    b.set_pipeline(pipeline).unwrap();
    b.set_accumulate(acc);
    let s = deep(32, bounces);
    b.render(&GpuScene::new(&s, bounces)).unwrap();
    b.session_bytes().unwrap()
}

/// Issue 10's "a small scene with 1000 bounces runs in memory that does not grow with the
/// bounces": forward (and mega) sessions allocate the same bytes at 10 and 1000 bounces,
/// the stack's grow by a layer per bounce (which shows that the count can see growth).
#[test]
fn forward_memory_does_not_grow_with_bounces() {
    let texels = 32 * 32 * 16;
    for pipeline in [Pipeline::Split, Pipeline::Fused, Pipeline::Mega] {
        let (few, many) = (
            session_bytes(Accumulate::Forward, pipeline, 10),
            session_bytes(Accumulate::Forward, pipeline, 1000),
        );
        eprintln!("{pipeline:?} forward: {few} bytes at 10 bounces, {many} at 1000");
        assert_eq!(
            few, many,
            "{pipeline:?}: forward memory grew with the bounces"
        );
    }
    let (few, many) = (
        session_bytes(Accumulate::Stack, Pipeline::Split, 10),
        session_bytes(Accumulate::Stack, Pipeline::Split, 1000),
    );
    eprintln!("stack: {few} bytes at 10 bounces, {many} at 1000");
    assert_eq!(
        many - few,
        990 * texels,
        "the stack holds one layer per bounce"
    );
}
