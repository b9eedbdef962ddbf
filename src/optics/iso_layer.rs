//! Isosurfaces drawn inside the volume, the same way by every method: where the (linear) field crosses
//! an isovalue within a segment, the ray meets a surface shaded with a headlight (Blinn-Phong, normal =
//! the tet's field gradient), composited in depth order with the volume on either side of it.

use super::segment::{composite, Rgba};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoLayer {
    pub value: f64,
    /// Linear RGB.
    pub color: [f64; 3],
    pub opacity: f64,
}

/// Crossings one segment can hold: isovalues are few.
pub const MAX_ISO_LAYERS: usize = 16;

/// The isosurfaces a renderer may draw on `field`: a point field, and at most `MAX_ISO_LAYERS`.
pub fn check_isosurfaces(isos: &[IsoLayer], field: &crate::Field) -> crate::Result<()> {
    if !isos.is_empty() && field.association == crate::Association::Cell {
        return Err(crate::Error::Usage(format!("field '{}' is a cell field: isosurfaces need a point field", field.name)));
    }
    if isos.len() > MAX_ISO_LAYERS {
        return Err(crate::Error::Usage(format!("{} isosurfaces: at most {MAX_ISO_LAYERS} can be drawn at once", isos.len())));
    }
    Ok(())
}

/// Composite the segment from s_in to s_out into `acc` with the isosurfaces it crosses: the volume
/// between crossings is `piece(s_a, s_b, u_a, u_b)` for its stretch u_a..u_b of the segment (0 at
/// the front, 1 at the back); `layer(iso, u)` is the layer where the segment crosses it at u (asked
/// only at a crossing: `shade` by the headlight, or lit by the scene's light). True once `acc` is
/// opaque enough to stop.
pub fn composite_segment(acc: &mut Rgba, isos: &[IsoLayer], s_in: f64, s_out: f64, piece: impl Fn(f64, f64, f64, f64) -> Rgba, layer: impl Fn(&IsoLayer, f64) -> Rgba, max_alpha: f64) -> bool {
    let mut cuts = [(0.0f64, 0usize); MAX_ISO_LAYERS];
    let mut n = 0;
    for (i, iso) in isos.iter().enumerate().take(MAX_ISO_LAYERS) {
        // The marching-tets rule: inside is f >= value; a crossing changes sides.
        if (s_in >= iso.value) != (s_out >= iso.value) {
            cuts[n] = ((iso.value - s_in) / (s_out - s_in), i);
            n += 1;
        }
    }
    cuts[..n].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let (mut s_prev, mut u_prev) = (s_in, 0.0);
    for &(u, i) in &cuts[..n] {
        let iso = isos[i];
        composite(acc, piece(s_prev, iso.value, u_prev, u));
        composite(acc, layer(&iso, u));
        if acc[3] >= max_alpha {
            return true;
        }
        (s_prev, u_prev) = (iso.value, u);
    }
    composite(acc, piece(s_prev, s_out, u_prev, 1.0));
    acc[3] >= max_alpha
}

/// Headlight Blinn-Phong: the light looks along the ray.
pub fn shade(iso: &IsoLayer, cos: f64) -> Rgba {
    let light = 0.25 + 0.65 * cos;
    let specular = 0.3 * cos.powi(32);
    let a = iso.opacity;
    [(iso.color[0] * light + specular) * a, (iso.color[1] * light + specular) * a, (iso.color[2] * light + specular) * a, a]
}
