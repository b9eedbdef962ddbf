//! Transfer functions: scalar value to colour and extinction, both piecewise linear.
//!
//! Units. Opacity control points are given, as in ParaView and VTK, as the opacity `a` (0..1) that a
//! slab of thickness `unit_distance` (world units; VTK's ScalarOpacityUnitDistance) would have. They are
//! stored as the extinction coefficient `tau = -ln(1 - a) / unit_distance` (per world unit) and `tau` is
//! interpolated *linearly in the scalar* between control points, so integrals over a tet (where the
//! scalar is linear along a ray) can be split exactly at control points. Colours are given in sRGB, as
//! colour maps are published, and decoded to linear RGB: all integration and image error is linear.

use crate::{Error, Result};
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// (scalar, linear RGB), sorted by scalar.
    color: Vec<(f64, [f64; 3])>,
    /// (scalar, extinction per world unit), sorted by scalar.
    extinction: Vec<(f64, f64)>,
    /// All control-point scalars of both curves, sorted and unique: where the integrands have kinks.
    breaks: Vec<f64>,
}

/// The largest opacity a control point may ask for: a = 1 would be infinite extinction.
const MAX_OPACITY: f64 = 0.999_999;

pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn linear_to_srgb(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The presets' colours, sRGB, at evenly spaced positions over the scalar range.
#[allow(clippy::approx_constant)] // 0.318 is a colour, not 1/pi
const VIRIDIS: [[f64; 3]; 9] = [
    [0.267, 0.005, 0.329],
    [0.283, 0.141, 0.458],
    [0.254, 0.265, 0.530],
    [0.207, 0.372, 0.553],
    [0.164, 0.471, 0.558],
    [0.128, 0.567, 0.551],
    [0.135, 0.659, 0.518],
    [0.478, 0.821, 0.3180],
    [0.993, 0.906, 0.144],
];
/// Moreland's diverging cool-warm map.
const COOL_WARM: [[f64; 3]; 5] =
    [[0.230, 0.299, 0.754], [0.552, 0.690, 0.996], [0.866, 0.866, 0.866], [0.958, 0.603, 0.482], [0.706, 0.016, 0.150]];
const GRAYSCALE: [[f64; 3]; 2] = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];

pub const PRESETS: [&str; 3] = ["viridis", "cool-warm", "grayscale"];

impl TransferFunction {
    /// Build from sRGB colour points and opacity points (opacity per `unit_distance`).
    pub fn new(color_srgb: &[(f64, [f64; 3])], opacity: &[(f64, f64)], unit_distance: f64) -> Result<TransferFunction> {
        if color_srgb.is_empty() || opacity.is_empty() {
            return Err(Error::Usage("a transfer function needs at least one colour and one opacity point".into()));
        }
        if !(unit_distance > 0.0 && unit_distance.is_finite()) {
            return Err(Error::Usage(format!("opacity unit distance {unit_distance} must be a positive length")));
        }
        let bad = |what: &str, s: f64| Error::Usage(format!("{what} control point at {s} is not finite or out of [0, 1]"));
        let mut color: Vec<(f64, [f64; 3])> = Vec::with_capacity(color_srgb.len());
        for &(s, rgb) in color_srgb {
            if !s.is_finite() || rgb.iter().any(|c| !(0.0..=1.0).contains(c)) {
                return Err(bad("colour", s));
            }
            color.push((s, rgb.map(srgb_to_linear)));
        }
        let mut extinction = Vec::with_capacity(opacity.len());
        for &(s, a) in opacity {
            if !s.is_finite() || !(0.0..=1.0).contains(&a) {
                return Err(bad("opacity", s));
            }
            extinction.push((s, -(1.0 - a.min(MAX_OPACITY)).ln() / unit_distance));
        }
        color.sort_by(|a, b| a.0.total_cmp(&b.0));
        extinction.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut breaks: Vec<f64> = color.iter().map(|c| c.0).chain(extinction.iter().map(|e| e.0)).collect();
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        Ok(TransferFunction { color, extinction, breaks })
    }

