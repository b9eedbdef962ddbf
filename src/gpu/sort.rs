//! Host side of `shaders/sort_radix.wgsl`: a stable radix sort of (key, value) pairs of u32 on the
//! device, the GPU twin of the CPU stages' sorts (the centroid order, the tile lists, edge keys).

use super::common::{bind_group, dispatch_linear, stage_pipeline, stage_source, uniform, zeroed};
use super::scan::exclusive_scan;
use super::GpuContext;
use crate::layout::{GatherParams, SortParams, SORT_BLOCK, SORT_DIGIT_BITS};
use crate::Result;

fn source() -> String {
    stage_source(include_str!("../../shaders/sort_radix.wgsl"))
}

/// Two (keys, values) buffers a sort ping-pongs between, each of `n` pairs.
pub(crate) struct SortPairs {
    pub keys: [wgpu::Buffer; 2],
    pub values: [wgpu::Buffer; 2],
    pub n: u32,
}

impl SortPairs {
    /// Room for `n` pairs; what `what` names goes in the messages of a device that cannot hold them.
    pub fn new(gpu: &GpuContext, what: &str, n: u32) -> Result<SortPairs> {
        let bytes = n as u64 * 4;
        let buffer = |part: &str| zeroed(gpu, &format!("{what} ({part}, 4 bytes each)"), bytes);
        Ok(SortPairs { keys: [buffer("keys")?, buffer("sort keys")?], values: [buffer("values")?, buffer("sort values")?], n })
    }

    pub fn bytes(&self) -> u64 {
        self.n as u64 * 16
    }

    /// Record the sort of the pairs in `keys[0]`, `values[0]` by their lowest `bits` bits; returns which
    /// of the two buffers holds the sorted pairs.
    pub fn sort(&self, gpu: &GpuContext, pass: &mut wgpu::ComputePass, bits: u32) -> Result<usize> {
        self.sort_from(gpu, pass, bits, 0)
    }

    /// Record `keys[from]` = the word at `offset` of each value's `stride`-word record in `records`,
    /// the next key of a sort by several keys (shaders/sort_gather.wgsl).
    pub fn gather(&self, gpu: &GpuContext, pass: &mut wgpu::ComputePass, from: usize, records: &wgpu::Buffer, stride: u32, offset: u32) -> Result<()> {
        let gather = stage_pipeline(gpu, "sort_gather.wgsl", "sort_gather", || stage_source(include_str!("../../shaders/sort_gather.wgsl")))?;
        let params = uniform(gpu, "gather", &GatherParams { n: self.n, stride, offset, _pad: 0 });
        pass.set_pipeline(&gather);
        pass.set_bind_group(0, &bind_group(gpu, "gather", &gather, &[(0, &params), (1, records), (2, &self.values[from]), (3, &self.keys[from])]), &[]);
        dispatch_linear(gpu, pass, self.n.div_ceil(64));
        Ok(())
    }

    /// The same, starting from the pairs in buffer `from` (0 or 1).
    pub fn sort_from(&self, gpu: &GpuContext, pass: &mut wgpu::ComputePass, bits: u32, from: usize) -> Result<usize> {
        let histogram = stage_pipeline(gpu, "sort_radix.wgsl", "sort_histogram", source)?;
        let scatter = stage_pipeline(gpu, "sort_radix.wgsl", "sort_scatter", source)?;
        let blocks = self.n.div_ceil(SORT_BLOCK);
        let hist = zeroed(gpu, "the sort's digit counts", blocks as u64 * 16 * 4)?;
        let mut from = from;
        for shift in (0..bits).step_by(SORT_DIGIT_BITS as usize) {
            let params = uniform(gpu, "sort", &SortParams { n: self.n, shift, blocks, _pad: 0 });
            let to = 1 - from;
            let counting = bind_group(gpu, "sort histogram", &histogram, &[(0, &params), (1, &self.keys[from]), (5, &hist)]);
            pass.set_pipeline(&histogram);
            pass.set_bind_group(0, &counting, &[]);
            dispatch_linear(gpu, pass, blocks);
            exclusive_scan(gpu, pass, &hist, blocks * 16)?;
            let buffers = [(0, &params), (1, &self.keys[from]), (2, &self.values[from]), (3, &self.keys[to]), (4, &self.values[to]), (5, &hist)];
            let moving = bind_group(gpu, "sort scatter", &scatter, &buffers);
            pass.set_pipeline(&scatter);
            pass.set_bind_group(0, &moving, &[]);
            dispatch_linear(gpu, pass, blocks);
            from = to;
        }
        Ok(from)
    }
}

