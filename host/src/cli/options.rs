//! The one rule for options that would not apply, shared by `render` and `bench`: an
//! option given explicitly that the chosen algorithm or backend would ignore is refused,
//! naming both in their command-line spellings. (`--backend auto` choosing the CPU is the
//! exception: the user left the choice to strata, which says where it rendered.)

use strata::backend::{BackendKind, LayoutChoice};

use super::render::Algorithm;

/// The command-line spelling of a value (clap's ValueEnum name, not its Debug name).
pub fn name<T: clap::ValueEnum>(value: T) -> String {
    value
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

/// Refuses `--backend` and `--layout` values (`layouts`: the ones given explicitly) that
/// `algorithm` on `backend` would ignore.
pub fn check(
    algorithm: Algorithm,
    backend: BackendKind,
    layouts: &[LayoutChoice],
) -> anyhow::Result<()> {
    let cpu_only = algorithm != Algorithm::Layered;
    if cpu_only && !matches!(backend, BackendKind::Auto | BackendKind::Cpu) {
        anyhow::bail!(
            "--algorithm {} runs on the CPU only; --backend {} applies to --algorithm layered",
            name(algorithm),
            name(backend)
        );
    }
    if let Some(&layout) = layouts.first() {
        if cpu_only {
            anyhow::bail!(
                "--layout {} applies to --algorithm layered on a GPU backend, not to \
                 --algorithm {}",
                name(layout),
                name(algorithm)
            );
        }
        // The CPU's one sphere loop serves the paper's three layouts; it has the hierarchy.
        let paper = matches!(layout, LayoutChoice::Given(l) if l.is_paper());
        if backend == BackendKind::Cpu && paper {
            anyhow::bail!(
                "--layout {} applies to the GPU backends (cuda, wgpu); the cpu backend has \
                 one sphere loop, and the bvh layout",
                name(layout)
            );
        }
    }
    Ok(())
}
