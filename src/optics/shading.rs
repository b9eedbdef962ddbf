//! Gradient shading of the volume (`--shade`), the same way by every method and backend.
//!
//! A linear field's gradient g is constant inside a tet, so one Blinn–Phong factor holds for the
//! whole of a segment, and shading the segment's pre-integrated colour C (premultiplied) and
//! opacity A is exact for the model inside it:
//!
//!   C' = C (1 - w + w (ka + kd |n.l|)) + w ks |n.h|^p A,      A' = A,
//!
//! n the unit gradient, two-sided (|n.l|: a field's gradient may point either way through a surface
//! of the volume, and turning it toward the viewer would flip the light where the gradient is
//! across the view, by rounding), l toward the light, h the half vector of l and the view, ka, kd,
//! ks, p ambient, diffuse, specular and shininess (VTK's vtkVolumeProperty defaults: 0.1, 0.7, 0.2,
//! 10). The weight w = min(1, |g| / g_full) fades shading out where the field is flat, so noise in
//! a nearly constant region is not lit as if it were a surface (the idea of ParaView's gradient
//! opacity, applied to the light instead of the opacity): g_full is the gradient of a field that
//! crosses the colour range over the mesh's diagonal, so a field varying across the part at the
//! scale of its colours is fully shaded and a plateau is not shaded at all.
//!
//! `shaders/common/shading.wgsl` is the twin.

use crate::camera::Camera;
use crate::{Error, Result};
use glam::DVec3;

/// What `--shade` lights the volume with: ParaView's names, VTK's volume defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Lighting {
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    /// The specular exponent (ParaView's Specular Power).
    pub shininess: f64,
    /// The light's direction relative to the camera: degrees to the right of the view direction and
    /// above it (0, 0: a headlight, shining along the view).
    pub light: (f64, f64),
    /// Volumetric shadows (`--shadows`): the light's transmittance through the volume at every
    /// vertex (`raycast::vertex_light`), linear in each tet.
    pub shadows: bool,
    /// The light's angular diameter in degrees for soft shadows (`--light-size`; 0: a point-like light).
    pub light_size: f64,
    /// Ambient occlusion within this distance in mesh units (`--ambient-occlusion`,
    /// `raycast::occlusion`): the ambient light's visibility at every vertex. 0: none.
    pub ambient_occlusion: f64,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting { ambient: 0.1, diffuse: 0.7, specular: 0.2, shininess: 10.0, light: (0.0, 0.0), shadows: false, light_size: 0.0, ambient_occlusion: 0.0 }
    }
}

impl Lighting {
    /// Whether the light varies from vertex to vertex (shadows or ambient occlusion): a vertex light
    /// pass, and a table with the light's weights.
    pub fn per_vertex(&self) -> bool {
        self.shadows || self.ambient_occlusion > 0.0
    }

    /// Refuse coefficients no light has, by name.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [("ambient", self.ambient), ("diffuse", self.diffuse), ("specular", self.specular)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::Usage(format!("--{name} {v}: give a coefficient in 0..1")));
            }
        }
        if !(0.0..=1000.0).contains(&self.shininess) {
            return Err(Error::Usage(format!("--shininess {}: give an exponent in 0..1000", self.shininess)));
        }
        if !(0.0..=90.0).contains(&self.light_size) {
            return Err(Error::Usage(format!("--light-size {}: give the light's diameter in degrees, 0..90", self.light_size)));
        }
        if !(self.ambient_occlusion >= 0.0 && self.ambient_occlusion.is_finite()) {
            return Err(Error::Usage(format!("--ambient-occlusion {}: give the radius the ambient light is occluded within, in mesh units (> 0)", self.ambient_occlusion)));
        }
        let (az, el) = self.light;
        if !(az.is_finite() && (-90.0..=90.0).contains(&el)) {
            return Err(Error::Usage(format!("--light {az},{el}: give AZIMUTH,ELEVATION in degrees, elevation in -90..90")));
        }
        Ok(())
    }

    /// The light for one view: its direction in the mesh's frame, from the camera's axes.
    pub fn for_camera(&self, camera: &Camera, full_gradient: f64) -> Shading {
        let (forward, right, up) = camera.basis();
        let (az, el) = (self.light.0.to_radians(), self.light.1.to_radians());
        let light = (-forward * az.cos() + right * az.sin()) * el.cos() + up * el.sin();
        Shading { light: light.normalize(), ambient: self.ambient, diffuse: self.diffuse, specular: self.specular, shininess: self.shininess, full_gradient }
    }
}

