//! Several devices in one render (strata::backend::devices, `strata render --devices`):
//! bands from a shared queue, each device's rows bit for bit those of a one-device render;
//! a slower device takes fewer bands; a failing device stops the render, named. CPU
//! sessions stand in for the devices (each `--devices` entry on the CPU backend is one
//! more session on the same cores); the CUDA form is in `cuda_devices_equal_one_device`.

use std::path::Path;

mod common;
use common::cli::{ok, p, root, strata};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use strata::backend::devices::{self, RenderRows};
use strata::backend::{AnyBackend, BackendError, BackendKind, Layout};
use strata::image_io::Rendered;
use strata::layered::Pixels;
use strata::scene::gpu::GpuScene;

const SCENE: &str = "scenes/mirrors.toml";

fn render(out: &Path, extra: &[&str]) -> String {
    let args = ["render", SCENE, "-o", p(out)];
    ok(&strata(&[&args[..], extra].concat()))
}

#[test]
fn cpu_devices_render_the_one_device_image_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["pfm", "png"] {
        let one = dir.path().join(format!("one.{ext}"));
        render(&one, &["--backend", "cpu"]);
        let expect = std::fs::read(&one).unwrap();
        for (list, rows) in [
            ("0,1", "1"),
            ("0,1", "7"),
            ("0,1,2", "64"),
            ("0", "5"),
            ("all", "120"),
        ] {
            let out = dir.path().join(format!("d.{ext}"));
            let log = render(
                &out,
                &["--backend", "cpu", "--devices", list, "--band-rows", rows],
            );
            assert!(
                std::fs::read(&out).unwrap() == expect,
                "--devices {list} --band-rows {rows} ({ext}) differs from one device"
            );
            assert!(log.contains(&format!("bands of {rows} row")), "{log}");
        }
    }
}

#[test]
fn wgpu_devices_render_the_one_device_image_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one.pfm");
    render(&one, &["--backend", "wgpu"]);
    let out = dir.path().join("d.pfm");
    let log = render(
        &out,
        &["--backend", "wgpu", "--devices", "0", "--band-rows", "16"],
    );
    assert!(log.contains("wgpu[0]: 8 bands"), "{log}");
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&one).unwrap());
}

/// On the GPU machine: `--devices 0` with small bands equals the one-device CUDA render.
#[test]
#[ignore = "needs a CUDA GPU"]
fn cuda_devices_equal_one_device() {
    let dir = tempfile::tempdir().unwrap();
    for scene in [SCENE, "scenes/paper51.toml"] {
        let one = dir.path().join("one.pfm");
        ok(&strata(&[
            "render",
            scene,
            "--backend",
            "cuda",
            "-o",
            p(&one),
        ]));
        let expect = std::fs::read(&one).unwrap();
        for rows in ["1", "7", "64"] {
            let out = dir.path().join("d.pfm");
            let args = ["render", scene, "--backend", "cuda", "--devices", "all"];
            ok(&strata(
                &[&args[..], &["--band-rows", rows, "-o", p(&out)]].concat(),
            ));
            assert!(
                std::fs::read(&out).unwrap() == expect,
                "{scene}: --devices all --band-rows {rows} differs from one device"
            );
        }
    }
}

#[test]
fn bad_device_options_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d.png");
    let fails = |extra: &[&str], cause: &str| {
        let o = strata(&[&["render", SCENE, "-o", p(&out)][..], extra].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(cause),
            "{extra:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists());
    };
    fails(
        &["--devices", "0"],
        "--devices needs --backend cuda, wgpu or cpu",
    );
    fails(
        &["--backend", "wgpu", "--devices", "9"],
        "there is no device 9",
    );
    fails(
        &["--backend", "cpu", "--devices", "0,0"],
        "device 0 is listed twice",
    );
    fails(
        &["--backend", "cpu", "--devices", "x"],
        "is not a device ordinal",
    );
    fails(&["--backend", "cpu", "--band-rows", "4"], "--devices");
    fails(
        &["--backend", "cpu", "--devices", "0", "--band-rows", "0"],
        "--band-rows",
    );
    fails(
        &["--backend", "cpu", "--devices", "0", "--tile", "0/2"],
        "--devices renders whole images: it does not combine with --tile",
    );
    fails(
        &["--backend", "cpu", "--devices", "0", "--algorithm", "naive"],
        "--devices renders with --algorithm layered only",
    );
}

/// A CPU session standing in for a device; `gate` runs before each band.
struct Stand<'a> {
    backend: AnyBackend,
    gate: &'a (dyn Fn() -> Result<(), BackendError> + Sync),
    bands: &'a AtomicU32,
}

impl RenderRows for Stand<'_> {
    fn describe(&self) -> String {
        self.backend.describe()
    }
    fn render_rows(
        &mut self,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        out: Pixels<'_>,
    ) -> Result<(), BackendError> {
        (self.gate)()?;
        self.backend.render_rows(scene, rows, out)?;
        self.bands.fetch_add(1, Ordering::SeqCst);
        Ok(())
    }
}

