//! `strata view SCENE`: the window. A winit event loop whose every redraw renders the
//! current frame (through the viewer's kept session), uploads it, draws it with the
//! overlay and presents; mouse and keys move the camera and turn the knobs between
//! frames.

use std::collections::{HashSet, VecDeque};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, KeyCode, NamedKey, PhysicalKey};
use winit::window::{Window, WindowId};

use super::accuracy::Accuracy;
use super::controls::{self, Action};
use super::overlay::{Overlay, Tone};
use super::present::{Acquired, Gpu};
use super::record::median;
use super::render::{Viewer, PIPELINES, PRECISIONS};
use super::worker::{Done, Worker};
use strata::scene::MAX_BOUNCES;

/// Look-at distances a second that WASD flies.
const FLY_SPEED: f64 = 0.5;

/// Refuses to start without a display, naming what is missing (winit's own message is
/// less plain).
pub fn check_display() -> anyhow::Result<()> {
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
        let headless = "for frames without a window: strata view SCENE --frames N --record DIR (or --no-write)";
        if !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
            bail!("no display to open a window on: neither DISPLAY nor WAYLAND_DISPLAY is set ({headless})");
        }
        if !set("DISPLAY") {
            bail!("WAYLAND_DISPLAY is set but DISPLAY is not: strata's window is drawn through X11 (XWayland on a Wayland desktop) ({headless})");
        }
    }
    Ok(())
}

pub fn run(viewer: Viewer, shots: PathBuf, vsync: bool) -> anyhow::Result<()> {
    let display = std::env::var("DISPLAY").unwrap_or_default();
    let event_loop =
        EventLoop::new().map_err(|e| anyhow!("cannot open the display {display:?}: {e}"))?;
    let mut app = App {
        worker: Worker::start().context("cannot start the render thread")?,
        shown_input: None,
        viewer,
        shots,
        vsync,
        window: None,
        gpu: None,
        overlay: None,
        accuracy: Accuracy::default(),
        fatal: None,
        orbiting: false,
        panning: false,
        cursor: None,
        held: HashSet::new(),
        last_tick: Instant::now(),
        pending_input: None,
        latencies: Vec::new(),
        walls: Vec::new(),
        presented: VecDeque::new(),
        note: None,
    };
    event_loop
        .run_app(&mut app)
        .context("the window's event loop failed")?;
    if let Some(e) = app.fatal {
        return Err(e);
    }
    app.summary();
    Ok(())
}

struct App {
    viewer: Viewer,
    /// Renders the CUDA and CPU backends' frames while the last one is shown.
    worker: Worker,
    /// The oldest input the frame about to be presented is the first to show.
    shown_input: Option<Instant>,
    shots: PathBuf,
    vsync: bool,
    window: Option<Arc<Window>>,
    gpu: Option<Gpu>,
    overlay: Option<Overlay>,
    accuracy: Accuracy,
    /// Why the viewer stopped, returned once the loop has ended.
    fatal: Option<anyhow::Error>,
    orbiting: bool,
    panning: bool,
    cursor: Option<(f64, f64)>,
    /// WASD held down.
    held: HashSet<KeyCode>,
    last_tick: Instant,
    /// When the oldest input not yet shown arrived.
    pending_input: Option<Instant>,
    /// Input event to the present call of the first frame after it.
    latencies: Vec<Duration>,
    walls: Vec<Duration>,
    /// Present times of the last second (at least two), for the frame rate.
    presented: VecDeque<Instant>,
    /// A passing message (a PNG written, a knob refused) and when it came.
    note: Option<(Tone, String, Instant)>,
}

impl App {
    fn stop(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.fatal.get_or_insert(e);
        event_loop.exit();
    }

    fn input(&mut self) {
        self.pending_input.get_or_insert_with(Instant::now);
    }

    fn note(&mut self, tone: Tone, text: String) {
        eprintln!("strata: {text}");
        self.note = Some((tone, text, Instant::now()));
    }

