//! The WGSL declarations (shaders/types.wgsl) against the Rust structs of kernels-ptx:
//! every member's offset and every struct's size, as naga lays them out. A shader that
//! disagreed would read every buffer at the wrong offsets, so this fails first. Also
//! checks that every stage's module parses and validates (no device needed).

use std::mem::{offset_of, size_of};

use strata_kernels::registry::{Layout, Stage};
use strata_kernels::{BvhNode, BvhSphere, Hit, Light, Node, Params, Ray, Sphere};
use strata_wgpu::shaders::{module_source, module_source_for, Module, TYPES};

/// (member, offset) of a Rust struct, in declaration order.
macro_rules! members {
    ($t:ty: $($f:ident),* $(,)?) => {
        (stringify!($t), size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
    };
}

/// A Rust struct's name, size and (member, offset) list.
type RustStruct = (&'static str, usize, Vec<(&'static str, usize)>);

fn rust_structs() -> Vec<RustStruct> {
    vec![
        members!(Ray: origin, alive, dir, weight),
        members!(Hit: point, t, normal, sphere),
        members!(Sphere: center, radius, color, alpha, specular, shininess, transmission, ior),
        members!(Light: position, occluders, color, _pad1),
        members!(BvhNode: min, index, max, count),
        members!(BvhSphere: center, radius),
        members!(Params: cam_origin, tan_half_fov, cam_forward, aspect, cam_right, width,
            cam_up, height, ambient, num_spheres, background, num_lights, tile_x, tile_y,
            tile_width, tile_height, mask_words, shared_spheres, intersect, test_precision,
            encode, exposure, tree_step, tree_prune),
        members!(Node: weights, child),
    ]
}

#[test]
fn wgsl_structs_match_rust_layouts() {
    let module = naga::front::wgsl::parse_str(TYPES).expect("types.wgsl parses");
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .expect("types.wgsl lays out");
    for (name, size, fields) in rust_structs() {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("types.wgsl declares no struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{name} in types.wgsl is not a struct");
        };
        let wgsl: Vec<(&str, usize)> = members
            .iter()
            .map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize))
            .collect();
        assert_eq!(
            wgsl, fields,
            "{name}: WGSL members (name, offset) differ from the Rust struct's"
        );
        assert_eq!(
            *span as usize, size,
            "{name}: WGSL size {span} != Rust size {size}"
        );
        assert_eq!(
            layouter[handle].size as usize, size,
            "{name}: naga's layout size differs from Rust's"
        );
        // Arrays of the struct (the storage buffers) step by the Rust size too.
        assert_eq!(
            layouter[handle].to_stride() as usize,
            size,
            "{name}: array stride differs"
        );
    }
}

#[test]
fn every_stage_module_validates() {
    use naga::valid::Capabilities;
    // f32 modules need no capability; f64 ones FLOAT64 (SHADER_F64) only.
    let precisions = [
        (strata_kernels::PRECISION_F32, Capabilities::empty()),
        (strata_kernels::PRECISION_F64, Capabilities::FLOAT64),
    ];
    for stage in Module::all() {
        // The smallest and the largest workgroup cache the engine may choose.
        // Over every pixel, and over a work list (`--compact on`), in either precision.
        let variants = [1, strata_wgpu::MAX_SHARED_SPHERES]
            .into_iter()
            .flat_map(|c| [(c, false), (c, true)]);
        for (capacity, listed) in variants {
            // With and without subgroups (packet.wgsl, in the fused stage's module).
            for ((precision, caps), subgroups) in
                precisions.into_iter().flat_map(|p| [(p, false), (p, true)])
            {
                let src = module_source_for(stage, capacity, listed, precision, subgroups);
                let name = format!(
                    "{}.wgsl, listed {listed}, precision {precision}, subgroups {subgroups}",
                    stage.name()
                );
                let caps = match subgroups {
                    true => caps | Capabilities::SUBGROUP,
                    false => caps,
                };
                let module = naga::front::wgsl::parse_str(&src)
                    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
                    .validate(&module)
                    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&src)));
            }
        }
    }
}

/// The f64 modules of the stages that test spheres do use f64 (so an adapter without
/// SHADER_F64 must be refused them), and the f32 ones do not.
#[test]
fn f64_modules_need_float64_and_f32_ones_do_not() {
    use naga::valid::Capabilities;
    let flat_and_bvh = |s| [Module::of(s, Layout::Naive), Module::of(s, Layout::Bvh)];
    for stage in [Stage::Intersect, Stage::Shadows, Stage::BounceFused]
        .into_iter()
        .flat_map(flat_and_bvh)
        .chain([Module::of(Stage::Mega, Layout::Naive)])
    {
        let src = module_source(stage, 1, strata_kernels::PRECISION_F64);
        let module = naga::front::wgsl::parse_str(&src).expect("parses");
        let without =
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), Capabilities::empty())
                .validate(&module);
        assert!(
            without.is_err(),
            "{}: f64 module validates without FLOAT64",
            stage.name()
        );
    }
}
