// Exclusive prefix sum of u32 counts, in place: the GPU twin of a sequential running total (how the
// CPU stages turn counts into offsets, e.g. `Projector::bin`'s per-tile lists and marching_tets'
// triangle offsets). Blocks of SCAN_BLOCK counts are scanned by one workgroup each (`scan_blocks`),
// which also writes the block's total to `sums`; the host scans `sums` the same way (recursively)
// and `scan_add` adds each block's offset back. The host scans one slot more than it has counts, kept
// 0, so that slot ends up holding the total.

@group(0) @binding(0) var<uniform> params: ScanParams;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> sums: array<u32>;

const SCAN_THREADS: u32 = 256u;
const SCAN_PER_THREAD: u32 = 4u;
const SCAN_BLOCK: u32 = 1024u;

var<workgroup> partial: array<u32, 256>;

@compute @workgroup_size(256)
fn scan_blocks(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = workgroup_number(id, groups);
    if (block * SCAN_BLOCK >= params.n) {
        return;
    }
    let first = block * SCAN_BLOCK + lid * SCAN_PER_THREAD;
    var own = array<u32, 4>(0u, 0u, 0u, 0u);
    var total = 0u;
    for (var k = 0u; k < SCAN_PER_THREAD; k++) {
        if (first + k < params.n) {
            own[k] = data[first + k];
        }
        total += own[k];
    }
    // Hillis-Steele over the threads' totals: inclusive in `partial`.
    partial[lid] = total;
    for (var step = 1u; step < SCAN_THREADS; step *= 2u) {
        workgroupBarrier();
        var add = 0u;
        if (lid >= step) {
            add = partial[lid - step];
        }
        workgroupBarrier();
        partial[lid] += add;
    }
    workgroupBarrier();
    var running = partial[lid] - total;
    for (var k = 0u; k < SCAN_PER_THREAD; k++) {
        if (first + k < params.n) {
            data[first + k] = running;
        }
        running += own[k];
    }
    if (lid == SCAN_THREADS - 1u) {
        sums[block] = partial[lid];
    }
}

@compute @workgroup_size(256)
fn scan_add(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = workgroup_number(id, groups);
    if (block * SCAN_BLOCK >= params.n) {
        return;
    }
    let offset = sums[block];
    for (var k = 0u; k < SCAN_PER_THREAD; k++) {
        let i = block * SCAN_BLOCK + lid * SCAN_PER_THREAD + k;
        if (i < params.n) {
            data[i] += offset;
        }
    }
}
