//! The bvh layout: the hierarchy's structure, its traversal against the plain sphere loop
//! (closest hit and shadow rays, ties included), the CPU layout's images against the naive
//! layout's bit for bit, and the f64 reference through the hierarchy against the
//! reference over every sphere.

use glam::DVec3;
use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::bvh::MAX_DEPTH;
use strata::reference::recursive::{render_in, Search};
use strata::scene::{balls, gpu::GpuScene, random, Light, Scene, Sphere};
use strata_kernels::intersect::SphereTest;
use strata_kernels::{bvh, camera, intersect, reflect, shadows, Ray, PRECISION_F32, PRECISION_F64};

fn small(mut s: Scene, side: u32) -> Scene {
    s.width = side;
    s.height = side;
    s
}

/// Sphere pairs at the very same place and size, told apart by colour: every hit on a
/// pair must go to its lower index, wherever the build put the two.
fn twins() -> Scene {
    let mut s = random::generate(200, 11);
    let n = s.spheres.len();
    for i in 0..n {
        let mut twin = s.spheres[i];
        twin.color = DVec3::new(1.0, 0.0, 1.0);
        s.spheres.push(twin);
    }
    // A few concentric spheres (identical centroids) too.
    for k in 0..20 {
        s.spheres.push(Sphere {
            center: DVec3::new(0.3, -0.2, 0.1),
            radius: 0.05 + 0.01 * k as f64,
            ..s.spheres[0]
        });
    }
    s
}

fn scenes() -> Vec<(String, Scene)> {
    let mut v: Vec<_> = (1..=3)
        .map(|n| (format!("balls {n}"), small(balls::generate(n, false), 48)))
        .collect();
    v.push((
        "balls 2 + floor".into(),
        small(balls::generate(2, true), 48),
    ));
    v.push(("random 2000".into(), small(random::generate(2000, 5), 48)));
    v.push(("twins".into(), small(twins(), 48)));
    v
}

#[test]
fn every_sphere_is_in_exactly_one_leaf_inside_its_box() {
    for (name, scene) in scenes() {
        let gpu = GpuScene::new(&scene, 3);
        let b = gpu.bvh();
        let mut seen = vec![0u32; gpu.spheres.len()];
        for id in &b.ids {
            seen[*id as usize] += 1;
        }
        assert!(
            seen.iter().all(|&c| c == 1),
            "{name}: ids are a permutation"
        );
        assert!(b.depth() <= MAX_DEPTH, "{name}: depth {}", b.depth());
        for node in b.nodes.iter().filter(|n| n.count > 0) {
            for k in node.index..node.index + node.count {
                let s = &b.spheres[k as usize];
                assert_eq!(s.center, gpu.spheres[b.ids[k as usize] as usize].center);
                for a in 0..3 {
                    assert!(node.min[a] <= s.center[a] - s.radius, "{name}");
                    assert!(node.max[a] >= s.center[a] + s.radius, "{name}");
                }
            }
        }
    }
}

/// The escape index of each node is the node after its subtree in depth-first order (or
/// the end past the root's), so the stackless walk that follows it visits every node of
/// a box it enters.
#[test]
fn every_escape_is_the_node_after_its_subtree() {
    fn size(nodes: &[strata_kernels::BvhNode], i: usize) -> usize {
        match nodes[i].count {
            0 => 1 + size(nodes, i + 1) + size(nodes, nodes[i].index as usize),
            _ => 1,
        }
    }
    for (name, scene) in scenes() {
        let b = GpuScene::new(&scene, 3).bvh();
        assert_eq!(b.escape.len(), b.nodes.len(), "{name}");
        for i in 0..b.nodes.len() {
            let after = i + size(&b.nodes, i);
            let want = match after < b.nodes.len() {
                true => after as u32,
                false => bvh::BVH_END,
            };
            assert_eq!(b.escape[i], want, "{name}: node {i}");
        }
    }
}

#[test]
fn bvh_stays_within_the_memory_target() {
    let scene = balls::generate(4, false);
    let b = GpuScene::new(&scene, 3).bvh();
    let per_sphere = b.bytes() as f64 / scene.spheres.len() as f64;
    assert!(per_sphere <= 64.0, "{per_sphere} bytes per sphere");
}

/// Primary rays and the rays of two bounces, with the kernels' own stages.
fn rays(gpu: &GpuScene) -> Vec<Ray> {
    let p = &gpu.params;
    let mut out = Vec::new();
    let mut rays: Vec<Ray> = (0..p.width * p.height)
        .map(|i| camera::primary_ray(p, i % p.width, i / p.width))
        .collect();
    for _ in 0..3 {
        out.extend_from_slice(&rays);
        rays = rays
            .iter()
            .map(|r| reflect::bounce(r, &intersect::closest_hit(r, &gpu.spheres), &gpu.spheres))
            .collect();
    }
    out
}

