//! Image comparison figures and the `strata compare` command.
use std::process::Command;

use strata::image_io::{self, Image};
use strata::metrics::{clamp01, within_1_mask, Comparison, MetricsError, Tolerance};

fn flat(w: u32, h: u32, c: f32) -> Image {
    Image {
        width: w,
        height: h,
        pixels: vec![[c; 3]; (w * h) as usize],
    }
}

#[test]
fn identical_images() {
    let a = flat(4, 3, 0.3);
    let cmp = Comparison::new(&a, &a).unwrap();
    assert_eq!(cmp.max_abs, 0.0);
    assert_eq!(cmp.rmse, 0.0);
    assert!(cmp.psnr.is_infinite() && cmp.psnr > 0.0);
    assert_eq!((cmp.within_1, cmp.within_2), (1.0, 1.0));
    assert!(cmp.to_string().contains("psnr inf dB"), "{cmp}");
}

#[test]
fn the_within_mask_counts_as_the_comparison_does() {
    let a = flat(3, 2, 0.5);
    let mut b = a.clone();
    b.pixels[0][1] += 0.1;
    b.pixels[2] = [0.5 + 1.0 / 255.0; 3];
    b.pixels[4][2] = f32::NAN;
    b.pixels[5][0] = f32::INFINITY;
    let mask = within_1_mask(&a, &b).unwrap();
    assert_eq!(mask, [false, true, true, true, false, false]);
    let share = mask.iter().filter(|&&w| w).count() as f64 / 6.0;
    assert_eq!(share, Comparison::new(&a, &b).unwrap().within_1);
    assert!(within_1_mask(&a, &flat(2, 3, 0.5)).is_err());
    assert_eq!(
        within_1_mask(&flat(0, 0, 0.0), &flat(0, 0, 0.0)),
        Err(MetricsError::Empty)
    );
}

#[test]
fn hand_computed_figures() {
    // 4 pixels: one off by 0.1 in one channel, one by 1.5/255 in all three.
    let a = flat(2, 2, 0.5);
    let mut b = a.clone();
    b.pixels[0][1] += 0.1;
    let d = 1.5 / 255.0;
    b.pixels[3] = [0.5 + d; 3];
    let cmp = Comparison::new(&a, &b).unwrap();
    let e0 = (b.pixels[0][1] - 0.5) as f64;
    let e3 = (b.pixels[3][0] - 0.5) as f64;
    let mse = (e0 * e0 + 3.0 * e3 * e3) / 12.0;
    assert_eq!(cmp.max_abs, e0);
    assert!((cmp.rmse - mse.sqrt()).abs() < 1e-15);
    assert!((cmp.psnr - (-10.0 * mse.log10())).abs() < 1e-12);
    assert_eq!(cmp.within_1, 0.5);
    assert_eq!(cmp.within_2, 0.75);
}

#[test]
fn values_are_not_clamped() {
    let (a, b) = (flat(1, 1, 3.0), flat(1, 1, 2.0));
    assert_eq!(Comparison::new(&a, &b).unwrap().max_abs, 1.0);
    let cmp = Comparison::new(&clamp01(&a), &clamp01(&b)).unwrap();
    assert_eq!(cmp.max_abs, 0.0);
}

#[test]
fn nan_never_passes() {
    let a = flat(2, 1, 0.5);
    let mut b = a.clone();
    b.pixels[1][2] = f32::NAN;
    let cmp = Comparison::new(&a, &b).unwrap();
    assert!(cmp.max_abs.is_nan() && cmp.rmse.is_nan());
    assert_eq!(cmp.within_1, 0.5);
}

#[test]
fn sizes_must_match() {
    let err = Comparison::new(&flat(4, 3, 0.0), &flat(3, 4, 0.0)).unwrap_err();
    assert_eq!(
        err,
        MetricsError::SizeMismatch {
            a: (4, 3),
            b: (3, 4)
        }
    );
    assert!(err.to_string().contains("4x3"), "{err}");
}

fn strata(args: &[&std::path::Path]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .arg("compare")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn compare_command() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        dir.path().join("a.pfm"),
        dir.path().join("b.png"),
        dir.path().join("c.pfm"),
    );
    image_io::write_pfm(&a, &flat(4, 3, 0.5)).unwrap();
    image_io::write_png(&b, &flat(4, 3, 0.5)).unwrap();
    image_io::write_pfm(&c, &flat(3, 4, 0.5)).unwrap();

    let ok = strata(&[&a, &b]);
    assert!(ok.status.success(), "{ok:?}");
    let out = String::from_utf8_lossy(&ok.stdout);
    assert!(
        out.contains("rmse") && out.contains("within 1/255 100.0000%"),
        "{out}"
    );

    let sizes = strata(&[&a, &c]);
    assert!(!sizes.status.success());
    let err = String::from_utf8_lossy(&sizes.stderr);
    assert!(err.contains("4x3") && err.contains("3x4"), "{err}");

    let missing = strata(&[&a, &dir.path().join("nope.png")]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.png"));
}

#[test]
fn non_finite_pixels_are_counted_and_never_pass() {
    // One infinite pixel in 1000: 99.9% within 1/255, which the fraction alone passes.
    let a = flat(100, 10, 0.5);
    let mut b = a.clone();
    b.pixels[42][0] = f32::INFINITY;
    let cmp = Comparison::new(&a, &b).unwrap();
    assert_eq!(cmp.non_finite, 1);
    assert_eq!(cmp.within_1, 0.999);
    let tol = Tolerance {
        min_within: Some(0.999),
        max_abs: None,
    };
    let why = tol.failures(&cmp);
    assert_eq!(why.len(), 1, "{why:?}");
    assert!(why[0].contains("1 of 1000 pixels is not finite"), "{why:?}");
    // Infinite in both: the difference is NaN, and the pixel still counts once.
    let cmp = Comparison::new(&b, &b).unwrap();
    assert_eq!(cmp.non_finite, 1);
    assert!(!Tolerance::default().failures(&cmp).is_empty());
    assert!(Tolerance::default()
        .failures(&Comparison::new(&a, &a).unwrap())
        .is_empty());
}

#[test]
fn max_abs_threshold() {
    let a = flat(2, 1, 0.5);
    let mut b = a.clone();
    b.pixels[1][2] = 0.75;
    let cmp = Comparison::new(&a, &b).unwrap();
    let tol = |max| Tolerance {
        min_within: None,
        max_abs: Some(max),
    };
    assert!(tol(0.25).failures(&cmp).is_empty());
    assert_eq!(tol(0.2).failures(&cmp).len(), 1);
}

#[test]
fn empty_images_do_not_agree() {
    let e = flat(0, 0, 0.0);
    assert_eq!(Comparison::new(&e, &e).unwrap_err(), MetricsError::Empty);
}
