//! Cameras: perspective or orthographic, look-at, with the default framing the mesh bounds from an
//! azimuth and elevation. Rays are generated in f64 and relative to the mesh origin, like the mesh.

use glam::DVec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Vertical field of view in degrees.
    Perspective { fov_y_deg: f64 },
    /// Half the view's height in world units.
    Orthographic { half_height: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// World-space eye position.
    pub eye: DVec3,
    pub target: DVec3,
    pub up: DVec3,
    pub projection: Projection,
    pub width: u32,
    pub height: u32,
}

/// A ray `origin + t * direction`, `direction` unit length, in mesh-relative coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub direction: DVec3,
}

impl Camera {
    /// Look at the centre of `bounds` from `azimuth` degrees around +z (0 = looking along +y from -y)
    /// and `elevation` degrees above the xy plane, far enough that the bounding sphere fills the view.
    pub fn framing(bounds: (DVec3, DVec3), azimuth: f64, elevation: f64, projection: Projection, width: u32, height: u32) -> Camera {
        let center = (bounds.0 + bounds.1) * 0.5;
        let radius = ((bounds.1 - bounds.0).length() * 0.5).max(1e-30);
        let (az, el) = (azimuth.to_radians(), elevation.to_radians());
        let toward = DVec3::new(az.sin() * el.cos(), -az.cos() * el.cos(), el.sin());
        let aspect = width as f64 / height.max(1) as f64;
        let (distance, projection) = match projection {
            Projection::Perspective { fov_y_deg } => {
                // The narrower of the vertical and horizontal half-angles limits the framing.
                let vertical = fov_y_deg.to_radians() * 0.5;
                let horizontal = (vertical.tan() * aspect).atan();
                (radius / vertical.min(horizontal).sin() * 1.02, projection)
            }
            Projection::Orthographic { .. } => (radius * 3.0, Projection::Orthographic { half_height: radius * 1.02 / aspect.min(1.0) }),
        };
        let up = if el.cos().abs() < 1e-6 { DVec3::Y } else { DVec3::Z };
        Camera { eye: center + toward * distance, target: center, up, projection, width, height }
    }

    /// VTK's camera: eye at `position` looking at `focal_point`, `view_up` projected to be orthogonal to
    /// the view direction, `projection` as given; or an error naming what is degenerate.
    pub fn look_at(position: DVec3, focal_point: DVec3, view_up: DVec3, projection: Projection, width: u32, height: u32) -> Result<Camera, String> {
        let forward = focal_point - position;
        if forward.length() == 0.0 {
            return Err(format!("the camera position {position} is its focal point: they must differ"));
        }
        if forward.cross(view_up).length() <= 1e-12 * forward.length() * view_up.length() {
            return Err(format!("the view-up {view_up} is parallel to the view direction {}: choose another", forward.normalize()));
        }
        Ok(Camera { eye: position, target: focal_point, up: view_up, projection, width, height })
    }

    /// VTK's Zoom: a factor above 1 narrows the view angle (perspective: tan(fov / 2) / factor) or the
    /// parallel scale (orthographic: half height / factor).
    pub fn zoomed(mut self, factor: f64) -> Camera {
        self.projection = match self.projection {
            Projection::Perspective { fov_y_deg } => Projection::Perspective { fov_y_deg: 2.0 * ((fov_y_deg.to_radians() * 0.5).tan() / factor).atan().to_degrees() },
            Projection::Orthographic { half_height } => Projection::Orthographic { half_height: half_height / factor },
        };
        self
    }

    /// (forward, right, up): the orthonormal view basis; screen x runs along `right`, y along -`up`.
    pub fn basis(&self) -> (DVec3, DVec3, DVec3) {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        (forward, right, right.cross(forward))
    }

