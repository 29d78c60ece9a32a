//! PNG/PFM files: round trips, the 8-bit rule, atomic writes.
use std::io::{self, Write};
use std::path::Path;

use strata::image_io::{self, Image, ImageError};

fn gradient(w: u32, h: u32) -> Image {
    let mut img = Image::new(w, h);
    for y in 0..h {
        for x in 0..w {
            img.set(
                x,
                y,
                [x as f32 * 0.37 - 0.5, y as f32 * 1.7, (x * y) as f32 / 7.0],
            );
        }
    }
    img
}

#[test]
fn pfm_round_trip_is_exact_and_unclamped() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.pfm");
    let mut img = gradient(7, 5);
    img.set(3, 2, [1e30, -2.5, f32::MIN_POSITIVE]);
    image_io::write_pfm(&path, &img).unwrap();
    assert_eq!(image_io::read(&path).unwrap(), img);
}

#[test]
fn pfm_layout_is_standard() {
    // Header, little-endian, bottom row first.
    let mut img = Image::new(2, 2);
    img.set(0, 0, [1.0, 2.0, 3.0]); // top left
    img.set(0, 1, [4.0, 5.0, 6.0]); // bottom left
    let mut bytes = Vec::new();
    image_io::encode_pfm(&img, &mut bytes).unwrap();
    let header = b"PF\n2 2\n-1.0\n";
    assert_eq!(&bytes[..header.len()], header);
    let data = &bytes[header.len()..];
    assert_eq!(data.len(), 2 * 2 * 3 * 4);
    assert_eq!(&data[..4], &4.0f32.to_le_bytes());
    assert_eq!(&data[24..28], &1.0f32.to_le_bytes());
}

#[test]
fn pfm_big_endian_and_greyscale_are_read() {
    let mut bytes = b"Pf\n2 1\n1.0\n".to_vec();
    bytes.extend(0.25f32.to_be_bytes());
    bytes.extend(3.0f32.to_be_bytes());
    let img = image_io::decode_pfm(&bytes).unwrap();
    assert_eq!(img.pixels, vec![[0.25; 3], [3.0; 3]]);
}

#[test]
fn truncated_pfm_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.pfm");
    std::fs::write(&path, b"PF\n4 4\n-1.0\n\0\0\0\0").unwrap();
    let err = image_io::read(&path).unwrap_err();
    assert!(matches!(err, ImageError::Pfm { .. }), "{err}");
    assert!(err.to_string().contains("short.pfm"), "{err}");
}

#[test]
fn png_round_trip_quantises_as_spec() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.png");
    let img = gradient(9, 4);
    image_io::write_png(&path, &img).unwrap();
    let back = image_io::read(&path).unwrap();
    assert_eq!((back.width, back.height), (9, 4));
    for (a, b) in img.pixels.iter().zip(&back.pixels) {
        for c in 0..3 {
            let want = (a[c].clamp(0.0, 1.0) * 255.0).round() / 255.0;
            assert_eq!(b[c], want, "{a:?} -> {b:?}");
        }
    }
    // Writing what was read changes nothing: values k / 255 are fixed points.
    let path2 = dir.path().join("b.png");
    image_io::write_png(&path2, &back).unwrap();
    assert_eq!(image_io::read(&path2).unwrap(), back);
}

#[test]
fn eight_bit_rule() {
    assert_eq!(image_io::to_u8(-1.0), 0);
    assert_eq!(image_io::to_u8(0.5), 128); // 127.5 rounds half away from zero
    assert_eq!(image_io::to_u8(0.499 / 255.0), 0);
    assert_eq!(image_io::to_u8(0.501 / 255.0), 1);
    assert_eq!(image_io::to_u8(7.0), 255);
    assert_eq!(image_io::to_u8(f32::NAN), 0);
}

#[test]
fn unknown_format_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    std::fs::write(&path, b"not an image").unwrap();
    let err = image_io::read(&path).unwrap_err();
    assert!(matches!(err, ImageError::UnknownFormat { .. }), "{err}");
    let missing = image_io::read(&dir.path().join("missing.pfm")).unwrap_err();
    assert!(missing.to_string().contains("missing.pfm"), "{missing}");
}

