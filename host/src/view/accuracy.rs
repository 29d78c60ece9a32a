//! The error of the frame shown against the f64 reference (Algorithm 1), computed on a
//! background thread so the window keeps its rate: RMSE and the fraction of pixels within
//! 1/255, on the unclamped floats, as `strata check` measures them.

use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::time::{Duration, Instant};

use strata::metrics::Comparison;
use strata::reference::recursive;

use super::render::Viewer;

/// One measured frame.
#[derive(Clone, Copy, Debug)]
pub struct Measured {
    /// [`Viewer::generation`] of the frame measured.
    pub generation: u64,
    pub comparison: Comparison,
    /// How long the reference took.
    pub took: Duration,
}

/// A measurement under way: the generation measured, when it started, and its result.
type Running = (u64, Instant, Receiver<Result<Comparison, String>>);

#[derive(Default)]
pub struct Accuracy {
    pub on: bool,
    running: Option<Running>,
    pub last: Option<Measured>,
    pub error: Option<String>,
}

impl Accuracy {
    /// Collects a finished measurement, and starts one for the viewer's current frame
    /// when none runs and the last is of another frame.
    pub fn poll(&mut self, viewer: &mut Viewer) {
        if let Some((generation, started, rx)) = &self.running {
            match rx.try_recv() {
                Ok(Ok(comparison)) => {
                    self.last = Some(Measured {
                        generation: *generation,
                        comparison,
                        took: started.elapsed(),
                    });
                    self.error = None;
                    self.running = None;
                }
                Ok(Err(e)) => {
                    self.error = Some(e);
                    self.running = None;
                }
                Err(TryRecvError::Empty) => {}
                Err(TryRecvError::Disconnected) => {
                    self.error = Some("the reference thread ended without a result".into());
                    self.running = None;
                }
            }
        }
        let current = self.last.is_some_and(|m| m.generation == viewer.generation);
        if !self.on || self.running.is_some() || current {
            return;
        }
        let frame = match viewer.render_float() {
            Ok(frame) => frame,
            Err(e) => {
                self.error = Some(format!("{e:#}"));
                return;
            }
        };
        let scene = viewer.posed();
        let bounces = viewer.knobs.bounces;
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let reference = recursive::render(&scene, bounces);
            // The viewer may be gone by now; nothing is left to tell.
            let _ = tx.send(Comparison::new(&frame, &reference).map_err(|e| e.to_string()));
        });
        self.running = Some((viewer.generation, Instant::now(), rx));
    }

    /// The overlay's line, None while off.
    pub fn line(&self, generation: u64) -> Option<String> {
        if !self.on {
            return None;
        }
        if let Some(e) = &self.error {
            return Some(format!("error vs f64 reference: failed: {e}"));
        }
        let busy = if self.running.is_some() {
            " (computing the next...)"
        } else {
            ""
        };
        Some(match &self.last {
            Some(m) => format!(
                "error vs f64 reference: RMSE {:.3e}, {:.3}% within 1/255, reference {:.2} s{}{busy}",
                m.comparison.rmse,
                m.comparison.within_1 * 100.0,
                m.took.as_secs_f64(),
                if m.generation == generation { "" } else { ", of an earlier frame" },
            ),
            None => format!("error vs f64 reference: computing{busy}"),
        })
    }
}
