//! Algorithm 2 (naive) against Algorithms 1 and 3: it is wrong wherever a reflection
//! chain has two hits, and agrees wherever the order of folding cannot matter.
mod common;

use common::*;
use strata::backend::cpu::CpuBackend;
use strata::metrics::Comparison;
use strata::reference::{naive, recursive};
use strata::scene::{gpu::GpuScene, Scene};

fn renders(scene: &Scene) -> (strata::image_io::Image, strata::image_io::Image) {
    let b = scene.max_bounces;
    let gpu = GpuScene::new(scene, b);
    (
        naive::render(&gpu),
        strata::layered::render(&mut CpuBackend::default(), &gpu).unwrap(),
    )
}

#[test]
fn naive_is_wrong_on_a_reflective_scene() {
    let scene = mirrors(96, 64, 4);
    let (naive, _) = renders(&scene);
    let reference = recursive::render(&scene, 4);
    let cmp = Comparison::new(&naive, &reference).unwrap();
    eprintln!("naive vs recursive, mirrors b4: {cmp}");
    // Measured: max 0.41, rmse 0.18 (PSNR 14.8 dB), 0.23% of pixels within 1/255 (the
    // floor and mirrors reflect something nearly everywhere). The f32 error is ~1e-6.
    assert!(cmp.max_abs > 0.3, "{cmp}");
    assert!(cmp.rmse > 0.03, "{cmp}");
    assert!(cmp.within_1 < 0.8, "{cmp}");
}

#[test]
fn naive_equals_layered_without_bounces() {
    // With one layer both compute (1 - a) local + a * 0 by the same stage calls. Black
    // background: naive writes black for a primary miss, the others the background.
    let mut scene = mirrors(96, 64, 0);
    scene.background = v(0.0, 0.0, 0.0);
    let (naive, layered) = renders(&scene);
    assert_eq!(naive, layered);
    let cmp = Comparison::new(&naive, &recursive::render(&scene, 0)).unwrap();
    eprintln!("naive vs recursive, mirrors b0: {cmp}");
    assert!(cmp.within_1 >= 0.999 && cmp.rmse < 1e-5, "{cmp}");
}

#[test]
fn naive_equals_layered_when_alpha_is_zero_and_reflections_escape() {
    // Every alpha 0 makes the reflected colour weigh nothing, but naive still overwrites
    // the pixel with the next hit's local colour: it agrees only where every reflected
    // ray escapes. Here one convex sphere, whose reflections always leave the scene, under
    // several bounces; a background colour to show it is ignored like in Algorithm 1.
    let scene = Scene {
        max_bounces: 5,
        background: v(0.0, 0.0, 0.0),
        ..axis_scene(
            48,
            32,
            vec![shiny(
                sphere(v(0.3, -0.2, 4.0), 2.0, v(0.7, 0.4, 0.2), 0.0),
                0.5,
                16.0,
            )],
            vec![light(v(3.0, 4.0, -1.0), v(1.0, 0.9, 0.8))],
        )
    };
    let (naive, layered) = renders(&scene);
    assert_eq!(naive, layered);
    let cmp = Comparison::new(&naive, &recursive::render(&scene, 5)).unwrap();
    assert!(cmp.within_1 >= 0.999 && cmp.rmse < 1e-5, "{cmp}");
}

#[test]
fn naive_differs_with_alpha_zero_once_reflections_hit() {
    // The same rule without escaping reflections: with every alpha 0 the layered and
    // recursive images are just the primary local colour, naive the last hit's.
    let scene = with_alpha(mirrors(96, 64, 3), 0.0);
    let (naive, layered) = renders(&scene);
    let reference = recursive::render(&scene, 3);
    let good = Comparison::new(&layered, &reference).unwrap();
    let bad = Comparison::new(&naive, &reference).unwrap();
    eprintln!("alpha 0, b3: layered {good}\nalpha 0, b3: naive {bad}");
    assert!(good.within_1 >= 0.999, "{good}");
    assert!(bad.within_1 < 0.9 && bad.max_abs > 0.1, "{bad}");
}
