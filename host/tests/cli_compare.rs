//! `strata compare` end to end: figures, pass/fail thresholds, and files that are not
//! what they claim (huge headers, non-finite values, empty images).

use std::path::Path;
use std::process::{Command, Output};

use strata::image_io::{self, Image};

fn compare(a: &Path, b: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .arg("compare")
        .arg(a)
        .arg(b)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Exit 1, `cause` in the one error line, no panic.
fn assert_fails(o: &Output, cause: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(
        err.contains("strata: error:") && err.contains(cause),
        "expected {cause:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

fn flat(w: u32, h: u32, c: f32) -> Image {
    Image {
        width: w,
        height: h,
        pixels: vec![[c; 3]; (w * h) as usize],
    }
}

#[test]
fn huge_pfm_headers_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.pfm");
    image_io::write_pfm(&good, &flat(2, 2, 0.5)).unwrap();
    for (size, cause) in [
        ("2147483648 2147483648", "too large"),
        ("4294967295 4294967295", "too large"),
        // No wrap-around: the real byte count (65536^2 * 12).
        ("65536 65536", "needs 51539607552 bytes of samples, found 4"),
    ] {
        let bad = dir.path().join("bad.pfm");
        std::fs::write(&bad, format!("PF\n{size}\n-1.0\n\0\0\0\0")).unwrap();
        assert_fails(&compare(&good, &bad, &[]), cause);
    }
}

#[test]
fn non_finite_pixels_are_counted_and_fail() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.pfm"), dir.path().join("b.pfm"));
    let mut img = flat(100, 10, 0.5);
    image_io::write_pfm(&a, &img).unwrap();
    img.pixels[3][1] = f32::INFINITY;
    img.pixels[7][0] = f32::NAN;
    image_io::write_pfm(&b, &img).unwrap();
    // 998 of 1000 pixels agree, which a 0.99 threshold alone would pass.
    for extra in [&[][..], &["--min-within", "0.99"]] {
        let o = compare(&a, &b, extra);
        assert_fails(&o, "2 of 1000 pixels are not finite");
        assert!(stdout(&o).contains("NON-FINITE 2 px"), "{}", stdout(&o));
    }
    // Non-finite in both at the same pixel is no agreement either.
    assert_fails(&compare(&b, &b, &[]), "2 of 1000 pixels are not finite");
}

/// D7: clamping never turns an infinity into agreement, and no option lets a NaN or an
/// infinity pass.
#[test]
fn a_non_finite_pixel_fails_whatever_the_options() {
    let dir = tempfile::tempdir().unwrap();
    let (inf, zero, one) = (
        dir.path().join("inf.pfm"),
        dir.path().join("zero.pfm"),
        dir.path().join("one.pfm"),
    );
    let mut img = flat(8, 8, 0.0);
    image_io::write_pfm(&zero, &img).unwrap();
    image_io::write_pfm(&one, &flat(8, 8, 1.0)).unwrap();
    img.pixels[9][2] = f32::INFINITY;
    image_io::write_pfm(&inf, &img).unwrap();
    for options in [
        &["--clamp"][..],
        &["--clamp", "--min-within", "0"],
        &["--report-only"],
        &["--report-only", "--clamp"],
        &["--max-abs", "1e9", "--min-within", "0"],
    ] {
        let o = compare(&inf, &zero, options);
        assert_fails(&o, "1 of 64 pixels is not finite");
        assert!(stdout(&o).contains("NON-FINITE 1 px"), "{}", stdout(&o));
    }
    // +inf clamped would be 1, the value of every channel of one.pfm: still a failure.
    let mut white = flat(8, 8, 1.0);
    white.pixels[0] = [f32::INFINITY, 1.0, f32::NEG_INFINITY];
    image_io::write_pfm(&inf, &white).unwrap();
    assert_fails(
        &compare(&inf, &one, &["--clamp"]),
        "1 of 64 pixels is not finite",
    );
}

/// A PFM with bytes after its samples is not the image its header describes: refused,
/// naming the trailing bytes, whichever side it is on.
#[test]
fn a_pfm_with_trailing_data_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (good, bad) = (dir.path().join("good.pfm"), dir.path().join("bad.pfm"));
    image_io::write_pfm(&good, &flat(4, 3, 0.25)).unwrap();
    let mut bytes = std::fs::read(&good).unwrap();
    bytes.extend_from_slice(b"junk");
    std::fs::write(&bad, &bytes).unwrap();
    for (a, b) in [(&good, &bad), (&bad, &good)] {
        let o = compare(a, b, &["--report-only"]);
        assert_fails(&o, "4 bytes after the 4x3 image's 144 bytes of samples");
        assert!(stderr(&o).contains("bad.pfm"), "{}", stderr(&o));
        assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    }
    // One byte short is refused too (as before).
    std::fs::write(&bad, &bytes[..bytes.len() - 5]).unwrap();
    assert_fails(
        &compare(&good, &bad, &[]),
        "needs 144 bytes of samples, found 143",
    );
}

