//! The colour legend drawn into a picture, as ParaView shows one: the field's name, a colour bar over
//! the transfer function's range with labelled ticks (powers of ten on a log scale), and beside it the
//! opacity curve (the opacity of a slab one opacity unit thick), so a picture can be read without the
//! command that made it.

use crate::image::Image;
use crate::text;
use crate::optics::TransferFunction;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Legend {
    pub title: String,
    /// Labelled ticks from the bottom of the bar (the range's low end) to the top: the render-scale
    /// value (log10 of the field on a log scale) and its label in the field's units.
    pub ticks: Vec<(f64, String)>,
    /// The transfer function's span on the render scale.
    pub range: (f64, f64),
    pub log: bool,
}

/// A value as a short label: four significant digits, scientific where that is shorter.
pub fn label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Round numbers (1, 2 or 5 times a power of ten) strictly inside (lo, hi), about `n` of them.
fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if span <= 0.0 || span.is_nan() {
        return Vec::new();
    }
    let raw = span / n as f64;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * power).find(|s| *s >= raw).unwrap_or(10.0 * power);
    let first = (lo / step).floor() as i64 + 1;
    (first..).map(|k| k as f64 * step).take_while(|&t| t < hi - 1e-9 * span).filter(|&t| t > lo + 1e-9 * span).collect()
}

impl Legend {
    /// The legend of `title` over `range` (render scale; `log`: log10 of the field).
    pub fn new(title: &str, range: (f64, f64), log: bool) -> Legend {
        let (lo, hi) = range;
        let to_field = |v: f64| if log { 10f64.powf(v) } else { v };
        let inner: Vec<f64> = if log {
            // Powers of ten inside the range.
            ((lo.floor() as i64 + 1)..=(hi.ceil() as i64 - 1)).map(|k| k as f64).filter(|&k| k > lo && k < hi).collect()
        } else {
            nice_ticks(lo, hi, 4)
        };
        let mut ticks = vec![(lo, label(to_field(lo)))];
        // Inner ticks too close to an end would overprint its label.
        let gap = 0.08 * (hi - lo);
        ticks.extend(inner.into_iter().filter(|&t| t - lo > gap && hi - t > gap).map(|t| (t, label(to_field(t)))));
        if hi > lo {
            ticks.push((hi, label(to_field(hi))));
        }
        Legend { title: title.to_string(), ticks, range, log }
    }

    /// Draw into `image` (linear premultiplied RGBA) at its right edge, its text `size` pixels tall
    /// (None: `text::size_for` the image's height), dark or light to read on `background` (linear
    /// RGB). Images smaller than 160 x 120 get no legend: it would cover them.
    pub fn draw(&self, image: &mut Image, tf: &TransferFunction, opacity_unit: f64, background: [f32; 3], size: Option<f32>) -> bool {
        let (w, h) = (image.width, image.height);
        if w < 160 || h < 120 {
            return false;
        }
        let luminance = 0.2126 * background[0] + 0.7152 * background[1] + 0.0722 * background[2];
        let ink = if luminance > 0.2 { [0.02, 0.02, 0.02] } else { [0.9, 0.9, 0.9] };
        let faint = if luminance > 0.2 { [0.6, 0.6, 0.6] } else { [0.35, 0.35, 0.35] };
        let size = size.unwrap_or_else(|| text::size_for(h));
        // Bars and gaps in proportion to the text (12 pixels of bar at 11-pixel text).
        let unit = |k: f32| (k * size / 11.0).round().max(1.0) as u32;
        let (bar_w, curve_w, gap, margin) = (unit(12.0), unit(24.0), unit(4.0), unit(4.0));
        let line = text::line_height(size);
        // The labels may take up to a third of the image; wider ones shrink.
        let widest = self.ticks.iter().map(|t| text::width(&t.1, size)).fold(0.0, f32::max);
        let label_size = if widest > w as f32 / 3.0 { size * w as f32 / 3.0 / widest } else { size };
        let label_w = widest * label_size / size;
        let x_labels = w as f32 - margin as f32 - label_w;
        let x_bar = (x_labels as u32).saturating_sub(2 * gap + bar_w);
        let x_curve = x_bar.saturating_sub(gap + curve_w);
        let (y0, y1) = (h / 5, h - h / 5);
        let (lo, hi) = self.range;
        let value_at = |y: u32| lo + (hi - lo) * (y1 - 1 - y) as f64 / (y1 - 1 - y0).max(1) as f64;
        for y in y0..y1 {
            let v = value_at(y);
            let c = tf.color(v).map(|c| c as f32);
            for x in x_bar..x_bar + bar_w {
                put(image, x, y, c);
            }
            // The opacity curve: one dot per row at the opacity of a unit slab, in a frame of 0..1.
            let opacity = 1.0 - (-tf.extinction(v) * opacity_unit).exp();
            put(image, x_curve, y, faint);
            put(image, x_curve + curve_w - 1, y, faint);
            let x = x_curve + ((opacity.clamp(0.0, 1.0) * (curve_w - 1) as f64).round() as u32);
            put(image, x, y, ink);
            put(image, x.saturating_sub(1).max(x_curve), y, ink);
        }
        let label_line = text::line_height(label_size);
        for &(t, ref label) in &self.ticks {
            let y = y1 - 1 - ((t - lo) / (hi - lo).max(f64::MIN_POSITIVE) * (y1 - 1 - y0) as f64).round() as u32;
            // The tick: a notch into the bar's right edge (a mark beside the label would read as a minus).
            for x in x_bar + bar_w - bar_w / 3..x_bar + bar_w {
                put(image, x, y, ink);
            }
            // Right-aligned, so the figures line up.
            let x = w as f32 - margin as f32 - text::width(label, label_size);
            text::draw(image, (x, y as f32 - 0.5 * label_line), label, label_size, ink, background);
        }
        let title = if self.log { format!("{} (log)", self.title) } else { self.title.clone() };
        let (title, title_size) = text::fit(&title, size, (w - 2 * margin) as f32);
        let x_title = w as f32 - margin as f32 - text::width(&title, title_size);
        text::draw(image, (x_title, y0 as f32 - 0.5 * line - text::line_height(title_size)), &title, title_size, ink, background);
        text::draw(image, (x_curve as f32, (y1 + gap) as f32), "opacity", size, ink, background);
        true
    }
}