    fn act(&mut self, action: Action, event_loop: &ActiveEventLoop) {
        if matches!(action, Action::Layout | Action::Pipeline | Action::Shot) {
            // These need the backend, which may be rendering on the worker.
            if let Err(e) = self.home() {
                return self.stop(event_loop, e);
            }
        }
        let v = &mut self.viewer;
        let k = v.knobs;
        let done: anyhow::Result<()> = match action {
            Action::Bounces(d) => {
                v.set_bounces((k.bounces as i64 + d as i64).clamp(0, MAX_BOUNCES as i64) as u32);
                Ok(())
            }
            Action::Tolerance => {
                v.set_tolerance(controls::next(&controls::TOLERANCES, k.tolerance));
                Ok(())
            }
            Action::Precision => {
                v.set_precision(controls::next(&PRECISIONS, k.precision));
                Ok(())
            }
            Action::Layout => {
                let next = controls::next(&v.layouts(), k.layout);
                v.set_layout(next)
            }
            Action::Pipeline => v.set_pipeline(controls::next(&PIPELINES, k.pipeline)),
            Action::Shot => {
                match v.shoot(&self.shots) {
                    Ok(p) => self.note(
                        Tone::Dim,
                        format!(
                            "wrote {} and its camera, {}",
                            p.display(),
                            p.with_extension("toml").display()
                        ),
                    ),
                    Err(e) => self.note(Tone::Bad, format!("P: {e:#}")),
                }
                return;
            }
            Action::Error => {
                self.accuracy.on = !self.accuracy.on;
                return;
            }
            Action::Reset => {
                let camera = v.scene.camera;
                v.set_camera(camera);
                Ok(())
            }
            Action::Overlay => {
                if let Some(o) = &mut self.overlay {
                    o.shown = !o.shown;
                }
                Ok(())
            }
            Action::Quit => {
                event_loop.exit();
                return;
            }
        };
        match done {
            Ok(()) => self.input(),
            Err(e) => self.note(Tone::Bad, format!("{e:#}")),
        }
    }

    fn key(&mut self, event: &KeyEvent, event_loop: &ActiveEventLoop) {
        if let PhysicalKey::Code(
            code @ (KeyCode::KeyW | KeyCode::KeyA | KeyCode::KeyS | KeyCode::KeyD),
        ) = event.physical_key
        {
            match event.state {
                ElementState::Pressed => {
                    if self.held.insert(code) {
                        self.input();
                    }
                }
                ElementState::Released => {
                    self.held.remove(&code);
                }
            }
            return;
        }
        // A key held down steps its knob once (an auto-repeat would step it on and on).
        if event.state != ElementState::Pressed || event.repeat {
            return;
        }
        let text = match &event.logical_key {
            Key::Character(s) => s.to_string(),
            Key::Named(NamedKey::Escape) => "escape".to_string(),
            _ => return,
        };
        if let Some(action) = controls::action_for(&text) {
            self.act(action, event_loop);
        }
    }

    /// The camera flown by the WASD keys held, over the time since the last frame.
    fn fly(&mut self, dt: f64) {
        let axis = |plus: KeyCode, minus: KeyCode| {
            (self.held.contains(&plus) as i32 - self.held.contains(&minus) as i32) as f64
        };
        let forward = axis(KeyCode::KeyW, KeyCode::KeyS) * FLY_SPEED * dt;
        let right = axis(KeyCode::KeyD, KeyCode::KeyA) * FLY_SPEED * dt;
        let camera = controls::fly(self.viewer.camera, forward, right);
        self.viewer.set_camera(camera);
    }

