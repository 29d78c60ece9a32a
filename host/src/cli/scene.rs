//! `strata scene balls|random -o FILE`: writes a generated scene file (SPD's sphereflake,
//! random spheres), atomically: a failed write leaves no partial file.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use strata::image_io::write_atomic;
use strata::scene::{balls, random, write::write_toml, Scene};

#[derive(clap::Args)]
pub struct SceneArgs {
    #[command(subcommand)]
    pub kind: SceneKind,
}

/// Most spheres `strata scene random` writes (its file is about 110 bytes a sphere).
pub const MAX_RANDOM_SPHERES: usize = 10_000_000;

#[derive(clap::Subcommand)]
pub enum SceneKind {
    /// SPD's "balls" (sphereflake): 10, 91, 820, 7381, 66430, 597871 spheres for sizes 1..6.
    Balls {
        /// SPD's size factor, 1 ..= 6.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=balls::MAX_SIZE as i64))]
        size: u32,
        /// Stand in SPD's floor polygon by a large sphere (left out by default).
        #[arg(long)]
        floor: bool,
        /// The scene file to write (TOML: its name must end in .toml).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Spheres scattered uniformly in a cube, for scaling measurements.
    Random {
        /// Number of spheres, 1 ..= 10,000,000.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_RANDOM_SPHERES as u64))]
        spheres: u64,
        /// Seed of the random positions, radii and colours (one seed, one scene).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The scene file to write (TOML: its name must end in .toml).
        #[arg(short, long)]
        output: PathBuf,
    },
}

pub fn run(a: SceneArgs) -> anyhow::Result<()> {
    let out = match &a.kind {
        SceneKind::Balls { output, .. } | SceneKind::Random { output, .. } => output,
    };
    // Checked before the scene is generated, which takes a while for big ones.
    if !out
        .extension()
        .is_some_and(|x| x.eq_ignore_ascii_case("toml"))
    {
        anyhow::bail!(
            "-o {}: a scene is written as TOML; name a .toml file",
            out.display()
        );
    }
    strata::outputs::check(&[out.as_path()], &[])?;
    let (scene, header, output): (Scene, String, PathBuf) = match a.kind {
        SceneKind::Balls {
            size,
            floor,
            output,
        } => (
            balls::generate(size, floor),
            balls::header(size, floor),
            output,
        ),
        SceneKind::Random {
            spheres,
            seed,
            output,
        } => (
            random::generate(spheres as usize, seed),
            random::header(spheres as usize, seed),
            output,
        ),
    };
    let mut bytes = 0u64;
    write_atomic(&output, |w: &mut dyn Write| {
        let mut w = Counting {
            inner: std::io::BufWriter::with_capacity(1 << 20, w),
            bytes: &mut bytes,
        };
        write_toml(&scene, &header, &mut w)?;
        w.flush()
    })
    .with_context(|| format!("writing {}", output.display()))?;
    eprintln!(
        "{}: {}, {} ({:.1} MB)",
        output.display(),
        super::plural(scene.spheres.len(), "sphere"),
        super::plural(scene.lights.len(), "light"),
        bytes as f64 / 1e6
    );
    Ok(())
}

/// A writer that counts the bytes written through it, for the size it reports.
struct Counting<'a, W: Write> {
    inner: W,
    bytes: &'a mut u64,
}

impl<W: Write> Write for Counting<'_, W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        *self.bytes += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}