    /// The ray through the centre of pixel (x, y) (y down), relative to `origin`.
    pub fn ray(&self, x: u32, y: u32, origin: DVec3) -> Ray {
        let (forward, right, up) = self.basis();
        let aspect = self.width as f64 / self.height as f64;
        // Pixel centre in [-1, 1] (y up).
        let px = (2.0 * (x as f64 + 0.5) / self.width as f64 - 1.0) * aspect;
        let py = 1.0 - 2.0 * (y as f64 + 0.5) / self.height as f64;
        let eye = self.eye - origin;
        match self.projection {
            Projection::Perspective { fov_y_deg } => {
                let k = (fov_y_deg.to_radians() * 0.5).tan();
                Ray { origin: eye, direction: (forward + right * (px * k) + up * (py * k)).normalize() }
            }
            Projection::Orthographic { half_height } => {
                Ray { origin: eye + right * (px * half_height) + up * (py * half_height), direction: forward }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vtk_camera_gives_the_hand_computed_ray() {
        // Eye at (1, 2, 10) looking at (1, 2, 0), up +y, 90 degrees, 4 x 2 pixels (aspect 2): pixel
        // (0, 0)'s centre is at x = (2 * 0.5 / 4 - 1) * 2 = -1.5, y = 1 - 2 * 0.5 / 2 = 0.5 in units of
        // tan(45) = 1, so its ray runs along (-1.5, 0.5, -1) in world axes (right = +x, up = +y).
        let cam = Camera::look_at(DVec3::new(1.0, 2.0, 10.0), DVec3::new(1.0, 2.0, 0.0), DVec3::Y, Projection::Perspective { fov_y_deg: 90.0 }, 4, 2).unwrap();
        let r = cam.ray(0, 0, DVec3::ZERO);
        assert!((r.direction - DVec3::new(-1.5, 0.5, -1.0).normalize()).length() < 1e-12, "{:?}", r.direction);
        assert_eq!(r.origin, DVec3::new(1.0, 2.0, 10.0));
        // Zoom 2 halves tan(fov / 2): the same pixel's ray leans half as far.
        let r = cam.zoomed(2.0).ray(0, 0, DVec3::ZERO);
        assert!((r.direction - DVec3::new(-0.75, 0.25, -1.0).normalize()).length() < 1e-12, "{:?}", r.direction);
        // An up vector along the view, or an eye at the focal point, is refused by name.
        assert!(Camera::look_at(DVec3::Z, DVec3::ZERO, DVec3::Z, Projection::Perspective { fov_y_deg: 30.0 }, 4, 4).unwrap_err().contains("parallel"));
        assert!(Camera::look_at(DVec3::ZERO, DVec3::ZERO, DVec3::Y, Projection::Perspective { fov_y_deg: 30.0 }, 4, 4).unwrap_err().contains("focal point"));
    }

    #[test]
    fn the_default_framing_sees_the_whole_bounding_sphere() {
        let bounds = (DVec3::new(-1.0, -2.0, 0.0), DVec3::new(3.0, 2.0, 1.0));
        for projection in [Projection::Perspective { fov_y_deg: 30.0 }, Projection::Orthographic { half_height: 1.0 }] {
            for (az, el) in [(0.0, 0.0), (30.0, 20.0), (200.0, -60.0), (0.0, 90.0)] {
                let cam = Camera::framing(bounds, az, el, projection, 64, 48);
                let center = (bounds.0 + bounds.1) * 0.5;
                let radius = (bounds.1 - bounds.0).length() * 0.5;
                // The centre ray hits the centre; every corner ray misses the bounding sphere.
                let r = cam.ray(32, 24, DVec3::ZERO);
                let to_center = center - r.origin;
                assert!((to_center - r.direction * to_center.dot(r.direction)).length() < 0.1 * radius);
                for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47)] {
                    let r = cam.ray(x, y, DVec3::ZERO);
                    let oc = center - r.origin;
                    let miss = (oc - r.direction * oc.dot(r.direction)).length();
                    assert!(miss > radius * 0.99, "{projection:?} az {az} el {el} corner {x},{y}: {miss} vs {radius}");
                }
            }
        }
    }
}