    fn lines(&self) -> Vec<(Tone, String)> {
        let v = &self.viewer;
        let mut lines = vec![(Tone::Plain, v.title())];
        let fps = self.presented.len().saturating_sub(1) as f64
            / match (self.presented.front(), self.presented.back()) {
                (Some(a), Some(b)) if b > a => (*b - *a).as_secs_f64(),
                _ => f64::INFINITY,
            };
        let ms = |d: Duration| format!("{:.2} ms", d.as_secs_f64() * 1e3);
        let mut rate = format!("{fps:.1} fps");
        if let Some(t) = v.times {
            rate += &format!(
                "  last frame: wall {}, device {}",
                ms(t.wall),
                t.device.map_or("not measured by this backend".into(), ms)
            );
        }
        if let Some(l) = self.latencies.last() {
            rate += &format!("  input->present {}", ms(*l));
        }
        lines.push((Tone::Plain, rate));
        lines.extend(v.choices.iter().map(|c| (Tone::Dim, c.clone())));
        if let Some(line) = self.accuracy.line(v.generation) {
            lines.push((Tone::Plain, line));
        }
        for e in [&v.reload_error, &v.render_error].into_iter().flatten() {
            lines.push((Tone::Bad, e.clone()));
        }
        if let Some((tone, text, at)) = &self.note {
            if at.elapsed() < Duration::from_secs(5) {
                lines.push((*tone, text.clone()));
            }
        }
        lines.extend(controls::HELP.iter().map(|h| (Tone::Dim, h.to_string())));
        lines
    }

    fn frame(&mut self) -> anyhow::Result<()> {
        let now = Instant::now();
        let dt = (now - self.last_tick).as_secs_f64().min(0.25);
        self.last_tick = now;
        self.fly(dt);
        self.viewer.reload_if_changed();
        if self.gpu.is_none() {
            return Ok(());
        }
        if self.viewer.renders_on_window_device() {
            self.render_here()?;
            self.accuracy.poll(&mut self.viewer);
        } else {
            // The frame the worker finished, if it has; the next one starts at once, and
            // the last finished frame is what this present shows meanwhile.
            if let Some(done) = self.worker.poll(Duration::from_millis(1))? {
                self.arrived(done);
            }
            if !self.worker.busy {
                // The backend is here between two frames: the reference may use it.
                self.accuracy.poll(&mut self.viewer);
                let job = self.viewer.lend(self.pending_input.take());
                self.worker.send(job)?;
            }
        }
        let lines = self.lines();
        let (Some(gpu), Some(overlay), Some(window)) =
            (&mut self.gpu, &mut self.overlay, &self.window)
        else {
            return Ok(());
        };
        let texture = match gpu.acquire()? {
            Acquired::Ready(t) => t,
            Acquired::Skip => return Ok(()),
        };
        let view = texture.texture.create_view(&Default::default());
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let size = (gpu.config.width, gpu.config.height);
        let prepared = overlay.prepare(&gpu.device, &gpu.queue, &mut encoder, size, &lines);
        gpu.draw(&mut encoder, &view, |pass| overlay.paint(pass, &prepared));
        gpu.queue.submit([encoder.finish()]);
        window.pre_present_notify();
        gpu.queue.present(texture);
        overlay.finish(prepared);
        let presented = Instant::now();
        if let Some(at) = self.shown_input.take() {
            self.latencies.push(presented - at);
        }
        self.presented.push_back(presented);
        // The last second's presents, and at least the last two (a rate below 1 fps).
        while self.presented.len() > 2
            && self
                .presented
                .front()
                .is_some_and(|t| presented - *t > Duration::from_secs(1))
        {
            self.presented.pop_front();
        }
        Ok(())
    }

    /// Renders the frame on the window's device into the texture not shown (the wgpu
    /// backend: nothing read back), else into the viewer's image, uploaded into it. A
    /// failed render is shown on screen; the last good frame stays.
    fn render_here(&mut self) -> anyhow::Result<()> {
        let Some(gpu) = &mut self.gpu else {
            return Ok(());
        };
        let (w, h) = (self.viewer.scene.width, self.viewer.scene.height);
        let texture = gpu.next_texture(w, h);
        let input = self.pending_input.take();
        match self.viewer.render_to(&texture) {
            Ok((t, on_device)) => {
                self.walls.push(t.wall);
                if on_device {
                    gpu.show_next();
                } else {
                    gpu.upload(&self.viewer.image);
                }
                self.shown_input = self.shown_input.or(input);
            }
            Err(e) if lost_device(&e) => return Err(e),
            Err(_) => {}
        }
        Ok(())
    }

