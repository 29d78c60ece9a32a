//! Algorithm 3 with a tree of rays (a scene with glass: docs/spec.md "Transmission",
//! kernels-ptx/src/stages/tree.rs). Each depth's rays are a queue on the device, held in
//! the frame's ray buffer: the chain's intersect, shadows and lighting run over it (the
//! depth's layer gets each ray's local colour), split weighs each ray's children, scan
//! counts them (the one read-back of a depth: the next depth's length), and spawn writes
//! them as the next queue, in an order fixed by the scene alone. The stack is unwound
//! from the deepest depth up, each ray's value made from its children's.
//!
//! The queues share the frame's tile: a band of pixels is traced whole when every depth's
//! queue fits the frame, else the band is halved and traced again, so memory stays what
//! the plan allotted and the image is the same whatever the bands (each pixel's tree is
//! traced alone). The session's tree buffers and their plan are driver.rs's (`Tree`):
//! this module adds the session's methods that trace them, and the driver imports nothing
//! from it.

use strata_kernels::{Params, TREE_FIRST, TREE_LAST};

use super::driver::{next_tile, read_tile, HostTimes, Pixels, Session};
use crate::backend::Backend;
use crate::scene::gpu::GpuScene;

impl<B: Backend> Session<B> {
    /// [`Session::render_rows`] of a scene with glass: band by band, each traced as a tree
    /// ([`Session::trace_band`]) and read back.
    pub(super) fn render_tree_rows(
        &mut self,
        backend: &mut B,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        mut out: Pixels<'_>,
        progress: &dyn Fn(u64, u64),
        times: &mut HostTimes,
    ) -> Result<(), B::Error> {
        let p = scene.params;
        let prune = scene.cut().prune as f32;
        let lights = p.num_lights > 0;
        let total = p.width as u64 * (rows.end - rows.start) as u64;
        let (mut x, mut y) = (0, rows.start);
        let mut done = 0u64;
        self.tree.as_mut().expect("a tree session").rays.clear();
        while y < rows.end {
            let band = self.tree.as_ref().expect("a tree session").band;
            let (bx, by, w, h) = next_tile(p.width, x, y, rows.end, band);
            let params = Params {
                tile_x: bx,
                tile_y: by,
                tile_width: w,
                tile_height: h,
                tree_prune: prune,
                ..p
            };
            let clock = std::time::Instant::now();
            if let Some(needed) = self.trace_band(backend, &params, lights)? {
                let tree = self.tree.as_mut().expect("a tree session");
                if tree.band == 1 {
                    return Err(B::queue_full(needed, self.tile_pixels));
                }
                tree.band = (tree.band / 2).max(1);
                times.launch += clock.elapsed();
                continue;
            }
            times.launch += clock.elapsed();
            let clock = std::time::Instant::now();
            let start = ((by - rows.start) * p.width + bx) as usize;
            let run = start..start + (w * h) as usize;
            read_tile(
                backend,
                &mut self.frame,
                &mut self.stack[0],
                &p,
                &mut out,
                run,
            )?;
            times.read += clock.elapsed();
            done += (w * h) as u64;
            progress(done, total);
            (x, y) = if bx + w == p.width {
                (0, by + h)
            } else {
                (bx + w, by)
            };
        }
        Ok(())
    }

    /// The tree of every pixel of the band `band` (a tile's params), depth by depth, then
    /// unwound into the first layer; Ok(Some(entries)) where a depth's queue of that many
    /// entries would outgrow the frame (nothing is written past it: the band is traced
    /// again, smaller).
    fn trace_band(
        &mut self,
        backend: &mut B,
        band: &Params,
        lights: bool,
    ) -> Result<Option<u64>, B::Error> {
        let capacity = self.tile_pixels;
        let depths = self.stack.len();
        let tree = self.tree.as_mut().expect("a tree session");
        let frame = &mut self.frame;
        // A depth's queue: one row of `entries` entries (the camera's are the band's).
        let queue = |entries: u32, step: u32| Params {
            tile_x: 0,
            tile_y: 0,
            tile_width: entries,
            tile_height: 1,
            tree_step: step,
            ..*band
        };
        backend.set_tile(frame, band)?;
        backend.camera(frame)?;
        let mut entries = band.tile_pixels();
        let mut lengths = Vec::with_capacity(depths);
        for d in 0..depths {
            let last = d + 1 == depths;
            let step = if d == 0 { TREE_FIRST } else { 0 } | if last { TREE_LAST } else { 0 };
            backend.set_tile(frame, &queue(entries, step))?;
            backend.intersect(frame)?;
            if lights {
                backend.shadows(frame)?;
            }
            backend.lighting(frame, &mut self.stack[d])?;
            backend.tree_split(frame, &mut tree.nodes[d])?;
            lengths.push(entries);
            if last {
                break;
            }
            let next = backend.tree_scan(frame)?;
            if next == 0 {
                break;
            }
            if next as u64 > capacity {
                return Ok(Some(next as u64));
            }
            backend.tree_spawn(frame, &mut tree.nodes[d])?;
            entries = next;
        }
        // The deepest depth traced spawned nothing: its `deeper` is never read, and any
        // other layer may stand in for it.
        for (d, &entries) in lengths.iter().enumerate().rev() {
            backend.set_tile(frame, &queue(entries, 0))?;
            let (upper, lower) = self.stack.split_at_mut(d + 1);
            let deeper = lower.first().unwrap_or(&self.image);
            backend.tree_unwind(frame, &tree.nodes[d], &mut upper[d], deeper)?;
        }
        backend.set_tile(frame, band)?;
        let rays = &mut tree.rays;
        rays.resize(rays.len().max(lengths.len()), 0);
        for (total, &n) in rays.iter_mut().zip(&lengths) {
            *total += n as u64;
        }
        Ok(None)
    }
}