    /// A preset colour map over `range`, opacity rising linearly from 0 at the low end to `max_opacity`
    /// at the high end (ParaView's default ramp).
    pub fn preset(name: &str, range: (f64, f64), max_opacity: f64, unit_distance: f64) -> Result<TransferFunction> {
        let colors: &[[f64; 3]] = match name {
            "viridis" => &VIRIDIS,
            "cool-warm" | "coolwarm" => &COOL_WARM,
            "grayscale" | "greyscale" => &GRAYSCALE,
            other => {
                return Err(Error::Usage(format!(
                    "unknown transfer function preset '{other}'; presets are {}, or give a ParaView colormap .json",
                    PRESETS.join(", ")
                )))
            }
        };
        let (lo, hi) = range;
        let at = |k: usize, n: usize| lo + (hi - lo) * k as f64 / (n - 1).max(1) as f64;
        let color: Vec<(f64, [f64; 3])> = colors.iter().enumerate().map(|(k, &c)| (at(k, colors.len()), c)).collect();
        TransferFunction::new(&color, &[(lo, 0.0), (hi, max_opacity)], unit_distance)
    }

    /// A ParaView colormap JSON (a list of presets or one preset object): `RGBPoints` (x, r, g, b, ...)
    /// and, where present, `Points` (x, opacity, midpoint, sharpness, ...; midpoint and sharpness are
    /// ignored: opacity is linear between points). Positions are rescaled from the file's own range to
    /// `range`, as ParaView does when it applies a preset. Without `Points`, opacity ramps 0..`max_opacity`.
    pub fn from_paraview_json(path: &Path, range: (f64, f64), max_opacity: f64, unit_distance: f64) -> Result<TransferFunction> {
        let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        TransferFunction::from_paraview_json_bytes(path, &data, range, max_opacity, unit_distance)
    }

    /// The same from the file's bytes (the path names it in errors).
    pub fn from_paraview_json_bytes(path: &Path, data: &[u8], range: (f64, f64), max_opacity: f64, unit_distance: f64) -> Result<TransferFunction> {
        let fail = |m: &str| Error::format(path, None, m.to_string());
        let json: serde_json::Value = serde_json::from_slice(data).map_err(|e| fail(&format!("not JSON: {e}")))?;
        let preset = match &json {
            serde_json::Value::Array(list) => list.iter().find(|p| p.get("RGBPoints").is_some()),
            obj => Some(obj).filter(|p| p.get("RGBPoints").is_some()),
        }
        .ok_or_else(|| fail("no colormap with RGBPoints"))?;
        let numbers = |key: &str, stride: usize| -> Result<Option<Vec<f64>>> {
            let Some(v) = preset.get(key) else { return Ok(None) };
            let list = v.as_array().ok_or_else(|| fail(&format!("{key} is not a list")))?;
            let n: Vec<f64> = list.iter().map(|x| x.as_f64().ok_or_else(|| fail(&format!("{key} holds a non-number")))).collect::<Result<_>>()?;
            if n.is_empty() || !n.len().is_multiple_of(stride) {
                return Err(fail(&format!("{key} must hold groups of {stride} numbers")));
            }
            Ok(Some(n))
        };
        let rgb = numbers("RGBPoints", 4)?.expect("checked above");
        let (lo, hi) = rgb.chunks(4).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), c| (l.min(c[0]), h.max(c[0])));
        let rescale = |x: f64| if hi > lo { range.0 + (x - lo) / (hi - lo) * (range.1 - range.0) } else { range.0 };
        let color: Vec<(f64, [f64; 3])> = rgb.chunks(4).map(|c| (rescale(c[0]), [c[1], c[2], c[3]])).collect();
        let opacity: Vec<(f64, f64)> = match numbers("Points", 4)? {
            Some(p) => p.chunks(4).map(|c| (rescale(c[0]), c[1])).collect(),
            None => vec![(range.0, 0.0), (range.1, max_opacity)],
        };
        TransferFunction::new(&color, &opacity, unit_distance).map_err(|e| fail(&e.to_string()))
    }

    /// Extinction per world unit at scalar `s` (clamped to the end values outside the control points).
    pub fn extinction(&self, s: f64) -> f64 {
        lerp_points(&self.extinction, s, |&v| v, |a, b, t| a + (b - a) * t)
    }

    /// Linear RGB at scalar `s`.
    /// The same transfer function with its colours in display space: the control colours as given
    /// (sRGB values), not decoded to linear light. VTK and ParaView interpolate and blend colour maps
    /// this way; `--compositing display` renders in this space.
    pub fn in_display_space(mut self) -> TransferFunction {
        for c in &mut self.color {
            c.1 = c.1.map(linear_to_srgb);
        }
        self
    }

    /// The same opacities under VTK's model (`--opacity-model vtk`): extinction = opacity / unit, what
    /// VTK's unstructured-grid mappers and ParaView integrate, instead of -ln(1 - opacity) / unit (a slab
    /// one unit thick has the opacity given). `unit_distance` is the one this function was built with.
    pub fn in_vtk_opacity_model(mut self, unit_distance: f64) -> TransferFunction {
        for e in &mut self.extinction {
            let opacity = -(-e.1 * unit_distance).exp_m1();
            e.1 = opacity / unit_distance;
        }
        self
    }

    pub fn color(&self, s: f64) -> [f64; 3] {
        lerp_points(&self.color, s, |&v| v, |a, b, t| [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t))
    }

    /// Scalars where either curve has a control point, sorted.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// The largest extinction anywhere (for choosing step sizes and table ranges).
    pub fn max_extinction(&self) -> f64 {
        self.extinction.iter().map(|e| e.1).fold(0.0, f64::max)
    }
}

