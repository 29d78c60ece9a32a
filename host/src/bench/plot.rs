//! The plots of `strata report` (plotters): for each scene, every configuration's error
//! against its time with the Pareto front, and each sweep. Each is written as SVG and
//! PNG.
//!
//! plotters draws text through ab_glyph from a TrueType font registered at run time, not
//! through fontconfig or system font libraries (which CI and the GPU machine may lack):
//! [`init_font`] finds one (STRATA_PLOT_FONT, else the usual DejaVu and Liberation
//! paths); without one no plot is drawn and the report says so.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::Context;
use plotters::prelude::*;

use super::report::{error_of, pareto, time_ms};
use super::Row;

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

static FONT: OnceLock<Result<PathBuf, String>> = OnceLock::new();

/// Registers the plots' font once; the path used, or why there is none.
pub fn init_font() -> Result<PathBuf, String> {
    FONT.get_or_init(|| {
        let candidates: Vec<PathBuf> = std::env::var_os("STRATA_PLOT_FONT")
            .map(PathBuf::from)
            .into_iter()
            .chain(FONT_PATHS.iter().map(PathBuf::from))
            .collect();
        for p in &candidates {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(p.clone());
                }
            }
        }
        Err(format!(
            "no TrueType font found (set STRATA_PLOT_FONT; tried {})",
            FONT_PATHS.join(", ")
        ))
    })
    .clone()
}

/// One series of a plot: a label and its points (x, y), in order.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Draw the points joined by a line.
    pub line: bool,
    /// A label per point, drawn beside it.
    pub point_labels: Vec<String>,
}

pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series>,
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    // A margin of a fifth of a decade each side (and a decade for a single value).
    let (lo, hi) = if lo == hi {
        (lo / 3.0, hi * 3.0)
    } else {
        (lo, hi)
    };
    (lo / 1.6, hi * 1.6)
}

/// The plot area's size; the legend is drawn beside it, in as many columns as it needs.
const CHART: (u32, u32) = (760, 640);
/// One legend entry's height and one legend column's width, in pixels.
const LEGEND_ROW: u32 = 16;
const LEGEND_COLUMN: u32 = 330;

fn legend_rows() -> u32 {
    (CHART.1 - 2 * LEGEND_ROW) / LEGEND_ROW
}

/// The image size for `c`: the plot and its legend's columns beside it, so that no entry
/// hides a point however many configurations there are.
fn size(c: &Chart) -> (u32, u32) {
    let columns = (c.series.len() as u32).div_ceil(legend_rows()).max(1);
    (CHART.0 + columns * LEGEND_COLUMN, CHART.1)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    c: &Chart,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let (plot, legend) = root.split_horizontally(CHART.0);
    let root = plot;
    let xs = bounds(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let ys = bounds(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((xs.0..xs.1).log_scale(), (ys.0..ys.1).log_scale())
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .x_label_formatter(&|v| {
            // Sphere counts and widths as integers, times with the digits they need.
            if *v >= 100.0 {
                format!("{v:.0}")
            } else {
                format!("{v:.3}")
            }
        })
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for (i, s) in c.series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite())
            .collect();
        let (column, row) = (i as u32 / legend_rows(), i as u32 % legend_rows());
        let (lx, ly) = (
            (column * LEGEND_COLUMN + 8) as i32,
            ((row + 2) * LEGEND_ROW) as i32,
        );
        if s.line {
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            legend
                .draw(&PathElement::new(
                    [(lx, ly), (lx + 16, ly)],
                    color.stroke_width(2),
                ))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        } else {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 5, color.filled())))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            legend
                .draw(&Circle::new((lx + 8, ly), 5, color.filled()))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        legend
            .draw(&Text::new(
                s.label.clone(),
                (lx + 22, ly - 7),
                ("sans-serif", 12).into_font().color(&BLACK),
            ))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        for (p, l) in s.points.iter().zip(&s.point_labels) {
            if p.0 > 0.0 && p.1 > 0.0 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        l.clone(),
                        *p,
                        ("sans-serif", 11).into_font().color(&BLACK),
                    )))
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
            }
        }
    }
    root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// Writes `stem`.svg and `stem`.png in `dir`, each through a temporary file renamed into
