//! Images: linear, premultiplied float RGBA in memory; PNG (8-bit sRGB over a background) for people,
//! EXR (linear float) for measuring; and the difference between two images.

use crate::optics::transfer_function::{linear_to_srgb, srgb_to_linear};
use crate::{Error, Result};
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row first; linear RGB premultiplied by alpha.
    pub pixels: Vec<[f32; 4]>,
}

/// The PNG tEXt keyword of the version that wrote a picture (the PNG specification's own keyword):
/// every PNG tetvr writes carries it, with no date, so one picture gives the same bytes each time.
pub const SOFTWARE_KEYWORD: &str = "Software";

/// `tetvr <version>`.
pub fn software() -> String {
    format!("tetvr {}", env!("CARGO_PKG_VERSION"))
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ImageDiff {
    /// Root mean square over all pixels and the four channels.
    pub rmse: f64,
    pub max_abs: f64,
    /// The pixel (x, y) where the largest difference is.
    pub max_at: (u32, u32),
    /// 20 log10(1 / rmse), peak value 1; infinite for identical images.
    pub psnr_db: f64,
}

impl Image {
    pub fn new(width: u32, height: u32) -> Image {
        Image { width, height, pixels: vec![[0.0; 4]; (width * height) as usize] }
    }

    /// Copy a `width`-wide block of pixels (row-major) into the image with its top-left at (x0, y0).
    pub fn put_tile(&mut self, x0: u32, y0: u32, width: u32, pixels: &[[f32; 4]]) {
        for (row, line) in pixels.chunks(width as usize).enumerate() {
            let at = ((y0 + row as u32) * self.width + x0) as usize;
            self.pixels[at..at + width as usize].copy_from_slice(line);
        }
    }

    /// Write by extension: `.png` (composited over `background`, linear RGB, then sRGB-encoded) or
    /// `.exr` (linear premultiplied RGBA, the values error is measured on).
    pub fn save(&self, path: &Path, background: [f32; 3]) -> Result<()> {
        self.save_encoded(path, background, true)
    }

    /// `save`, where `srgb` false writes a PNG's composited values as they are: pictures composited in
    /// display space (VTK's convention, `--compositing display`) are already display values.
    pub fn save_encoded(&self, path: &Path, background: [f32; 3], srgb: bool) -> Result<()> {
        self.save_with_text(path, background, srgb, &[(SOFTWARE_KEYWORD.to_string(), software())])
    }

    /// `save_encoded`, a PNG carrying `text` as tEXt chunks (keyword, text).
    pub fn save_with_text(&self, path: &Path, background: [f32; 3], srgb: bool, text: &[(String, String)]) -> Result<()> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        let fail = |e: image::ImageError| Error::Usage(format!("{}: cannot write image: {e}", path.display()));
        match ext.as_str() {
            "png" => std::fs::write(path, self.png_bytes(background, srgb, text)?).map_err(|e| Error::Usage(format!("{}: cannot write image: {e}", path.display()))),
            "exr" => {
                let flat: Vec<f32> = self.pixels.iter().flatten().copied().collect();
                let img = image::Rgba32FImage::from_raw(self.width, self.height, flat).expect("pixel count matches");
                img.save(path).map_err(fail)
            }
            other => Err(Error::Usage(format!("{}: unknown image type '.{other}': use .png or .exr", path.display()))),
        }
    }

    /// The PNG of `save_with_text`, as bytes: 8-bit RGB, with `text` as tEXt chunks before the pixels
    /// (iTXt, UTF-8, for text beyond Latin-1: a file name in another script).
    pub fn png_bytes(&self, background: [f32; 3], srgb: bool, text: &[(String, String)]) -> Result<Vec<u8>> {
        let fail = |e: png::EncodingError| Error::Usage(format!("cannot encode PNG: {e}"));
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        for (keyword, value) in text {
            if value.chars().all(|c| (c as u32) < 256) {
                encoder.add_text_chunk(keyword.clone(), value.clone()).map_err(fail)?;
            } else {
                encoder.add_itxt_chunk(keyword.clone(), value.clone()).map_err(fail)?;
            }
        }
        let mut writer = encoder.write_header().map_err(fail)?;
        writer.write_image_data(&self.to_rgb8(background, srgb).into_iter().flatten().collect::<Vec<u8>>()).map_err(fail)?;
        writer.finish().map_err(fail)?;
        Ok(bytes)
    }

    /// The tEXt chunks of the PNG at `path`: (keyword, text), in file order.
    pub fn png_text(path: &Path) -> Result<Vec<(String, String)>> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().map_err(|e| Error::Usage(format!("{}: not a readable PNG: {e}", path.display())))?;
        let info = reader.info();
        let latin1 = info.uncompressed_latin1_text.iter().map(|t| (t.keyword.clone(), t.text.clone()));
        let utf8 = info.utf8_text.iter().filter_map(|t| t.get_text().ok().map(|text| (t.keyword.clone(), text)));
        Ok(latin1.chain(utf8).collect())
    }

    /// The 8-bit pixels a PNG holds: composited over `background`, sRGB-encoded unless `srgb` is false
    /// (display-space pictures are display values already).
    pub fn to_rgb8(&self, background: [f32; 3], srgb: bool) -> Vec<[u8; 3]> {
        self.pixels
            .iter()
            .map(|p| {
                [0, 1, 2].map(|k| {
                    let v = p[k] + (1.0 - p[3]) * background[k];
                    let v = v.clamp(0.0, 1.0) as f64;
                    ((if srgb { linear_to_srgb(v) } else { v }) * 255.0).round() as u8
                })
            })
            .collect()
    }

    /// This image enlarged to `width` x `height` by repeating pixels (a preview shown at full size).
    pub fn enlarged(&self, width: u32, height: u32) -> Image {
        let mut out = Image::new(width, height);
        for y in 0..height {
            let sy = (y as u64 * self.height as u64 / height as u64) as u32;
            for x in 0..width {
                let sx = (x as u64 * self.width as u64 / width as u64) as u32;
                out.pixels[(y * width + x) as usize] = self.pixels[(sy * self.width + sx) as usize];
            }
        }
        out
    }

    /// Read a `.exr` (linear values as written) or a `.png` (sRGB decoded to linear, opaque).
    pub fn load(path: &Path) -> Result<Image> {
        let img = image::open(path).map_err(|e| Error::format(path, None, format!("cannot read image: {e}")))?;
        let is_exr = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("exr"));
        let rgba = img.to_rgba32f();
        let pixels = rgba
            .pixels()
            .map(|p| if is_exr { p.0 } else { [0, 1, 2, 3].map(|k| if k == 3 { p.0[3] } else { srgb_to_linear(p.0[k] as f64) as f32 }) })
            .collect();
        Ok(Image { width: rgba.width(), height: rgba.height(), pixels })
    }

    pub fn diff(&self, other: &Image) -> Result<ImageDiff> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(Error::Usage(format!(
                "images differ in size: {}x{} and {}x{}",
                self.width, self.height, other.width, other.height
            )));
        }
        let (mut sum, mut max, mut at) = (0.0f64, 0.0f64, 0usize);
        for (i, (a, b)) in self.pixels.iter().zip(&other.pixels).enumerate() {
            for k in 0..4 {
                let d = (a[k] as f64 - b[k] as f64).abs();
                sum += d * d;
                if d > max {
                    (max, at) = (d, i);
                }
            }
        }
        let max_at = ((at % self.width.max(1) as usize) as u32, (at / self.width.max(1) as usize) as u32);
        let rmse = (sum / (4.0 * self.pixels.len().max(1) as f64)).sqrt();
        Ok(ImageDiff { rmse, max_abs: max, max_at, psnr_db: if rmse > 0.0 { -20.0 * rmse.log10() } else { f64::INFINITY } })
    }

    /// Per-pixel max channel difference as an opaque heat map (black 0, white `scale` and above).
    pub fn heatmap(&self, other: &Image, scale: f64) -> Image {
        let mut out = Image::new(self.width, self.height);
        for ((o, a), b) in out.pixels.iter_mut().zip(&self.pixels).zip(&other.pixels) {
            let d = (0..4).map(|k| (a[k] - b[k]).abs() as f64).fold(0.0, f64::max);
            let x = (d / scale).clamp(0.0, 1.0);
            // black -> red -> yellow -> white
            let (r, g, bl) = ((3.0 * x).min(1.0), (3.0 * x - 1.0).clamp(0.0, 1.0), (3.0 * x - 2.0).clamp(0.0, 1.0));
            *o = [r as f32, g as f32, bl as f32, 1.0];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trips_exactly_and_png_to_8_bits() {
        let mut img = Image::new(3, 2);
        for (i, p) in img.pixels.iter_mut().enumerate() {
            *p = [i as f32 * 0.1, 0.5, 0.25, 0.75];
        }
        let dir = tempfile::tempdir().unwrap();
        img.save(&dir.path().join("a.exr"), [0.0; 3]).unwrap();
        assert_eq!(Image::load(&dir.path().join("a.exr")).unwrap(), img);
        let mut opaque = img.clone();
        opaque.pixels.iter_mut().for_each(|p| p[3] = 1.0);
        opaque.save(&dir.path().join("a.png"), [0.0; 3]).unwrap();
        let back = Image::load(&dir.path().join("a.png")).unwrap();
        let d = back.diff(&opaque).unwrap();
        assert!(d.max_abs < 0.01, "{d:?}");
        let same = img.diff(&img).unwrap();
        assert_eq!((same.rmse, same.psnr_db), (0.0, f64::INFINITY));
    }
}
