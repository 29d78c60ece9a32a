//! The markdown of `strata report`: the method, the machines, the paper's table per
//! scene (every configuration, its times, speedup and error in one row), the Pareto front
//! of error against time, and the sweeps.

use std::collections::BTreeSet;
use std::fmt::Write;

use strata_kernels::registry::Stage;

use super::{Row, Summary};

/// The time a row is placed at on error-against-time plots and fronts: the median wall
/// time (what a caller of render waits), else the median device time (a peer that
/// reports only events).
pub fn time_ms(r: &Row) -> Option<f64> {
    r.wall_ms.or(r.device_ms).map(|s| s.median)
}

/// The error a row is placed at: its RMSE against its reference.
pub fn error_of(r: &Row) -> Option<f64> {
    r.error.and_then(|e| e.rmse)
}

/// For each point (time, error), whether no other point is at least as good in both and
/// better in one (the Pareto front of the fastest for each error).
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(t, e)| {
            !points
                .iter()
                .any(|&(t2, e2)| t2 <= t && e2 <= e && (t2 < t || e2 < e))
        })
        .collect()
}

fn f(x: Option<f64>, prec: usize) -> String {
    x.map_or("–".into(), |v| format!("{v:.prec$}"))
}

fn e(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.2e}"))
}

fn ms(s: Option<Summary>) -> [String; 4] {
    match s {
        Some(s) => [s.median, s.mean, s.min, s.max].map(|v| format!("{v:.3}")),
        None => std::array::from_fn(|_| "–".into()),
    }
}

fn scenes(rows: &[Row]) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in rows {
        if !v.contains(&r.scene) {
            v.push(r.scene.clone());
        }
    }
    v
}

/// The paper's table of the rows of one scene (no sweep rows).
pub fn table(rows: &[&Row]) -> String {
    let mut out = String::new();
    let points: Vec<Option<(f64, f64)>> = rows
        .iter()
        .map(|r| Some((time_ms(r)?, error_of(r)?)))
        .collect();
    let known: Vec<(f64, f64)> = points.iter().flatten().copied().collect();
    let front = pareto(&known);
    let on_front = |p: Option<(f64, f64)>| {
        p.and_then(|p| known.iter().position(|&k| k == p))
            .is_some_and(|i| front[i])
    };
    let _ = writeln!(
        out,
        "| configuration | renders | wall median | mean | min | max | device median | mean | min | max | speedup (wall) | speedup (device) | RMSE | max abs | PSNR dB | within 1/255 | ꟻLIP mean | front |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(18));
    for (r, p) in rows.iter().zip(&points) {
        let [wm, wa, wn, wx] = ms(r.wall_ms);
        let [dm, da, dn, dx] = ms(r.device_ms);
        let err = r.error;
        let name = if r.peer {
            format!("{} (peer)", r.config)
        } else {
            r.config.clone()
        };
        let _ = writeln!(
            out,
            "| {name} | {} | {wm} | {wa} | {wn} | {wx} | {dm} | {da} | {dn} | {dx} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.renders,
            f(r.speedup.wall, 1),
            f(r.speedup.device, 1),
            e(err.and_then(|x| x.rmse)),
            e(err.and_then(|x| x.max_abs)),
            f(err.and_then(|x| x.psnr), 1),
            err.map_or("–".into(), |x| format!("{:.4}%", x.within_1_255 * 100.0)),
            e(err.and_then(|x| x.flip_mean)),
            if on_front(*p) { "●" } else { "" },
        );
    }
    let notes: Vec<String> = rows
        .iter()
        .filter_map(|r| Some(format!("{}: {}", r.config, r.note.as_ref()?)))
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "\nNotes: {}.", notes.join("; "));
    }
    out
}

