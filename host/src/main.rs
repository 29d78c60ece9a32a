//! The `strata` command line: argument parsing only; each subcommand lives in cli/<name>.rs.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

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
    /// Render a scene to an 8-bit PNG (and optionally a float PFM).
    Render(cli::render::RenderArgs),
    /// Compare two images (PNG or PFM): max abs diff, RMSE, PSNR, fractions within 1/255, 2/255.
    Compare(cli::compare::CompareArgs),
    /// Describe a scene: counts, bounds and the features it uses.
    Info(cli::info::InfoArgs),
    /// Render with every available backend and layout; print each one's error against the
    /// recursive f64 reference.
    Check(cli::check::CheckArgs),
    /// Time repeated renders (median, min, max of wall and device time).
    Bench(cli::bench::BenchArgs),
    /// Write a generated scene file: SPD's sphereflake ("balls") or random spheres.
    Scene(cli::scene::SceneArgs),
    /// List the compute devices strata can use (CUDA GPUs, wgpu adapters, the CPU).
    Devices(cli::devices::DevicesArgs),
}

fn main() -> ExitCode {
    // A closed pipe (`strata devices | grep -q ...`) should end strata quietly, as it does
    // any Unix tool; Rust ignores SIGPIPE, so println! would panic instead.
    #[cfg(unix)]
    // SAFETY: restores the default action of one signal, before any other thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args = Args::parse();
    let result = match args.command {
        Command::Render(a) => cli::render::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::Info(a) => cli::info::run(a),
        Command::Check(a) => cli::check::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Devices(a) => cli::devices::run(a),
        Command::Scene(a) => cli::scene::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("strata: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
