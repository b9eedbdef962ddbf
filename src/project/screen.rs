//! The camera as a map from mesh-relative points to the screen, in the exact pixel geometry the ray
//! caster uses (`Camera::ray`), so the two methods sample the same rays.
//!
//! Screen coordinates are continuous pixels, x right and y down, pixel centres at `i + 0.5`; depth is the
//! view depth `z = (p - eye) . forward`. Positions are not snapped to a sub-pixel grid: coverage and
//! interpolation read the same f32 positions, so a pixel a triangle covers is always inside it and its
//! interpolated values are convex combinations of the corners' (snapping moves a thin triangle's edges
//! but not its interpolation, and near an edge-on face that costs tens of percent of the thickness).

use crate::camera::{Camera, Projection};
use glam::DVec3;

/// Farthest a vertex may lie from the screen, in pixels, and keep f32 screen coordinates (precise to
/// 1/256 pixel there).
pub const GUARD_PIXELS: f64 = 65536.0;

/// One vertex on the screen. `clipped` vertices (behind the near plane or outside the guard band) have no
/// usable screen position: a tet with one is drawn by the exact per-pixel path instead.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ScreenVertex {
    pub x: f32,
    pub y: f32,
    /// View depth.
    pub z: f32,
    pub clipped: u32,
}

#[derive(Debug, Clone, Copy)]
pub struct ScreenTransform {
    /// Eye relative to the mesh origin.
    pub eye: DVec3,
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub perspective: bool,
    /// tan(fov / 2) for perspective, the half height for orthographic.
    scale: f64,
    aspect: f64,
    pub width: u32,
    pub height: u32,
    /// Vertices nearer than this are clipped (a tiny fraction of the eye-target distance).
    pub z_near: f64,
}

impl ScreenTransform {
    pub fn new(camera: &Camera, origin: DVec3) -> ScreenTransform {
        let (forward, right, up) = camera.basis();
        let (perspective, scale) = match camera.projection {
            Projection::Perspective { fov_y_deg } => (true, (fov_y_deg.to_radians() * 0.5).tan()),
            Projection::Orthographic { half_height } => (false, half_height),
        };
        ScreenTransform {
            eye: camera.eye - origin,
            forward,
            right,
            up,
            perspective,
            scale,
            aspect: camera.width as f64 / camera.height as f64,
            width: camera.width,
            height: camera.height,
            z_near: 1e-9 * (camera.target - camera.eye).length().max(f64::MIN_POSITIVE),
        }
    }

    /// (x, y) in continuous pixels and the view depth of a mesh-relative point. Points at or behind the
    /// eye plane (perspective) give non-finite or meaningless (x, y): check `z` first.
    #[inline]
    pub fn project(&self, p: DVec3) -> (f64, f64, f64) {
        let q = p - self.eye;
        let z = q.dot(self.forward);
        let d = if self.perspective { z * self.scale } else { self.scale };
        let (nx, ny) = (q.dot(self.right) / d, q.dot(self.up) / d);
        ((nx / self.aspect + 1.0) * 0.5 * self.width as f64, (1.0 - ny) * 0.5 * self.height as f64, z)
    }

    pub fn vertex(&self, p: DVec3) -> ScreenVertex {
        let (x, y, z) = self.project(p);
        let on_screen = |v: f64, n: u32| v.is_finite() && v > -GUARD_PIXELS && v < n as f64 + GUARD_PIXELS;
        if z < self.z_near || !on_screen(x, self.width) || !on_screen(y, self.height) {
            return ScreenVertex { x: 0.0, y: 0.0, z: z as f32, clipped: 1 };
        }
        ScreenVertex { x: x as f32, y: y as f32, z: z as f32, clipped: 0 }
    }

    /// The ray through the centre of pixel (x, y): origin and a direction with `direction . forward = 1`,
    /// so the ray parameter is the view depth. The same rays as `Camera::ray`.
    pub fn ray(&self, x: u32, y: u32) -> (DVec3, DVec3) {
        let px = (2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0) * self.aspect;
        let py = 1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64;
        if self.perspective {
            (self.eye, self.forward + self.right * (px * self.scale) + self.up * (py * self.scale))
        } else {
            (self.eye + self.right * (px * self.scale) + self.up * (py * self.scale), self.forward)
        }
    }

    /// Ray length per unit of view depth at each pixel, as (per-column, per-row) squared tangents:
    /// the factor at (x, y) is `sqrt(1 + columns[x] + rows[y])` (1 everywhere for orthographic views).
    pub fn length_factors(&self) -> (Vec<f64>, Vec<f64>) {
        let k = if self.perspective { self.scale } else { 0.0 };
        let columns = (0..self.width).map(|x| ((2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0) * self.aspect * k).powi(2)).collect();
        let rows = (0..self.height).map(|y| ((1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64) * k).powi(2)).collect();
        (columns, rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_centre_rays_project_back_to_their_pixel_centres() {
        for projection in [Projection::Perspective { fov_y_deg: 40.0 }, Projection::Orthographic { half_height: 2.0 }] {
            let cam = Camera::framing((DVec3::splat(-1.0), DVec3::new(2.0, 1.0, 1.0)), 35.0, 25.0, projection, 64, 40);
            let origin = DVec3::new(0.5, 0.0, 0.0);
            let view = ScreenTransform::new(&cam, origin);
            for (x, y) in [(0, 0), (63, 39), (17, 22)] {
                let (o, d) = view.ray(x, y);
                let r = cam.ray(x, y, origin);
                assert!((d.normalize() - r.direction).length() < 1e-12 && (o - r.origin).length() < 1e-12);
                let (sx, sy, z) = view.project(o + d * 3.0);
                assert!((sx - (x as f64 + 0.5)).abs() < 1e-9 && (sy - (y as f64 + 0.5)).abs() < 1e-9, "{sx} {sy}");
                assert!((z - 3.0 - (o - view.eye).dot(view.forward)).abs() < 1e-9);
                let (c, r) = view.length_factors();
                assert!(((1.0 + c[x as usize] + r[y as usize]).sqrt() - d.length()).abs() < 1e-12);
            }
        }
    }
}