/// Which of strata's configurations to pick, read off the rows: the fastest, the most
/// accurate, and the Pareto front between them (peers are for comparison, not choices).
pub fn picks(rows: &[&Row]) -> String {
    let pts: Vec<(&Row, f64, f64)> = rows
        .iter()
        .filter(|r| !r.peer)
        .filter_map(|r| Some((*r, time_ms(r)?, error_of(r)?)))
        .collect();
    if pts.is_empty() {
        return String::new();
    }
    // Speed counts only among the images that are right: 99% of pixels within 1/255.
    let right = |r: &Row| r.error.is_some_and(|e| e.within_1_255 >= 0.99);
    let Some(fastest) = pts
        .iter()
        .filter(|p| right(p.0))
        .min_by(|a, b| a.1.total_cmp(&b.1))
    else {
        return String::new();
    };
    let exact = pts
        .iter()
        .min_by(|a, b| a.2.total_cmp(&b.2).then(a.1.total_cmp(&b.1)))
        .unwrap();
    let just: Vec<(f64, f64)> = pts.iter().map(|p| (p.1, p.2)).collect();
    let front = pareto(&just);
    let mut on: Vec<&(&Row, f64, f64)> = pts
        .iter()
        .zip(&front)
        .filter(|x| *x.1)
        .map(|x| x.0)
        .collect();
    on.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Which of strata's configurations to pick (of what ran here): for speed (of those with 99% of pixels within 1/255), **{}** ({:.3} ms, RMSE {:.2e}); for the least error, **{}** ({:.3} ms, RMSE {:.2e}). The front, fastest first: {}.\n",
        fastest.0.config,
        fastest.1,
        fastest.2,
        exact.0.config,
        exact.1,
        exact.2,
        on.iter().map(|p| p.0.config.as_str()).collect::<Vec<_>>().join(", ")
    );
    out
}

