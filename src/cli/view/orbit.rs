//! The window's orbit (`tetvr::orbit`) written back as `render`'s camera flags.

use crate::cli::scene::SceneArgs;
pub use tetvr::orbit::Orbit;

/// Write `orbit` into `scene` as VTK's look-at camera flags.
pub fn apply(orbit: &Orbit, scene: &mut SceneArgs) {
    scene.view.position = Some(orbit.eye());
    scene.view.focal_point = Some(orbit.target);
    scene.view.view_up = Some(orbit.up);
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use tetvr::camera::{Camera, Projection};

    #[test]
    fn applied_flags_give_the_orbit_s_camera() {
        let orbit = Orbit::of(&Camera::look_at(DVec3::new(2.0, -3.0, 1.5), DVec3::new(0.1, 0.2, 0.3), DVec3::Z, Projection::Perspective { fov_y_deg: 30.0 }, 64, 64).unwrap());
        let mut scene = crate::cli::view::flags::defaults().scene;
        apply(&orbit, &mut scene);
        let c = scene.camera((DVec3::ZERO, DVec3::ONE)).unwrap();
        assert_eq!((c.eye, c.target, c.up), (orbit.eye(), orbit.target, orbit.up));
    }
}
