// Stable least-significant-digit radix sort of (key, value) pairs of u32, SORT_DIGIT_BITS bits per
// pass: the GPU twin of the CPU stages' sorts (`order::centroid_order`'s sort of (depth key, tet),
// `Projector::bin`'s tile lists kept in drawing order). Stability is what both rely on: pairs with
// equal keys keep their input order, so sorting values 0..n by key orders ties by index, as the CPU's
// sort of (key << 32 | index) does.
//
// One pass, for the digit at `params.shift`: `sort_histogram` counts each block's digits into
// hist[digit * blocks + block]; the host scans hist (scan.wgsl), which makes it every (digit, block)'s
// first output slot; `sort_scatter` then writes each pair to its slot, its rank among the equal
// digits of its block found by a workgroup prefix sum of one-hot digit counters (16 counters of 16
// bits packed in two vec4<u32> per invocation).

@group(0) @binding(0) var<uniform> params: SortParams;
@group(0) @binding(1) var<storage, read> keys_in: array<u32>;
@group(0) @binding(2) var<storage, read> values_in: array<u32>;
@group(0) @binding(3) var<storage, read_write> keys_out: array<u32>;
@group(0) @binding(4) var<storage, read_write> values_out: array<u32>;
@group(0) @binding(5) var<storage, read_write> hist: array<u32>;

const SORT_THREADS: u32 = 256u;
const SORT_PER_THREAD: u32 = 8u;
const SORT_BLOCK: u32 = 2048u;
const SORT_DIGIT_BITS: u32 = 4u;
const SORT_DIGITS: u32 = 16u;

var<workgroup> digit_counts: array<atomic<u32>, 16>;
var<workgroup> prefix: array<array<vec4<u32>, 2>, 256>;
var<workgroup> running: array<u32, 16>;

fn digit_of(key: u32) -> u32 {
    return (key >> params.shift) & (SORT_DIGITS - 1u);
}

@compute @workgroup_size(256)
fn sort_histogram(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = workgroup_number(id, groups);
    if (lid < SORT_DIGITS) {
        atomicStore(&digit_counts[lid], 0u);
    }
    workgroupBarrier();
    for (var k = 0u; k < SORT_PER_THREAD; k++) {
        let i = block * SORT_BLOCK + k * SORT_THREADS + lid;
        if (i < params.n) {
            atomicAdd(&digit_counts[digit_of(keys_in[i])], 1u);
        }
    }
    workgroupBarrier();
    if (lid < SORT_DIGITS && block < params.blocks) {
        hist[lid * params.blocks + block] = atomicLoad(&digit_counts[lid]);
    }
}

// Digit d's 16-bit lane of a packed set of counters.
fn lane(counters: array<vec4<u32>, 2>, d: u32) -> u32 {
    let word = counters[d >> 3u][(d >> 1u) & 3u];
    return (word >> ((d & 1u) * 16u)) & 0xffffu;
}

@compute @workgroup_size(256)
fn sort_scatter(@builtin(workgroup_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let block = workgroup_number(id, groups);
    if (block >= params.blocks) {
        return;
    }
    if (lid < SORT_DIGITS) {
        running[lid] = hist[lid * params.blocks + block];
    }
    // The block's chunks of SORT_THREADS pairs in input order, each ranked within itself.
    for (var k = 0u; k < SORT_PER_THREAD; k++) {
        let i = block * SORT_BLOCK + k * SORT_THREADS + lid;
        let valid = i < params.n;
        var key = 0u;
        var value = 0u;
        var own = array<vec4<u32>, 2>(vec4<u32>(0u), vec4<u32>(0u));
        var d = 0u;
        if (valid) {
            key = keys_in[i];
            value = values_in[i];
            d = digit_of(key);
            own[d >> 3u][(d >> 1u) & 3u] = 1u << ((d & 1u) * 16u);
        }
        prefix[lid] = own;
        for (var step = 1u; step < SORT_THREADS; step *= 2u) {
            workgroupBarrier();
            var add = array<vec4<u32>, 2>(vec4<u32>(0u), vec4<u32>(0u));
            if (lid >= step) {
                add = prefix[lid - step];
            }
            workgroupBarrier();
            prefix[lid][0] += add[0];
            prefix[lid][1] += add[1];
        }
        workgroupBarrier();
        if (valid) {
            let before = lane(prefix[lid], d) - 1u;
            let slot = running[d] + before;
            keys_out[slot] = key;
            values_out[slot] = value;
        }
        workgroupBarrier();
        if (lid < SORT_DIGITS) {
            running[lid] += lane(prefix[SORT_THREADS - 1u], lid);
        }
        // The next chunk overwrites prefix (the totals just read) and reads running.
        workgroupBarrier();
    }
}
