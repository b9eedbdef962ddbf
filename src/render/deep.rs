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
            image.pixels[(y * first.width + x) as usize] = flatten(&mut runs);
        }
    }
    Ok(image)
}

/// Which rank composites which pixels when the runs of many ranks meet (sort-last, direct send): the
/// image is cut into `tile`-pixel squares, dealt round-robin, so every rank owns tiles all over the
/// picture and the work stays even wherever the mesh is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TileOwners {
    pub width: u32,
    pub height: u32,
    pub tile: u32,
    pub ranks: u32,
}

/// Bytes of one run in a message: depth in and out (f64), premultiplied RGBA (4 x f64).
const RUN_BYTES: usize = 48;

impl TileOwners {
    pub fn new(width: u32, height: u32, tile: u32, ranks: u32) -> Result<TileOwners> {
        if width == 0 || height == 0 || tile == 0 || ranks == 0 {
            return Err(Error::Usage(format!("tiles of {tile} pixels over {width}x{height} for {ranks} ranks: every number must be positive")));
        }
        Ok(TileOwners { width, height, tile, ranks })
    }

    fn tiles_x(&self) -> u32 {
        self.width.div_ceil(self.tile)
    }

    fn tile_count(&self) -> u32 {
        self.tiles_x() * self.height.div_ceil(self.tile)
    }

    /// The tiles `rank` owns, as (x0, y0, width, height), in the order messages carry them.
    pub fn tiles_of(&self, rank: u32) -> impl Iterator<Item = (u32, u32, u32, u32)> + '_ {
        (rank..self.tile_count()).step_by(self.ranks as usize).map(move |t| {
            let (x0, y0) = ((t % self.tiles_x()) * self.tile, (t / self.tiles_x()) * self.tile);
            (x0, y0, self.tile.min(self.width - x0), self.tile.min(self.height - y0))
        })
    }

    /// The message for `owner`: for each of its tiles, each pixel (row-major): the run count (u32),
    /// then the runs, little-endian.
    pub fn encode_for(&self, deep: &DeepImage, owner: u32) -> Result<Vec<u8>> {
        if (deep.width, deep.height) != (self.width, self.height) {
            return Err(Error::Usage(format!("a {}x{} deep image for {}x{} tiles", deep.width, deep.height, self.width, self.height)));
        }
        let mut out = Vec::new();
        for (x0, y0, w, h) in self.tiles_of(owner) {
            for y in y0..y0 + h {
                for x in x0..x0 + w {
                    let runs = deep.pixel(x, y);
                    out.extend((runs.len() as u32).to_le_bytes());
                    for r in runs {
                        for v in [r.t_in, r.t_out, r.rgba[0], r.rgba[1], r.rgba[2], r.rgba[3]] {
                            out.extend(v.to_le_bytes());
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    /// `owner`'s tiles composited from the messages every rank sent it (`encode_for`): their pixels,
    /// tile after tile, each tile row-major. A message that does not hold the tiles is an error
    /// naming the rank that sent it.
    pub fn composite_owned(&self, owner: u32, messages: &[Vec<u8>]) -> Result<Vec<[f32; 4]>> {
        let mut at = vec![0usize; messages.len()];
        let mut pixels = Vec::new();
        let mut runs: Vec<Run> = Vec::new();
        for (_, _, w, h) in self.tiles_of(owner) {
            for _ in 0..w * h {
                runs.clear();
                for (rank, message) in messages.iter().enumerate() {
                    let short = || Error::Usage(format!("rank {rank}'s runs for rank {owner} end at byte {} of {}", at[rank], message.len()));
                    let count = message.get(at[rank]..at[rank] + 4).ok_or_else(short)?;
                    let count = u32::from_le_bytes(count.try_into().expect("4 bytes")) as usize;
                    let body = message.get(at[rank] + 4..at[rank] + 4 + count * RUN_BYTES).ok_or_else(short)?;
                    for run in body.chunks_exact(RUN_BYTES) {
                        let v = |k: usize| f64::from_le_bytes(run[8 * k..8 * k + 8].try_into().expect("8 bytes"));
                        runs.push(Run { t_in: v(0), t_out: v(1), rgba: [v(2), v(3), v(4), v(5)] });
                    }
                    at[rank] += 4 + count * RUN_BYTES;
                }
                pixels.push(flatten(&mut runs));
            }
        }
        if let Some(rank) = (0..messages.len()).find(|&r| at[r] != messages[r].len()) {
            return Err(Error::Usage(format!("rank {rank} sent rank {owner} {} bytes past its tiles' runs", messages[rank].len() - at[rank])));
        }
        Ok(pixels)
    }

    /// The picture from every owner's composited tiles (`composite_owned`, by rank).
    pub fn assemble(&self, owned: &[Vec<[f32; 4]>]) -> Result<Image> {
        if owned.len() != self.ranks as usize {
            return Err(Error::Usage(format!("tiles of {} ranks for {}", owned.len(), self.ranks)));
        }
        let mut image = Image::new(self.width, self.height);
        for (rank, pixels) in owned.iter().enumerate() {
            let expected: u32 = self.tiles_of(rank as u32).map(|(_, _, w, h)| w * h).sum();
            if pixels.len() != expected as usize {
                return Err(Error::Usage(format!("rank {rank} composited {} pixels of its {expected}", pixels.len())));
            }
            let mut from = 0;
            for (x0, y0, w, h) in self.tiles_of(rank as u32) {
                image.put_tile(x0, y0, w, &pixels[from..from + (w * h) as usize]);
                from += (w * h) as usize;
            }
        }
        Ok(image)
    }
}

/// One pixel from its runs: sorted by entry depth (then exit), composited front to back.
fn flatten(runs: &mut [Run]) -> [f32; 4] {
    runs.sort_by(|a, b| a.t_in.total_cmp(&b.t_in).then(a.t_out.total_cmp(&b.t_out)));
    let mut acc = [0.0f64; 4];
    for run in runs.iter() {
        over(&mut acc, run.rgba);
    }
    acc.map(|v| v as f32)
}
