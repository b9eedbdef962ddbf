//! A distributed frame: every rank ray casts its piece into runs per pixel (`render::deep`), sends
//! each run to the rank owning its pixel's tile (one all-to-all: direct send), each owner composites
//! its tiles' runs in depth order, and rank 0 gathers the tiles into the picture. Exact for any
//! partition: no rank needs a visibility order with the others.

use super::comm::{Comm, CommExt};
use super::scene::DistributedScene;
use crate::camera::Camera;
use crate::image::Image;
use crate::progress::Progress;
use crate::raycast::RenderStats;
use crate::render::deep::TileOwners;
use crate::render::{Backend, Frame, RenderOptions, Renderer};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use web_time::Instant;

/// Pixels on a side of the tiles dealt to the ranks for compositing.
pub const COMPOSITE_TILE: u32 = 32;

/// What one rank did for a frame (`--stats`' `ranks`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RankStats {
    pub rank: u32,
    pub tets: usize,
    /// Where its walk ran: `cpu`, or `gpu` and the adapter.
    pub backend: String,
    /// What the rank read (`LocalPiece::read`).
    pub read: String,
    pub read_ms: f64,
    /// Runs the rank's walk kept, and the most any pixel had.
    pub runs: usize,
    pub max_runs_per_pixel: usize,
    /// Pixels with more runs than the GPU walk's first pass had room for (`gpu::RUN_SLOTS`), walked
    /// again with room for all; 0 on the CPU.
    pub overflowed_pixels: usize,
    pub tet_steps: u64,
    pub lost_rays: u64,
    pub stuck_rays: u64,
    /// Its walk.
    pub render_ms: f64,
    /// Waiting for the slowest rank's walk.
    pub wait_ms: f64,
    /// The all-to-all of runs.
    pub exchange_ms: f64,
    /// Compositing its tiles.
    pub composite_ms: f64,
    /// Sending its tiles to rank 0.
    pub gather_ms: f64,
    /// Bytes of runs it sent to other ranks.
    pub bytes_sent: usize,
    /// The process's peak resident memory (Linux), bytes.
    pub peak_memory_bytes: Option<u64>,
}

/// Render `camera`'s frame of the distributed scene on `backend` (this rank's; collective): on rank 0
/// the frame, with every rank's statistics in `stats.ranks`; None on the other ranks.
pub fn render(comm: &dyn Comm, ds: &DistributedScene, options: &RenderOptions, backend: &Backend, camera: &Camera, progress: &dyn Progress) -> Result<Option<Frame>> {
    let renderer = comm.agree(Renderer::new(&ds.scene, options, backend))?;
    let start = Instant::now();
    let walked = renderer.render_runs(camera, progress);
    let render_ms = ms(start);
    // Agreeing on the outcome is where a rank waits for the slowest walk.
    let t = Instant::now();
    let (deep, walk, overflowed_pixels) = comm.agree(walked)?;
    let wait_ms = ms(t);
    let owners = TileOwners::new(camera.width, camera.height, COMPOSITE_TILE, comm.size())?;
    let messages: Vec<Vec<u8>> = (0..comm.size()).map(|owner| owners.encode_for(&deep, owner)).collect::<Result<_>>()?;
    let bytes_sent = messages.iter().enumerate().filter(|(o, _)| *o as u32 != comm.rank()).map(|(_, m)| m.len()).sum();
    let (runs, max_runs_per_pixel) = (deep.runs.len(), deep.max_runs_per_pixel());
    drop(deep);
    let t = Instant::now();
    let received = comm.all_to_all(messages)?;
    let exchange_ms = ms(t);
    let t = Instant::now();
    let pixels = comm.agree(owners.composite_owned(comm.rank(), &received))?;
    drop(received);
    let composite_ms = ms(t);
    let t = Instant::now();
    let tiles = comm.gather(bytemuck::cast_slice(&pixels))?;
    let gather_ms = ms(t);
    let mine = RankStats {
        rank: comm.rank(),
        tets: ds.scene.mesh().tet_count(),
        backend: backend_name(backend),
        read: ds.read.clone(),
        read_ms: ds.scene.input.load_ms,
        runs,
        max_runs_per_pixel,
        overflowed_pixels,
        tet_steps: walk.tet_steps,
        lost_rays: walk.lost_rays,
        stuck_rays: walk.stuck_rays,
        render_ms,
        wait_ms,
        exchange_ms,
        composite_ms,
        gather_ms,
        bytes_sent,
        peak_memory_bytes: peak_memory_bytes(),
    };
    let ranks = comm.gather(&serde_json::to_vec(&mine).map_err(|e| Error::Usage(format!("rank statistics: {e}")))?)?;
    let (Some(tiles), Some(ranks)) = (tiles, ranks) else { return Ok(None) };
    let owned: Vec<Vec<[f32; 4]>> = tiles.iter().map(|t| bytemuck::pod_collect_to_vec(t)).collect();
    let image: Image = owners.assemble(&owned)?;
    let ranks: Vec<RankStats> = ranks.iter().map(|r| serde_json::from_slice(r).map_err(|e| Error::Usage(format!("rank statistics: {e}")))).collect::<Result<_>>()?;
    let total = RenderStats {
        tet_steps: ranks.iter().map(|r| r.tet_steps).sum(),
        lost_rays: ranks.iter().map(|r| r.lost_rays).sum(),
        stuck_rays: ranks.iter().map(|r| r.stuck_rays).sum(),
        ..walk
    };
    let frame_ms = ms(start);
    let total = RenderStats { million_steps_per_s: total.tet_steps as f64 / frame_ms / 1e3, ..total };
    let mut frame = renderer.frame_of(camera, image, total, ds.tets, frame_ms);
    frame.stats.ranks = Some(ranks);
    Ok(Some(frame))
}

fn backend_name(backend: &Backend) -> String {
    match backend {
        Backend::Cpu => "cpu".into(),
        #[cfg(feature = "gpu")]
        Backend::Gpu(gpu) => format!("gpu ({})", gpu.describe()),
    }
}

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// The process's peak resident set (VmHWM), where /proc says.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
}
