//! Every WGSL module declares, at group 0, the registry's arguments of its stage in order
//! (kernels-ptx's `Stage::args`, the ones wgpu passes): binding k the k-th argument, by
//! name, by address space and access, and by type, and nothing else. The engine makes its
//! bind group layouts and bind groups from the same table, so a file that disagrees would
//! bind the wrong buffer; kernels-ptx's registry tests hold the PTX entries to the table.

use strata_kernels::registry::{Arg, Stage};
use strata_wgpu::shaders::{Module, LIST_DISPATCH};

/// The `@group(0) @binding(N) var<SPACE> NAME: TYPE;` lines of `src`, as
/// `(N, SPACE, NAME, TYPE)`.
fn bindings(src: &str) -> Vec<(u32, String, String, String)> {
    let mut out = Vec::new();
    for line in src.lines() {
        let Some(rest) = line.trim().strip_prefix("@group(0) @binding(") else {
            continue;
        };
        let (n, rest) = rest.split_once(')').expect("a binding number");
        let rest = rest.trim().strip_prefix("var<").expect("a var declaration");
        let (space, rest) = rest.split_once('>').expect("an address space");
        let (name, ty) = rest.split_once(':').expect("name: type");
        let ty = ty.trim().trim_end_matches(';').trim();
        let space = space
            .split(',')
            .map(str::trim)
            .collect::<Vec<_>>()
            .join(", ");
        out.push((
            n.parse().expect("a number"),
            space,
            name.trim().to_string(),
            ty.to_string(),
        ));
    }
    out.sort();
    out
}

/// What the table says binding `n` of a module is.
fn declared(n: u32, a: Arg) -> (u32, String, String, String) {
    let space = match (a.buf.uniform(), a.write) {
        (true, _) => "uniform",
        (false, false) => "storage, read",
        (false, true) => "storage, read_write",
    };
    (
        n,
        space.to_string(),
        a.buf.name().to_string(),
        a.buf.wgsl_type().to_string(),
    )
}

/// The group 0 bindings of `module` by the table: its stage's wgpu arguments, and for
/// compact.wgsl the list dispatch's after them.
fn want(module: Module) -> Vec<(u32, String, String, String)> {
    let mut out: Vec<_> = module
        .args()
        .enumerate()
        .map(|(k, a)| declared(k as u32, a))
        .collect();
    if module.stage == Stage::Compact {
        let after = out.len() as u32;
        out.extend((after..).zip(LIST_DISPATCH).map(|(k, a)| declared(k, a)));
    }
    out
}

#[test]
fn every_module_binds_the_table() {
    let mut checked = 0;
    for module in Module::all() {
        let found = bindings(module.source());
        assert!(
            !found.is_empty(),
            "{}.wgsl declares no bindings",
            module.name()
        );
        assert_eq!(
            found,
            want(module),
            "{}.wgsl's group 0 and the registry's arguments of {}",
            module.name(),
            module.stage.name()
        );
        checked += 1;
    }
    // Each stage's file, and the bvh layout's intersect, shadows and fused bounce.
    assert_eq!(checked, Stage::ALL.len() + 3);
}

/// The parser reads what it must, so a passing check above compares real declarations.
#[test]
fn the_parser_reads_a_declaration() {
    let src = "@group(0) @binding(2) var<storage, read_write> hits: array<Hit>;\n\
               @group(1) @binding(0) var<storage, read> work: array<u32>;\n\
               @group(0) @binding(0) var<uniform> params: Params;";
    assert_eq!(
        bindings(src),
        [
            (0, "uniform".into(), "params".into(), "Params".into()),
            (
                2,
                "storage, read_write".into(),
                "hits".into(),
                "array<Hit>".into()
            ),
        ]
    );
}