fn only_file(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

#[test]
fn failed_write_keeps_the_old_file_and_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.pfm");
    let good = gradient(3, 3);
    image_io::write_pfm(&path, &good).unwrap();
    let before = std::fs::read(&path).unwrap();

    // An error injected mid-write, after part of the content went out.
    let err = image_io::write_atomic(&path, |w: &mut dyn Write| {
        w.write_all(b"PF\n3 3\n-1.0\n")?;
        w.write_all(&[0u8; 8])?;
        Err(io::Error::other("disk on fire"))
    })
    .unwrap_err();
    assert!(err.to_string().contains("out.pfm"), "{err}");
    assert!(err.to_string().contains("disk on fire"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert_eq!(only_file(dir.path()), vec!["out.pfm".to_string()]);
    assert_eq!(image_io::read(&path).unwrap(), good);
}

#[test]
fn write_into_a_missing_directory_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/out.png");
    let err = image_io::write_png(&path, &gradient(2, 2)).unwrap_err();
    assert!(matches!(err, ImageError::Refused { .. }), "{err}");
    assert!(err.to_string().contains("out.png"), "{err}");
    assert!(err.to_string().contains("No such file"), "{err}");
    assert!(!dir.path().join("no").exists());
}

#[cfg(unix)]
#[test]
fn unwritable_directory_keeps_the_old_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.png");
    image_io::write_png(&path, &gradient(2, 2)).unwrap();
    let before = std::fs::read(&path).unwrap();
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o500)).unwrap();
    let probe = std::fs::File::create(dir.path().join("probe"));
    let result = image_io::write_png(&path, &gradient(5, 5));
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o700)).unwrap();
    if probe.is_ok() {
        // Running as root: permissions do not bind, so this case proves nothing here.
        eprintln!("skipped: the directory stayed writable (root?)");
        return;
    }
    assert!(result.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

#[cfg(target_os = "linux")]
#[test]
fn written_files_get_ordinary_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.png");
    strata::image_io::write_png(&path, &strata::image_io::Image::new(2, 2)).unwrap();
    let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
    // Whatever the umask, the owner can read and write, and it is not the 0600 of a
    // temporary file unless the umask itself says so.
    let umask = process_umask();
    assert_eq!(mode, 0o666 & !umask, "mode {mode:o}, umask {umask:o}");
}

/// The process umask, read from /proc (no libc call needed).
#[cfg(target_os = "linux")]
fn process_umask() -> u32 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("Umask:")).unwrap();
    u32::from_str_radix(line.split_whitespace().nth(1).unwrap(), 8).unwrap()
}

#[test]
fn pfm_sizes_are_checked_before_allocating() {
    // 2^31 x 2^31 x 12 bytes overflows 64 bits; must be an error, not a panic or a
    // wrapped byte count.
    let err = image_io::decode_pfm(b"PF\n2147483648 2147483648\n-1.0\n\0\0\0\0").unwrap_err();
    assert!(err.contains("too large"), "{err}");
    let err = image_io::decode_pfm(b"Pf\n100000 100000\n-1.0\n").unwrap_err();
    assert_eq!(
        err,
        "100000x100000 needs 40000000000 bytes of samples, found 0"
    );
}

#[test]
fn png_limits_admit_strata_s_largest_image_and_no_more() {
    let limits = image_io::png_limits();
    assert_eq!(limits.max_image_width, Some(16384));
    assert_eq!(limits.max_image_height, Some(16384));
    // 16-bit RGBA at the largest side fits; the default 512 MiB does not hold 8-bit RGB.
    assert!(limits.max_alloc.unwrap() >= 16384 * 16384 * 8);
}

#[test]
fn io_errors_name_the_path_once_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gone").join("out.png");
    let err = image_io::write_png(&path, &gradient(2, 2)).unwrap_err();
    let text = format!("{:#}", anyhow::Error::new(err));
    assert_eq!(text.matches("os error").count(), 1, "{text}");
    assert_eq!(text.matches("out.png").count(), 1, "{text}");
    assert!(!text.contains(".strata-"), "{text}");
}

#[test]
fn outputs_are_renamed_only_when_all_are_written() {
    use image_io::{Format, Outputs};
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("a.png");
    std::fs::write(&png, b"old").unwrap();
    // Both prepared, then the PFM's directory goes away: the commit must fail as a whole.
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let sub_pfm = sub.join("a.pfm");
    let pending = Outputs::prepare(
        &[
            (png.as_path(), None),
            (sub_pfm.as_path(), Some(Format::Pfm)),
        ],
        &[],
    )
    .unwrap();
    assert_eq!(
        only_file(dir.path()).len(),
        4,
        "a temporary and the output lock beside a.png, a.png, sub"
    );
    std::fs::remove_dir_all(&sub).unwrap();
    assert!(pending.commit(&gradient(3, 3)).is_err());
    assert_eq!(std::fs::read(&png).unwrap(), b"old");
    assert_eq!(only_file(dir.path()), vec!["a.png".to_string()]);
}