/// Bits a key below `count` needs (at least 1).
pub(crate) fn key_bits(count: u32) -> u32 {
    (32 - count.saturating_sub(1).leading_zeros()).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::common::{map_read, readback};

    fn read(gpu: &GpuContext, buffer: &wgpu::Buffer, n: usize) -> Vec<u32> {
        let out = readback(gpu, "test", n as u64 * 4);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &out, 0, n as u64 * 4);
        gpu.queue.submit([encoder.finish()]);
        let values = bytemuck::cast_slice(&map_read(gpu, &out).unwrap()).to_vec();
        values
    }

    fn random(n: usize, seed: u64) -> Vec<u32> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state as u32
            })
            .collect()
    }

    #[test]
    fn the_scan_gives_the_running_totals_over_three_levels() {
        let Some(gpu) = GpuContext::for_tests() else { return };
        let n = 1_100_000;
        let counts: Vec<u32> = random(n, 7).iter().map(|r| r % 5).collect();
        let data = zeroed(&gpu, "counts", n as u64 * 4).unwrap();
        gpu.queue.write_buffer(&data, 0, bytemuck::cast_slice(&counts));
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            exclusive_scan(&gpu, &mut pass, &data, n as u32).unwrap();
        }
        gpu.queue.submit([encoder.finish()]);
        let got = read(&gpu, &data, n);
        let mut total = 0;
        for (i, &c) in counts.iter().enumerate() {
            assert_eq!(got[i], total, "slot {i}");
            total += c;
        }
    }

    #[test]
    fn the_sort_is_stable_and_ordered_as_the_cpus() {
        let Some(gpu) = GpuContext::for_tests() else { return };
        for (n, bits, modulus) in [(70_001u32, 32, u32::MAX), (5_000, 12, 4096), (3, 4, 3), (2_048, 8, 7)] {
            let keys: Vec<u32> = random(n as usize, n as u64).iter().map(|r| if modulus == u32::MAX { *r } else { r % modulus }).collect();
            let pairs = SortPairs::new(&gpu, "test pairs", n).unwrap();
            gpu.queue.write_buffer(&pairs.keys[0], 0, bytemuck::cast_slice(&keys));
            gpu.queue.write_buffer(&pairs.values[0], 0, bytemuck::cast_slice(&(0..n).collect::<Vec<u32>>()));
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            let result = {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pairs.sort(&gpu, &mut pass, bits).unwrap()
            };
            gpu.queue.submit([encoder.finish()]);
            let mut expected: Vec<u64> = keys.iter().enumerate().map(|(i, &k)| (k as u64) << 32 | i as u64).collect();
            expected.sort_unstable();
            let (got_keys, got_values) = (read(&gpu, &pairs.keys[result], n as usize), read(&gpu, &pairs.values[result], n as usize));
            for (i, e) in expected.iter().enumerate() {
                assert_eq!((got_keys[i], got_values[i]), ((e >> 32) as u32, *e as u32), "n {n}, bits {bits}: pair {i}");
            }
        }
    }

    #[test]
    fn key_bits_cover_every_key_below_the_count() {
        assert_eq!([key_bits(1), key_bits(2), key_bits(16), key_bits(17), key_bits(4096)], [1, 1, 4, 5, 12]);
    }
}
