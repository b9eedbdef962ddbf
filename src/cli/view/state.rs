//! What the window shows, as one value: the `render` options being edited (the camera among them, as an
//! orbit), the quality mode, and a revision number that tells whether a frame on screen is current.
//! The panel and the script change it through the same methods.

use super::orbit::Orbit;
use crate::cli::quality::Predicate;
use crate::cli::render;
use glam::DVec3;
use tetvr::camera::Camera;
use tetvr::optics::context::ContextKind;
use tetvr::optics::transfer_function::PRESETS;

/// The methods the window switches between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Raycast,
    ProjectMpvo,
    ProjectCentroid,
    /// The f64 reference: exact segment integrals on the CPU, no early termination.
    Reference,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Raycast, Method::ProjectMpvo, Method::ProjectCentroid, Method::Reference];

    pub fn name(self) -> &'static str {
        match self {
            Method::Raycast => "raycast",
            Method::ProjectMpvo => "project-mpvo",
            Method::ProjectCentroid => "project-centroid",
            Method::Reference => "reference",
        }
    }

    pub fn parse(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    pub fn of(args: &render::Args) -> Method {
        match (args.reference, args.method.as_str(), args.sort.as_str()) {
            (true, _, _) => Method::Reference,
            (false, "project", "centroid") => Method::ProjectCentroid,
            (false, "project", _) => Method::ProjectMpvo,
            _ => Method::Raycast,
        }
    }

    fn set(self, args: &mut render::Args) {
        args.reference = self == Method::Reference;
        args.samples = None;
        args.method = if matches!(self, Method::ProjectMpvo | Method::ProjectCentroid) { "project" } else { "raycast" }.into();
        args.sort = if self == Method::ProjectCentroid { "centroid" } else { "mpvo" }.into();
    }
}

/// A field the mesh holds, with its range (for the range controls).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldInfo {
    pub name: String,
    pub range: (f64, f64),
    pub point: bool,
}

pub struct View {
    /// The render options; their camera flags are written from `orbit` when a frame is asked for.
    args: render::Args,
    pub orbit: Orbit,
    home: Orbit,
    /// Quality mode: the cells failing this test drawn opaque in a faint mesh, instead of the field.
    quality: Option<Predicate>,
    revision: u64,
    pub fields: Vec<FieldInfo>,
    /// The colour maps offered: the presets and a ParaView map given with --tf.
    pub colour_maps: Vec<String>,
    /// The mesh's bounds, which the camera is framed by (an orthographic view's height among it).
    bounds: (DVec3, DVec3),
    /// The times of the file's time series (empty for a single dataset): the time slider's steps.
    pub times: Vec<f64>,
}

impl View {
    /// The view of `args` (as given on the command line) of a mesh within `bounds`, whose camera is
    /// `camera`.
    pub fn new(args: render::Args, bounds: (DVec3, DVec3), camera: &Camera, fields: Vec<FieldInfo>, times: Vec<f64>) -> View {
        let orbit = Orbit::of(camera);
        let mut colour_maps: Vec<String> = PRESETS.iter().map(|p| p.to_string()).collect();
        if !colour_maps.contains(&args.scene.tf) {
            colour_maps.push(args.scene.tf.clone());
        }
        View { args, orbit, home: orbit, quality: None, revision: 0, fields, colour_maps, bounds, times }
    }

    /// Bumped by every change: a frame shows the revision it was asked for.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The length of the mesh's bounding box diagonal (what the occlusion radius's slider spans).
    pub fn diagonal(&self) -> f64 {
        (self.bounds.1 - self.bounds.0).length()
    }

    pub fn args(&self) -> &render::Args {
        &self.args
    }

    pub fn quality(&self) -> Option<&Predicate> {
        self.quality.as_ref()
    }

    /// Change the options (a no-op change keeps the revision).
    pub fn edit(&mut self, change: impl FnOnce(&mut render::Args)) {
        let before = self.args.clone();
        change(&mut self.args);
        if self.args != before {
            self.revision += 1;
        }
    }

