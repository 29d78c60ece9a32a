//! The output encoding stage (`render --encode`, `--exposure`; kernels-ptx/src/stages/
//! encode.rs, encode.wgsl and the CUDA `encode` entry) on every backend: the 8-bit image
//! of sRGB or of an exposure is the host's encoding of the linear float image the same
//! backend renders, and the default (linear, exposure 1) runs no stage and stays the
//! linear image bit for bit.

use strata::backend::AnyBackend;
use strata::image_io::to_u8;
use strata::scene::gpu::GpuScene;
use strata_kernels::stages::encode;
use strata_kernels::{ENCODE_LINEAR, ENCODE_SRGB};
use strata_tests::backend_test;
use strata_tests::scenes::field;

/// The sRGB transfer function in f64 (IEC 61966-2-1), independent of the stage's f32.
fn srgb_f64(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The linear float image and the 8-bit image of `gpu` with its output encoding set to
/// `encode` and `exposure`.
fn images(b: &mut AnyBackend, encode: u32, exposure: f32) -> (Vec<[f32; 3]>, Vec<[u8; 3]>) {
    let scene = field(61, 37, 3, 24, 2);
    let linear = GpuScene::new(&scene, scene.max_bounces);
    let float = b.render(&linear).unwrap().pixels;
    let mut gpu = GpuScene::new(&scene, scene.max_bounces);
    gpu.params.encode = encode;
    gpu.params.exposure = exposure;
    let rgb8 = b.render_rgb8_timed(&gpu).unwrap().0.pixels;
    (float, rgb8)
}

/// Every channel of `got` within one 8-bit level of `want`'s; returns how many differ.
fn within_a_level(got: &[[u8; 3]], want: &[[u8; 3]]) -> usize {
    assert_eq!(got.len(), want.len());
    let mut differ = 0;
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for k in 0..3 {
            let d = (g[k] as i32 - w[k] as i32).abs();
            assert!(d <= 1, "pixel {i} channel {k}: {} against {}", g[k], w[k]);
            differ += (d > 0) as usize;
        }
    }
    differ
}

backend_test!(srgb_is_the_hosts_encoding_of_the_linear_image, |b| {
    let (float, rgb8) = images(b, ENCODE_SRGB, 1.0);
    // The host's f32 stage function on the same floats: what the CPU backend computes.
    let p = GpuScene::new(&field(1, 1, 1, 1, 1), 1).params;
    let p = strata_kernels::Params {
        encode: ENCODE_SRGB,
        ..p
    };
    let same_fn: Vec<[u8; 3]> = float
        .iter()
        .map(|c| {
            let t = encode::encode(&p, [c[0], c[1], c[2], 1.0]);
            [t[0], t[1], t[2]].map(to_u8)
        })
        .collect();
    // The independent f64 formula: within a level where the f32 rounding (and a GPU's
    // pow) lands on the other side of a half level.
    let f64_formula: Vec<[u8; 3]> = float
        .iter()
        .map(|c| c.map(|c| to_u8(srgb_f64(c as f64) as f32)))
        .collect();
    within_a_level(&rgb8, &f64_formula);
    if b.kind() == strata::backend::BackendKind::Cpu {
        // The same function on the same floats: bit for bit.
        assert_eq!(rgb8, same_fn);
    } else {
        within_a_level(&rgb8, &same_fn);
    }
    // The stage ran: sRGB lifts every mid-tone, so the image is not the linear one.
    let linear: Vec<[u8; 3]> = float.iter().map(|c| c.map(to_u8)).collect();
    assert!(rgb8.iter().zip(&linear).filter(|(s, l)| s != l).count() > float.len() / 4);
});

backend_test!(exposure_scales_before_quantising, |b| {
    // Two stops: a factor of 4, exact in f32, so the product is the same on every backend.
    let (float, rgb8) = images(b, ENCODE_LINEAR, 4.0);
    let want: Vec<[u8; 3]> = float.iter().map(|c| c.map(|c| to_u8(c * 4.0))).collect();
    assert_eq!(rgb8, want);
});

backend_test!(linear_at_exposure_one_is_the_linear_image, |b| {
    let (float, rgb8) = images(b, ENCODE_LINEAR, 1.0);
    let want: Vec<[u8; 3]> = float.iter().map(|c| c.map(to_u8)).collect();
    assert_eq!(rgb8, want);
});
