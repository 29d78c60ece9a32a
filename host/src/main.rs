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
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Command::Render(a) => cli::render::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::Info(a) => cli::info::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("strata: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
