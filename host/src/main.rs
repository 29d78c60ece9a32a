//! The `strata` command line: argument parsing only; each subcommand lives in cli/<name>.rs.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;
#[cfg(feature = "view")]
mod view;

#[derive(Parser)]
#[command(
    name = "strata",
    version,
    about = "Iterative layer-based raytracing on the CPU, CUDA and wgpu"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to an 8-bit PNG or a float PFM or OpenEXR (and optionally a float
    /// copy beside a PNG).
    Render(cli::render::RenderArgs),
    /// Join the tiles `strata render --tile I/N` wrote into one image, checking that they
    /// are every tile of one render, each intact (docs/jobs.md).
    Assemble(cli::jobs::AssembleArgs),
    /// Compare two images (PNG, PFM or OpenEXR): max abs diff, RMSE, PSNR, fractions within
    /// 1/255, 2/255; exit 1 on NaN/infinite pixels, below --min-within (default 0.999) or
    /// above --max-abs; --report-only sets no threshold.
    Compare(cli::compare::CompareArgs),
    /// Describe a scene: counts, bounds and the features it uses.
    Info(cli::info::InfoArgs),
    /// Render with every available backend and layout; print each one's error against the
    /// recursive f64 reference.
    Check(cli::check::CheckArgs),
    /// The paper's table: every configuration timed over repeated renders, its speedup over
    /// the sequential reference and its error against the f64 reference (and sweeps).
    #[cfg(feature = "bench")]
    Bench(Box<cli::bench::BenchArgs>),
    /// Run the stress suite (scenes/stress) on every backend against the f64 reference.
    #[cfg(feature = "bench")]
    Stress(cli::stress::StressArgs),
    /// Write a scene as the plain text the benchmark's peers read (bench/peers/).
    #[cfg(feature = "bench")]
    Export(cli::export::ExportArgs),
    /// Markdown tables and plots (SVG, PNG) from `strata bench --json` files.
    #[cfg(feature = "bench")]
    Report(cli::report::ReportArgs),
    /// Write a generated scene file: SPD's sphereflake ("balls") or random spheres.
    Scene(cli::scene::SceneArgs),
    /// List the compute devices strata can use (CUDA GPUs, wgpu adapters, the CPU).
    Devices(cli::devices::DevicesArgs),
    /// Open a scene in a window: the camera moved by mouse and keys, the bounces,
    /// tolerance, precision, layout and pipeline turned live, time and error on screen;
    /// or, with --frames N, the same loop headless (docs/view.md).
    #[cfg(feature = "view")]
    View(cli::view::ViewArgs),
}

/// Mesa's Vulkan drivers (lavapipe among them) look for a Wayland display through
/// libwayland on every adapter opened, and libwayland prints "error: XDG_RUNTIME_DIR is
/// invalid or not set in the environment." (twice per adapter) when the variable is unset
/// or not an absolute path, as under cron, CI or `env -i`: noise on runs that succeed.
/// strata draws nothing on a display, so where the variable is unusable it is pointed at a
/// private directory of this user's (created 0700, or left alone if anything but ours is
/// there). Done first in main, while the process has one thread: setting a variable
/// races with any other thread reading the environment.
#[cfg(unix)]
fn private_runtime_dir() {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let usable =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_absolute());
    if usable {
        return;
    }
    // SAFETY: getuid has no preconditions and cannot fail.
    let uid = unsafe { libc::getuid() };
    let dir = std::env::temp_dir().join(format!("strata-runtime-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    // Ours only if it is a real directory (not a link) owned by this user, private.
    let ours = std::fs::symlink_metadata(&dir)
        .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.mode() & 0o077 == 0);
    if ours {
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

fn main() -> ExitCode {
    // A closed pipe (`strata devices | grep -q ...`) ends strata quietly, as it does any
    // Unix tool, and removes its temporary files: the handler of every terminating signal.
    cli::signals::clean_up_on_signals();
    #[cfg(unix)]
    private_runtime_dir();
    let args = Args::parse();
    let result = match args.command {
        Command::Render(a) => cli::render::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::Assemble(a) => cli::jobs::assemble(a),
        Command::Info(a) => cli::info::run(a),
        Command::Check(a) => cli::check::run(a),
        #[cfg(feature = "bench")]
        Command::Bench(a) => cli::bench::run(*a),
        #[cfg(feature = "bench")]
        Command::Report(a) => cli::report::run(a),
        #[cfg(feature = "bench")]
        Command::Export(a) => cli::export::run(a),
        Command::Devices(a) => cli::devices::run(a),
        #[cfg(feature = "bench")]
        Command::Stress(a) => cli::stress::run(a),
        Command::Scene(a) => cli::scene::run(a),
        #[cfg(feature = "view")]
        Command::View(a) => cli::view::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("strata: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
