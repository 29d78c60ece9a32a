//! The registry against entry.rs, the shipped PTX and its own rules.

use super::*;
use std::collections::BTreeSet;
use std::format;
use std::string::{String, ToString};
use std::vec::Vec;

/// kernels-ptx/src/entry.rs compiled, without and with the any-sphere-test feature
/// (ci/build-ptx.sh keeps both current): the same entry points.
const MODULES: [&str; 2] = [
    include_str!("../ptx/strata_kernels.ptx"),
    include_str!("../ptx/strata_kernels_any_test.ptx"),
];

/// The `.entry NAME(` of a shipped module, with their parameter counts.
fn ptx_entries(ptx: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    let mut rest = ptx;
    while let Some(at) = rest.find(".entry ") {
        let after = &rest[at + ".entry ".len()..];
        let open = after.find('(').expect("an entry's parameter list");
        let close = after.find(')').expect("an entry's parameter list ends");
        out.push((
            after[..open].trim().into(),
            after[open..close].matches(".param").count(),
        ));
        rest = &after[close..];
    }
    out
}

/// Every kernel the registry names is in both modules with the parameters the host
/// passes, and every PTX entry is in the registry.
#[test]
fn the_registry_is_the_shipped_ptx() {
    for ptx in MODULES {
        let entries = ptx_entries(ptx);
        assert!(!entries.is_empty());
        for k in KERNELS {
            let found = entries.iter().find(|(n, _)| n == k.name);
            assert_eq!(found.map(|e| e.1), Some(k.params()), "kernel {}", k.name);
        }
        for (name, _) in &entries {
            assert!(
                kernel_named(name).is_some(),
                "PTX entry {name} is not in KERNELS"
            );
        }
    }
    let names: BTreeSet<_> = KERNELS.iter().map(|k| k.name).collect();
    assert_eq!(names.len(), KERNELS.len(), "a kernel named twice");
}

/// A `kernel!` row: its entries' names, and its buffers as `(name, type)`.
type EntryRow = (Vec<String>, Vec<(String, String)>);

/// The `kernel!` rows of entry.rs: each entry's name (and its work-list twin's) with
/// the buffers after `params`, as `(name, type)` in order.
fn entry_rows() -> Vec<EntryRow> {
    let src = include_str!("entry.rs");
    let body = &src[src
        .find("// ---- The entries")
        .expect("the entries' section")..];
    let mut rows = Vec::new();
    for chunk in body.split("\nkernel!(").skip(1) {
        let end = chunk.find("\n);").expect("a kernel! row ends");
        let row: String = chunk[..end]
            .lines()
            .filter(|l| !l.trim_start().starts_with("///"))
            .collect::<Vec<_>>()
            .join(" ");
        let head = &row[..row.find('=').expect("a row's `=`")];
        let names = head
            .split(',')
            .map(|n| n.split_whitespace().next().expect("a name").to_string())
            .collect();
        // The buffers: the row's last parenthesised list.
        let close = row.rfind(')').expect("the buffers' list");
        let mut depth = 0;
        let open = (0..close)
            .rev()
            .find(|&i| match &row[i..=i] {
                ")" => {
                    depth += 1;
                    false
                }
                "(" if depth == 0 => true,
                "(" => {
                    depth -= 1;
                    false
                }
                _ => false,
            })
            .expect("the list opens");
        let args = row[open + 1..close]
            .split(',')
            .filter(|a| !a.trim().is_empty())
            .map(|a| {
                let (n, t) = a.split_once(':').expect("name: type");
                (
                    n.trim().to_string(),
                    t.split_whitespace().collect::<Vec<_>>().join(" "),
                )
            })
            .collect();
        rows.push((names, args));
    }
    rows
}

/// Each entry of entry.rs takes `params`, the work list for a twin, then the table's
/// CUDA arguments ([`Stage::args`]) in order, by name and type.
#[test]
fn entry_parameters_are_the_table() {
    let rows = entry_rows();
    let mut seen = BTreeSet::new();
    for (names, args) in &rows {
        for name in names {
            let k = kernel_named(name).unwrap_or_else(|| panic!("entry {name} not in KERNELS"));
            let want: Vec<(String, String)> = k
                .args()
                .skip(1)
                .map(|a| {
                    let ptr = if a.write { "*mut" } else { "*const" };
                    (a.buf.name().into(), format!("{ptr} {}", a.buf.element()))
                })
                .collect();
            assert_eq!(args, &want, "entry {name}: its buffers and the table's");
            assert_eq!(k.args().next().map(|a| a.buf), Some(Buf::Params));
            seen.insert(k.name);
        }
    }
    assert_eq!(seen.len(), KERNELS.len(), "a kernel without a kernel! row");
}

