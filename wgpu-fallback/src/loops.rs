//! The loop budget: how many spheres one intersect or shadows dispatch may fold where the
//! driver bounds the loop iterations of a shader invocation.
//!
//! Mesa's llvmpipe (lavapipe, the Vulkan driver of a machine without a GPU) guards against
//! endless shaders with one counter per invocation, shared by every loop of the shader:
//! each pass through a loop's end decrements it, and at zero every loop exits at once
//! (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS, 65,535). Nothing reports it: a shader past it
//! just stops folding spheres, so a scene of 65,536 or more spheres rendered wrongly and
//! silently. The engine therefore splits the sphere list into ranges, one dispatch each,
//! small enough that every invocation stays within the budget (the shaders carry the best
//! hit and the shadow mask from one range to the next, so the image is the same).
//!
//! The cost model counts, per loop entered, its iterations plus one (the pass that finds
//! the loop done also reaches the loop's end in llvmpipe's SIMD code), which bounds what
//! the driver counts from above.

use crate::error::WgpuError;
use crate::shaders::WORKGROUP_SIZE;
use strata_kernels::registry::Layout;

/// llvmpipe's loop iterations per invocation (Mesa's LP_MAX_TGSI_LOOP_ITERATIONS).
pub const LLVMPIPE_LOOP_LIMIT: u32 = 65_535;

/// Iterations left unused below the budget, against loops the cost model does not see
/// (a compiler may add one).
const MARGIN: u32 = 64;

/// Whether the adapter bounds shader loops, by its driver: llvmpipe is the one known to.
pub fn budget_of(adapter: &crate::AdapterSummary) -> Option<u32> {
    let llvmpipe = |s: &str| s.to_lowercase().contains("llvmpipe");
    (llvmpipe(&adapter.name) || llvmpipe(&adapter.driver)).then_some(LLVMPIPE_LOOP_LIMIT)
}

/// The sphere ranges of each stage for one scene under a budget.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Split {
    pub intersect: Vec<(u32, u32)>,
    pub shadows: Vec<(u32, u32)>,
}

/// `n` spheres in ranges of at most `chunk`, in index order (one empty range for n = 0).
fn ranges(n: u32, chunk: u32) -> Vec<(u32, u32)> {
    let chunk = chunk.max(1);
    let mut out: Vec<(u32, u32)> = (0..n.div_ceil(chunk))
        .map(|k| (k * chunk, n.min((k + 1) * chunk)))
        .collect();
    if out.is_empty() {
        out.push((0, 0));
    }
    out
}

/// Spheres one intersect dispatch may fold in `budget` iterations, with workgroup batches
/// (or the hybrid prefix) of `batch` spheres.
fn intersect_chunk(layout: Layout, batch: u32, budget: u32) -> u32 {
    let loads = batch.div_ceil(WORKGROUP_SIZE);
    match layout {
        // The one loop over the range. (The bvh layout's walk is not split: it visits a
        // few nodes per level, far below any budget; its ranges go unused.)
        Layout::Naive | Layout::Bvh => budget - 1,
        // The batch loop, and per batch its load loop and its fold loop.
        Layout::Incremental => (budget - 1) / (batch + loads + 3) * batch,
        // The prefix load, the prefix fold, the rest.
        Layout::Hybrid => budget - loads - 3,
    }
}

/// Loop iterations of one megakernel invocation (mega.wgsl, which cannot split its sphere
/// loops), counted as [`split`] counts: per bounce the bounce loop's pass, the closest-hit
/// loop, the light loop and each light's occlusion loop, each with its closing pass.
pub fn mega_iterations(spheres: u32, lights: u32, bounces: u32) -> u64 {
    let (s, l) = (spheres as u64, lights as u64);
    bounces as u64 * (1 + (s + 1) + (l + 1) + l * (s + 1)) + 1 + MARGIN as u64
}

/// Loop iterations of one fused-bounce invocation (bounce_fused.wgsl, which cannot split
/// its sphere loops either), counted as [`split`] counts: the closest hit's loops in
/// `layout` with workgroup batches (or the hybrid prefix) of `batch` spheres, the light
/// loop and each light's occlusion loop. The bvh layout's walks are not counted, as its
/// split stages' are not: a walk visits a few nodes per level.
pub fn fused_iterations(layout: Layout, batch: u32, spheres: u32, lights: u32) -> u64 {
    let (s, l) = (spheres as u64, lights as u64);
    let b = (batch as u64).clamp(1, s.max(1));
    let loads = b.div_ceil(WORKGROUP_SIZE as u64);
    let closest = match layout {
        Layout::Naive => s + 1,
        Layout::Incremental => {
            let batches = s.div_ceil(b);
            batches + 1 + batches * (loads + 1 + b + 1)
        }
        Layout::Hybrid => {
            let p = b.min(s);
            p.div_ceil(WORKGROUP_SIZE as u64) + 1 + p + 1 + (s - p) + 1
        }
        Layout::Bvh => return l + 1 + MARGIN as u64,
    };
    closest + (l + 1) + l * (s + 1) + MARGIN as u64
}

