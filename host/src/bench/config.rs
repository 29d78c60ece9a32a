//! What one row of the benchmark measures: an algorithm, where it runs, and the options
//! that change its output or its speed. New options (pipelines, precisions) become new
//! fields here and new parts of [`Config::name`], so old JSON stays readable.

use serde::{Deserialize, Serialize};

use crate::backend::{Accumulate, BackendKind, Compact, Layout, Pipeline, Precision};

/// The algorithm of a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// Algorithm 1, recursive, f64, one thread: the sequential reference.
    Recursive,
    /// Algorithm 2, the naive loop (f32 stage functions, CPU).
    Naive,
    /// Algorithm 3 on a backend.
    Layered,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    pub algo: Algo,
    /// "cpu", "cuda" or "wgpu" (for the CPU-only algorithms: "cpu").
    pub backend: String,
    /// The sphere layout of the GPU intersect stage; None where it means nothing.
    pub layout: Option<String>,
    /// How the stages are launched: "split" (one launch per stage), "fused" (one per
    /// bounce) or "mega" (one per frame); the CPU-only algorithms' own name.
    pub pipeline: String,
    /// Arithmetic of the stages: "f32", or "f64" for the reference; for a layered row
    /// the sphere test's (`--precision f32|f64`).
    pub precision: String,
    pub bounces: u32,
    /// What the timed renders read back: "f32" (the linear floats) or "rgb8" (the 8-bit
    /// image a PNG holds, quantised on the device by the GPU backends).
    #[serde(default = "f32_output")]
    pub output: String,
    /// How the bounces become the image: "stack" (the layer stack, unwound by lerp) or
    /// "forward" (composited as they come; the megakernel's only way).
    #[serde(default = "stack")]
    pub accumulate: String,
    /// `--devices`: the devices of the backend the row renders on at once ("all",
    /// "0,2,3"), with bands of `band_rows` rows (None: the default of `render --devices`);
    /// absent for one device opened as `render` opens it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub devices: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_rows: Option<u32>,
    /// `--compact`: "on" where the bounces after the first trace the live rays only
    /// (the same image bit for bit), else "off".
    #[serde(default = "compact_off")]
    pub compact: String,
    /// `--tolerance` of the bounce cut-off (crate::plan::Cut); None: exact, every bounce
    /// (rows from before the cut-off existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// `--specialise off`: the general kernels; true (the default) takes the kernels
    /// specialised for the scene's plan.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub specialise: bool,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

fn f32_output() -> String {
    "f32".into()
}

fn stack() -> String {
    Accumulate::Stack.name().into()
}

fn compact_off() -> String {
    Compact::Off.name().into()
}

/// `v` to four significant figures in exponent form, trailing zeros dropped
/// (1.961e-3, 1e-3): short enough for a row name, precise enough to tell options apart.
pub fn short_figure(v: f64) -> String {
    let full = format!("{v:.3e}");
    match full.split_once('e') {
        Some((mantissa, exp)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exp}")
        }
        _ => full,
    }
}

impl Config {
    pub fn recursive(bounces: u32) -> Config {
        Config {
            algo: Algo::Recursive,
            backend: "cpu".into(),
            layout: None,
            pipeline: "recursive".into(),
            precision: "f64".into(),
            bounces,
            output: f32_output(),
            accumulate: stack(),
            devices: None,
            band_rows: None,
            compact: compact_off(),
            tolerance: None,
            specialise: true,
        }
    }

    pub fn naive(bounces: u32) -> Config {
        Config {
            algo: Algo::Naive,
            backend: "cpu".into(),
            layout: None,
            pipeline: "naive".into(),
            precision: "f32".into(),
            bounces,
            output: f32_output(),
            accumulate: stack(),
            devices: None,
            band_rows: None,
            compact: compact_off(),
            tolerance: None,
            specialise: true,
        }
    }

    /// Algorithm 3 on `backend` (not `Auto`); the CPU has no layouts.
    pub fn layered(backend: BackendKind, layout: Layout, bounces: u32) -> Config {
        let name = backend.name();
        Config {
            algo: Algo::Layered,
            backend: name.into(),
            // The CPU's only layout besides its sphere loop is the hierarchy.
            layout: (backend != BackendKind::Cpu || layout == Layout::Bvh)
                .then(|| layout.name().to_string()),
            pipeline: Pipeline::Split.name().into(),
            precision: "f32".into(),
            bounces,
            output: f32_output(),
            accumulate: stack(),
            devices: None,
            band_rows: None,
            compact: compact_off(),
            tolerance: None,
            specialise: true,
        }
    }

    /// This layered configuration with the bounces launched as `pipeline` (mega:
    /// composited forward).
    pub fn with_pipeline(mut self, pipeline: Pipeline) -> Config {
        self.pipeline = pipeline.name().into();
        if pipeline == Pipeline::Mega {
            self.accumulate = Accumulate::Forward.name().into();
        }
        self
    }

