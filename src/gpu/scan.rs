//! Host side of `shaders/scan.wgsl`: an exclusive prefix sum of u32 counts in place on the device,
//! the GPU twin of the running totals the CPU stages turn counts into offsets with.

use super::common::{bind_group, dispatch_linear, stage_pipeline, stage_source, uniform, zeroed};
use super::GpuContext;
use crate::layout::{ScanParams, SCAN_BLOCK};
use crate::Result;

fn source() -> String {
    stage_source(include_str!("../../shaders/scan.wgsl"))
}

/// Record the exclusive scan of `data[..n]` into `pass` (blocks, then their totals recursively, then
/// the totals added back). A caller that wants the total scans one zeroed slot more.
pub(crate) fn exclusive_scan(gpu: &GpuContext, pass: &mut wgpu::ComputePass, data: &wgpu::Buffer, n: u32) -> Result<()> {
    let blocks_pipeline = stage_pipeline(gpu, "scan.wgsl", "scan_blocks", source)?;
    let add_pipeline = stage_pipeline(gpu, "scan.wgsl", "scan_add", source)?;
    let blocks = n.div_ceil(SCAN_BLOCK);
    let sums = zeroed(gpu, "the scan's block totals", blocks as u64 * 4)?;
    let params = uniform(gpu, "scan", &ScanParams { n, ..Default::default() });
    let group = bind_group(gpu, "scan", &blocks_pipeline, &[(0, &params), (1, data), (2, &sums)]);
    pass.set_pipeline(&blocks_pipeline);
    pass.set_bind_group(0, &group, &[]);
    dispatch_linear(gpu, pass, blocks);
    if blocks > 1 {
        exclusive_scan(gpu, pass, &sums, blocks)?;
        let group = bind_group(gpu, "scan", &add_pipeline, &[(0, &params), (1, data), (2, &sums)]);
        pass.set_pipeline(&add_pipeline);
        pass.set_bind_group(0, &group, &[]);
        dispatch_linear(gpu, pass, blocks);
    }
    Ok(())
}
