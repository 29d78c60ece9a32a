//! `strata compare` of large images in memory proportional to a row: two 8192x8192 PNGs
//! (192 MiB of samples each, 768 MiB each as floats) and two 4096x4096 PFMs (192 MiB
//! each), compared with the child's peak resident memory read from wait4, which a
//! comparison holding either image whole could not stay under.

use std::io::{BufWriter, Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};

/// Far below one of the images as floats; room for the binary and a few rows.
const PEAK_LIMIT_BYTES: u64 = 128 << 20;

/// Runs `strata compare a b`; its exit code, stdout, stderr and peak RSS in bytes.
fn compare_measured(a: &Path, b: &Path) -> (Option<i32>, String, String, u64) {
    let child = Command::new(env!("CARGO_BIN_EXE_strata"))
        .arg("compare")
        .arg(a)
        .arg(b)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: rusage is plain data, filled by the kernel for this one child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(waited, pid, "wait4: {}", std::io::Error::last_os_error());
    let mut child = child;
    let (mut out, mut err) = (String::new(), String::new());
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    // ru_maxrss is in kilobytes on Linux.
    (code, out, err, usage.ru_maxrss as u64 * 1024)
}

/// An 8-bit RGB PNG written a row at a time: `row(y, out)` fills row y.
fn write_png(path: &Path, w: u32, h: u32, row: impl Fn(u32, &mut [u8])) {
    let file = BufWriter::new(std::fs::File::create(path).unwrap());
    let mut encoder = png::Encoder::new(file, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().unwrap();
    let mut stream = writer.stream_writer().unwrap();
    let mut buf = vec![0u8; w as usize * 3];
    for y in 0..h {
        row(y, &mut buf);
        stream.write_all(&buf).unwrap();
    }
    stream.finish().unwrap();
}

/// A little-endian RGB PFM written a row at a time (file rows run bottom to top, so
/// `row(y, out)` is asked for y = h - 1 first).
fn write_pfm(path: &Path, w: u32, h: u32, row: impl Fn(u32, &mut Vec<u8>)) {
    let mut file = BufWriter::new(std::fs::File::create(path).unwrap());
    write!(file, "PF\n{w} {h}\n-1.0\n").unwrap();
    let mut buf = Vec::with_capacity(w as usize * 12);
    for y in (0..h).rev() {
        buf.clear();
        row(y, &mut buf);
        assert_eq!(buf.len(), w as usize * 12);
        file.write_all(&buf).unwrap();
    }
    file.flush().unwrap();
}

#[test]
fn large_pngs_are_compared_a_row_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    let side = 8192;
    let pattern = |y: u32, out: &mut [u8]| {
        for (x, px) in out.chunks_exact_mut(3).enumerate() {
            px.copy_from_slice(&[(x % 251) as u8, (y % 241) as u8, 100]);
        }
    };
    write_png(&a, side, side, pattern);
    // Every 1024th row 2/255 brighter in blue: 8 of 8192 rows beyond 1/255.
    write_png(&b, side, side, |y, out| {
        pattern(y, out);
        if y % 1024 == 7 {
            out.chunks_exact_mut(3).for_each(|px| px[2] += 2);
        }
    });
    let (code, out, err, peak) = compare_measured(&a, &b);
    assert_eq!(code, Some(0), "{err}");
    // 1 - 8/8192 of the pixels within 1/255: every row was read and compared.
    assert!(
        out.contains("within 1/255 99.9023%") && out.contains("(67108864 px)"),
        "{out}"
    );
    assert!(out.contains("max abs 7.843e-3"), "{out}");
    assert!(
        peak < PEAK_LIMIT_BYTES,
        "peak RSS {peak} bytes for two {side}x{side} PNGs"
    );
}

#[test]
fn large_pfms_are_compared_a_row_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.pfm"), dir.path().join("b.pfm"));
    let side = 4096;
    let pattern = |y: u32, out: &mut Vec<u8>| {
        for x in 0..side {
            for c in [x as f32 / side as f32, y as f32 / side as f32, 0.5] {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    };
    write_pfm(&a, side, side, pattern);
    // The top row differs by 0.5 in red.
    write_pfm(&b, side, side, |y, out| {
        pattern(y, out);
        if y == 0 {
            for px in out.chunks_exact_mut(12) {
                let r = f32::from_le_bytes(px[..4].try_into().unwrap()) + 0.5;
                px[..4].copy_from_slice(&r.to_le_bytes());
            }
        }
    });
    let (code, out, err, peak) = compare_measured(&a, &b);
    // 4095 of 4096 rows within, above the default 99.9%.
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("within 1/255 99.9756%") && out.contains("max abs 5.000e-1"),
        "{out}"
    );
    assert!(
        peak < PEAK_LIMIT_BYTES,
        "peak RSS {peak} bytes for two {side}x{side} PFMs"
    );
}

/// The row reader gives the values the whole-file decoder does (the image crate's, which
/// `strata` uses elsewhere) for every PNG colour type and depth: a PFM of the decoder's
/// image compares equal to the PNG, to the bit.
#[test]
fn png_rows_match_the_whole_file_decoder_for_every_colour_type() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (7u32, 5u32);
    for (color, depth) in [
        (png::ColorType::Grayscale, png::BitDepth::Eight),
        (png::ColorType::Grayscale, png::BitDepth::Sixteen),
        (png::ColorType::Grayscale, png::BitDepth::Four),
        (png::ColorType::GrayscaleAlpha, png::BitDepth::Eight),
        (png::ColorType::Rgb, png::BitDepth::Sixteen),
        (png::ColorType::Rgba, png::BitDepth::Eight),
        (png::ColorType::Rgba, png::BitDepth::Sixteen),
        (png::ColorType::Indexed, png::BitDepth::Eight),
    ] {
        let path = dir.path().join("x.png");
        let mut encoder = png::Encoder::new(std::fs::File::create(&path).unwrap(), w, h);
        encoder.set_color(color);
        encoder.set_depth(depth);
        if color == png::ColorType::Indexed {
            encoder.set_palette(
                (0..=255u8)
                    .flat_map(|i| [i, 255 - i, i / 2])
                    .collect::<Vec<_>>(),
            );
        }
        let samples = match color {
            png::ColorType::Grayscale | png::ColorType::Indexed => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
        };
        let bits = depth as usize;
        let row_bytes = (w as usize * samples * bits).div_ceil(8);
        let data: Vec<u8> = (0..row_bytes * h as usize)
            .map(|i| (i * 37 + 11) as u8)
            .collect();
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&data).unwrap();
        writer.finish().unwrap();

        let whole = strata::image_io::read(&path).unwrap();
        let pfm = dir.path().join("x.pfm");
        strata::image_io::write_pfm(&pfm, &whole).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_strata"))
            .args(["compare", "--min-within", "1", "--max-abs", "0"])
            .arg(&path)
            .arg(&pfm)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && out.contains("max abs 0.000e0"),
            "{color:?} {depth:?}: {out} {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