/// The gradient magnitude at which a tet is fully shaded: a field crossing the colour range
/// `range` over the mesh's `diagonal` (the least positive value where either is empty).
pub fn full_gradient(range: (f64, f64), diagonal: f64) -> f64 {
    let g = (range.1 - range.0).abs() / diagonal;
    if g > 0.0 && g.is_finite() {
        g
    } else {
        f64::MIN_POSITIVE
    }
}

/// The light of one view, in the mesh's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shading {
    /// Toward the light, unit length.
    pub light: DVec3,
    pub ambient: f64,
    pub diffuse: f64,
    pub specular: f64,
    pub shininess: f64,
    /// `full_gradient`.
    pub full_gradient: f64,
}

/// One ray's light, in the frame its gradients are given in: toward the light, and the half vector
/// of the light and the view (toward the eye).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayLight {
    pub light: DVec3,
    pub half: DVec3,
}

/// A tet's light in parts: its colour times `ambient` (seen by the ambient light) plus `direct` (seen
/// by the light), plus `highlight` times its opacity (seen by the light). Unshadowed, they make
/// `ShadeFactor { scale: ambient + direct, add: highlight }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightTerms {
    pub ambient: f64,
    pub direct: f64,
    pub highlight: f64,
}

impl LightTerms {
    /// An isosurface of linear colour `color` and opacity `opacity` lit by these terms, with the
    /// light's transmittance `light` and the ambient light's visibility `ambient` where the ray
    /// crosses it (premultiplied).
    #[inline]
    pub fn layer(self, color: [f64; 3], opacity: f64, light: f64, ambient: f64) -> [f64; 4] {
        let (k, add) = (self.ambient * ambient + self.direct * light, self.highlight * light);
        [(color[0] * k + add) * opacity, (color[1] * k + add) * opacity, (color[2] * k + add) * opacity, opacity]
    }

    /// In full light.
    #[inline(always)]
    pub fn full(self) -> ShadeFactor {
        ShadeFactor { scale: self.ambient + self.direct, add: self.highlight }
    }

    /// A segment (`seg`, its far end's part `far`: `Integrator::segment_lit`) whose light's
    /// transmittance runs linearly from `light.0` at the front to `light.1` at the back, and the
    /// ambient light's visibility from `ambient.0` to `ambient.1`: with L(u) = L0 + (L1 - L0) u
    /// the emission is L0 C + (L1 - L0) C_u, exactly.
    #[inline(always)]
    pub fn apply_varying(self, seg: [f64; 4], far: [f64; 4], light: (f64, f64), ambient: (f64, f64)) -> [f64; 4] {
        let (l0, dl, q0, dq) = (light.0, light.1 - light.0, ambient.0, ambient.1 - ambient.0);
        let add = self.highlight * (l0 * seg[3] + dl * far[3]);
        let rgb = |k: usize| self.ambient * (q0 * seg[k] + dq * far[k]) + self.direct * (l0 * seg[k] + dl * far[k]) + add;
        [rgb(0), rgb(1), rgb(2), seg[3]]
    }
}

/// How a segment's shading changes it: premultiplied colour times `scale`, plus `add` times its
/// opacity (the specular highlight, white).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadeFactor {
    pub scale: f64,
    pub add: f64,
}

impl ShadeFactor {
    /// Unlit: the segment as it is.
    pub const NONE: ShadeFactor = ShadeFactor { scale: 1.0, add: 0.0 };

    /// The shaded segment.
    #[inline(always)]
    pub fn apply(self, rgba: [f64; 4]) -> [f64; 4] {
        let add = self.add * rgba[3];
        [rgba[0] * self.scale + add, rgba[1] * self.scale + add, rgba[2] * self.scale + add, rgba[3]]
    }

