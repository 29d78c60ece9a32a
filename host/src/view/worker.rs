//! The CUDA and CPU backends' frames rendered on a worker thread while the last one is
//! shown: the viewer lends its backend (the render session in it) and its image to the
//! worker with the frame's scene, and takes both back with the finished frame, which the
//! window then uploads into the texture not shown. Camera moves and knobs keep changing
//! the viewer meanwhile; a change that needs the backend waits for it to come back.

use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

use strata::backend::AnyBackend;
use strata::image_io::Image8;
use strata::scene::gpu::GpuScene;

/// A frame to render: the backend and image lent, the scene in kernel form.
pub struct Job {
    pub backend: AnyBackend,
    pub image: Image8,
    pub scene: GpuScene,
    /// The viewer's generation the scene is of.
    pub generation: u64,
    /// The oldest input this frame is the first to show.
    pub input: Option<Instant>,
}

/// A rendered frame, the backend and image given back.
pub struct Done {
    pub job: Job,
    pub rendered: Result<(), String>,
    pub wall: Duration,
    pub device: Option<Duration>,
}

/// A job or its result on its way between the threads.
struct Handed<T>(T);

// SAFETY: the CUDA backend is not Send only for the raw handles of its recorded graph
// (cudarc marks them so because a graph must not be used from two threads at once). A
// Handed value moves the whole backend to the other thread and the sender keeps no
// reference to it (the viewer holds a stand-in until it is handed back), so the backend is
// used by one thread at a time, each call on a context cudarc binds to the calling thread.
unsafe impl<T> Send for Handed<T> {}

pub struct Worker {
    jobs: Sender<Handed<Job>>,
    done: Receiver<Handed<Done>>,
    /// A job is out (the viewer's backend is with the worker).
    pub busy: bool,
}

impl Worker {
    pub fn start() -> anyhow::Result<Worker> {
        let (jobs, inbox) = channel::<Handed<Job>>();
        let (outbox, done) = channel();
        // One thread for the viewer's life: a device context stays on one thread.
        std::thread::Builder::new()
            .name("strata view render".into())
            .spawn(move || {
                for Handed(mut job) in inbox {
                    let start = Instant::now();
                    let rendered = job
                        .backend
                        .render_rgb8_reusing(&job.scene, &mut job.image, &|_, _| {})
                        .map(|_| ())
                        .map_err(|e| format!("{:#}", anyhow::Error::from(e)));
                    let wall = start.elapsed();
                    let device = job.backend.device_time();
                    let done = Done {
                        job,
                        rendered,
                        wall,
                        device,
                    };
                    if outbox.send(Handed(done)).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Worker {
            jobs,
            done,
            busy: false,
        })
    }

    pub fn send(&mut self, job: Job) -> anyhow::Result<()> {
        self.jobs
            .send(Handed(job))
            .map_err(|_| anyhow::anyhow!("the render thread has ended"))?;
        self.busy = true;
        Ok(())
    }

    /// The finished frame, waiting at most `wait` for it; None while it renders.
    pub fn poll(&mut self, wait: Duration) -> anyhow::Result<Option<Done>> {
        if !self.busy {
            return Ok(None);
        }
        let got = match self.done.recv_timeout(wait) {
            Ok(Handed(d)) => Some(d),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => {
                anyhow::bail!("the render thread ended without its frame (it panicked)")
            }
        };
        self.busy = got.is_none();
        Ok(got)
    }

    /// Waits for the job out, if any (before the backend is needed here).
    pub fn wait(&mut self) -> anyhow::Result<Option<Done>> {
        if !self.busy {
            return Ok(None);
        }
        match self.done.recv() {
            Ok(Handed(d)) => {
                self.busy = false;
                Ok(Some(d))
            }
            Err(_) => anyhow::bail!("the render thread ended without its frame (it panicked)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::view::ViewArgs;
    use crate::view::render::Viewer;
    use clap::Parser;

    #[derive(Parser)]
    struct Args {
        #[command(flatten)]
        view: ViewArgs,
    }

    #[test]
    fn a_lent_frame_comes_back_as_the_frame_rendered_here() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/mirrors.toml");
        let args = Args::parse_from(["t", root, "--backend", "cpu", "--size", "40x30"]);
        let mut v = Viewer::open(&args.view).unwrap();
        let title = v.title();
        let mut worker = Worker::start().unwrap();
        worker.send(v.lend(None)).unwrap();
        // While lent, the viewer names the backend it lent, not its stand-in.
        assert_eq!(v.title(), title);
        // The camera moves while the frame renders: the frame back is the one sent.
        let sent = v.camera;
        v.set_camera(crate::view::controls::orbit(sent, 0.5, 0.0));
        let done = worker.wait().unwrap().expect("the frame sent");
        assert!(!worker.busy);
        v.take_back(done).unwrap();
        let away = v.image.pixels.clone();
        v.set_camera(sent);
        v.render().unwrap();
        assert!(
            v.image.pixels == away,
            "the worker's frame is the sent camera's"
        );
        v.set_camera(crate::view::controls::orbit(sent, 0.5, 0.0));
        v.render().unwrap();
        assert!(
            v.image.pixels != away,
            "the moved camera renders another frame"
        );
    }
}
