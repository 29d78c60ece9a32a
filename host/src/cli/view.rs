//! `strata view SCENE`: the viewer's arguments (the viewer itself is host/src/view/).

use std::path::PathBuf;

use strata::backend::{BackendKind, LayoutChoice, PipelineChoice, Precision};

#[derive(clap::Args, Clone, Debug)]
pub struct ViewArgs {
    /// The scene file (TOML, docs/spec.md); watched, and reloaded when it changes.
    pub scene: PathBuf,
    /// Where the frames are rendered (auto: CUDA, then a wgpu GPU, then the CPU).
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    /// Present as fast as frames come (the surface's immediate or mailbox mode) rather
    /// than at the display's rate: for measuring.
    #[arg(long)]
    pub no_vsync: bool,
    /// Override the scene's max_bounces (+ and - change it live).
    #[arg(long, value_parser = super::render::bounces_parser())]
    pub bounces: Option<u32>,
    /// The sphere layout, as `strata render --layout` (L cycles it live).
    #[arg(long, value_enum)]
    pub layout: Option<LayoutChoice>,
    /// How a bounce's stages are launched, as `strata render --pipeline` (K cycles it).
    #[arg(long, value_enum, default_value_t = PipelineChoice::Auto)]
    pub pipeline: PipelineChoice,
    /// The sphere test's arithmetic, as `strata render --precision` (F cycles it).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub precision: Precision,
    /// The bounce cut-off, as `strata render --tolerance` (T cycles it).
    #[arg(long, value_parser = super::render::tolerance_parser)]
    pub tolerance: Option<f64>,
    /// Render at WIDTHxHEIGHT instead of the scene's size (the camera's field of view
    /// is kept; the aspect follows the size).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Where P writes its PNGs (view_NNNN.png, the first number not taken).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub shots: PathBuf,
    /// Headless: render N frames orbiting the camera once around its look-at point, with
    /// no window and no input (frame 0 is the scene's own camera), then print the frame
    /// rate. Needs --record DIR or --no-write.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: Option<u32>,
    /// With --frames: write frame i to DIR/frame_%04d.png.
    #[arg(
        long,
        value_name = "DIR",
        requires = "frames",
        conflicts_with = "no_write"
    )]
    pub record: Option<PathBuf>,
    /// With --frames: write nothing (a benchmark of the loop).
    #[arg(long, requires = "frames")]
    pub no_write: bool,
}

/// `--size WxH`: two positive integers.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?}: give the size as WIDTHxHEIGHT (1920x1080)"))?;
    let n = |t: &str| match t.trim().parse::<u32>() {
        Ok(v) if v > 0 => Ok(v),
        _ => Err(format!(
            "{s:?}: {t:?} is not a positive whole number of pixels"
        )),
    };
    Ok((n(w)?, n(h)?))
}

pub fn run(a: ViewArgs) -> anyhow::Result<()> {
    if a.frames.is_some() && a.record.is_none() && !a.no_write {
        anyhow::bail!("--frames N renders headless: add --record DIR to write the frames, or --no-write to time them");
    }
    crate::view::run(&a)
}

#[cfg(test)]
mod tests {
    use super::parse_size;

    #[test]
    fn sizes() {
        assert_eq!(parse_size("1920x1080"), Ok((1920, 1080)));
        assert_eq!(parse_size("512X512"), Ok((512, 512)));
        for bad in ["512", "0x5", "ax5", "5x", "-1x3"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }
}