fn cpu() -> AnyBackend {
    AnyBackend::open(BackendKind::Cpu, Layout::Naive).unwrap()
}

fn mirrors() -> GpuScene {
    let scene = strata::scene::load(&root().join(SCENE)).unwrap();
    GpuScene::new(&scene, scene.max_bounces)
}

#[test]
fn a_slower_device_takes_fewer_bands() {
    let scene = mirrors();
    let expect = cpu().render(&scene).unwrap();
    let (band_rows, total) = (4, devices::bands(120, 4));
    let fast_bands = AtomicU32::new(0);
    let slow_bands = AtomicU32::new(0);
    let go = || Ok(());
    // The slow device's first band waits until the fast one has rendered all the others
    // (bounded, so a broken queue fails the test rather than hanging it).
    let wait = || {
        let start = Instant::now();
        while fast_bands.load(Ordering::SeqCst) < total - 1
            && start.elapsed() < Duration::from_secs(60)
        {
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    };
    let labels = vec!["fast".to_string(), "slow".to_string()];
    let open = |i: usize| {
        Ok(if i == 0 {
            Stand {
                backend: cpu(),
                gate: &go,
                bands: &fast_bands,
            }
        } else {
            Stand {
                backend: cpu(),
                gate: &wait,
                bands: &slow_bands,
            }
        })
    };
    let (image, shares) =
        devices::render(&labels, open, &scene, band_rows, false, &|_, _| {}).unwrap();
    let Rendered::Float(image) = image else {
        panic!("asked for floats")
    };
    assert!(
        image.pixels == expect.pixels,
        "the bands differ from the one-device render"
    );
    assert_eq!(
        (shares[0].label.as_str(), shares[0].bands),
        ("fast", total - 1)
    );
    assert_eq!((shares[1].label.as_str(), shares[1].bands), ("slow", 1));
    assert_eq!(shares[0].rows + shares[1].rows, 120);
}

#[test]
fn a_failing_device_stops_the_render_and_is_named() {
    let scene = mirrors();
    let bands = AtomicU32::new(0);
    let fine = || Ok(());
    let broken = || {
        Err(BackendError::Unavailable(
            "cpu",
            "the stand-in device broke".into(),
        ))
    };
    let labels = vec!["good".to_string(), "bad".to_string()];
    let open = |i: usize| {
        Ok(Stand {
            backend: cpu(),
            gate: if i == 0 { &fine } else { &broken },
            bands: &bands,
        })
    };
    let Err(e) = devices::render(&labels, open, &scene, 1, true, &|_, _| {}) else {
        panic!("a failing device went unnoticed")
    };
    assert_eq!(e.label, "bad");
    assert!(e.to_string().contains("the stand-in device broke"), "{e}");
    // A device that cannot open fails the render the same way.
    let open = |i: usize| {
        if i == 1 {
            Err(BackendError::Unavailable("cuda", "no such GPU".into()))
        } else {
            Ok(Stand {
                backend: cpu(),
                gate: &fine,
                bands: &bands,
            })
        }
    };
    let Err(e) = devices::render(&labels, open, &scene, 1, true, &|_, _| {}) else {
        panic!("a failing device went unnoticed")
    };
    assert!(e.to_string().starts_with("bad: "), "{e}");
}

#[test]
fn info_and_devices_say_what_would_be_used() {
    let o = strata(&[
        "info",
        SCENE,
        "--backend",
        "cpu",
        "--devices",
        "0,1",
        "--band-rows",
        "8",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("devices             cpu[0], cpu[1]: bands of 8 rows (of 15 bands)"),
        "{text}"
    );
    let o = strata(&["devices"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("--backend cpu --devices all: cpu[0]"),
        "{text}"
    );
    assert!(text.contains("--backend cuda --devices all: "), "{text}");
}

#[test]
fn a_pool_opens_each_device_once_for_many_renders() {
    let first = mirrors();
    // The same shape, the camera moved: the devices' sessions take it in place.
    let mut scene = strata::scene::load(&root().join(SCENE)).unwrap();
    scene.camera.position.x += 1.5;
    let second = std::sync::Arc::new(GpuScene::new(&scene, scene.max_bounces));
    let first = std::sync::Arc::new(first);
    let opens = AtomicU32::new(0);
    let bands = AtomicU32::new(0);
    let go = || Ok(());
    let labels = vec!["a".to_string(), "b".to_string()];
    let open = |_| {
        opens.fetch_add(1, Ordering::SeqCst);
        Ok(Stand {
            backend: cpu(),
            gate: &go,
            bands: &bands,
        })
    };
    let images = devices::with_pool(&labels, open, |pool| {
        [&first, &second, &first].map(|s| match pool.render(s, 9, false, &|_, _| {}) {
            Ok((Rendered::Float(image), _)) => image,
            _ => panic!("a pool render failed"),
        })
    })
    .unwrap();
    assert_eq!(opens.load(Ordering::SeqCst), 2, "each device opened once");
    let one_first = cpu().render(&first).unwrap();
    let one_second = cpu().render(&second).unwrap();
    assert!(images[0].pixels == one_first.pixels);
    assert!(images[1].pixels == one_second.pixels);
    assert!(images[2].pixels == one_first.pixels);
    assert!(
        one_first.pixels != one_second.pixels,
        "the camera did not move"
    );
}

/// `strata bench --devices`: a devices row beside each one-device row, with the same image
/// (so the same error against the reference).
#[test]
fn bench_times_a_devices_row_of_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let o = strata(&[
        "bench",
        SCENE,
        "--backend",
        "cpu",
        "--devices",
        "0,1",
        "--band-rows",
        "8",
        "--renders",
        "1",
        "--json",
        p(&json),
    ]);
    ok(&o);
    let rows: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = rows.as_array().expect("an array of rows");
    let row = |name: &str| {
        rows.iter()
            .find(|r| r["config"] == name)
            .unwrap_or_else(|| panic!("no row {name} in {rows:?}"))
            .clone()
    };
    let one = row("cpu/split/f32/b8");
    let on = row("cpu/split/f32/devices=0,1:8rows/b8");
    assert_eq!(on["config_detail"]["devices"], "0,1");
    assert_eq!(on["config_detail"]["band_rows"], 8);
    assert!(one["error"].is_object(), "{one}");
    assert_eq!(
        one["error"], on["error"],
        "the devices row rendered another image"
    );
}

/// `--tolerance` cuts the bounces of a `--devices` render as of a one-device one.
#[test]
fn devices_render_the_planned_scene() {
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("cut.pfm");
    let exact = dir.path().join("exact.pfm");
    let on = dir.path().join("on.pfm");
    render(&cut, &["--backend", "cpu", "--tolerance", "1"]);
    render(&exact, &["--backend", "cpu", "--tolerance", "0"]);
    let devices = ["--backend", "cpu", "--devices", "0,1", "--band-rows", "9"];
    render(&on, &[&devices[..], &["--tolerance", "1"]].concat());
    let read = |p: &Path| std::fs::read(p).unwrap();
    assert!(read(&cut) != read(&exact), "--tolerance 1 cut nothing here");
    assert!(read(&on) == read(&cut), "--devices ignored --tolerance");
    // And --precision: the sphere test in f64.
    let f64_one = dir.path().join("f64.pfm");
    let f64_on = dir.path().join("f64on.pfm");
    let f32_one = dir.path().join("f32.pfm");
    render(&f32_one, &["--backend", "cpu", "--precision", "f32"]);
    render(&f64_one, &["--backend", "cpu", "--precision", "f64"]);
    render(&f64_on, &[&devices[..], &["--precision", "f64"]].concat());
    assert!(
        read(&f64_one) != read(&exact),
        "--precision f64 changed nothing here"
    );
    assert!(
        read(&f64_on) == read(&f64_one),
        "--devices ignored --precision"
    );
}

/// Two sessions of one backend on its device 0, as two devices of one render: the
/// multi-device path through real device backends where the machine has one device. Each
/// device's first band waits until both are open, so both render bands.
fn two_sessions_on_device_0(kind: BackendKind) {
    let scene = mirrors();
    let expect = devices::open(kind, Layout::Naive, 0)
        .unwrap()
        .render(&scene)
        .unwrap();
    let opened = AtomicU32::new(0);
    let both_open = || {
        let start = Instant::now();
        while opened.load(Ordering::SeqCst) < 2 && start.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    };
    let bands = [AtomicU32::new(0), AtomicU32::new(0)];
    let labels = vec![
        devices::label(kind, 0) + " (session 1)",
        devices::label(kind, 0) + " (session 2)",
    ];
    let open = |i: usize| {
        let backend = devices::open(kind, Layout::Naive, 0)?;
        opened.fetch_add(1, Ordering::SeqCst);
        Ok(Stand {
            backend,
            gate: &both_open,
            bands: &bands[i],
        })
    };
    let (image, shares) = devices::render(&labels, open, &scene, 1, false, &|_, _| {}).unwrap();
    let Rendered::Float(image) = image else {
        panic!("asked for floats")
    };
    assert!(
        image.pixels == expect.pixels,
        "two sessions on {} differ from one",
        labels[0]
    );
    assert!(shares.iter().all(|s| s.bands > 0), "{shares:?}");
    assert_eq!(shares[0].rows + shares[1].rows, 120);
}

#[test]
fn two_wgpu_sessions_on_one_adapter_render_the_one_device_image() {
    two_sessions_on_device_0(BackendKind::Wgpu);
}

/// On the GPU machine: two CUDA sessions (each its own streams and buffers, on the
/// device's primary context) on GPU 0 as two devices.
#[test]
#[ignore = "needs a CUDA GPU"]
fn two_cuda_sessions_on_one_gpu_render_the_one_device_image() {
    two_sessions_on_device_0(BackendKind::Cuda);
}