/// The fastest layered row of `backend` by the median of `by`, of those whose image is
/// right (99% of pixels within 1/255) and, with `rgb8`, that read back the 8-bit image.
fn fastest_right<'a>(
    rows: &[&'a Row],
    backend: &str,
    rgb8: bool,
    by: fn(&Row) -> Option<Summary>,
) -> Option<(&'a Row, f64)> {
    rows.iter()
        .copied()
        .filter(|r| !r.peer && r.error.is_some_and(|e| e.within_1_255 >= 0.99))
        .filter(|r| {
            r.config_detail
                .as_ref()
                .is_some_and(|c| c.backend == backend && (!rgb8 || c.output == "rgb8"))
        })
        .filter_map(|r| Some((r, by(r)?.median)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// strata against each peer of the same run: per GPU backend, its fastest layered row by
/// median device time and its fastest by median wall time (of the rows whose image is
/// right: 99% of pixels within 1/255), each as a ratio to the peer's (below 1: strata is
/// faster).
pub fn peer_table(rows: &[&Row]) -> String {
    let peers: Vec<&Row> = rows.iter().copied().filter(|r| r.peer).collect();
    let fastest = |backend: &str, by| fastest_right(rows, backend, false, by);
    let mut out = String::new();
    for peer in &peers {
        for backend in ["cuda", "wgpu"] {
            for (what, by) in [
                (
                    "device",
                    (|r: &Row| r.device_ms) as fn(&Row) -> Option<Summary>,
                ),
                ("wall", |r: &Row| r.wall_ms),
            ] {
                let (Some((r, t)), Some(pt)) = (fastest(backend, by), by(peer).map(|s| s.median))
                else {
                    continue;
                };
                if out.is_empty() {
                    let _ = writeln!(
                        out,
                        "| peer | strata's fastest | by | strata ms | peer ms | strata / peer |\n|---|---|---|---|---|---|"
                    );
                }
                let _ = writeln!(
                    out,
                    "| {} | {} | {what} | {t:.3} | {pt:.3} | {:.2} |",
                    peer.config,
                    r.config,
                    t / pt
                );
            }
        }
    }
    out
}

/// The row of `backend` at 2048x2048 with 8 bounces (a resolution sweep's point) whose
/// median wall time is the shortest, with its wall / device ratio.
fn big_frame_ratio<'a>(rows: &[&'a Row], backend: &str) -> Option<(&'a Row, f64)> {
    rows.iter()
        .copied()
        .filter(|r| !r.peer && (r.scene_info.width, r.scene_info.height) == (2048, 2048))
        .filter(|r| {
            r.config_detail
                .as_ref()
                .is_some_and(|c| c.backend == backend && c.bounces == 8)
        })
        .filter_map(|r| Some((r, r.wall_ms?.median, r.device_ms?.median)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(r, wall, device)| (r, wall / device))
}

/// The fast-frames targets (docs/performance.md) read off paper51's rows of one run: the
/// fastest right CUDA row's device time against the CUDA megakernel peer's (at most 0.5),
/// the fastest 8-bit wall time of each GPU backend (at most 0.150 ms on CUDA, 0.500 ms
/// on wgpu), wgpu's fastest device time against CUDA's (at most 1.5), and the wall /
/// device ratio of each GPU backend's fastest 2048x2048 frame with 8 bounces (at most
/// 1.3; from the sweep rows, which have no reference at that size). Empty where the rows
/// lack what a target needs.
pub fn targets(all: &[&Row]) -> String {
    let rows: Vec<&Row> = all.iter().copied().filter(|r| r.sweep.is_none()).collect();
    let rows = &rows[..];
    let best = |backend: &str, rgb8: bool, by| fastest_right(rows, backend, rgb8, by);
    let device = |r: &Row| r.device_ms;
    let wall = |r: &Row| r.wall_ms;
    let peer = rows
        .iter()
        .find(|r| r.peer && r.config.starts_with("cuda-megakernel"))
        .and_then(|r| r.device_ms)
        .map(|s| s.median);
    let mut lines = Vec::new();
    let mut line = |what: &str, row: &Row, value: f64, unit: &str, target: f64| {
        let verdict = if value <= target { "met" } else { "missed" };
        lines.push(format!(
            "| {what} | {} | {value:.3}{unit} | <= {target}{unit} | {verdict} |",
            row.config
        ));
    };
    if let (Some((r, t)), Some(p)) = (best("cuda", false, device), peer) {
        line(
            "CUDA device time / CUDA megakernel peer's",
            r,
            t / p,
            "x",
            0.5,
        );
    }
    if let Some((r, t)) = best("cuda", true, wall) {
        line("CUDA wall, 8-bit image", r, t, " ms", 0.150);
    }
    if let (Some((r, t)), Some((_, c))) = (best("wgpu", false, device), best("cuda", false, device))
    {
        line("wgpu device time / CUDA's", r, t / c, "x", 1.5);
    }
    if let Some((r, t)) = best("wgpu", true, wall) {
        line("wgpu wall, 8-bit image", r, t, " ms", 0.500);
    }
    for (backend, what) in [
        ("cuda", "CUDA wall / device, 2048^2, 8 bounces"),
        ("wgpu", "wgpu wall / device, 2048^2, 8 bounces"),
    ] {
        if let Some((r, ratio)) = big_frame_ratio(all, backend) {
            line(what, r, ratio, "x", 1.3);
        }
    }
    if lines.is_empty() {
        return String::new();
    }
    format!(
        "| target | fastest configuration | measured | target | |\n|---|---|---|---|---|\n{}\n\nWhat stands in the way of the missed ones: [performance.md](performance.md).\n",
        lines.join("\n")
    )
}

/// A sweep's table: one line per point and configuration.
pub fn sweep_table(rows: &[&Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| point | configuration | size | spheres | wall median ms | device median ms | RMSE | ꟻLIP mean | against |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(9));
    for r in rows {
        let s = r.sweep.as_ref().map_or(0, |s| s.value);
        let _ = writeln!(
            out,
            "| {s} | {} | {}x{} | {} | {} | {} | {} | {} | {} |",
            r.config,
            r.scene_info.width,
            r.scene_info.height,
            r.scene_info.spheres,
            f(r.wall_ms.map(|s| s.median), 3),
            f(r.device_ms.map(|s| s.median), 3),
            e(error_of(r)),
            e(r.error.and_then(|x| x.flip_mean)),
            r.error_against.as_deref().unwrap_or("–"),
        );
    }
    out
}

/// FP32 instructions of one ray-sphere test (`sphere_t`: the differences, dot products,
/// discriminant, square root, the pair of roots and their comparisons), an FMA counted
/// once: an estimate read off the source, the compute floor's unit.
pub const INSTRUCTIONS_PER_TEST: f64 = 20.0;

/// The least time one frame can take on the row's GPU: its sphere and shadow tests at
/// the measured FP32 rate (`INSTRUCTIONS_PER_TEST` each, an FMA being 2 of the rate's
/// flops), or the layer stack (16 bytes a texel, written once and read once in the
/// unwind) at the measured bandwidth, whichever is longer. None without counts or rates.
pub fn floor_ms(r: &Row) -> Option<f64> {
    let c = r.counts?;
    let gflops = r.machine.fp32_gflops?;
    let compute = (c.sphere_tests + c.shadow_tests) as f64 * INSTRUCTIONS_PER_TEST
        / (gflops / 2.0 * 1e9)
        * 1e3;
    let memory = r
        .machine
        .bandwidth_gbs
        .map_or(0.0, |bw| c.rays as f64 * 16.0 * 2.0 / (bw * 1e9) * 1e3);
    Some(compute.max(memory))
}

/// The floor of each row that has counts: sphere and shadow tests per frame, the tests
/// per second the row's median time comes to, and its distance from the floor.
fn floor_table(rows: &[&Row]) -> String {
    let mut out = String::new();
    let counted: Vec<&&Row> = rows.iter().filter(|r| r.counts.is_some()).collect();
    if counted.is_empty() {
        return out;
    }
    let _ = writeln!(
        out,
        "| configuration | rays | sphere tests | shadow rays | shadow tests | tests per second (median time) | floor ms | time / floor |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(8));
    for r in counted {
        let c = r.counts.unwrap_or_default();
        let t = r.device_ms.or(r.wall_ms).map(|s| s.median);
        let rate = t.map(|t| (c.sphere_tests + c.shadow_tests) as f64 / (t * 1e-3));
        let floor = floor_ms(r);
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.config,
            c.rays,
            c.sphere_tests,
            c.shadow_rays,
            c.shadow_tests,
            e(rate),
            f(floor, 4),
            f(t.zip(floor).map(|(t, fl)| t / fl), 1)
        );
    }
    out
}

/// Each stage's median device time, for the rows whose backend timed its stages (wgpu's
/// passes; CUDA's launches when run without its graph, else the graph as one stage, with
/// the quantize launch and the read-back beside it). The kernel stages in the registry's
/// order (`Stage::ALL`), then any other (the graph, the read-back) by name.
fn stage_table(rows: &[&Row]) -> String {
    let mut out = String::new();
    let timed: Vec<&&Row> = rows.iter().filter(|r| !r.stages_ms.is_empty()).collect();
    if timed.is_empty() {
        return out;
    }
    let present: BTreeSet<&str> = timed
        .iter()
        .flat_map(|r| r.stages_ms.keys().map(String::as_str))
        .collect();
    let kernels = Stage::ALL.map(Stage::name);
    let mut columns: Vec<&str> = kernels
        .iter()
        .copied()
        .filter(|s| present.contains(s))
        .collect();
    columns.extend(present.iter().filter(|s| !kernels.contains(s)));
    let _ = writeln!(out, "| configuration | device | {} |", columns.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(columns.len() + 2));
    for r in timed {
        let cells: Vec<String> = columns
            .iter()
            .map(|c| f(r.stages_ms.get(*c).map(|s| s.median), 3))
            .collect();
        let device = f(r.device_ms.map(|s| s.median), 3);
        let _ = writeln!(out, "| {} | {device} | {} |", r.config, cells.join(" | "));
    }
    out
}

/// Plot file stems for a scene and a kind ("error-time", "sweep-bounces", ...).
pub fn plot_stem(scene: &str, kind: &str) -> String {
    let clean: String = scene
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{clean}-{kind}")
}

pub const METHOD: &str = "\
## The paper's figures

Segovia, Li and Gao report speedups of their layered CUDA raytracer over a sequential CPU
one of up to 85x (a GTX 280 against a Pentium D), on their own scene of 51 spheres at
512x512 with 3 bounces, which scenes/paper51.toml is made to match (the paper does not
publish its scene). The speedups above are over strata's own sequential reference on the
CPU of the machine named, so they compare a newer CPU as well as a newer GPU.

## Method

Every figure here was measured by `strata bench` and turned into this page by
`strata report` from the JSON files in docs/bench/; nothing is typed in by hand. On a GPU
machine `ci/gpu-bench.sh` (from the `ci/package-gpu-check.sh` folder) runs it all, peers
included; without a GPU `ci/bench-cpu.sh` does; then
`strata report docs/bench/*.json -o docs --plots bench/plots` writes this page.

- **Configurations**: the sequential recursive reference (Algorithm 1, f64, one thread:
  the paper's CPU baseline), the naive Algorithm 2 (f32, CPU), the layered Algorithm 3 on
  the CPU backend (rayon, every core), and every GPU backend that opened (CUDA, wgpu) in
  each sphere layout (naive, incremental, hybrid). A configuration is named
  `backend/layout/pipeline/precision/bBOUNCES`, with `forward` after the pipeline where the
  bounces are composited forward (`--accumulate forward`; the mega pipeline always is) and
  `compact` where only the live rays are traced (`--compact on`). Peers (bench/peers/) are other programs
  run on the same inputs.
- **Times**: each configuration renders `--warmup` times untimed, then `--renders` times
  timed (the reference fewer: `--reference-renders`, said in the notes). Wall time is the
  whole render as a caller sees it (upload, every launch, the read-back); device time is
  the GPU's own events over the stages, where the backend has them. Median, mean, min and
  max in milliseconds. \"Device time by stage\" splits it per stage, summed over the
  frame's launches: wgpu times each pass, CUDA its replayed frame graph as one (run with
  `STRATA_CUDA_GRAPH=0` it times each launch).
- **Speedup**: the reference's median wall time over the configuration's median wall (or
  device) time, both measured in the same run on the same machine.
- **Error**: of the last timed image against the recursive f64 reference at the same
  bounces (the bounce sweep: against the converged 256-bounce f64 image): RMSE, max abs,
  PSNR on linear radiance, the fraction of pixels within 1/255, and the mean ꟻLIP
  (nv-flip, LDR: both images clamped and stored as 8 bits, as the PNGs are). Where the
  reference would take too long (`--reference-max-work`), no error is given.
- **The floor**: the sphere tests (every alive ray of every traced layer against every
  sphere) and shadow tests (each shadow ray against the spheres up to the first blocker)
  of one frame are counted by a pass over the very stage functions (`--count`); where the
  GPU's FP32 rate and bandwidth were measured in the same run (bench/peers/cuda/floor.cu,
  `--floor`), the floor is the longer of the tests at that rate (an estimated 20 FP32
  instructions a test) and the layer stack's traffic at that bandwidth, and each row's
  distance from it is its time over the floor.
- **Plots**: error (RMSE, log) against time (median wall time, else device time; log) for
  every configuration; the Pareto front (no configuration both faster and more accurate)
  is drawn as a line and marked ● in the tables. The reference itself has no error and is
  not plotted.
";

/// The whole markdown page of `rows`; `plots` is the folder of the plots relative to the
/// page, or None where none were drawn.
pub fn markdown(rows: &[Row], plots: Option<&str>, machine_note: Option<&str>) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Benchmarks\n\n<!-- Generated by `strata report`; edit the JSON's run or bench/report.rs, not this file. -->\n"
    );
    let _ = writeln!(out, "Measured on:\n");
    for m in super::record::machines(rows) {
        let _ = writeln!(out, "{m}");
    }
    if let Some(n) = machine_note {
        let _ = writeln!(out, "\n{n}");
    }
    let _ = writeln!(out);
    let img = |stem: &str| -> String {
        match plots {
            Some(dir) => format!("![{stem}]({dir}/{stem}.svg)\n\n"),
            None => String::new(),
        }
    };
    for scene in scenes(rows) {
        let main: Vec<&Row> = rows
            .iter()
            .filter(|r| r.scene == scene && r.sweep.is_none())
            .collect();
        if !main.is_empty() {
            let i = &main[0].scene_info;
            let _ = writeln!(
                out,
                "## {scene}: {}x{}, {}, {}\n",
                i.width,
                i.height,
                crate::words::plural(i.spheres, "sphere"),
                crate::words::plural(i.lights, "light")
            );
            out.push_str(&table(&main));
            out.push('\n');
            out.push_str(&picks(&main));
            out.push_str(&img(&plot_stem(&scene, "error-time")));
            let against = peer_table(&main);
            if !against.is_empty() {
                let _ = writeln!(out, "### {scene}: strata against the peers\n");
                out.push_str(&against);
                out.push('\n');
            }
            let goals = if scene == "paper51" {
                let all: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
                targets(&all)
            } else {
                String::new()
            };
            if !goals.is_empty() {
                let _ = writeln!(out, "### {scene}: the fast-frames targets\n");
                out.push_str(&goals);
                out.push('\n');
            }
            let stages = stage_table(&main);
            if !stages.is_empty() {
                let _ = writeln!(out, "### {scene}: device time by stage (ms, medians)\n");
                out.push_str(&stages);
                out.push('\n');
            }
            let floor = floor_table(&main);
            if !floor.is_empty() {
                let _ = writeln!(out, "### {scene}: the work of one frame\n");
                out.push_str(&floor);
                out.push('\n');
            }
        }
        for kind in ["bounces", "resolution", "spheres"] {
            let sweep: Vec<&Row> = rows
                .iter()
                .filter(|r| r.scene == scene && r.sweep.as_ref().is_some_and(|s| s.kind == kind))
                .collect();
            if sweep.is_empty() {
                continue;
            }
            let _ = writeln!(out, "## {scene}: sweep over {kind}\n");
            out.push_str(&img(&plot_stem(&scene, &format!("sweep-{kind}"))));
            out.push_str(&sweep_table(&sweep));
            out.push('\n');
        }
    }
    out.push_str(METHOD);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_the_points_nothing_beats() {
        let pts = [(1.0, 5.0), (2.0, 1.0), (3.0, 3.0), (1.0, 5.0), (0.5, 9.0)];
        assert_eq!(pareto(&pts), [true, true, false, true, true]);
    }

    /// A row of `config` on `backend` (None: a peer) with median device and wall times.
    fn timed(config: &str, backend: Option<&str>, device: f64, wall: f64, within: f64) -> Row {
        let detail = backend.map_or("null".to_string(), |b| {
            format!(
                r#"{{"algo":"layered","backend":"{b}","layout":"naive","pipeline":"split","precision":"f32","bounces":3}}"#
            )
        });
        let summary = |m: f64| format!(r#"{{"median":{m},"mean":{m},"min":{m},"max":{m},"n":1}}"#);
        let text = format!(
            r#"{{"scene":"s","scene_info":{{"width":1,"height":1,"spheres":1,"lights":1}},
            "config":"{config}","config_detail":{detail},"peer":{},"renders":1,"warmup":0,
            "device_ms":{},"wall_ms":{},"speedup":{{"wall":null,"device":null}},
            "error":{{"rmse":1e-4,"max_abs":1e-2,"psnr":80.0,"within_1_255":{within},"flip_mean":null}},
            "error_against":null,"machine":{{"card":null,"driver":null,"cores":1}},"sweep":null,
            "note":null}}"#,
            backend.is_none(),
            summary(device),
            summary(wall)
        );
        serde_json::from_str(&text).unwrap()
    }

    #[test]
    fn stages_are_tabled_in_the_registrys_order_and_untimed_rows_left_out() {
        let summary = |m: f64| Summary {
            median: m,
            mean: m,
            min: m,
            max: m,
            n: 1,
        };
        let mut wgpu = timed("wgpu/a", Some("wgpu"), 0.3, 1.0, 1.0);
        for (stage, ms) in [("lerp", 0.03), ("camera", 0.01), ("bounce_fused", 0.2)] {
            wgpu.stages_ms.insert(stage.into(), summary(ms));
        }
        let mut cuda = timed("cuda/a", Some("cuda"), 0.25, 0.5, 1.0);
        for (stage, ms) in [
            ("read-back", 0.07),
            ("frame graph", 0.25),
            ("quantize", 0.005),
        ] {
            cuda.stages_ms.insert(stage.into(), summary(ms));
        }
        let cpu = timed("cpu/a", Some("cpu"), 1.0, 1.0, 1.0);
        let text = stage_table(&[&wgpu, &cpu, &cuda]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "| configuration | device | camera | lerp | bounce_fused | quantize | frame graph | read-back |"
        );
        assert_eq!(
            lines[2],
            "| wgpu/a | 0.300 | 0.010 | 0.030 | 0.200 | – | – | – |"
        );
        assert_eq!(
            lines[3],
            "| cuda/a | 0.250 | – | – | – | 0.005 | 0.250 | 0.070 |"
        );
        assert_eq!(lines.len(), 4, "the CPU row has no stages: {text}");
        assert!(stage_table(&[&cpu]).is_empty());
    }

    #[test]
    fn strata_is_set_against_each_peer_by_its_fastest_right_rows() {
        let rows = [
            timed("cuda/a", Some("cuda"), 0.4, 0.8, 1.0),
            timed("cuda/b", Some("cuda"), 0.5, 0.7, 1.0),
            // Faster, but its image is wrong: never the one compared.
            timed("cuda/wrong", Some("cuda"), 0.1, 0.1, 0.5),
            timed("peer", None, 0.2, 0.35, 1.0),
        ];
        let refs: Vec<&Row> = rows.iter().collect();
        let t = peer_table(&refs);
        assert!(
            t.contains("| peer | cuda/a | device | 0.400 | 0.200 | 2.00 |"),
            "{t}"
        );
        assert!(
            t.contains("| peer | cuda/b | wall | 0.700 | 0.350 | 2.00 |"),
            "{t}"
        );
        assert!(!t.contains("wrong") && !t.contains("wgpu"), "{t}");
        assert_eq!(peer_table(&refs[..3]), "", "no peer, no table");
    }

    #[test]
    fn a_configuration_measured_in_two_steps_is_kept_once_with_its_most_renders() {
        let mut thirty = timed("cuda/a", Some("cuda"), 0.4, 0.8, 1.0);
        thirty.renders = 30;
        let rows = vec![
            timed("cuda/a", Some("cuda"), 0.5, 0.9, 1.0),
            timed("cuda/b", Some("cuda"), 0.6, 0.9, 1.0),
            thirty,
        ];
        let (kept, left_out) = crate::bench::record::merge_repeats(rows);
        assert_eq!(left_out, 1);
        let names: Vec<&str> = kept.iter().map(|r| r.config.as_str()).collect();
        assert_eq!(names, ["cuda/a", "cuda/b"]);
        assert_eq!(
            kept[0].renders, 30,
            "the row of the most renders, in the first's place"
        );
    }

    #[test]
    fn the_targets_are_judged_from_the_rows() {
        let rows = [
            timed("cuda/a", Some("cuda"), 0.09, 0.8, 1.0),
            timed("wgpu/a", Some("wgpu"), 0.2, 0.4, 1.0),
            timed("cuda-megakernel/b3", None, 0.2, 0.35, 1.0),
        ];
        let refs: Vec<&Row> = rows.iter().collect();
        let t = targets(&refs);
        assert!(
            t.contains(
                "| CUDA device time / CUDA megakernel peer's | cuda/a | 0.450x | <= 0.5x | met |"
            ),
            "{t}"
        );
        assert!(
            t.contains("| wgpu device time / CUDA's | wgpu/a | 2.222x | <= 1.5x | missed |"),
            "{t}"
        );
        // No 8-bit rows: no wall targets.
        assert!(!t.contains("wall"), "{t}");
        assert_eq!(
            targets(&refs[..1]),
            "",
            "no peer, no wgpu: nothing to judge"
        );
    }

    /// The large-frame target: the fastest-wall row of each backend at 2048x2048 with 8
    /// bounces, from the sweep rows; a row of other bounces or size never counts.
    #[test]
    fn the_large_frame_target_takes_the_2048_rows_of_8_bounces() {
        let big = |config: &str, backend: &str, device: f64, wall: f64, bounces: u32| {
            let mut r = timed(config, Some(backend), device, wall, 1.0);
            (r.scene_info.width, r.scene_info.height) = (2048, 2048);
            r.config_detail.as_mut().unwrap().bounces = bounces;
            r.sweep = Some(crate::bench::record::Sweep {
                kind: "resolution".into(),
                value: 2048,
            });
            r.error = None;
            r
        };
        let rows = [
            big("cuda/split/b8", "cuda", 10.0, 12.0, 8),
            big("cuda/fused/b8", "cuda", 11.0, 11.5, 8),
            // Shorter wall, but 3 bounces: not the target's frame.
            big("cuda/split/b3", "cuda", 1.0, 2.0, 3),
            big("wgpu/split/b8", "wgpu", 10.0, 20.0, 8),
            // Not a sweep row, not 2048: ignored by this target.
            timed("cuda/small", Some("cuda"), 0.1, 0.2, 1.0),
        ];
        let refs: Vec<&Row> = rows.iter().collect();
        let t = targets(&refs);
        assert!(
            t.contains(
                "| CUDA wall / device, 2048^2, 8 bounces | cuda/fused/b8 | 1.045x | <= 1.3x | met |"
            ),
            "{t}"
        );
        assert!(
            t.contains(
                "| wgpu wall / device, 2048^2, 8 bounces | wgpu/split/b8 | 2.000x | <= 1.3x | missed |"
            ),
            "{t}"
        );
        assert!(!t.contains("b3"), "{t}");
    }

    #[test]
    fn the_floor_is_the_longer_of_compute_and_memory() {
        let text = r#"{"scene":"s","scene_info":{"width":1,"height":1,"spheres":1,"lights":1},
            "config":"c","config_detail":null,"peer":false,"renders":1,"warmup":0,
            "device_ms":null,"wall_ms":null,"speedup":{"wall":null,"device":null},
            "error":null,"error_against":null,"machine":{"card":null,"driver":null,"cores":1,
            "cpu":null,"fp32_gflops":2000.0,"bandwidth_gbs":1.0},"sweep":null,
            "counts":{"rays":1000000,"sphere_tests":50000000,"shadow_rays":0,"shadow_tests":50000000},
            "note":null}"#;
        let mut r: Row = serde_json::from_str(text).unwrap();
        // 1e8 tests x 20 instructions at 1e12 instructions/s = 2 ms; 32 MB at 1 GB/s = 32 ms.
        assert!((floor_ms(&r).unwrap() - 32.0).abs() < 1e-9);
        r.machine.bandwidth_gbs = Some(1000.0);
        assert!((floor_ms(&r).unwrap() - 2.0).abs() < 1e-9);
        r.machine.fp32_gflops = None;
        assert_eq!(floor_ms(&r), None);
    }
}