    /// `apply` in f32, for the per-fragment loops.
    #[inline(always)]
    pub fn apply_f32(self, rgba: [f32; 4]) -> [f32; 4] {
        let (scale, add) = (self.scale as f32, self.add as f32 * rgba[3]);
        [rgba[0] * scale + add, rgba[1] * scale + add, rgba[2] * scale + add, rgba[3]]
    }
}

impl Shading {
    /// The light of a ray with unit direction `direction`, both it and the light given in the
    /// frame the ray's gradients will be (`light`: this shading's light in that frame).
    pub fn for_ray(light: DVec3, direction: DVec3) -> RayLight {
        let view = -direction;
        let h = light + view;
        let half = if h.length_squared() > 0.0 { h.normalize() } else { view };
        RayLight { light, half }
    }

    /// The factor of a tet whose field gradient is `g` (in the ray's frame).
    #[inline]
    pub fn factor(&self, ray: &RayLight, g: DVec3) -> ShadeFactor {
        self.terms(ray, g).full()
    }

    /// The parts of a tet's light (field gradient `g`, in the ray's frame): what the ambient light
    /// lights, what the light itself lights, and its highlight. A flat field's part of the light
    /// (1 - w) is lit as a whole by the light less its ambient share, so a shadow darkens a plateau
    /// to the ambient level as it darkens a surface facing away.
    #[inline]
    pub fn terms(&self, ray: &RayLight, g: DVec3) -> LightTerms {
        self.terms_faded(ray, g, true)
    }

    /// The light of an isosurface in a tet with field gradient `g`: a surface has its normal
    /// however flat the field is, so it is lit in full (no fading; no gradient at all takes the
    /// light less its ambient share, as a flat field does).
    #[inline]
    pub fn surface_terms(&self, ray: &RayLight, g: DVec3) -> LightTerms {
        self.terms_faded(ray, g, false)
    }

    #[inline(always)]
    fn terms_faded(&self, ray: &RayLight, g: DVec3, fade: bool) -> LightTerms {
        let magnitude = g.length();
        if !(magnitude > 0.0 && magnitude.is_finite()) {
            return LightTerms { ambient: self.ambient, direct: 1.0 - self.ambient, highlight: 0.0 };
        }
        let w = if fade { (magnitude / self.full_gradient).min(1.0) } else { 1.0 };
        let n = g / magnitude;
        let diffuse = n.dot(ray.light).abs();
        let highlight = n.dot(ray.half).abs();
        let specular = if diffuse > 0.0 && highlight > 0.0 { highlight.powf(self.shininess) } else { 0.0 };
        LightTerms { ambient: self.ambient, direct: (1.0 - w) * (1.0 - self.ambient) + w * self.diffuse * diffuse, highlight: w * self.specular * specular }
    }

    /// `factor` of a tet with corners `p` and point values `s` (f64, any frame the ray's light is in).
    #[inline]
    pub fn factor_of_tet(&self, ray: &RayLight, p: [DVec3; 4], s: [f64; 4]) -> ShadeFactor {
        self.factor(ray, gradient(p, s))
    }
}

