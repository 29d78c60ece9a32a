//! `strata stress`: the stress suite on every available backend, a table of criteria,
//! non-zero exit on a failure that no documented limit covers.

use std::path::PathBuf;

use strata::backend::{AnyBackend, Intersect, Layout, Precision};
use strata::image_io;
use strata::stress::run::{self, Reference, Row, Runner, Status};
use strata::stress::suite;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StressBackend {
    Cpu,
    Wgpu,
    Cuda,
}

impl StressBackend {
    fn name(self) -> &'static str {
        match self {
            StressBackend::Cpu => "cpu",
            StressBackend::Wgpu => "wgpu",
            StressBackend::Cuda => "cuda",
        }
    }
}

#[derive(clap::Args)]
pub struct StressArgs {
    /// A directory of suite scenes (every *.toml in it); without one, the suite built
    /// into strata (the scenes of scenes/stress/).
    pub dir: Option<PathBuf>,
    /// Backends to run (comma-separated; default every one available: the CPU, wgpu on
    /// any adapter, CUDA). A backend named here that cannot be opened is an error.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub backend: Vec<StressBackend>,
    /// Root formulations to run (default both).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub intersect: Vec<Intersect>,
    /// Precisions to run (default f32, f64 and auto; a scene's limits name the
    /// precision they hold in, and `auto` is judged by the one it chose).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub precision: Vec<Precision>,
    /// Only the scenes whose name contains this.
    #[arg(long)]
    pub only: Option<String>,
    /// Also write the rows as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the suite's scene files into this directory instead of running it.
    #[arg(long)]
    pub generate: Option<PathBuf>,
}

fn open(kind: StressBackend) -> Result<AnyBackend, strata::backend::BackendError> {
    match kind {
        StressBackend::Cpu => AnyBackend::open(strata::backend::BackendKind::Cpu, Layout::Naive),
        StressBackend::Wgpu => AnyBackend::open_wgpu(Layout::Naive, false),
        StressBackend::Cuda => AnyBackend::open_cuda(Layout::Naive),
    }
}

fn generate(dir: &std::path::Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let cases = suite::cases();
    for case in &cases {
        let path = dir.join(format!("{}.toml", case.name));
        let text = suite::file_text(case);
        image_io::write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
    }
    eprintln!("wrote {} stress scenes to {}", cases.len(), dir.display());
    Ok(())
}

fn fmt_figure(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(v) if v.fract() == 0.0 && v.abs() < 1e9 => format!("{v}"),
        Some(v) => format!("{v:.5}"),
    }
}

pub fn run(a: StressArgs) -> anyhow::Result<()> {
    if let Some(dir) = &a.generate {
        return generate(dir);
    }
    let all = match &a.dir {
        Some(dir) => run::load_dir(dir)?,
        None => run::builtin()?,
    };
    // The JSON's path is checked before the suite runs: no input may be it.
    let input_paths: Vec<PathBuf> = all.iter().map(|f| f.path.clone()).collect();
    let inputs: Vec<&std::path::Path> = input_paths.iter().map(PathBuf::as_path).collect();
    if let Some(path) = &a.json {
        strata::outputs::check(&[path.as_path()], &inputs)?;
    }
    let files: Vec<_> = all
        .into_iter()
        .filter(|f| a.only.as_ref().is_none_or(|o| f.name.contains(o.as_str())))
        .collect();
    if files.is_empty() {
        anyhow::bail!("no stress scene matches --only {:?}", a.only);
    }
    let explicit = !a.backend.is_empty();
    let kinds = if explicit {
        a.backend.clone()
    } else {
        vec![StressBackend::Cpu, StressBackend::Wgpu, StressBackend::Cuda]
    };
    let mut runners = Vec::new();
    for kind in kinds {
        match open(kind) {
            Ok(backend) => {
                eprintln!("{}: {}", kind.name(), backend.describe());
                runners.push(Runner {
                    name: kind.name(),
                    backend,
                });
            }
            Err(e) if explicit => anyhow::bail!("--backend {}: {e}", kind.name()),
            Err(e) => eprintln!("{}: not run ({e})", kind.name()),
        }
    }
    let intersects = if a.intersect.is_empty() {
        Intersect::ALL.to_vec()
    } else {
        a.intersect.clone()
    };

    let precisions = if a.precision.is_empty() {
        vec![Precision::F32, Precision::F64, Precision::Auto]
    } else {
        a.precision.clone()
    };

    println!(
        "{:<24} {:<7} {:<9} {:<9} {:<9} {:>10} {:>10} {:<6} {:>9}  note",
        "scene",
        "backend",
        "precision",
        "intersect",
        "criterion",
        "measured",
        "threshold",
        "status",
        "time_ms"
    );
    let mut rows: Vec<Row> = Vec::new();
    let runs = files.len() * runners.len() * precisions.len() * intersects.len();
    let _activity = super::progress::Activity::start("stress", Some(runs as u64));
    for file in &files {
        let reference = Reference::new(file);
        for runner in &mut runners {
            for (&precision, &intersect) in precisions
                .iter()
                .flat_map(|p| intersects.iter().map(move |i| (p, i)))
            {
                super::progress::doing(&format!(
                    "{} on {}, {} {}",
                    file.name,
                    runner.name,
                    precision.name(),
                    intersect.name()
                ));
                let results = run::run(file, &reference, runner, intersect, precision);
                super::progress::step();
                for r in results {
                    say!(
                        "{:<24} {:<7} {:<9} {:<9} {:<9} {:>10} {:>10} {:<6} {:>9.1}  {}",
                        r.scene,
                        r.backend,
                        r.precision,
                        r.intersect,
                        r.criterion,
                        fmt_figure(r.measured),
                        fmt_figure(r.threshold),
                        r.status.name(),
                        r.time_ms,
                        r.note
                    );
                    rows.push(r);
                }
            }
        }
    }
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&rows)?;
        strata::outputs::write_file(path, &inputs, |w| w.write_all(text.as_bytes()))?;
    }
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    eprintln!(
        "{}: {} pass, {} limit, {} n/a, {} FAIL",
        super::plural(rows.len(), "row"),
        count(Status::Pass),
        count(Status::Limit),
        count(Status::NotApplicable),
        count(Status::Fail)
    );
    if count(Status::Fail) > 0 {
        anyhow::bail!(
            "{} stress criteria failed that no documented limit covers",
            count(Status::Fail)
        );
    }
    Ok(())
}
