//! Facts about a scene that `strata info`, the scene tests and scenes/README.md report:
//! bounds, and how many primary rays hit, computed with the very kernel code the layered
//! backends run (f32 camera and intersection), so the figure is what they will see.

use glam::DVec3;
use rayon::prelude::*;
use strata_kernels::math::Vec3;
use strata_kernels::{bvh::closest_hit, camera::primary_ray, NO_HIT};

use super::gpu::GpuScene;
use super::Scene;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    fn around(mut points: impl Iterator<Item = (DVec3, f64)>) -> Option<Aabb> {
        let (c, r) = points.next()?;
        let first = Aabb {
            min: c - DVec3::splat(r),
            max: c + DVec3::splat(r),
        };
        Some(points.fold(first, |b, (c, r)| Aabb {
            min: b.min.min(c - DVec3::splat(r)),
            max: b.max.max(c + DVec3::splat(r)),
        }))
    }
}

/// The box around every sphere (a validated scene has at least one).
pub fn sphere_bounds(scene: &Scene) -> Aabb {
    Aabb::around(scene.spheres.iter().map(|s| (s.center, s.radius)))
        .expect("a validated scene has a sphere")
}

/// The box around the lights' positions, None without lights.
pub fn light_bounds(scene: &Scene) -> Option<Aabb> {
    Aabb::around(scene.lights.iter().map(|l| (l.position, 0.0)))
}

/// Indices of the spheres that strictly contain `p`, decided as the f32 backends decide
/// it: |p - c|^2 < r^2 on the values rounded to f32, the sign of the numerator of
/// intersect's near root, so a sphere listed here is one a ray from `p` leaves.
pub fn spheres_containing(scene: &Scene, p: DVec3) -> Vec<usize> {
    let gpu = GpuScene::new(scene, 0);
    let p = Vec3::new(p.x as f32, p.y as f32, p.z as f32);
    gpu.spheres
        .iter()
        .enumerate()
        .filter(|(_, s)| (p - Vec3::from_array(s.center)).length_squared() < s.radius * s.radius)
        .map(|(i, _)| i)
        .collect()
}

/// Where the primary rays (one per pixel centre) first land.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimaryHits {
    /// Rays whose closest hit is sphere i.
    pub per_sphere: Vec<u64>,
    pub misses: u64,
}

impl PrimaryHits {
    pub fn rays(&self) -> u64 {
        self.misses + self.per_sphere.iter().sum::<u64>()
    }

    /// Fraction of primary rays that hit any sphere.
    pub fn hit_fraction(&self) -> f64 {
        1.0 - self.misses as f64 / self.rays() as f64
    }
}

pub fn primary_hits(scene: &Scene) -> PrimaryHits {
    primary_hits_in(&GpuScene::new(scene, scene.max_bounces))
}

/// [`primary_hits`] of a scene already in kernel form (whose hierarchy may be built).
pub fn primary_hits_in(gpu: &GpuScene) -> PrimaryHits {
    let n = gpu.spheres.len();
    let (width, height) = (gpu.params.width, gpu.params.height);
    // Through the hierarchy: the very hits of the sphere loop (see kernels-ptx bvh.rs),
    // at a cost that a 600,000-sphere scene can afford.
    let bvh = gpu.bvh();
    // One count vector per rayon job, not per row: a row's vector is as long as the
    // sphere list.
    let count_row = |mut counts: Vec<u64>, py: u32| {
        for px in 0..width {
            let ray = primary_ray(&gpu.params, px, py);
            let hit = closest_hit(
                gpu.params.test_precision,
                &ray,
                &bvh.nodes,
                &bvh.spheres,
                &bvh.ids,
                &gpu.spheres,
            );
            let slot = if hit.sphere == NO_HIT {
                n
            } else {
                hit.sphere as usize
            };
            counts[slot] += 1;
        }
        counts
    };
    let counts = (0..height)
        .into_par_iter()
        .fold(|| vec![0u64; n + 1], count_row)
        .reduce(
            || vec![0u64; n + 1],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                a
            },
        );
    PrimaryHits {
        per_sphere: counts[..n].to_vec(),
        misses: counts[n],
    }
}