/// One opaque pixel, where it is inside the image.
fn put(image: &mut Image, x: u32, y: u32, c: [f32; 3]) {
    if x < image.width && y < image.height {
        let w = image.width;
        image.pixels[(y * w + x) as usize] = [c[0], c[1], c[2], 1.0];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_ticks_and_range_ends() {
        assert_eq!(label(350.0), "350");
        assert_eq!(label(0.014035), "0.01404");
        assert_eq!(label(23.269), "23.27");
        assert_eq!(label(2.5e7), "2.50e7");
        let l = Legend::new("p", (0.0, 350.0), false);
        let labels: Vec<&str> = l.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0", "100", "200", "300", "350"]);
        // A log scale labels the ends in the field's units and the powers of ten between them.
        let l = Legend::new("stress", (-1.5, 2.3), true);
        let labels: Vec<&str> = l.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0.03162", "0.1", "1", "10", "199.5"]);
    }

    #[test]
    fn the_legend_is_drawn_at_the_right_edge_and_not_into_tiny_images() {
        let tf = TransferFunction::new(&[(0.0, [0.0, 0.0, 1.0]), (1.0, [1.0, 0.0, 0.0])], &[(0.0, 0.0), (1.0, 0.8)], 1.0).unwrap();
        let legend = Legend::new("f", (0.0, 1.0), false);
        let mut small = Image::new(100, 100);
        assert!(!legend.draw(&mut small, &tf, 1.0, [1.0; 3], None));
        assert!(small.pixels.iter().all(|p| p[3] == 0.0));
        let mut image = Image::new(400, 300);
        assert!(legend.draw(&mut image, &tf, 1.0, [1.0; 3], None));
        let drawn: Vec<u32> = (0..image.pixels.len() as u32).filter(|&i| image.pixels[i as usize][3] > 0.0).map(|i| i % 400).collect();
        assert!(drawn.iter().all(|&x| x >= 300), "only the right edge is drawn on");
        // The bar runs from the low colour (blue, bottom) to the high one (red, top).
        let at = |x: u32, y: u32| image.pixels[(y * 400 + x) as usize];
        let bar: Vec<u32> = (0..400).filter(|&x| at(x, 61)[0] > 0.9 && at(x, 61)[2] < 0.1 && at(x, 238)[2] > 0.9 && at(x, 238)[0] < 0.1).collect();
        assert_eq!(bar.len(), 12, "a 12-pixel bar, red at the top and blue at the bottom");
    }
}
