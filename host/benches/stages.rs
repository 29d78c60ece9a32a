//! The CPU stages of Algorithm 3 on paper51's spheres and lights, one pixel's work at a
//! time, and whole small frames of the layered CPU backend and the reference. Built by
//! CI (`cargo bench --no-run`), timed only when run by hand: `cargo bench -p strata`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::reference::recursive;
use strata::scene::gpu::GpuScene;
use strata::scene::{paper51, parse};
use strata_kernels::{camera, intersect, lighting, reflect, shadows};

fn stages(c: &mut Criterion) {
    let mut scene = parse(&paper51::generate(), "paper51").expect("paper51 parses");
    let gpu = GpuScene::new(&scene, scene.max_bounces);
    let p = gpu.params;
    let rays: Vec<_> = (0..64)
        .map(|i| camera::primary_ray(&p, 200 + i, 256))
        .collect();
    let hits: Vec<_> = rays
        .iter()
        .map(|r| intersect::closest_hit(r, &gpu.spheres))
        .collect();
    c.bench_function("camera: 64 primary rays", |b| {
        b.iter(|| {
            (0..64)
                .map(|i| camera::primary_ray(black_box(&p), 200 + i, 256).dir[0])
                .sum::<f32>()
        })
    });
    c.bench_function("intersect: 64 rays x 51 spheres", |b| {
        b.iter(|| {
            rays.iter()
                .map(|r| intersect::closest_hit(black_box(r), &gpu.spheres).t)
                .sum::<f32>()
        })
    });
    c.bench_function("shadows: 64 hits x 3 lights", |b| {
        b.iter(|| {
            hits.iter()
                .map(|h| shadows::visibility_word(black_box(h), &gpu.spheres, &gpu.lights))
                .fold(0, |a, w| a ^ w)
        })
    });
    c.bench_function("lighting: 64 hits", |b| {
        b.iter(|| {
            rays.iter()
                .zip(&hits)
                .map(|(r, h)| {
                    lighting::shade(&p, r, black_box(h), &gpu.spheres, &gpu.lights, &[7])[0]
                })
                .sum::<f32>()
        })
    });
    c.bench_function("reflect: 64 rays", |b| {
        b.iter(|| {
            rays.iter()
                .zip(&hits)
                .map(|(r, h)| reflect::bounce(black_box(r), h, &gpu.spheres).dir[0])
                .sum::<f32>()
        })
    });
    scene.width = 64;
    scene.height = 64;
    let small = GpuScene::new(&scene, scene.max_bounces);
    let mut cpu = AnyBackend::open(BackendKind::Cpu, Layout::Naive).expect("the CPU backend opens");
    let mut group = c.benchmark_group("frame 64x64");
    group.sample_size(20);
    group.bench_function("layered cpu", |b| {
        b.iter(|| cpu.render(black_box(&small)).unwrap())
    });
    group.bench_function("recursive f64", |b| {
        b.iter(|| recursive::render(black_box(&scene), scene.max_bounces))
    });
    group.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
