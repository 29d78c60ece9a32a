//! `strata view --frames N`: the viewer's render loop with no window and no input, the
//! camera orbiting its look-at point once over the N frames (frame 0 is the scene's own
//! camera), each frame written to --record DIR or, with --no-write, only timed.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;

use super::controls;
use super::render::Viewer;

/// The median of `d` (sorted in place).
pub fn median(d: &mut [Duration]) -> Duration {
    d.sort();
    d.get(d.len() / 2).copied().unwrap_or_default()
}

pub fn run(viewer: &mut Viewer, frames: u32, record: Option<&Path>) -> anyhow::Result<()> {
    if let Some(dir) = record {
        std::fs::create_dir_all(dir).with_context(|| format!("--record {}", dir.display()))?;
    }
    let start = viewer.camera;
    let (mut walls, mut devices) = (Vec::new(), Vec::new());
    let mut first = Duration::ZERO;
    let mut steady = Duration::ZERO;
    for i in 0..frames {
        let angle = std::f64::consts::TAU * i as f64 / frames as f64;
        viewer.set_camera(controls::orbit(start, angle, 0.0));
        let t = Instant::now();
        let times = viewer.render()?;
        if let Some(dir) = record {
            viewer.write_png(&dir.join(format!("frame_{i:04}.png")))?;
        }
        let took = t.elapsed();
        if i == 0 {
            // The first frame opens the session (plan, allocation, upload).
            first = took;
        } else {
            steady += took;
            walls.push(times.wall);
            devices.extend(times.device);
        }
    }
    let (w, h) = (viewer.scene.width, viewer.scene.height);
    let what = if record.is_some() {
        "rendered and written"
    } else {
        "rendered"
    };
    let mut line = format!(
        "{}: {frames} frames {w}x{h}, {} bounces, {what} on {}: first frame {:.1} ms (opens the session)",
        viewer.file.display(),
        viewer.knobs.bounces,
        viewer.backend.describe(),
        first.as_secs_f64() * 1e3
    );
    if frames > 1 {
        let fps = (frames - 1) as f64 / steady.as_secs_f64();
        line += &format!(
            "; then {fps:.1} fps, wall {:.2} ms median a frame",
            median(&mut walls).as_secs_f64() * 1e3
        );
        if !devices.is_empty() {
            line += &format!(
                ", device {:.3} ms median",
                median(&mut devices).as_secs_f64() * 1e3
            );
        }
    }
    println!("{line}");
    for c in &viewer.choices {
        eprintln!("strata: {c}");
    }
    if let Some(dir) = record {
        eprintln!(
            "strata: frames -> {}/frame_0000.png..frame_{:04}.png",
            dir.display(),
            frames - 1
        );
    }
    Ok(())
}