    /// This layered configuration compositing the bounces as `accumulate` (stack or
    /// forward; the megakernel stays forward).
    pub fn with_accumulate(mut self, accumulate: Accumulate) -> Config {
        if self.pipeline != Pipeline::Mega.name() {
            self.accumulate = accumulate.name().into();
        }
        self
    }

    /// The accumulation of a layered configuration.
    pub fn accumulate_kind(&self) -> Accumulate {
        Accumulate::ALL
            .into_iter()
            .find(|a| a.name() == self.accumulate)
            .unwrap_or_default()
    }

    /// This layered configuration on the devices `list` (`--devices`), in bands of
    /// `band_rows` rows.
    pub fn with_devices(mut self, list: &str, band_rows: Option<u32>) -> Config {
        self.devices = Some(list.to_string());
        self.band_rows = band_rows;
        self
    }

    /// This layered configuration with `--compact`.
    pub fn with_compact(mut self, compact: Compact) -> Config {
        self.compact = compact.name().into();
        self
    }

    /// The compaction of a layered configuration.
    pub fn compact_kind(&self) -> Compact {
        Compact::ALL
            .into_iter()
            .find(|c| c.name() == self.compact)
            .unwrap_or_default()
    }

    /// This layered configuration reading back the 8-bit image.
    pub fn rgb8(mut self) -> Config {
        self.output = "rgb8".into();
        self
    }

    /// This layered configuration with the sphere test in `precision` (f32 or f64).
    pub fn with_precision(mut self, precision: Precision) -> Config {
        self.precision = precision.name().into();
        self
    }

    /// The sphere-test precision of a layered configuration.
    pub fn precision_kind(&self) -> Precision {
        match self.precision.as_str() {
            "f64" => Precision::F64,
            _ => Precision::F32,
        }
    }

    /// This layered configuration with the bounce cut-off at `tolerance` (0: none).
    pub fn with_tolerance(mut self, tolerance: f64) -> Config {
        self.tolerance = (tolerance > 0.0).then_some(tolerance);
        self
    }

    /// This layered configuration on the general kernels (`--specialise off`).
    pub fn general(mut self) -> Config {
        self.specialise = false;
        self
    }

    /// The scene as this row renders it: its tolerance and kernels applied.
    pub fn apply(&self, scene: &crate::scene::gpu::GpuScene) -> crate::scene::gpu::GpuScene {
        let mut gpu = scene.clone().with_tolerance(self.tolerance.unwrap_or(0.0));
        gpu.specialise = self.specialise;
        gpu.params.test_precision = self.precision_kind().code();
        gpu
    }

    /// The pipeline of a layered configuration.
    pub fn pipeline_kind(&self) -> Pipeline {
        Pipeline::ALL
            .into_iter()
            .find(|p| p.name() == self.pipeline)
            .unwrap_or_default()
    }

    /// The row's label: "cuda/hybrid/split/f32/b3", "cuda/naive/split/compact/f32/b3",
    /// "recursive/f64/b3".
    pub fn name(&self) -> String {
        let mut parts: Vec<&str> = Vec::new();
        match self.algo {
            Algo::Recursive => parts.push("recursive"),
            Algo::Naive => parts.push("naive-alg2"),
            Algo::Layered => {
                parts.push(&self.backend);
                parts.extend(self.layout.as_deref());
                parts.push(&self.pipeline);
                if self.accumulate != stack() {
                    parts.push(&self.accumulate);
                }
                if self.compact_kind() == Compact::On {
                    parts.push("compact");
                }
            }
        }
        parts.push(&self.precision);
        if self.output != "f32" {
            parts.push(&self.output);
        }
        let tol = self.tolerance.map(|t| format!("tol{}", short_figure(t)));
        parts.extend(tol.as_deref());
        if !self.specialise {
            parts.push("general");
        }
        // "devices=0,1" or "devices=all:128rows".
        let devices = self.devices.as_ref().map(|list| match self.band_rows {
            Some(r) => format!("devices={list}:{r}rows"),
            None => format!("devices={list}"),
        });
        parts.extend(devices.as_deref());
        format!("{}/b{}", parts.join("/"), self.bounces)
    }

    /// The backend and layout to open, for a layered row.
    pub fn backend_kind(&self) -> Option<(BackendKind, Layout)> {
        if self.algo != Algo::Layered {
            return None;
        }
        let kind = match self.backend.as_str() {
            "cpu" => BackendKind::Cpu,
            "cuda" => BackendKind::Cuda,
            "wgpu" => BackendKind::Wgpu,
            _ => return None,
        };
        let layout = self
            .layout
            .as_deref()
            .and_then(Layout::from_name)
            .unwrap_or_default();
        Some((kind, layout))
    }
}