#[test]
fn traversal_finds_the_hits_and_shadows_of_the_sphere_loop() {
    for (name, scene) in scenes() {
        let gpu = GpuScene::new(&scene, 3);
        let b = gpu.bvh();
        let mut hits = 0;
        // In either precision the hierarchy's f32 boxes cull no sphere the test reports.
        for precision in [PRECISION_F32, PRECISION_F64] {
            let test = SphereTest {
                precision,
                ..SphereTest::ROBUST
            };
            for ray in rays(&gpu) {
                let want = intersect::closest_hit_by(test, &ray, &gpu.spheres);
                let got =
                    bvh::closest_hit(precision, &ray, &b.nodes, &b.spheres, &b.ids, &gpu.spheres);
                assert_eq!(got, want, "{name} precision {precision}: {ray:?}");
                let stackless = bvh::closest_hit_stackless(
                    precision,
                    &ray,
                    &b.nodes,
                    &b.escape,
                    &b.spheres,
                    &b.ids,
                    &gpu.spheres,
                );
                assert_eq!(
                    stackless, want,
                    "{name} precision {precision} stackless: {ray:?}"
                );
                hits += (want.sphere != strata_kernels::NO_HIT) as usize;
                let want = shadows::visibility_word_by(test, &want, &gpu.spheres, &gpu.lights);
                let got = bvh::visibility_word(
                    precision,
                    &got,
                    &b.nodes,
                    &b.spheres,
                    &gpu.spheres,
                    &gpu.lights,
                );
                assert_eq!(got, want, "{name} precision {precision}: {ray:?}");
                let stackless = bvh::visibility_word_stackless(
                    precision,
                    &stackless,
                    &b.nodes,
                    &b.escape,
                    &b.spheres,
                    &gpu.spheres,
                    &gpu.lights,
                );
                assert_eq!(
                    stackless, want,
                    "{name} precision {precision} stackless: {ray:?}"
                );
            }
        }
        assert!(hits > 0, "{name}: no ray hit anything");
    }
}

#[test]
fn cpu_bvh_layout_equals_the_naive_layout_bit_for_bit() {
    let mut all = scenes();
    all.push(("balls 4".into(), small(balls::generate(4, false), 40)));
    for (name, scene) in all {
        let gpu = GpuScene::new(&scene, 3);
        let mut naive = AnyBackend::open(BackendKind::Cpu, Layout::Naive).unwrap();
        let mut tree = AnyBackend::open(BackendKind::Cpu, Layout::Bvh).unwrap();
        let a = naive.render(&gpu).unwrap();
        let b = tree.render(&gpu).unwrap();
        assert!(a == b, "{name}: bvh image differs from naive");
    }
}

#[test]
fn reference_through_the_bvh_equals_the_reference_over_every_sphere() {
    for (name, scene) in scenes() {
        let gpu = GpuScene::new(&scene, 3);
        let b = gpu.bvh();
        let all = render_in(&scene, 3, Search::All);
        let culled = render_in(&scene, 3, Search::Bvh(&b));
        assert!(all == culled, "{name}: reference differs through the bvh");
    }
}

#[test]
fn the_twins_show_their_lower_index() {
    // Only the magenta twins come after the originals: a frame with no magenta pixel
    // means every tie went to the lower index.
    let mut scene = small(twins(), 48);
    scene.lights = vec![Light {
        position: DVec3::new(0.0, 0.0, -5.0),
        color: DVec3::ONE,
    }];
    let gpu = GpuScene::new(&scene, 0);
    let image = AnyBackend::open(BackendKind::Cpu, Layout::Bvh)
        .unwrap()
        .render(&gpu)
        .unwrap();
    let naive = AnyBackend::open(BackendKind::Cpu, Layout::Naive)
        .unwrap()
        .render(&gpu)
        .unwrap();
    assert!(image == naive);
    let b = gpu.bvh();
    let twin_hits = (0..48 * 48)
        .map(|i| camera::primary_ray(&gpu.params, i % 48, i / 48))
        .map(|r| {
            bvh::closest_hit(
                PRECISION_F32,
                &r,
                &b.nodes,
                &b.spheres,
                &b.ids,
                &gpu.spheres,
            )
        })
        .filter(|h| (200..400).contains(&h.sphere))
        .count();
    assert_eq!(twin_hits, 0);
}

#[test]
fn auto_takes_bvh_from_each_backends_threshold() {
    use strata::backend::{
        choose_layout, LayoutChoice, CPU_BVH_MIN_SPHERES, CUDA_BVH_MIN_SPHERES,
        WGPU_BVH_MIN_SPHERES,
    };
    for (kind, min) in [
        (BackendKind::Cpu, CPU_BVH_MIN_SPHERES),
        (BackendKind::Cuda, CUDA_BVH_MIN_SPHERES),
        (BackendKind::Wgpu, WGPU_BVH_MIN_SPHERES),
    ] {
        assert_eq!(choose_layout(kind, min - 1).0, Layout::Naive, "{kind:?}");
        assert_eq!(choose_layout(kind, min).0, Layout::Bvh, "{kind:?}");
        assert_eq!(LayoutChoice::Auto.resolve(kind, min).name(), "bvh");
    }
}