/// Splits `spheres` for `lights` lights under `budget` (None: no bound, one range each).
pub fn split(
    layout: Layout,
    batch: u32,
    spheres: u32,
    lights: u32,
    mask_words: u32,
    budget: Option<u32>,
) -> Result<Split, WgpuError> {
    let Some(budget) = budget else {
        return Ok(Split {
            intersect: ranges(spheres, spheres),
            shadows: ranges(spheres, spheres),
        });
    };
    let b = budget.saturating_sub(MARGIN);
    // lighting's loop over the lights cannot be split by sphere range.
    let light_loops = 2 * mask_words + 1 + 2 * lights;
    if lights + 1 > b || light_loops + lights > b {
        return Err(WgpuError::LoopBudget {
            lights,
            budget,
            most: (b.saturating_sub(2 * mask_words + 1)) / 3,
        });
    }
    // shadows: the word loop, per word its light loop, per light its sphere loop.
    let shadow_chunk = match lights {
        0 => spheres,
        _ => (b - light_loops) / lights,
    };
    let batch = batch.clamp(1, spheres.max(1));
    Ok(Split {
        intersect: ranges(spheres, intersect_chunk(layout, batch, b)),
        shadows: ranges(spheres, shadow_chunk),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_the_list_in_order() {
        assert_eq!(ranges(0, 5), vec![(0, 0)]);
        assert_eq!(ranges(5, 5), vec![(0, 5)]);
        assert_eq!(ranges(11, 5), vec![(0, 5), (5, 10), (10, 11)]);
    }

    #[test]
    fn unbounded_adapters_get_one_range() {
        let s = split(Layout::Naive, 1, 200_000, 35, 2, None).unwrap();
        assert_eq!(s.intersect, vec![(0, 200_000)]);
        assert_eq!(s.shadows, vec![(0, 200_000)]);
    }

    /// The cost model of each stage, as the shaders loop, within the budget for every
    /// range the split gives.
    #[test]
    fn every_range_fits_the_budget() {
        let budget = LLVMPIPE_LOOP_LIMIT - MARGIN;
        for layout in [Layout::Naive, Layout::Incremental, Layout::Hybrid] {
            for batch in [1, 7, 64, 256] {
                for (n, lights) in [(70_000u32, 0u32), (200_000, 1), (5_000, 35), (1, 100)] {
                    let words = lights.div_ceil(32);
                    let s =
                        split(layout, batch, n, lights, words, Some(LLVMPIPE_LOOP_LIMIT)).unwrap();
                    let b = batch.min(n);
                    for &(lo, hi) in &s.intersect {
                        let c = hi - lo;
                        let cost = match layout {
                            Layout::Naive | Layout::Bvh => c + 1,
                            Layout::Incremental => {
                                let batches = c.div_ceil(b);
                                batches + 1 + batches * (b.div_ceil(64) + 1 + b + 1)
                            }
                            Layout::Hybrid => {
                                let p = b.min(c);
                                p.div_ceil(64) + 1 + p + 1 + (c - p) + 1
                            }
                        };
                        assert!(cost <= budget, "{layout:?} batch {batch} n {n}: {cost}");
                    }
                    for &(lo, hi) in &s.shadows {
                        let cost = words + 1 + lights + words + lights * (hi - lo + 1);
                        assert!(cost <= budget, "shadows n {n} lights {lights}: {cost}");
                    }
                    assert_eq!(s.intersect.last().unwrap().1, n);
                    assert_eq!(s.shadows.last().unwrap().1, n);
                }
            }
        }
    }

    /// The fused bounce's count grows with the scene in every layout and stays below the
    /// megakernel's for one bounce plus its bounce loop.
    #[test]
    fn fused_iterations_count_every_loop() {
        for layout in [Layout::Naive, Layout::Incremental, Layout::Hybrid] {
            let small = fused_iterations(layout, 7, 10, 2);
            let large = fused_iterations(layout, 7, 1000, 2);
            assert!(small < large, "{layout:?}: {small} {large}");
            assert!(
                fused_iterations(layout, 7, 10, 3) > small,
                "{layout:?}: lights"
            );
        }
        // Naive: the closest-hit loop, the light loop, each light's occlusion loop.
        assert_eq!(
            fused_iterations(Layout::Naive, 0, 10, 2),
            11 + 3 + 2 * 11 + MARGIN as u64
        );
        assert_eq!(
            fused_iterations(Layout::Naive, 0, 10, 2),
            mega_iterations(10, 2, 1) - 2
        );
    }

    #[test]
    fn too_many_lights_is_an_error() {
        let e = split(
            Layout::Naive,
            1,
            10,
            40_000,
            1250,
            Some(LLVMPIPE_LOOP_LIMIT),
        );
        assert!(matches!(
            e,
            Err(WgpuError::LoopBudget { lights: 40_000, .. })
        ));
    }
}
