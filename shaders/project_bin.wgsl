// Twin of Projector::bin and Projector::place of src/project/mod.rs: the visibility order binned into
// PROJECT_TILE-pixel tiles on the device, each tile's list in drawing order. Where the CPU pushes each
// tet onto its tiles' lists chunk by chunk, the GPU counts, scans and sorts:
// * `bin_count`, per position of the order: the tet's tiles, counted per position and per tile;
// * the host scans both counts (scan.wgsl), giving each position its first entry and each tile its
//   first slot;
// * `bin_emit` writes one (tile, tet) entry per tile a tet covers, in order, and the host sorts the
//   entries by tile with a stable radix sort (sort_radix.wgsl), which keeps each tile's tets in order;
// * `bin_offsets` writes the tile offsets the drawing reads (project.wgsl's `bins`).
// A tet with a clipped vertex is placed by the CPU (ClippedPlacement: f32 cannot bound what a near
// plane at 1e-9 of the view distance cuts off), found here by binary search. A tet the transfer
// function hides (project::Projector::with_empty_space) is placed nowhere, as on the CPU.

@group(0) @binding(0) var<uniform> frame: ProjectFrame;
@group(0) @binding(1) var<storage, read> screen: array<ScreenVertex>;
@group(0) @binding(3) var<storage, read> tets: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read> order: array<u32>;
@group(0) @binding(5) var<uniform> params: BinParams;
@group(0) @binding(6) var<storage, read_write> position_counts: array<u32>;
@group(0) @binding(7) var<storage, read_write> tile_counts: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read_write> bin_counters: array<atomic<u32>, 4>;
@group(0) @binding(9) var<storage, read_write> entry_tiles: array<u32>;
@group(0) @binding(10) var<storage, read_write> entry_tets: array<u32>;
@group(0) @binding(11) var<storage, read_write> bins: array<u32>;
@group(0) @binding(12) var<storage, read> clipped: array<ClippedPlacement>;
// Where params.skips_hidden: a bit per tet, set where the transfer function hides it (Projector's
// empty_space: such a tet is left out as if it covered no pixel centre).
@group(0) @binding(13) var<storage, read> hidden: array<u32>;

const BIN_CLIPPED: u32 = 0x80000000u;
// layout::PROJECT_CYCLE_CELL: a tet of a visibility cycle, marked in the order and kept in its entry.
const BIN_CYCLE: u32 = 0x40000000u;

// Where a tet goes: its kind (BIN_CULLED, BIN_EMPTY, BIN_DRAWN), its inclusive tile bounds, and the
// entry the tiles' lists hold (the tet, with BIN_CLIPPED for the exact per-pixel path).
struct Placement {
    kind: u32,
    tiles: vec4<u32>,
    entry: u32,
}

// raster::centre_span over the whole image: the first and last pixel centre in [lo, hi] (a > b: none).
// f32 gives the CPU's f64 answer here: for |lo| < 2^23, lo - 0.5 is exact wherever it can decide.
fn centre_span(lo: f32, hi: f32, len: u32) -> vec2<i32> {
    return vec2<i32>(max(i32(ceil(lo - 0.5)), 0), min(i32(floor(hi - 0.5)), i32(len) - 1));
}

fn unpack_pixel(p: u32) -> vec2<u32> {
    return vec2<u32>(p & 0xffffu, p >> 16u);
}

fn clipped_placement(t: u32) -> ClippedPlacement {
    var lo = 0u;
    var hi = params.clipped_count;
    while (lo + 1u < hi) {
        let mid = (lo + hi) / 2u;
        if (clipped[mid].tet <= t) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return clipped[lo];
}

fn place(t: u32) -> Placement {
    if (params.skips_hidden != 0u && ((hidden[t >> 5u] >> (t & 31u)) & 1u) != 0u) {
        return Placement(BIN_EMPTY, vec4<u32>(0u), t);
    }
    let ids = tets[t];
    let v = array<ScreenVertex, 4>(screen[ids.x], screen[ids.y], screen[ids.z], screen[ids.w]);
    if ((v[0].clipped | v[1].clipped | v[2].clipped | v[3].clipped) != 0u) {
        let c = clipped_placement(t);
        let lo = unpack_pixel(c.lo) / PROJECT_TILE;
        let hi = unpack_pixel(c.hi) / PROJECT_TILE;
        return Placement(c.kind, vec4<u32>(lo, hi), t | BIN_CLIPPED);
    }
    let lo = min(min(vec2<f32>(v[0].x, v[0].y), vec2<f32>(v[1].x, v[1].y)), min(vec2<f32>(v[2].x, v[2].y), vec2<f32>(v[3].x, v[3].y)));
    let hi = max(max(vec2<f32>(v[0].x, v[0].y), vec2<f32>(v[1].x, v[1].y)), max(vec2<f32>(v[2].x, v[2].y), vec2<f32>(v[3].x, v[3].y)));
    let xs = centre_span(lo.x, hi.x, frame.width);
    let ys = centre_span(lo.y, hi.y, frame.height);
    if (xs.x > xs.y || ys.x > ys.y) {
        return Placement(BIN_EMPTY, vec4<u32>(0u), t);
    }
    return Placement(BIN_DRAWN, vec4<u32>(u32(xs.x), u32(ys.x), u32(xs.y), u32(ys.y)) / PROJECT_TILE, t);
}

@compute @workgroup_size(64)
fn bin_count(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i >= params.n) {
        return;
    }
    let p = place(order[i] & ~BIN_CYCLE);
    if ((p.entry & BIN_CLIPPED) != 0u && p.kind != BIN_CULLED) {
        atomicAdd(&bin_counters[2], 1u);
    }
    if (p.kind != BIN_DRAWN) {
        atomicAdd(&bin_counters[p.kind], 1u);
        position_counts[i] = 0u;
        return;
    }
    for (var ty = p.tiles.y; ty <= p.tiles.w; ty++) {
        for (var tx = p.tiles.x; tx <= p.tiles.z; tx++) {
            atomicAdd(&tile_counts[ty * frame.tiles_x + tx], 1u);
        }
    }
    position_counts[i] = (p.tiles.z - p.tiles.x + 1u) * (p.tiles.w - p.tiles.y + 1u);
}

// The longest tile list, for the host's count of drawing slices.
@compute @workgroup_size(64)
fn bin_longest(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let k = item_of(id, groups, lid);
    if (k < frame.tiles_x * params.tiles_y) {
        atomicMax(&bin_counters[3], atomicLoad(&tile_counts[k]));
    }
}

@compute @workgroup_size(64)
fn bin_emit(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let i = item_of(id, groups, lid);
    if (i >= params.n) {
        return;
    }
    let p = place(order[i] & ~BIN_CYCLE);
    if (p.kind != BIN_DRAWN) {
        return;
    }
    let entry = p.entry | (order[i] & BIN_CYCLE);
    var slot = position_counts[i];
    for (var ty = p.tiles.y; ty <= p.tiles.w; ty++) {
        for (var tx = p.tiles.x; tx <= p.tiles.z; tx++) {
            entry_tiles[slot] = ty * frame.tiles_x + tx;
            entry_tets[slot] = entry;
            slot++;
        }
    }
}

// project.wgsl's `bins` header: tiles + 1 offsets, counted from the start of `bins`, the sorted entries
// following them (the host copies them in).
@compute @workgroup_size(64)
fn bin_offsets(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let k = item_of(id, groups, lid);
    let tiles = frame.tiles_x * params.tiles_y;
    if (k <= tiles) {
        bins[k] = atomicLoad(&tile_counts[k]) + tiles + 1u;
    }
}
