// Compaction of the live rays (`--compact on`), as kernels-ptx/src/stages/compact.rs and
// the CUDA compact kernels: the tile pixels of this dispatch's work (every pixel, or the
// entries of a work list, through pixel_index) whose ray is alive after reflect are
// appended to `next` (count at word 0, zeroed before the dispatch; entries after it). A
// scan of the workgroup's flags gives each live thread its place and one atomic add per
// workgroup reserves the workgroup's run, so its pixels stay in order. The image does not
// depend on the order of a list: each entry owns its pixel.
// Thread mapping: one thread per pixel of the work; every thread meets the barriers.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rays: array<Ray>;
@group(0) @binding(2) var<storage, read_write> next: array<atomic<u32>>;

var<workgroup> scan: array<u32, WG_SIZE>;
var<workgroup> run_start: u32;

@compute @workgroup_size(WG_SIZE)
fn compact(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = pixel_index(wg, groups, lid);
    var live = 0u;
    if i < params.tile_width * params.tile_height {
        if rays[i].alive != 0u {
            live = 1u;
        }
    }
    scan[lid] = live;
    workgroupBarrier();
    for (var offset = 1u; offset < WG_SIZE; offset = offset * 2u) {
        var add = 0u;
        if lid >= offset {
            add = scan[lid - offset];
        }
        workgroupBarrier();
        scan[lid] += add;
        workgroupBarrier();
    }
    if lid == WG_SIZE - 1u {
        let total = scan[lid];
        var start = 0u;
        if total > 0u {
            start = atomicAdd(&next[0], total);
        }
        run_start = start;
    }
    workgroupBarrier();
    if live != 0u {
        atomicStore(&next[1u + run_start + scan[lid] - 1u], i);
    }
}

// The indirect dispatch of the work over `list`: workgroups for its count, in rows of at
// most the per-dimension bound every adapter has (pixel_index reads the row length from
// num_workgroups).
const MAX_GROUPS_PER_DIM: u32 = 65535u;

@group(0) @binding(3) var<storage, read> list: array<u32>;
@group(0) @binding(4) var<storage, read_write> args: array<u32>;

@compute @workgroup_size(1)
fn list_dispatch() {
    let groups = (list[0] + WG_SIZE - 1u) / WG_SIZE;
    let x = min(groups, MAX_GROUPS_PER_DIM);
    args[0] = x;
    args[1] = select(1u, (groups + x - 1u) / max(x, 1u), x > 0u);
    args[2] = 1u;
}