/// Every configuration of a full run, in table order: the reference, Algorithm 2, the
/// layered CPU backend, then each GPU backend in each layout.
pub fn all(bounces: u32) -> Vec<Config> {
    let cpu = Config::layered(BackendKind::Cpu, Layout::Naive, bounces);
    let mut v = vec![
        Config::recursive(bounces),
        Config::naive(bounces),
        cpu.clone(),
        cpu.with_pipeline(Pipeline::Fused),
        Config::layered(BackendKind::Cpu, Layout::Bvh, bounces),
    ];
    for kind in [BackendKind::Cuda, BackendKind::Wgpu] {
        for layout in Layout::ALL {
            v.push(Config::layered(kind, layout, bounces));
        }
        // The naive layout's image read back as 8 bits: what `render` does for a PNG.
        v.push(Config::layered(kind, Layout::Naive, bounces).rgb8());
    }
    // The fused pipeline reads the spheres as the naive layout does on CUDA; on wgpu it
    // finds the closest hit in each layout, as wgpu's intersect does.
    v.push(
        Config::layered(BackendKind::Cuda, Layout::Naive, bounces).with_pipeline(Pipeline::Fused),
    );
    for layout in Layout::ALL {
        v.push(Config::layered(BackendKind::Wgpu, layout, bounces).with_pipeline(Pipeline::Fused));
    }
    // Forward accumulation and the megakernel, on the naive layout's sphere loop.
    let forward = Accumulate::Forward;
    for kind in [BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu] {
        let naive = Config::layered(kind, Layout::Naive, bounces);
        v.push(naive.clone().with_accumulate(forward));
        v.push(
            naive
                .clone()
                .with_pipeline(Pipeline::Fused)
                .with_accumulate(forward),
        );
        v.push(naive.with_pipeline(Pipeline::Mega));
    }
    // Only the live rays traced: beside the rows above of the same layout.
    v.push(Config::layered(BackendKind::Cpu, Layout::Naive, bounces).with_compact(Compact::On));
    for kind in [BackendKind::Cuda, BackendKind::Wgpu] {
        for layout in [Layout::Naive, Layout::Hybrid, Layout::Bvh] {
            v.push(Config::layered(kind, layout, bounces).with_compact(Compact::On));
        }
    }
    // The plan's savings against their absence: the bounce cut-off at render's default
    // tolerance, and the general kernels beside the specialised ones.
    for kind in [BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu] {
        let c = Config::layered(kind, Layout::Naive, bounces);
        v.push(c.clone().with_tolerance(crate::plan::DEFAULT_TOLERANCE));
        v.push(c.general());
    }
    // The f64 sphere test (--precision f64): what it costs against the f32 rows above.
    for (kind, layout) in [
        (BackendKind::Cpu, Layout::Naive),
        (BackendKind::Cuda, Layout::Naive),
        (BackendKind::Cuda, Layout::Bvh),
        (BackendKind::Wgpu, Layout::Naive),
    ] {
        v.push(Config::layered(kind, layout, bounces).with_precision(Precision::F64));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_distinct_and_round_trip_to_backends() {
        let configs = all(3);
        let mut names: Vec<String> = configs.iter().map(Config::name).collect();
        assert_eq!(names[0], "recursive/f64/b3");
        assert_eq!(names[3], "cpu/fused/f32/b3");
        assert_eq!(names[4], "cpu/bvh/split/f32/b3");
        assert_eq!(names[5], "cuda/naive/split/f32/b3");
        assert_eq!(names[9], "cuda/naive/split/f32/rgb8/b3");
        assert!(names.contains(&"cuda/naive/mega/forward/f32/b3".to_string()));
        assert!(names.contains(&"wgpu/naive/split/forward/f32/b3".to_string()));
        assert!(names.contains(&"wgpu/hybrid/fused/f32/b3".to_string()));
        assert!(names.contains(&"wgpu/bvh/fused/f32/b3".to_string()));
        assert!(names.contains(&"wgpu/naive/fused/forward/f32/b3".to_string()));
        assert!(names.contains(&"cuda/naive/split/f64/b3".to_string()));
        let f64 = configs.iter().find(|c| c.name() == "cuda/bvh/split/f64/b3");
        assert_eq!(f64.map(Config::precision_kind), Some(Precision::F64));
        assert!(names.contains(&"cuda/hybrid/split/compact/f32/b3".to_string()));
        let on = Config::layered(BackendKind::Cuda, Layout::Naive, 3).with_compact(Compact::On);
        assert_eq!(on.compact_kind(), Compact::On);
        assert_eq!(configs[5].compact_kind(), Compact::Off);
        assert_eq!(
            Config::layered(BackendKind::Cuda, Layout::Naive, 3)
                .with_tolerance(0.5 / 255.0)
                .name(),
            "cuda/naive/split/f32/tol1.961e-3/b3"
        );
        assert_eq!(
            Config::layered(BackendKind::Cpu, Layout::Naive, 3)
                .general()
                .name(),
            "cpu/split/f32/general/b3"
        );
        names.sort();
        names.dedup();
        assert_eq!(names.len(), configs.len());
        let d = Config::layered(BackendKind::Cuda, Layout::Naive, 3).with_devices("0", Some(128));
        assert_eq!(d.name(), "cuda/naive/split/f32/devices=0:128rows/b3");
        let c = Config::layered(BackendKind::Wgpu, Layout::Hybrid, 2);
        assert_eq!(c.backend_kind(), Some((BackendKind::Wgpu, Layout::Hybrid)));
        assert_eq!(Config::naive(1).backend_kind(), None);
    }
}