/// The gradient of the linear field with values `s` at corners `p`; zero for a flat tet.
#[inline]
pub fn gradient(p: [DVec3; 4], s: [f64; 4]) -> DVec3 {
    let (e1, e2, e3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let (n1, n2, n3) = (e2.cross(e3), e3.cross(e1), e1.cross(e2));
    let det = e1.dot(n1);
    if det == 0.0 {
        return DVec3::ZERO;
    }
    (n1 * (s[1] - s[0]) + n2 * (s[2] - s[0]) + n3 * (s[3] - s[0])) / det
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shading(light: DVec3) -> Shading {
        Shading { light, ambient: 0.1, diffuse: 0.7, specular: 0.2, shininess: 10.0, full_gradient: 1.0 }
    }

    #[test]
    fn the_gradient_of_a_linear_field_is_its_slope() {
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z].map(|q| q * 2.0 + DVec3::new(1.0, -3.0, 0.5));
        let s = p.map(|q| 3.0 * q.x - q.y + 0.25 * q.z + 7.0);
        assert!((gradient(p, s) - DVec3::new(3.0, -1.0, 0.25)).length() < 1e-12);
        // The order of the corners (the tet's orientation) does not matter.
        let (q, t) = ([p[1], p[0], p[2], p[3]], [s[1], s[0], s[2], s[3]]);
        assert!((gradient(q, t) - DVec3::new(3.0, -1.0, 0.25)).length() < 1e-12);
    }

    #[test]
    fn a_headlit_gradient_along_the_view_gets_ambient_diffuse_and_specular() {
        let ray = Shading::for_ray(DVec3::Z, DVec3::NEG_Z);
        let s = shading(DVec3::Z);
        // Either sign of the gradient faces the viewer.
        for g in [DVec3::Z * 5.0, DVec3::NEG_Z * 5.0] {
            let f = s.factor(&ray, g);
            assert!((f.scale - 0.8).abs() < 1e-12 && (f.add - 0.2).abs() < 1e-12, "{f:?}");
        }
        // Across the view: ambient only, no highlight.
        let f = s.factor(&ray, DVec3::X * 5.0);
        assert!((f.scale - 0.1).abs() < 1e-12 && f.add == 0.0, "{f:?}");
    }

    #[test]
    fn a_flat_field_is_not_shaded_and_a_weak_one_partly() {
        let ray = Shading::for_ray(DVec3::Z, DVec3::NEG_Z);
        let s = shading(DVec3::Z);
        assert_eq!(s.factor(&ray, DVec3::ZERO), ShadeFactor::NONE);
        let f = s.factor(&ray, DVec3::X * 0.25);
        assert!((f.scale - (0.75 + 0.25 * 0.1)).abs() < 1e-12, "{f:?}");
        let rgba = [0.2, 0.4, 0.6, 0.5];
        assert_eq!(ShadeFactor::NONE.apply(rgba), rgba);
    }

    #[test]
    fn a_light_from_the_side_lights_a_gradient_at_45_degrees_by_its_cosine() {
        let ray = Shading::for_ray(DVec3::X, DVec3::NEG_Z);
        let s = Shading { specular: 0.0, ..shading(DVec3::X) };
        let f = s.factor(&ray, DVec3::new(1.0, 0.0, 1.0) * 3.0);
        assert!((f.scale - (0.1 + 0.7 * std::f64::consts::FRAC_1_SQRT_2)).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn the_light_turns_with_the_camera() {
        let camera = Camera::framing((DVec3::ZERO, DVec3::ONE), 30.0, 20.0, crate::camera::Projection::Perspective { fov_y_deg: 30.0 }, 64, 64);
        let (forward, right, up) = camera.basis();
        let l = |az, el| Lighting { light: (az, el), ..Lighting::default() }.for_camera(&camera, 1.0).light;
        assert!((l(0.0, 0.0) + forward).length() < 1e-12);
        assert!((l(90.0, 0.0) - right).length() < 1e-12);
        assert!((l(0.0, 90.0) - up).length() < 1e-12);
    }

    #[test]
    fn absurd_coefficients_are_refused_by_name() {
        for (l, name) in [
            (Lighting { ambient: 2.0, ..Lighting::default() }, "--ambient"),
            (Lighting { specular: f64::NAN, ..Lighting::default() }, "--specular"),
            (Lighting { shininess: -1.0, ..Lighting::default() }, "--shininess"),
            (Lighting { light: (0.0, 120.0), ..Lighting::default() }, "--light"),
            (Lighting { ambient_occlusion: -1.0, ..Lighting::default() }, "--ambient-occlusion"),
            (Lighting { ambient_occlusion: f64::INFINITY, ..Lighting::default() }, "--ambient-occlusion"),
        ] {
            assert!(l.check().unwrap_err().to_string().contains(name), "{l:?}");
        }
        Lighting::default().check().unwrap();
    }
}