/// place.
pub fn write(dir: &Path, stem: &str, chart: &Chart) -> anyhow::Result<Vec<PathBuf>> {
    init_font().map_err(|e| anyhow::anyhow!(e))?;
    let mut written = Vec::new();
    for ext in ["svg", "png"] {
        let target = dir.join(format!("{stem}.{ext}"));
        let mut builder = tempfile::Builder::new();
        let suffix = format!(".{ext}");
        builder.prefix(".strata-plot-").suffix(&suffix);
        // tempfile creates 0600 files; a plot is an ordinary file (0666 less the umask).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder
            .tempfile_in(dir)
            .with_context(|| format!("creating a temporary file in {}", dir.display()))?;
        if ext == "svg" {
            draw(
                SVGBackend::new(tmp.path(), size(chart)).into_drawing_area(),
                chart,
            )
        } else {
            draw(
                BitMapBackend::new(tmp.path(), size(chart)).into_drawing_area(),
                chart,
            )
        }
        .with_context(|| format!("drawing {}", target.display()))?;
        tmp.persist(&target)
            .with_context(|| format!("writing {}", target.display()))?;
        written.push(target);
    }
    Ok(written)
}

/// Error against time of a scene's configurations, the front as a line.
pub fn error_time(scene: &str, rows: &[&Row]) -> Chart<'static> {
    let pts: Vec<(&Row, (f64, f64))> = rows
        .iter()
        .filter_map(|r| Some((*r, (time_ms(r)?, error_of(r)?.max(1e-12)))))
        .collect();
    let just: Vec<(f64, f64)> = pts.iter().map(|p| p.1).collect();
    let on = pareto(&just);
    let mut front: Vec<(f64, f64)> = just
        .iter()
        .zip(&on)
        .filter(|x| *x.1)
        .map(|x| *x.0)
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut series: Vec<Series> = pts
        .iter()
        .map(|(r, p)| Series {
            label: if r.peer {
                format!("{} (peer)", r.config)
            } else {
                r.config.clone()
            },
            points: vec![*p],
            line: false,
            point_labels: vec![],
        })
        .collect();
    series.push(Series {
        label: "Pareto front".into(),
        points: front,
        line: true,
        point_labels: vec![],
    });
    Chart {
        title: Box::leak(format!("{scene}: error against time").into_boxed_str()),
        x_label: "median time per frame (ms)",
        y_label: "RMSE against the f64 reference",
        series,
    }
}

/// A sweep: for bounces, error against time (each point labelled with its bounces); for
/// resolution and spheres, time against the swept value; one series per configuration.
pub fn sweep(scene: &str, kind: &str, rows: &[&Row]) -> Chart<'static> {
    let mut names: Vec<String> = Vec::new();
    for r in rows {
        let key = r.config_detail.as_ref().map_or(r.config.clone(), |c| {
            let mut c = c.clone();
            c.bounces = 0;
            c.name().trim_end_matches("/b0").to_string()
        });
        if !names.contains(&key) {
            names.push(key);
        }
    }
    let key_of = |r: &Row| {
        r.config_detail.as_ref().map_or(r.config.clone(), |c| {
            let mut c = c.clone();
            c.bounces = 0;
            c.name().trim_end_matches("/b0").to_string()
        })
    };
    let series = names
        .iter()
        .map(|name| {
            let mine: Vec<&&Row> = rows.iter().filter(|r| &key_of(r) == name).collect();
            let value = |r: &Row| r.sweep.as_ref().map_or(0, |s| s.value);
            let (points, labels) = if kind == "bounces" {
                mine.iter()
                    .filter_map(|r| {
                        Some(((time_ms(r)?, error_of(r)?.max(1e-12)), value(r).to_string()))
                    })
                    .unzip()
            } else {
                mine.iter()
                    .filter_map(|r| Some(((value(r) as f64, time_ms(r)?), String::new())))
                    .unzip()
            };
            Series {
                label: name.clone(),
                points,
                line: true,
                point_labels: if kind == "bounces" { labels } else { vec![] },
            }
        })
        .collect();
    let (x_label, y_label) = match kind {
        "bounces" => (
            "median time per frame (ms)",
            "RMSE against the converged image",
        ),
        "resolution" => ("image width (pixels)", "median time per frame (ms)"),
        _ => ("spheres", "median time per frame (ms)"),
    };
    Chart {
        title: Box::leak(format!("{scene}: sweep over {kind}").into_boxed_str()),
        x_label,
        y_label,
        series,
    }
}