fn lerp_points<V: Copy>(points: &[(f64, V)], s: f64, get: impl Fn(&V) -> V, mix: impl Fn(V, V, f64) -> V) -> V {
    let i = points.partition_point(|p| p.0 <= s);
    if i == 0 {
        return get(&points[0].1);
    }
    if i == points.len() {
        return get(&points[points.len() - 1].1);
    }
    let (a, b) = (points[i - 1], points[i]);
    let t = if b.0 > a.0 { (s - a.0) / (b.0 - a.0) } else { 1.0 };
    mix(a.1, b.1, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opacity_is_stored_as_extinction_per_unit_distance() {
        let tf = TransferFunction::new(&[(0.0, [1.0, 1.0, 1.0])], &[(0.0, 0.5), (1.0, 0.5)], 2.0).unwrap();
        // A slab of thickness unit_distance has the control opacity: 1 - exp(-tau * 2) = 0.5.
        assert!((1.0 - (-tf.extinction(0.3) * 2.0).exp() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn curves_interpolate_linearly_and_clamp_outside() {
        let tf = TransferFunction::new(&[(0.0, [0.0, 0.0, 0.0]), (2.0, [1.0, 1.0, 1.0])], &[(0.0, 0.0), (1.0, 0.5)], 1.0).unwrap();
        let tau1 = -(0.5f64).ln();
        assert!((tf.extinction(0.5) - tau1 / 2.0).abs() < 1e-12);
        assert_eq!(tf.extinction(7.0), tau1);
        assert_eq!(tf.color(-3.0), [0.0; 3]);
        assert_eq!(tf.color(2.0), [1.0; 3]);
        // Halfway between sRGB black and white in *linear* RGB.
        assert!((tf.color(1.0)[0] - 0.5).abs() < 1e-12);
        assert_eq!(tf.breaks(), &[0.0, 1.0, 2.0]);
    }

    #[test]
    fn presets_and_bad_requests() {
        for p in PRESETS {
            let tf = TransferFunction::preset(p, (-1.0, 3.0), 0.8, 0.1).unwrap();
            assert_eq!(tf.extinction(-1.0), 0.0);
            assert!((1.0 - (-tf.extinction(3.0) * 0.1).exp() - 0.8).abs() < 1e-12);
        }
        let e = TransferFunction::preset("jet", (0.0, 1.0), 1.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("viridis") && e.contains(".json"), "{e}");
        assert!(TransferFunction::new(&[(0.0, [2.0, 0.0, 0.0])], &[(0.0, 0.1)], 1.0).is_err());
        assert!(TransferFunction::new(&[(0.0, [1.0, 0.0, 0.0])], &[(0.0, 0.1)], 0.0).is_err());
    }

    #[test]
    fn paraview_json_is_rescaled_to_the_field_range() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.json");
        std::fs::write(&path, r#"[{"Name":"t","RGBPoints":[-1,0,0,0, 1,1,1,1],"Points":[-1,0,0.5,0, 1,0.5,0.5,0]}]"#).unwrap();
        let tf = TransferFunction::from_paraview_json(&path, (10.0, 20.0), 1.0, 1.0).unwrap();
        assert_eq!(tf.breaks(), &[10.0, 20.0]);
        assert!((tf.extinction(20.0) + (0.5f64).ln()).abs() < 1e-12);
        std::fs::write(&path, r#"{"RGBPoints":[0,1,1]}"#).unwrap();
        let e = TransferFunction::from_paraview_json(&path, (0.0, 1.0), 1.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("map.json") && e.contains("groups of 4"), "{e}");
    }
}
