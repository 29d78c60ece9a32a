//! The on-screen text: lines laid out by egui and drawn by egui-wgpu into the frame's
//! render pass. The overlay takes no input (the viewer's keys and mouse drive the
//! camera), so egui is fed only the screen's size.

use egui_wgpu::{Renderer, RendererOptions, ScreenDescriptor};

/// A line's look.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tone {
    Plain,
    Dim,
    Bad,
}

pub struct Overlay {
    ctx: egui::Context,
    renderer: Renderer,
    pub shown: bool,
}

/// The tessellated overlay of one frame, ready for [`Overlay::paint`].
pub struct Prepared {
    primitives: Vec<egui::ClippedPrimitive>,
    screen: ScreenDescriptor,
    free: Vec<egui::TextureId>,
}

impl Overlay {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Overlay {
        Overlay {
            ctx: egui::Context::default(),
            renderer: Renderer::new(device, format, RendererOptions::default()),
            shown: true,
        }
    }

    /// Lays out `lines` in the top-left corner of a `size` surface and uploads what they
    /// need (font atlas, vertex buffers) through `encoder`.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        size: (u32, u32),
        lines: &[(Tone, String)],
    ) -> Prepared {
        let screen = ScreenDescriptor {
            size_in_pixels: [size.0, size.1],
            pixels_per_point: 1.0,
        };
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.0 as f32, size.1 as f32),
            )),
            ..Default::default()
        };
        let shown = self.shown;
        let output = self.ctx.run_ui(input, |ui| {
            if !shown {
                return;
            }
            egui::Area::new(egui::Id::unique("strata overlay"))
                .fixed_pos(egui::pos2(6.0, 6.0))
                .show(ui.ctx(), |ui| {
                    egui::Frame::new()
                        .fill(egui::Color32::from_black_alpha(170))
                        .inner_margin(6.0)
                        .corner_radius(4.0)
                        .show(ui, |ui| {
                            // A line wider than the window is cut at its edge, not wrapped.
                            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Truncate);
                            for (tone, text) in lines {
                                let color = match tone {
                                    Tone::Plain => egui::Color32::WHITE,
                                    Tone::Dim => egui::Color32::from_gray(170),
                                    Tone::Bad => egui::Color32::from_rgb(255, 110, 100),
                                };
                                ui.label(egui::RichText::new(text).monospace().color(color));
                            }
                        });
                });
        });
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                self.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let primitives = self.ctx.tessellate(output.shapes, output.pixels_per_point);
        let extra = self
            .renderer
            .update_buffers(device, queue, encoder, &primitives, &screen);
        // update_buffers records into `encoder`; it returns extra command buffers only
        // for paint callbacks, which the overlay has none of.
        debug_assert!(extra.is_empty());
        Prepared {
            primitives,
            screen,
            free: output.textures_delta.free.iter().copied().collect(),
        }
    }

    /// Draws a prepared overlay into `pass`.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'static>, prepared: &Prepared) {
        self.renderer
            .render(pass, &prepared.primitives, &prepared.screen);
    }

    /// Frees the textures egui let go of this frame (after the pass that used them).
    pub fn finish(&mut self, prepared: Prepared) {
        for id in &prepared.free {
            self.renderer.free_texture(id);
        }
    }
}
