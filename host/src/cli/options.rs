//! The one rule for options that would not apply, shared by `render` and `bench`: an
//! option given explicitly that the chosen algorithm or backend would ignore is refused,
//! naming both in their command-line spellings. (`--backend auto` choosing the CPU is the
//! exception: the user left the choice to strata, which says where it rendered.)

use strata::backend::{BackendKind, Intersect, Layout, LayoutChoice};

use super::render::Algorithm;

/// The command-line spelling of a value (clap's ValueEnum name, not its Debug name).
pub fn name<T: clap::ValueEnum>(value: T) -> String {
    value
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

/// `--layout` for `--intersect`: the bvh layout's leaves test with the robust roots alone
/// (stages/bvh.rs takes the precision, not the formulation), so `--intersect textbook`
/// refuses `--layout bvh` and takes naive where auto would have taken bvh (said on
/// stderr) rather than leave the textbook form out unsaid.
pub fn layout_for_intersect(
    intersect: Intersect,
    layout: Option<LayoutChoice>,
) -> anyhow::Result<Option<LayoutChoice>> {
    if intersect != Intersect::Textbook {
        return Ok(layout);
    }
    match layout {
        Some(LayoutChoice::Given(Layout::Bvh)) => anyhow::bail!(
            "--intersect textbook applies to the paper's layouts (naive, incremental, \
             hybrid): the bvh layout's leaves test with the robust roots"
        ),
        None | Some(LayoutChoice::Auto) => {
            eprintln!(
                "strata: --layout auto: naive (--intersect textbook: the bvh layout tests with the robust roots only)"
            );
            Ok(Some(LayoutChoice::Given(Layout::Naive)))
        }
        given => Ok(given),
    }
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
                "--layout {} applies to --algorithm layered, not to --algorithm {} (which \
                 tests every sphere in its own loop)",
                name(layout),
                name(algorithm)
            );
        }
        // The CPU's one sphere loop is the naive layout; it has the hierarchy too, and no
        // shared memory for the other two of the paper's layouts.
        let shared = |l: &LayoutChoice| matches!(l, LayoutChoice::Given(l) if l.is_paper() && *l != Layout::Naive);
        if let (BackendKind::Cpu, Some(&layout)) = (backend, layouts.iter().find(|l| shared(l))) {
            anyhow::bail!(
                "--layout {} applies to the GPU backends (cuda, wgpu): it stages spheres \
                 through workgroup memory; the cpu backend has the naive layout (its one \
                 sphere loop), bvh and auto",
                name(layout)
            );
        }
    }
    Ok(())
}
