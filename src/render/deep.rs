//! Deep images: per pixel, the runs of a ray through one piece of a mesh (depth in, depth out,
//! premultiplied RGBA), kept apart instead of flattened. Compositing every piece's runs by depth, front
//! to back, gives the picture of the whole mesh for any partition: no piece needs a visibility order
//! with the others, none needs to be convex. This is what each rank of a distributed render makes, and
//! the same code a single process ends with.

use crate::image::Image;
use crate::optics::segment::composite as over;
use crate::raycast::Run;
use crate::{Error, Result};

/// A picture as runs per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct DeepImage {
    pub width: u32,
    pub height: u32,
    /// Pixel `p`'s runs are `runs[offsets[p]..offsets[p + 1]]`, front to back (row-major pixels).
    pub offsets: Vec<usize>,
    pub runs: Vec<Run>,
}

impl DeepImage {
    /// Assemble from tiles of `tile` pixels square at (x0, y0), each with its pixels' run counts
    /// (row-major within the tile) and their runs in the same order.
    pub fn from_tiles<'a>(width: u32, height: u32, tile: u32, tiles: impl Iterator<Item = (u32, u32, &'a [u32], &'a [Run])> + Clone) -> DeepImage {
        let mut counts = vec![0usize; (width * height) as usize];
        let at = |x0: u32, y0: u32, i: usize| {
            let w = tile.min(width - x0) as usize;
            (y0 as usize + i / w) * width as usize + x0 as usize + i % w
        };
        for (x0, y0, n, _) in tiles.clone() {
            for (i, &c) in n.iter().enumerate() {
                counts[at(x0, y0, i)] = c as usize;
            }
        }
        let mut offsets = Vec::with_capacity(counts.len() + 1);
        offsets.push(0);
        for c in &counts {
            offsets.push(offsets.last().unwrap() + c);
        }
        let mut runs = vec![Run::default(); *offsets.last().unwrap()];
        for (x0, y0, n, tile_runs) in tiles {
            let mut from = 0;
            for (i, &c) in n.iter().enumerate() {
                let to = offsets[at(x0, y0, i)];
                runs[to..to + c as usize].copy_from_slice(&tile_runs[from..from + c as usize]);
                from += c as usize;
            }
        }
        DeepImage { width, height, offsets, runs }
    }

    /// The runs of pixel (x, y), front to back.
    pub fn pixel(&self, x: u32, y: u32) -> &[Run] {
        let p = (y * self.width + x) as usize;
        &self.runs[self.offsets[p]..self.offsets[p + 1]]
    }

    /// Bytes the runs take (what a rank sends to the tile owners), with the offsets.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.runs.as_slice()) + std::mem::size_of_val(self.offsets.as_slice())
    }

    /// The most runs any pixel has.
    pub fn max_runs_per_pixel(&self) -> usize {
        self.offsets.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0)
    }
}

/// The picture of every piece's runs together: per pixel, all runs sorted by entry depth and
/// composited front to back.
pub fn composite(pieces: &[DeepImage]) -> Result<Image> {
    let Some(first) = pieces.first() else { return Err(Error::Usage("no deep images to composite".into())) };
    if let Some(other) = pieces.iter().find(|p| (p.width, p.height) != (first.width, first.height)) {
        return Err(Error::Usage(format!("deep images of {}x{} and {}x{} cannot composite", first.width, first.height, other.width, other.height)));
    }
    let mut image = Image::new(first.width, first.height);
    let mut runs: Vec<Run> = Vec::new();
    for y in 0..first.height {
        for x in 0..first.width {
            runs.clear();
            for piece in pieces {
                runs.extend_from_slice(piece.pixel(x, y));
            }
            runs.sort_by(|a, b| a.t_in.total_cmp(&b.t_in).then(a.t_out.total_cmp(&b.t_out)));
            let mut acc = [0.0f64; 4];
            for run in &runs {
                over(&mut acc, run.rgba);
            }
            image.pixels[(y * first.width + x) as usize] = acc.map(|v| v as f32);
        }
    }
    Ok(image)
}
