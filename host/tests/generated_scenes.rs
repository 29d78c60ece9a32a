//! The generated scenes of `strata scene`: SPD's sphereflake counts and shape, random
//! scenes, and the TOML writer's round trip through the loader.

use strata::scene::{balls, parse, random, write::to_toml};

#[test]
fn sphereflake_counts_follow_spd() {
    let expected = [10, 91, 820, 7381, 66430, 597871];
    for (size, &n) in (1..=6).zip(&expected) {
        assert_eq!(balls::sphere_count(size), n, "size {size}");
        assert_eq!(balls::generate(size, false).spheres.len(), n, "size {size}");
        assert_eq!(
            balls::generate(size, true).spheres.len(),
            n + 1,
            "size {size}"
        );
    }
}

#[test]
fn sphereflake_children_touch_their_parents_and_fit_spds_bound() {
    let s = balls::generate(3, false);
    // balls.c: radius 1 encloses the whole object.
    for (i, sp) in s.spheres.iter().enumerate() {
        assert!(sp.center.length() + sp.radius <= 1.0 + 1e-12, "sphere {i}");
    }
    // Depth-first order: sphere 1 is the root's first child, sphere 2 its first grandchild.
    let (root, child, grandchild) = (&s.spheres[0], &s.spheres[1], &s.spheres[2]);
    assert_eq!(root.radius, 0.5);
    assert!((child.radius - 0.5 / 3.0).abs() < 1e-15);
    let touch = (child.center - root.center).length();
    assert!(
        (touch - (root.radius + child.radius)).abs() < 1e-12,
        "{touch}"
    );
    let touch = (grandchild.center - child.center).length();
    assert!(
        (touch - (child.radius + grandchild.radius)).abs() < 1e-12,
        "{touch}"
    );
    // Six children on the root's equator (z = 0), three above it.
    let children: Vec<_> = s
        .spheres
        .iter()
        .filter(|c| (c.radius - 0.5 / 3.0).abs() < 1e-12)
        .collect();
    assert_eq!(children.len(), 9);
    assert_eq!(
        children.iter().filter(|c| c.center.z.abs() < 1e-12).count(),
        6
    );
    assert_eq!(children.iter().filter(|c| c.center.z > 0.1).count(), 3);
}

#[test]
fn generated_files_load_back() {
    for (scene, header) in [
        (balls::generate(2, true), balls::header(2, true)),
        (random::generate(500, 7), random::header(500, 7)),
    ] {
        let text = to_toml(&scene, &header);
        let back = parse(&text, "generated.toml").unwrap();
        assert_eq!(back.spheres.len(), scene.spheres.len());
        assert_eq!(back.lights.len(), scene.lights.len());
        for (a, b) in back.lights.iter().zip(&scene.lights) {
            assert_eq!(a.position.as_vec3(), b.position.as_vec3());
            assert_eq!(a.color.as_vec3(), b.color.as_vec3());
        }
        for (a, b) in back.spheres.iter().zip(&scene.spheres) {
            // Written as f32: equal to the f32 rounding of the generated value.
            assert_eq!(a.center.as_vec3(), b.center.as_vec3());
            assert_eq!(a.radius as f32, b.radius as f32);
            assert_eq!(a.alpha as f32, b.alpha as f32);
            assert_eq!(a.shininess as f32, b.shininess as f32);
        }
    }
}

#[test]
fn random_scenes_are_fixed_by_their_seed() {
    assert_eq!(random::generate(1000, 3), random::generate(1000, 3));
    assert_ne!(random::generate(1000, 3), random::generate(1000, 4));
    let s = random::generate(1000, 3);
    assert_eq!(s.spheres.len(), 1000);
    assert!(s
        .spheres
        .iter()
        .all(|s| s.center.abs().max_element() <= 1.0));
}
