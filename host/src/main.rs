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
    /// Compare two images (PNG or PFM): max abs diff, RMSE, PSNR, fractions within 1/255, 2/255;
    /// exit 1 on NaN/infinite pixels or below --min-within / above --max-abs.
    Compare(cli::compare::CompareArgs),
    /// Describe a scene: counts, bounds and the features it uses.
    Info(cli::info::InfoArgs),
    /// Render with every available backend and layout; print each one's error against the
    /// recursive f64 reference.
    Check(cli::check::CheckArgs),
    /// Time repeated renders (median, min, max of wall and device time).
    Bench(cli::bench::BenchArgs),
    /// List the compute devices strata can use (CUDA GPUs, wgpu adapters, the CPU).
    Devices(cli::devices::DevicesArgs),
}

/// On SIGINT or SIGTERM, the temporary output files go before the process does (exit
/// status 128 + the signal, as a shell reports a process the signal ended); the outputs
/// that were there before are untouched, since only a complete set is ever renamed.
fn clean_up_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        match signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
            Ok(mut signals) => {
                std::thread::spawn(move || {
                    if let Some(signal) = signals.forever().next() {
                        strata::image_io::remove_temporaries();
                        // The progress bar may have left the cursor mid-line.
                        if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                            eprintln!();
                        }
                        std::process::exit(128 + signal);
                    }
                });
            }
            Err(e) => eprintln!("strata: warning: no SIGINT/SIGTERM handler ({e})"),
        }
    }
}

fn main() -> ExitCode {
    // A closed pipe (`strata devices | grep -q ...`) should end strata quietly, as it does
    // any Unix tool; Rust ignores SIGPIPE, so println! would panic instead.
    #[cfg(unix)]
    // SAFETY: restores the default action of one signal, before any other thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    clean_up_on_signals();
    let args = Args::parse();
    let result = match args.command {
        Command::Render(a) => cli::render::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::Info(a) => cli::info::run(a),
        Command::Check(a) => cli::check::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Devices(a) => cli::devices::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("strata: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