/// The name of a kernel is made of its place in the table.
#[test]
fn kernel_names_follow_the_rule() {
    for k in KERNELS {
        let mut want = String::from(k.stage.name());
        if let Layouts::Only(l) = k.layouts {
            want += "_";
            want += l.name();
        }
        if k.walk == Some(Walk::Stackless) {
            want += "_stackless";
        }
        match (k.stage, k.listed) {
            (Stage::Compact, false) => want += "_all",
            (_, true) => want += "_listed",
            _ => {}
        }
        if k.specular == Some(false) {
            want += "_nospec";
        }
        assert_eq!(k.name, want);
    }
}

/// Each stage has exactly one kernel for each variant a launch can ask for (a stage
/// without work-list kernels answers a listed launch with its own).
#[test]
fn every_variant_has_one_kernel() {
    for stage in Stage::ALL {
        for layout in Layout::ALL {
            for listed in [false, true] {
                for specular in [false, true] {
                    for walk in Walk::ALL {
                        let v = Variant {
                            layout,
                            listed,
                            specular,
                            walk,
                        };
                        let want = Variant {
                            listed: listed && stage.listed(),
                            ..v
                        };
                        let serving: Vec<_> =
                            KERNELS.iter().filter(|k| k.serves(stage, want)).collect();
                        assert_eq!(serving.len(), 1, "{stage:?} {v:?}: {serving:?}");
                        assert_eq!(kernel(stage, v), Some(serving[0]));
                    }
                }
            }
        }
    }
    assert_eq!(
        kernel(Stage::Intersect, Variant::of(Layout::Hybrid)).map(|k| k.name),
        Some("intersect_hybrid")
    );
    let f = format!("{:?}", kernel(Stage::Shadows, Variant::of(Layout::Bvh)));
    assert!(f.contains("shadows_bvh"), "{f}");
    // The paper's layouts hold the shadow stage's spheres as intersect's.
    for l in Layout::PAPER {
        for listed in [false, true] {
            let v = Variant {
                listed,
                ..Variant::of(l)
            };
            let want = format!(
                "shadows_{}{}",
                l.name(),
                if listed { "_listed" } else { "" }
            );
            assert_eq!(kernel(Stage::Shadows, v).map(|k| k.name), Some(&*want));
        }
    }
}

/// The stages a work list never reaches: the camera makes every ray, and the forward,
/// megakernel and 8-bit passes run over every pixel.
#[test]
fn listed_stages_are_the_bounce_stages() {
    // The listed ones, so that a stage added later over every pixel leaves this alone.
    let listed: Vec<_> = Stage::ALL.into_iter().filter(|s| s.listed()).collect();
    assert_eq!(
        listed,
        [
            Stage::Intersect,
            Stage::Shadows,
            Stage::Lighting,
            Stage::Reflect,
            Stage::Lerp,
            Stage::BounceFused,
            Stage::Compact,
        ]
    );
}

/// A stage over the image alone (`Stage::texel`) is what `Backend::texel_stage` launches:
/// the params and the image written in place, one thread per pixel, no work-list form.
#[test]
fn texel_stages_take_the_image_alone() {
    for s in Stage::ALL.into_iter().filter(|s| s.texel().is_some()) {
        assert_eq!(s.args(None), [P, rw(Buf::Image)], "{s:?}");
        assert!(!s.walks() && !s.listed(), "{s:?}");
        assert_eq!(s.launch().threads, Threads::Pixels, "{s:?}");
        assert_eq!(s.launch().shared, Shared::None, "{s:?}");
    }
}

#[test]
fn layout_names_round_trip() {
    for l in Layout::ALL {
        assert_eq!(Layout::from_name(l.name()), Some(l));
    }
    assert_eq!(Layout::from_name("auto"), None);
    assert!(Layout::PAPER.iter().all(|l| l.is_paper()));
    for w in Walk::ALL {
        assert_eq!(Walk::from_name(w.name()), Some(w));
    }
    assert_eq!(Walk::from_name("stackles"), None);
}
