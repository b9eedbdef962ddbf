//! The interactive camera of the window and the web page: a turntable around a focal point, as
//! ParaView's default interaction: dragging turns the eye around the world's up axis and tilts it
//! (short of the poles), panning moves the focal point in the view plane, the wheel dollies toward it
//! (into the mesh, where the walk starts inside). Front ends write it back as a look-at camera
//! (`--position`, `--focal-point`, `--view-up`), so `render` sees the same view.

use crate::camera::{Camera, Projection};
use glam::DVec3;

/// The highest tilt, in degrees: at the pole the view-up would be parallel to the view.
const MAX_ELEVATION: f64 = 89.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    pub target: DVec3,
    pub distance: f64,
    /// Degrees around `up`, from `east`.
    pub azimuth: f64,
    /// Degrees above the plane normal to `up`.
    pub elevation: f64,
    pub up: DVec3,
    east: DVec3,
}

impl Orbit {
    /// The orbit whose eye is `camera`'s.
    pub fn of(camera: &Camera) -> Orbit {
        let up = camera.up.normalize();
        let east = up.any_orthonormal_vector();
        let offset = camera.eye - camera.target;
        let distance = offset.length();
        let d = offset / distance;
        let along = d.dot(up).clamp(-1.0, 1.0);
        let flat = d - up * along;
        let azimuth = flat.dot(up.cross(east)).atan2(flat.dot(east)).to_degrees();
        let elevation = along.asin().to_degrees().clamp(-MAX_ELEVATION, MAX_ELEVATION);
        Orbit { target: camera.target, distance, azimuth, elevation, up, east }
    }

    pub fn eye(&self) -> DVec3 {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.to_radians());
        let north = self.up.cross(self.east);
        self.target + (self.east * (az.cos() * el.cos()) + north * (az.sin() * el.cos()) + self.up * el.sin()) * self.distance
    }

    /// Turn by `azimuth` degrees around the up axis and tilt by `elevation` degrees.
    pub fn rotate(&mut self, azimuth: f64, elevation: f64) {
        self.azimuth = (self.azimuth + azimuth).rem_euclid(360.0);
        self.elevation = (self.elevation + elevation).clamp(-MAX_ELEVATION, MAX_ELEVATION);
    }

    /// Move the focal point (and the eye with it) by (`dx`, `dy`) pixels of a `height`-pixel view, so
    /// that the point under the cursor at the focal distance follows it.
    pub fn pan(&mut self, dx: f64, dy: f64, height: u32, projection: Projection) {
        let eye = self.eye();
        let forward = (self.target - eye).normalize();
        let right = forward.cross(self.up).normalize();
        let screen_up = right.cross(forward);
        let half_height = match projection {
            Projection::Perspective { fov_y_deg } => self.distance * (fov_y_deg.to_radians() * 0.5).tan(),
            Projection::Orthographic { half_height } => half_height,
        };
        let per_pixel = 2.0 * half_height / height.max(1) as f64;
        self.target += (right * -dx + screen_up * dy) * per_pixel;
    }

    /// Move the eye toward the focal point (`factor` < 1) or away from it.
    pub fn dolly(&mut self, factor: f64) {
        self.distance = (self.distance * factor).max(1e-9 * self.target.length().max(1.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(eye: DVec3, target: DVec3, up: DVec3) -> Camera {
        Camera::look_at(eye, target, up, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64).unwrap()
    }

    #[test]
    fn an_orbit_starts_at_the_camera_it_was_made_from_and_turns_about_the_up_axis() {
        for (eye, up) in [(DVec3::new(3.0, -4.0, 2.0), DVec3::Z), (DVec3::new(0.5, 2.0, -7.0), DVec3::Y), (DVec3::new(1.0, 1.0, 1.0), DVec3::new(0.0, 0.0, 2.0))] {
            let target = DVec3::new(0.5, 0.25, -1.0);
            let mut orbit = Orbit::of(&camera(eye, target, up));
            assert!((orbit.eye() - eye).length() < 1e-12 * eye.length().max(1.0), "{eye} -> {}", orbit.eye());
            // A full turn comes back; a quarter turn keeps the height above the focal point and the distance.
            let height = (eye - target).dot(up.normalize());
            orbit.rotate(90.0, 0.0);
            let turned = orbit.eye();
            assert!(((turned - target).dot(up.normalize()) - height).abs() < 1e-9);
            assert!(((turned - target).length() - (eye - target).length()).abs() < 1e-9);
            assert!(((turned - target).dot(eye - target) - height * height).abs() < 1e-9, "a quarter turn is orthogonal in the plane");
            orbit.rotate(270.0, 0.0);
            assert!((orbit.eye() - eye).length() < 1e-9);
        }
    }

    #[test]
    fn tilting_stops_short_of_the_poles_and_panning_moves_the_eye_with_the_focal_point() {
        let mut orbit = Orbit::of(&camera(DVec3::new(0.0, -10.0, 0.0), DVec3::ZERO, DVec3::Z));
        orbit.rotate(0.0, 500.0);
        assert_eq!(orbit.elevation, MAX_ELEVATION);
        let before = orbit.eye();
        orbit.pan(10.0, 0.0, 100, Projection::Perspective { fov_y_deg: 90.0 });
        // 10 of 100 pixels at distance 10 and tan(45 degrees) = 1: 2 world units, to the left (-x).
        assert!((orbit.target - DVec3::new(-2.0, 0.0, 0.0)).length() < 1e-9, "{}", orbit.target);
        assert!((orbit.eye() - before - orbit.target).length() < 1e-9);
        orbit.dolly(0.5);
        assert!((orbit.distance - 5.0).abs() < 1e-12);
    }
}
