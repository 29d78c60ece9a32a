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

/// Ten colours told apart by most eyes, colour-blind ones included (Tableau 10).
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The marker shapes, as polygons in pixels around the point.
const MARKERS: usize = 5;

fn marker_outline(shape: usize) -> Vec<(i32, i32)> {
    match shape % MARKERS {
        0 => (0..12)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 12.0;
                (
                    (5.0 * a.cos()).round() as i32,
                    (5.0 * a.sin()).round() as i32,
                )
            })
            .collect(),
        1 => vec![(-4, -4), (4, -4), (4, 4), (-4, 4)],
        2 => vec![(0, -6), (5, 4), (-5, 4)],
        3 => vec![(0, -6), (6, 0), (0, 6), (-6, 0)],
        _ => vec![(-5, -4), (5, -4), (0, 6)],
    }
}

/// Series `i`'s colour, marker and whether the marker is filled: every colour with the
/// first marker, then every colour with the next, then all of them hollow, so that no two
/// of the first hundred series look alike.
fn look(i: usize) -> (RGBColor, usize, bool) {
    let n = COLOURS.len();
    (
        COLOURS[i % n],
        (i / n) % MARKERS,
        (i / (n * MARKERS)).is_multiple_of(2),
    )
}

/// The labelled ticks (bold) and the grid lines between them (light) of a log axis over
/// `lo..hi`: each decade, with 2 and 5 (and 3 under one decade) between decades where the
/// axis spans few, every other decade where it spans many.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let span = (hi / lo).log10();
    let mantissas: &[f64] = if span < 1.0 {
        &[1.0, 2.0, 3.0, 5.0]
    } else if span < 3.0 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let every = if span > 10.0 { 2 } else { 1 };
    let inside = |v: &f64| *v >= lo && *v <= hi;
    let mut bold = Vec::new();
    let mut light = Vec::new();
    for k in first..=last {
        let decade = 10f64.powi(k);
        if k.rem_euclid(every) == 0 {
            bold.extend(mantissas.iter().map(|m| m * decade).filter(inside));
        }
        light.extend((1..10).map(|m| m as f64 * decade).filter(inside));
    }
    (bold, light)
}

/// A tick's label: plain digits from 0.01 to 99999, else as 1e-6.
fn tick_label(v: f64) -> String {
    // The nudge keeps a power of ten computed a rounding below itself in its decade.
    let k = (v.log10() + 1e-9).floor() as i32;
    if (-2..=4).contains(&k) {
        format!("{:.*}", (-k).max(0) as usize, v)
    } else {
        let m = v / 10f64.powi(k);
        format!("{}e{k}", (m * 10.0).round() / 10.0)
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    c: &Chart,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    root.fill(&WHITE).map_err(e)?;
    let (plot, legend) = root.split_horizontally(CHART.0);
    let root = plot;
    let xs = bounds(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let ys = bounds(c.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let (x_bold, x_light) = log_ticks(xs.0, xs.1);
    let (y_bold, y_light) = log_ticks(ys.0, ys.1);
    let mut chart = ChartBuilder::on(&root)
        .caption(c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (xs.0..xs.1)
                .log_scale()
                .with_key_points(x_bold)
                .with_light_points(x_light),
            (ys.0..ys.1)
                .log_scale()
                .with_key_points(y_bold)
                .with_light_points(y_light),
        )
        .map_err(e)?;
    chart
        .configure_mesh()
        .bold_line_style(RGBColor(200, 200, 200))
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    for (i, s) in c.series.iter().enumerate() {
        let (colour, shape, filled) = look(i);
        let (fill, edge) = if filled {
            (colour.filled(), BLACK.mix(0.6).stroke_width(1))
        } else {
            (WHITE.filled(), colour.stroke_width(2))
        };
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
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(e)?;
            legend
                .draw(&PathElement::new(
                    [(lx, ly), (lx + 16, ly)],
                    colour.stroke_width(2),
                ))
                .map_err(e)?;
        }
        let outline = marker_outline(shape);
        let closed: Vec<(i32, i32)> = outline.iter().chain(outline.first()).copied().collect();
        chart
            .draw_series(pts.iter().map(|&p| {
                EmptyElement::at(p)
                    + Polygon::new(outline.clone(), fill)
                    + PathElement::new(closed.clone(), edge)
            }))
            .map_err(e)?;
        legend
            .draw(
                &(EmptyElement::at((lx + 8, ly))
                    + Polygon::new(outline.clone(), fill)
                    + PathElement::new(closed.clone(), edge)),
            )
            .map_err(e)?;
        legend
            .draw(&Text::new(
                s.label.clone(),
                (lx + 22, ly - 7),
                ("sans-serif", 12).into_font().color(&BLACK),
            ))
            .map_err(e)?;
        for (p, l) in s.points.iter().zip(&s.point_labels) {
            if p.0 > 0.0 && p.1 > 0.0 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        l.clone(),
                        *p,
                        ("sans-serif", 11).into_font().color(&BLACK),
                    )))
                    .map_err(e)?;
            }
        }
    }
    root.present().map_err(e)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every axis range a report draws gets at least two labels, at most a dozen, none
    /// repeated, each short (labels that ran together read `5.0006.0007.000`).
    #[test]
    fn log_axes_have_a_few_distinct_short_labels() {
        for (lo, hi) in [
            (5.0, 7.0),
            (0.2, 0.8),
            (0.004, 0.03),
            (300.0, 900.0),
            (64.0, 4096.0),
            (10.0, 1e6),
            (1e-12, 1.0),
            (2e-7, 3e-4),
        ] {
            let (lo, hi) = bounds([lo, hi].into_iter());
            let (bold, light) = log_ticks(lo, hi);
            let labels: Vec<String> = bold.iter().map(|&v| tick_label(v)).collect();
            assert!((2..=12).contains(&labels.len()), "{lo}..{hi}: {labels:?}");
            let mut unique = labels.clone();
            unique.dedup();
            assert_eq!(unique, labels, "{lo}..{hi}");
            assert!(
                labels.iter().all(|l| l.len() <= 6),
                "{lo}..{hi}: {labels:?}"
            );
            assert!(bold.iter().chain(&light).all(|v| (lo..=hi).contains(v)));
        }
        assert_eq!(tick_label(0.001), "1e-3");
        assert_eq!(tick_label(0.05), "0.05");
        assert_eq!(tick_label(0.5), "0.5");
        assert_eq!(tick_label(1000.0), "1000");
        assert_eq!(tick_label(1e-6), "1e-6");
        assert_eq!(tick_label(2e5), "2e5");
    }

    #[test]
    fn the_first_hundred_series_look_different() {
        let looks: Vec<_> = (0..100).map(look).collect();
        for (i, a) in looks.iter().enumerate() {
            assert!(!looks[..i].contains(a), "series {i} repeats {a:?}");
        }
    }
}
