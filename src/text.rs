//! Text in pictures (the legend, the compare sheet): anti-aliased glyphs of an embedded font,
//! rasterized by `ab_glyph` and blended by their coverage in display (sRGB) space, as a screen
//! blends text, so dark text on a light background and light text on a dark one read equally heavy.
//! The face is Hack (MIT and the Bitstream Vera licence; the window's monospace face, from
//! `epaint_default_fonts`): figures of one width keep a legend's tick labels aligned.

use crate::image::Image;
use crate::optics::transfer_function::{linear_to_srgb, srgb_to_linear};
use ab_glyph::{point, Font, FontRef, GlyphId, PxScale, ScaleFont};
use std::sync::OnceLock;

/// The smallest size text is drawn at (pixels from the font's ascent to its descent): smaller
/// glyphs no longer read.
pub const MIN_SIZE: f32 = 9.0;

fn face() -> &'static FontRef<'static> {
    static FACE: OnceLock<FontRef<'static>> = OnceLock::new();
    FACE.get_or_init(|| FontRef::try_from_slice(epaint_default_fonts::HACK_REGULAR).expect("the embedded font parses"))
}

/// Refuse a text size no picture can use, by name.
pub fn check_size(size: f32) -> crate::Result<()> {
    if !(6.0..=200.0).contains(&size) {
        return Err(crate::Error::Usage(format!("font size {size}: give 6 to 200 pixels")));
    }
    Ok(())
}

/// The size text takes in an image `height` pixels tall unless told (`--font-size`): a fortieth of
/// the height, 11 to 32 pixels.
pub fn size_for(height: u32) -> f32 {
    (height as f32 / 40.0).clamp(11.0, 32.0)
}

/// Pixels from a line's top to the next line's top at `size`.
pub fn line_height(size: f32) -> f32 {
    let font = face().as_scaled(PxScale::from(size));
    font.ascent() - font.descent() + font.line_gap()
}

/// The glyphs of `text` at `size` and their pen positions from the line's start.
fn layout(text: &str, size: f32) -> (Vec<(GlyphId, f32)>, f32) {
    let font = face().as_scaled(PxScale::from(size));
    let mut pen = 0.0;
    let mut last: Option<GlyphId> = None;
    let glyphs = text
        .chars()
        .map(|c| {
            let id = font.glyph_id(c);
            if let Some(prev) = last {
                pen += font.kern(prev, id);
            }
            let at = pen;
            pen += font.h_advance(id);
            last = Some(id);
            (id, at)
        })
        .collect();
    (glyphs, pen)
}

/// The advance width of `text` at `size`, in pixels.
pub fn width(text: &str, size: f32) -> f32 {
    layout(text, size).1
}

/// `text` at `size` as it fits in `max_width` pixels: shrunk (down to `MIN_SIZE`), then cut with an
/// ellipsis. Returns the text and its size.
pub fn fit(text: &str, size: f32, max_width: f32) -> (String, f32) {
    let w = width(text, size);
    if w <= max_width {
        return (text.to_string(), size);
    }
    // Widths scale with the size; a thousandth less keeps rounding from putting it a hair over.
    let shrunk = (0.999 * size * max_width / w).max(MIN_SIZE.min(size));
    if width(text, shrunk) <= max_width {
        return (text.to_string(), shrunk);
    }
    let chars: Vec<char> = text.chars().collect();
    let cut = (0..chars.len()).rev().map(|n| chars[..n].iter().collect::<String>() + "…").find(|t| width(t, shrunk) <= max_width);
    (cut.unwrap_or_default(), shrunk)
}

/// Draw `text` at `size` with its line's top-left corner at (x, y), in `colour` (linear RGB), over
/// the image's pixels (linear premultiplied RGBA) as they show over `background`: a covered pixel
/// becomes opaque.
pub fn draw(image: &mut Image, (x, y): (f32, f32), text: &str, size: f32, colour: [f32; 3], background: [f32; 3]) {
    let scale = PxScale::from(size);
    let baseline = y + face().as_scaled(scale).ascent();
    let ink = colour.map(|c| linear_to_srgb(c as f64));
    let (glyphs, _) = layout(text, size);
    for (id, at) in glyphs {
        let glyph = id.with_scale_and_position(scale, point(x + at, baseline));
        let Some(outline) = face().outline_glyph(glyph) else { continue };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let (px, py) = (bounds.min.x as i64 + gx as i64, bounds.min.y as i64 + gy as i64);
            if coverage <= 0.0 || px < 0 || py < 0 || px >= image.width as i64 || py >= image.height as i64 {
                return;
            }
            let pixel = &mut image.pixels[(py as u32 * image.width + px as u32) as usize];
            let c = coverage.min(1.0) as f64;
            for k in 0..3 {
                let under = linear_to_srgb((pixel[k] + (1.0 - pixel[3]) * background[k]) as f64);
                pixel[k] = srgb_to_linear(under + (ink[k] - under) * c) as f32;
            }
            pixel[3] = 1.0;
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn width_grows_with_the_text_and_scales_with_the_size() {
        assert!(width("1000", 12.0) > width("10", 12.0));
        // Hack's figures share one advance.
        assert!((width("1111", 12.0) - width("8888", 12.0)).abs() < 1e-3);
        assert!((width("pressure", 24.0) - 2.0 * width("pressure", 12.0)).abs() < 0.5);
        assert_eq!(width("", 12.0), 0.0);
    }

    #[test]
    fn text_is_anti_aliased_and_stays_in_its_box() {
        let mut image = Image::new(120, 40);
        image.pixels.iter_mut().for_each(|p| *p = [1.0, 1.0, 1.0, 1.0]);
        let (x, y, size) = (10.0, 8.0, 16.0);
        draw(&mut image, (x, y), "Stress 350", size, [0.0, 0.0, 0.0], [1.0; 3]);
        let (w, h) = (width("Stress 350", size), line_height(size));
        let mut full = 0;
        let mut partial = 0;
        for (i, p) in image.pixels.iter().enumerate() {
            let (px, py) = ((i % 120) as f32, (i / 120) as f32);
            if p[0] < 1.0 {
                assert!(px >= x - 1.0 && px <= x + w + 1.0 && py >= y - 1.0 && py <= y + h + 1.0, "ink at ({px}, {py}) outside the text's box");
                if p[0] < 0.01 {
                    full += 1;
                } else {
                    partial += 1;
                }
            }
        }
        // Stems fully inked, edges in between.
        assert!(full > 20 && partial > 100, "{full} fully and {partial} partly covered pixels");
    }

    #[test]
    fn text_too_wide_shrinks_then_ends_in_an_ellipsis() {
        let name = "Equivalent (von-Mises) Stress (psi)";
        assert_eq!(fit(name, 12.0, 1000.0), (name.to_string(), 12.0));
        let (shrunk, size) = fit(name, 12.0, 0.9 * width(name, 12.0));
        assert_eq!(shrunk, name);
        assert!(size < 12.0 && width(name, size) <= 0.9 * width(name, 12.0));
        let (cut, size) = fit(name, 12.0, 80.0);
        assert!(cut.ends_with('…') && cut.len() < name.len() && size == MIN_SIZE && width(&cut, size) <= 80.0, "{cut} at {size}");
    }
}