    /// The worker's frame taken back and uploaded into the texture not shown.
    fn arrived(&mut self, done: Done) {
        let input = done.job.input;
        if let Ok(t) = self.viewer.take_back(done) {
            self.walls.push(t.wall);
            if let Some(gpu) = &mut self.gpu {
                gpu.upload(&self.viewer.image);
            }
            self.shown_input = self.shown_input.or(input);
        }
    }

    /// Waits for the frame on the worker, so the backend is here.
    fn home(&mut self) -> anyhow::Result<()> {
        if let Some(done) = self.worker.wait()? {
            self.arrived(done);
        }
        Ok(())
    }

    fn summary(&mut self) {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let mut line = format!(
            "strata view: {} frames rendered, wall {:.2} ms median",
            self.walls.len(),
            ms(median(&mut self.walls))
        );
        if !self.latencies.is_empty() {
            let n = self.latencies.len();
            let max = self.latencies.iter().max().copied().unwrap_or_default();
            line += &format!(
                "; input -> present over {n} inputs: {:.1} ms median, {:.1} ms max",
                ms(median(&mut self.latencies)),
                ms(max)
            );
        }
        eprintln!("{line}");
    }
}

/// Whether a render failed because the device was lost (the wgpu backend's device is the
/// window's, and its renders are where a loss is seen).
fn lost_device(e: &anyhow::Error) -> bool {
    matches!(
        e.downcast_ref::<strata::backend::BackendError>(),
        Some(strata::backend::BackendError::Wgpu(
            strata_wgpu::WgpuError::DeviceLost { .. }
        ))
    )
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let (w, h) = (self.viewer.scene.width, self.viewer.scene.height);
        let attributes = Window::default_attributes()
            .with_title(format!("strata view {}", self.viewer.file.display()))
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        let opened = event_loop
            .create_window(attributes)
            .context("cannot open a window")
            .and_then(|window| {
                let window = Arc::new(window);
                let gpu = Gpu::open(window.clone(), self.vsync)?;
                eprintln!(
                    "strata: presenting on {} ({:?})",
                    gpu.adapter, gpu.config.present_mode
                );
                Ok((window, gpu))
            });
        match opened {
            Ok((window, gpu)) => {
                if let Err(e) = self.viewer.present_on(gpu.shared()) {
                    return self.stop(event_loop, e);
                }
                self.overlay = Some(Overlay::new(&gpu.device, gpu.config.format));
                self.gpu = Some(gpu);
                self.window = Some(window);
            }
            Err(e) => self.stop(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(gpu) = &mut self.gpu {
                    gpu.resize(size.width, size.height);
                }
            }
            WindowEvent::KeyboardInput { event, .. } => self.key(&event, event_loop),
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.orbiting = down,
                    MouseButton::Right | MouseButton::Middle => self.panning = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let Some((px, py)) = self.cursor.replace((x, y)) {
                    let (dx, dy) = (x - px, y - py);
                    let c = self.viewer.camera;
                    let moved = if self.orbiting {
                        controls::orbit(
                            c,
                            dx * controls::ORBIT_PER_PIXEL,
                            dy * controls::ORBIT_PER_PIXEL,
                        )
                    } else if self.panning {
                        controls::pan(c, dx, dy, self.viewer.scene.height)
                    } else {
                        c
                    };
                    if moved != c {
                        self.viewer.set_camera(moved);
                        self.input();
                    }
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                let camera = controls::dolly(self.viewer.camera, steps);
                self.viewer.set_camera(camera);
                self.input();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.frame() {
                    self.stop(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }
}
