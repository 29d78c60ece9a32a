//! `strata view SCENE`: an interactive viewer (a winit window presented through a wgpu
//! surface, an egui overlay), and its headless twin `--frames N` (docs/view.md).

mod accuracy;
mod controls;
#[cfg(test)]
mod on_device;
mod overlay;
mod present;
mod record;
mod render;
mod window;
mod worker;

use crate::cli::view::ViewArgs;

pub fn run(a: &ViewArgs) -> anyhow::Result<()> {
    if a.frames.is_none() {
        // Before the backend opens: a missing display is the first thing to say.
        window::check_display()?;
    }
    let mut viewer = render::Viewer::open(a)?;
    match a.frames {
        Some(n) => record::run(&mut viewer, n, a.record.as_deref()),
        None => window::run(viewer, a.shots.clone(), !a.no_vsync),
    }
}
