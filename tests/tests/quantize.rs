//! The 8-bit read-back (`Backend::read_rgb8`) quantises exactly as the host does (SPEC
//! "Output"; the GPU backends convert on the device), on values a render seldom lands on:
//! each side of every half level, 0 and 1 and their neighbours, out of range, infinite
//! and NaN.

use strata::backend::cpu::CpuBackend;
use strata::backend::{Backend, Layout};
use strata::image_io::to_u8;
use strata::scene::gpu::GpuScene;
use strata_kernels::{Params, Texel};
use strata_tests::scenes::field;

fn edge_texels() -> Vec<Texel> {
    let mut values = vec![
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -1.0,
        -0.0,
        0.0,
        f32::MIN_POSITIVE,
        1.0,
        f32::from_bits(1.0f32.to_bits() - 1),
        1.0 + f32::EPSILON,
        2.0,
        f32::MAX,
    ];
    for k in 0..=255u32 {
        let half = (k as f32 + 0.5) / 255.0;
        values.extend([
            half,
            f32::from_bits(half.to_bits() - 1),
            f32::from_bits(half.to_bits() + 1),
            k as f32 / 255.0,
        ]);
    }
    values
        .chunks(3)
        .map(|c| {
            let at = |i: usize| c.get(i).copied().unwrap_or(0.5);
            [at(0), at(1), at(2), 1.0]
        })
        .collect()
}

/// Every tile width from n - 3 to n, so that the packed 8-bit image's last word holds 1,
/// 2, 3 and 4 bytes of pixels.
fn check<B: Backend>(b: &mut B) {
    let texels = edge_texels();
    let n = texels.len() as u32;
    let scene = field(n, 1, 1, 2, 1);
    let gpu = GpuScene::new(&scene, scene.max_bounces);
    let mut frame = b.begin(&gpu, n as u64).unwrap();
    let mut image = b.new_layer(&frame).unwrap();
    for width in n - 3..=n {
        let params = Params {
            tile_x: 0,
            tile_y: 0,
            tile_width: width,
            tile_height: 1,
            ..gpu.params
        };
        b.set_tile(&mut frame, &params).unwrap();
        b.write_layer(&mut frame, &mut image, &texels).unwrap();
        let mut got = vec![[0u8; 3]; width as usize];
        b.read_rgb8(&mut frame, &image, &mut got).unwrap();
        for (t, g) in texels.iter().zip(&got) {
            assert_eq!(
                *g,
                [t[0], t[1], t[2]].map(to_u8),
                "texel {t:?}, width {width}"
            );
        }
    }
}

#[test]
fn cpu() {
    check(&mut CpuBackend { bvh: false });
}

#[test]
fn wgpu() {
    use strata::backend::wgpu::WgpuBackend;
    check(&mut WgpuBackend::open(&WgpuBackend::options(Layout::Naive)).unwrap());
}

#[test]
#[ignore = "needs a CUDA GPU: ci/gpu-check.sh runs it with --include-ignored"]
fn cuda() {
    use strata::backend::cuda::{CudaBackend, CudaOptions};
    check(&mut CudaBackend::open(Layout::Naive, CudaOptions::from_env()).unwrap());
}
