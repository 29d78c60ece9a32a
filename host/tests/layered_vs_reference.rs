//! The layered CPU backend (Algorithm 3, f32) against the recursive f64 oracle.
//!
//! Tolerance: at least 99.9% of pixels within 1/255 and a small RMSE, not a bound on the
//! max. The layered path is f32: on a smooth pixel it differs from f64 by about 1e-6..1e-5
//! relative (measured: RMSE 2e-7..1.4e-6, max 1e-5..1e-4, the max at a shininess-128
//! highlight where pow amplifies the error of n.h). A pixel whose ray grazes a silhouette
//! or whose shadow ray grazes an occluder can flip to another sphere or shadow state in
//! f32, and then differs by a whole colour; a max bound would reject correct f32
//! renderers, while a wrong stage (normal, offset, weight, order) moves far more than
//! 0.1% of pixels.
//! Measured (96x64 unless noted): mirrors b4 max 1.0e-4, rmse 1.3e-6, 100% within 1/255;
//! inside b6 (80x60) max 1.4e-5, rmse 2.2e-7, 100%; mirrors b30 (64x48) max 1.0e-5,
//! rmse 3.2e-7, 100%; the mirrors scene moved to (3000, -2000, 5000), where an f32 point
//! keeps ~4 decimals: max 5.1e-2, rmse 5.5e-4, 99.967% (2 pixels out).
mod common;

use common::*;
use strata::backend::cpu::CpuBackend;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::{gpu::GpuScene, Scene};

fn measure(name: &str, scene: &Scene) -> Comparison {
    let b = scene.max_bounces;
    let reference = recursive::render(scene, b);
    let layered =
        strata::layered::render(&mut CpuBackend::default(), &GpuScene::new(scene, b)).unwrap();
    let cmp = Comparison::new(&layered, &reference).unwrap();
    eprintln!("layered vs recursive, {name}: {cmp}");
    cmp
}

fn assert_close(name: &str, scene: &Scene, max_rmse: f64) {
    let cmp = measure(name, scene);
    assert!(cmp.max_abs.is_finite(), "{name}: non-finite pixel: {cmp}");
    assert!(cmp.within_1 >= 0.999, "{name}: {cmp}");
    assert!(cmp.rmse <= max_rmse, "{name}: {cmp}");
}

#[test]
fn mirrors_four_bounces() {
    assert_close("mirrors b4", &mirrors(96, 64, 4), 1e-5);
}

#[test]
fn mirrors_no_bounce() {
    assert_close("mirrors b0", &mirrors(96, 64, 0), 1e-5);
}

#[test]
fn mirrors_thirty_bounces() {
    assert_close("mirrors b30", &mirrors(64, 48, 30), 1e-5);
}

#[test]
fn inside_a_mirror_sphere() {
    assert_close("inside b6", &inside(80, 60, 6), 1e-5);
}

#[test]
fn far_from_the_origin() {
    // f32 holds a point near 5000 to ~5e-4, so the smooth error grows with it.
    let scene = translated(mirrors(96, 64, 4), v(3000.0, -2000.0, 5000.0));
    assert_close("far", &scene, 2e-3);
}

#[test]
fn tiles_do_not_change_the_image() {
    // Odd sizes, so the reference's row/column order and the layered pixel index agree
    // only if both map (px, py) the same way.
    assert_close("mirrors 37x23", &mirrors(37, 23, 3), 1e-5);
}

/// The progress callback counts every bounce of every tile and each tile's read-back,
/// in order, ending at the total, and the image is the one `render` gives.
#[test]
fn progress_reaches_the_total() {
    let scene = strata::scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/mirrors.toml"
    )))
    .unwrap();
    let gpu = GpuScene::new(&scene, scene.max_bounces);
    let seen = std::cell::RefCell::new(Vec::new());
    let (image, _) =
        strata::layered::render_progress(&mut CpuBackend::default(), &gpu, &|done, total| {
            seen.borrow_mut().push((done, total))
        })
        .unwrap();
    let seen = seen.into_inner();
    // One tile on the CPU: one step per traced layer, then the read-back.
    let total = gpu.traced_layers() as u64 + 1;
    let want: Vec<(u64, u64)> = (1..=total).map(|d| (d, total)).collect();
    assert_eq!(seen, want);
    assert_eq!(
        image,
        strata::layered::render(&mut CpuBackend::default(), &gpu).unwrap()
    );
}