    /// The time series' step shown (0-based, in time order).
    pub fn step(&self) -> usize {
        let s = &self.args.scene.steps;
        match (s.step, s.time) {
            (Some(n), _) => n,
            (None, Some(t)) => self.times.iter().enumerate().min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs())).map_or(0, |(k, _)| k),
            (None, None) => 0,
        }
    }

    /// Show step `k` of the time series (the worker reads it).
    pub fn set_step(&mut self, k: usize) {
        if k < self.times.len() {
            self.edit(|a| (a.scene.steps.step, a.scene.steps.time) = (Some(k), None));
        }
    }

    /// Change the camera.
    pub fn move_camera(&mut self, change: impl FnOnce(&mut Orbit)) {
        let before = self.orbit;
        change(&mut self.orbit);
        if self.orbit != before {
            self.revision += 1;
        }
    }

    /// Pan by (`dx`, `dy`) pixels of the image (a right-drag, or the script's `pan`).
    pub fn pan(&mut self, dx: f64, dy: f64) {
        let height = self.args.scene.view.size.1;
        if let Ok(camera) = self.args.scene.camera(self.bounds) {
            self.move_camera(|o| o.pan(dx, dy, height, camera.projection));
        }
    }

    /// Move the eye to `factor` of its distance (the wheel, or the script's `dolly`); an orthographic
    /// view, which distance does not change, zooms by 1 / `factor` instead.
    pub fn dolly(&mut self, factor: f64) {
        if self.args.scene.view.ortho {
            self.edit(|a| a.scene.view.zoom /= factor);
        } else {
            self.move_camera(|o| o.dolly(factor));
        }
    }

    /// Show another field: its own full range, and none of the last field's isosurfaces.
    pub fn set_field(&mut self, name: String) {
        self.edit(|a| {
            a.scene.field = Some(name);
            a.scene.range = None;
            a.isos.clear();
        });
    }

    /// A cell field as a point field, or back (which drops its isosurfaces: a cell field has none).
    pub fn set_cell_to_point(&mut self, on: bool) {
        let cell_field = self.field().is_some_and(|f| !f.point);
        self.edit(|a| {
            a.scene.cell_to_point = on;
            if !on && cell_field {
                a.isos.clear();
            }
        });
    }

    /// What `--context` draws (a change to what is already drawn changes nothing).
    pub fn set_context(&mut self, context: ContextKind) {
        if context != self.args.context() {
            self.edit(|a| a.context = Some(context));
        }
    }

    pub fn reset_camera(&mut self) {
        let home = self.home;
        self.move_camera(|o| *o = home);
    }

    pub fn set_quality(&mut self, predicate: Option<Predicate>) {
        if self.quality != predicate {
            self.quality = predicate;
            self.revision += 1;
        }
    }

    pub fn method(&self) -> Method {
        Method::of(&self.args)
    }

    pub fn set_method(&mut self, method: Method) {
        self.edit(|a| method.set(a));
    }

    /// The field shown (the first the mesh holds unless one was chosen).
    pub fn field(&self) -> Option<&FieldInfo> {
        match &self.args.scene.field {
            Some(name) => self.fields.iter().find(|f| &f.name == name),
            None => self.fields.first(),
        }
    }

    /// What the CPU alone can render now, if anything (the backend then shows as the CPU).
    pub fn cpu_only(&self) -> Option<&'static str> {
        if self.quality.is_some() {
            return Some("quality mode (exact segment integrals)");
        }
        self.args.options().cpu_only()
    }

    /// The options a frame is rendered with: the camera written from the orbit, and the CPU where the
    /// GPU cannot render what is asked. These are the flags the window prints.
    pub fn frame_args(&self) -> render::Args {
        let mut args = self.args.clone();
        super::orbit::apply(&self.orbit, &mut args.scene);
        if self.cpu_only().is_some() {
            args.backend = "cpu".into();
        }
        args
    }

    /// The command that gives the same picture, as its words after `tetvr`: `render` and its flags,
    /// or in quality mode `quality --show` with the camera flags.
    pub fn command_words(&self) -> Vec<String> {
        let args = self.frame_args();
        match &self.quality {
            None => std::iter::once("render".to_string()).chain(super::flags::flags(&args)).collect(),
            Some(p) => {
                let mut words = vec!["quality".to_string()];
                words.extend(args.scene.file.iter().map(|f| f.display().to_string()));
                words.push(format!("--show={}", p.to_string().replace(' ', "")));
                words.extend(super::flags::camera_flags(&args.scene.view));
                // quality writes quality.png unless told: the screenshot's path, always.
                words.push(format!("--output={}", args.output.display()));
                words
            }
        }
    }

    /// `command_words` as one line for a POSIX shell.
    pub fn command_line(&self) -> String {
        self.command_words().iter().fold("tetvr".to_string(), |line, w| line + " " + &tetvr::render::command::quote(w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvr::camera::Projection;

    fn view() -> View {
        let camera = Camera::look_at(DVec3::new(0.0, -5.0, 1.0), DVec3::ZERO, DVec3::Z, Projection::Perspective { fov_y_deg: 30.0 }, 32, 32).unwrap();
        View::new(super::super::flags::defaults(), (DVec3::splat(-1.0), DVec3::ONE), &camera, vec![FieldInfo { name: "p".into(), range: (0.0, 1.0), point: true }], vec![0.0, 0.5, 1.0])
    }

    #[test]
    fn the_time_slider_asks_for_a_step_of_the_series_and_no_other() {
        let mut v = view();
        assert_eq!(v.step(), 0);
        v.set_step(2);
        assert_eq!((v.step(), v.args().scene.steps.step, v.revision()), (2, Some(2), 1));
        v.set_step(3);
        assert_eq!((v.step(), v.revision()), (2, 1), "no step 3 of 3");
        v.edit(|a| (a.scene.steps.step, a.scene.steps.time) = (None, Some(0.4)));
        assert_eq!(v.step(), 1, "--time picks the nearest step");
    }

    #[test]
    fn each_change_bumps_the_revision_once_and_a_no_op_never() {
        let mut v = view();
        v.edit(|a| a.scene.tf = "cool-warm".into());
        v.move_camera(|o| o.rotate(10.0, 0.0));
        v.set_method(Method::ProjectCentroid);
        assert_eq!(v.revision(), 3);
        v.edit(|a| a.scene.tf = "cool-warm".into());
        v.set_method(Method::ProjectCentroid);
        v.move_camera(|_| {});
        assert_eq!(v.revision(), 3);
        assert_eq!((v.args().method.as_str(), v.args().sort.as_str()), ("project", "centroid"));
        v.reset_camera();
        assert_eq!(v.revision(), 4);
    }

    #[test]
    fn panning_an_orthographic_view_moves_by_the_mesh_s_own_view_height_and_dollying_zooms_it() {
        let bounds = (DVec3::splat(-50.0), DVec3::splat(50.0));
        let mut args = super::super::flags::defaults();
        args.scene.view.ortho = true;
        let camera = args.scene.camera(bounds).unwrap();
        let Projection::Orthographic { half_height } = camera.projection else { panic!("orthographic") };
        let mut v = View::new(args, bounds, &camera, Vec::new(), Vec::new());
        let before = v.orbit.target;
        v.pan(51.2, 0.0);
        // 51.2 of 512 pixels: a tenth of the view's height, 2 x half_height.
        assert!(((v.orbit.target - before).length() - 0.2 * half_height).abs() < 1e-9 * half_height, "{} vs {}", (v.orbit.target - before).length(), 0.2 * half_height);
        let distance = v.orbit.distance;
        v.dolly(0.5);
        assert_eq!((v.orbit.distance, v.args().scene.view.zoom), (distance, 2.0));
    }

    #[test]
    fn a_cell_field_back_from_points_drops_its_isosurfaces_and_an_unchanged_context_is_no_change() {
        let camera = Camera::look_at(DVec3::new(0.0, -5.0, 1.0), DVec3::ZERO, DVec3::Z, Projection::Perspective { fov_y_deg: 30.0 }, 32, 32).unwrap();
        let mut args = super::super::flags::defaults();
        args.scene.file = Some("stress.vtu".into());
        let mut v = View::new(args, (DVec3::splat(-1.0), DVec3::ONE), &camera, vec![FieldInfo { name: "s".into(), range: (0.0, 1.0), point: false }], Vec::new());
        v.set_context(ContextKind::None);
        assert_eq!(v.revision(), 0);
        v.set_cell_to_point(true);
        v.edit(|a| a.isos.push(crate::cli::view::script::new_iso(0.5, 0)));
        v.set_cell_to_point(false);
        assert!(v.args().isos.is_empty() && !v.args().scene.cell_to_point);
    }

    #[test]
    fn what_the_gpu_cannot_render_is_asked_of_the_cpu_and_printed_so() {
        let mut v = view();
        v.edit(|a| a.backend = "gpu".into());
        assert_eq!(v.frame_args().backend, "gpu");
        v.set_method(Method::Reference);
        assert_eq!(v.frame_args().backend, "cpu");
        assert!(v.command_line().contains("--reference") && v.command_line().contains("--position="), "{}", v.command_line());
        for m in Method::ALL {
            assert_eq!(Method::parse(m.name()), Some(m));
            v.set_method(m);
            assert_eq!(v.method(), m);
        }
    }
}