#[test]
fn empty_images_are_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.pfm");
    std::fs::write(&empty, b"PF\n0 0\n-1.0\n").unwrap();
    let o = compare(&empty, &empty, &[]);
    assert_fails(&o, "empty");
    assert!(!stdout(&o).contains("100"), "{}", stdout(&o));
}

#[test]
fn thresholds_pass_and_fail() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.pfm"), dir.path().join("b.pfm"));
    let img = flat(10, 10, 0.5);
    image_io::write_pfm(&a, &img).unwrap();
    let mut off = img.clone();
    off.pixels[0] = [0.6; 3]; // 99 of 100 within 1/255, max abs 0.1
    image_io::write_pfm(&b, &off).unwrap();

    // No threshold given: 99.9% within 1/255, which 99 of 100 misses.
    assert_fails(
        &compare(&a, &b, &[]),
        "99.0000% of pixels within 1/255, below the 99.9000% required",
    );
    let o = compare(&a, &b, &["--report-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("within 1/255 99.0000%"),
        "{}",
        stdout(&o)
    );
    assert!(compare(&a, &a, &[]).status.success());
    for pass in [
        &["--min-within", "0.99"][..],
        &["--max-abs", "0.2", "--min-within", "0.99"],
    ] {
        let o = compare(&a, &b, pass);
        assert!(o.status.success(), "{pass:?}: {}", stderr(&o));
    }
    assert_fails(
        &compare(&a, &b, &["--min-within", "0.995"]),
        "99.0000% of pixels within 1/255",
    );
    assert_fails(&compare(&a, &b, &["--max-abs", "0.05"]), "above the");
    // --max-abs adds to the default --min-within rather than replacing it.
    assert_fails(&compare(&a, &b, &["--max-abs", "0.2"]), "99.9000% required");
    // --report-only takes no threshold.
    for with in [
        ["--report-only", "--min-within=0.5"],
        ["--report-only", "--max-abs=1"],
    ] {
        let o = compare(&a, &b, &with);
        assert_eq!(o.status.code(), Some(2), "{with:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
    }
    assert!(compare(&a, &a, &["--min-within", "1", "--max-abs", "0"])
        .status
        .success());
}

#[test]
fn thresholds_are_validated() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.pfm");
    image_io::write_pfm(&a, &flat(2, 2, 0.5)).unwrap();
    for bad in [
        ["--min-within", "2"],
        ["--min-within", "nan"],
        ["--min-within", "-0.1"],
        ["--max-abs", "-1"],
        ["--max-abs", "inf"],
        ["--max-abs", "nan"],
    ] {
        let o = compare(&a, &a, &[&format!("{}={}", bad[0], bad[1])]);
        assert_eq!(o.status.code(), Some(2), "{bad:?} accepted: {}", stderr(&o));
        assert!(stderr(&o).contains(bad[1]), "{}", stderr(&o));
    }
    // check's threshold too.
    let o = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["check", "scenes/single.toml", "--min-within", "2"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("not a fraction in [0, 1]"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn png_against_pfm_says_what_clamp_does() {
    let dir = tempfile::tempdir().unwrap();
    let (png, pfm) = (dir.path().join("a.png"), dir.path().join("a.pfm"));
    let mut img = flat(4, 4, 0.5);
    img.pixels[0] = [3.0, 0.5, 0.5]; // a highlight the PNG clamps to 1
    image_io::write_png(&png, &img).unwrap();
    image_io::write_pfm(&pfm, &img).unwrap();
    let o = compare(&png, &pfm, &["--report-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("8-bit PNG") && stderr(&o).contains("--clamp"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("max abs 2.000e0"), "{}", stdout(&o));
    let o = compare(&png, &pfm, &["--clamp"]);
    assert!(o.status.success());
    assert!(!stderr(&o).contains("note"), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("within 1/255 100.0000%"),
        "{}",
        stdout(&o)
    );
}

/// Bitwise CRC-32 (PNG's), enough to forge a chunk.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A PNG claiming `w` x `h` 8-bit RGB whose image data stops after a few bytes.
fn png_header_only(w: u32, h: u32) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend(crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]); // 8-bit, RGB, deflate, adaptive filter, no interlace
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x01, 0x01, 0x00]);
    chunk(b"IEND", &[]);
    out
}

#[test]
fn png_sizes_up_to_strata_s_limit_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.png");
    image_io::write_png(&good, &flat(2, 2, 0.5)).unwrap();
    let path = dir.path().join("big.png");
    // 16384^2 RGB (768 MiB decoded, above the image crate's default 512 MiB limit) gets
    // past the limits to the data, which this forged file lacks.
    std::fs::write(&path, png_header_only(16384, 16384)).unwrap();
    let o = compare(&path, &good, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        !err.to_lowercase().contains("limit") && !err.contains("larger than"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // Past strata's side, and absurd sizes, are refused before any allocation.
    for (w, h) in [(16385, 16), (16, 16385), (0x7fff_ffff, 0x7fff_ffff)] {
        std::fs::write(&path, png_header_only(w, h)).unwrap();
        assert_fails(
            &compare(&path, &good, &[]),
            "larger than strata reads (at most 16384x16384",
        );
    }
}
