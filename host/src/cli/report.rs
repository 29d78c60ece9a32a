//! `strata report JSON... -o DIR`: the markdown tables and the plots of one or more
//! `strata bench --json` files (several scenes or runs combined).

use std::path::{Path, PathBuf};

use anyhow::Context;
use strata::bench::{plot, record, report, Row};

#[derive(clap::Args)]
pub struct ReportArgs {
    /// JSON files written by `strata bench --json`.
    #[arg(required = true)]
    pub json: Vec<PathBuf>,
    /// Folder for the markdown page and the plots (created if missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// File name of the markdown page inside the folder.
    #[arg(long, default_value = "benchmarks.md")]
    pub name: String,
    /// Folder of the plots, relative to the output folder.
    #[arg(long, default_value = "plots")]
    pub plots: String,
    /// A sentence about the machine that the rows cannot say (shared, throttled, ...),
    /// printed under the machine list.
    #[arg(long)]
    pub machine_note: Option<String>,
}

/// Checks, before the work, that the report can go into `dir`: a directory or a name
/// still free, and its page `dir/name` none of `inputs`.
pub fn check_report(dir: &Path, name: &str, inputs: &[&Path]) -> anyhow::Result<()> {
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => {
            anyhow::bail!(
                "{}: is not a directory; the report is a folder (its page and plots)",
                dir.display()
            )
        }
        Ok(_) => {
            strata::outputs::check(&[dir.join(name).as_path()], inputs)?;
        }
        Err(_) => {}
    }
    Ok(())
}

/// Writes `dir/name` and the plots under `dir/plots`; without a font the plots are left
/// out and the page says so. The page is none of `inputs`.
pub fn write_report(
    rows: &[Row],
    dir: &Path,
    name: &str,
    plots: &str,
    machine_note: Option<&str>,
    inputs: &[&Path],
) -> anyhow::Result<()> {
    check_report(dir, name, inputs)?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let plot_dir = dir.join(plots);
    let font = plot::init_font();
    let mut drawn = 0;
    if font.is_ok() {
        std::fs::create_dir_all(&plot_dir)
            .with_context(|| format!("creating {}", plot_dir.display()))?;
        let mut scenes: Vec<&str> = Vec::new();
        for r in rows {
            if !scenes.contains(&r.scene.as_str()) {
                scenes.push(&r.scene);
            }
        }
        for scene in scenes {
            let main: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == scene && r.sweep.is_none())
                .collect();
            if !main.is_empty() {
                let chart = plot::error_time(scene, &main);
                drawn +=
                    plot::write(&plot_dir, &report::plot_stem(scene, "error-time"), &chart)?.len();
            }
            for kind in ["bounces", "resolution", "spheres"] {
                let sweep: Vec<&Row> = rows
                    .iter()
                    .filter(|r| {
                        r.scene == scene && r.sweep.as_ref().is_some_and(|s| s.kind == kind)
                    })
                    .collect();
                if !sweep.is_empty() {
                    let chart = plot::sweep(scene, kind, &sweep);
                    let stem = report::plot_stem(scene, &format!("sweep-{kind}"));
                    drawn += plot::write(&plot_dir, &stem, &chart)?.len();
                }
            }
        }
    }
    let mut page = report::markdown(rows, font.is_ok().then_some(plots), machine_note);
    if let Err(why) = &font {
        page.push_str(&format!("\n(No plots: {why}.)\n"));
        eprintln!("strata report: no plots: {why}");
    }
    let path = dir.join(name);
    strata::outputs::write_file(&path, inputs, |w| w.write_all(page.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "strata report: {} -> {} ({} in {})",
        super::plural(rows.len(), "row"),
        path.display(),
        super::plural(drawn, "plot file"),
        plot_dir.display()
    );
    Ok(())
}

pub fn run(a: ReportArgs) -> anyhow::Result<()> {
    let inputs: Vec<&Path> = a.json.iter().map(PathBuf::as_path).collect();
    check_report(&a.output, &a.name, &inputs)?;
    let mut rows = Vec::new();
    for path in &a.json {
        rows.extend(record::read(path)?);
    }
    let (rows, repeats) = record::merge_repeats(rows);
    if repeats > 0 {
        eprintln!(
            "strata report: {} a configuration measured in another step: the one of the most renders is kept",
            match repeats {
                1 => "1 row repeats".to_string(),
                n => format!("{n} rows repeat"),
            }
        );
    }
    anyhow::ensure!(
        !rows.is_empty(),
        "no rows in {}",
        a.json
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    write_report(
        &rows,
        &a.output,
        &a.name,
        &a.plots,
        a.machine_note.as_deref(),
        &inputs,
    )
}
