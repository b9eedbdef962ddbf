//! Animations (`tetvr animate`): a turn around the part, the steps of a time series, or a sweep of an
//! isovalue. Every frame comes from `Renderer` with one set of options, and goes to the caller's sink
//! as soon as it is made (a movie encoder streams them; none are held).
//!
//! What each motion builds once: an orbit, one renderer (the table, the walk's or projection's
//! structures, the GPU upload) for every frame; a sweep, one scene whose tables every frame's renderer
//! shares (each frame's isosurface is a new renderer); a series, one scene and renderer per step, with
//! the colour range, the opacity unit and the camera fixed over all steps so the frames compare.

use super::scene::{derive_fields, resolve_range};
use super::{Backend, Frame, Input, RangeEnd, RenderOptions, Renderer, Scene, SceneOptions};
use crate::camera::Camera;
use crate::image::Image;
use crate::optics::IsoLayer;
use crate::progress::Progress;
use crate::{Error, Result};
use web_time::Instant;

/// What moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// The camera turns `degrees` about its up vector through its target, in `frames` equal steps (a
    /// whole turn ends one step short of the start, so the movie loops without a repeated frame).
    Orbit { degrees: f64, frames: u32 },
    /// One isosurface, from `from` to `to` in `frames` steps (both ends drawn).
    IsoSweep { from: f64, to: f64, frames: u32 },
}

impl Motion {
    pub fn frames(&self) -> u32 {
        match *self {
            Motion::Orbit { frames, .. } | Motion::IsoSweep { frames, .. } => frames,
        }
    }
}

/// One frame of an animation: its place, the frame, and the line drawn over it (the time of a
/// series' step, a sweep's isovalue).
pub struct AnimationFrame {
    pub index: u32,
    pub count: u32,
    pub frame: Frame,
    pub caption: Option<String>,
    /// Wall time of making this frame: its scene and renderer where it needs its own, and its render.
    pub render_ms: f64,
}

impl AnimationFrame {
    /// The picture as 8-bit RGB with its legend (where `legend`) and caption, as a movie holds it.
    pub fn rgb8(&self, legend: bool) -> Vec<u8> {
        let mut image = self.frame.image.clone();
        if legend {
            self.frame.draw_legend(&mut image);
        }
        let (background, srgb) = self.frame.output_style();
        if let Some(caption) = &self.caption {
            draw_caption(&mut image, caption, background, self.frame.font_size());
        }
        image.to_rgb8(background, srgb).into_iter().flatten().collect()
    }
}

/// A sweep's surface where the scene has none of its own (linear RGB: an sRGB orange).
const SWEEP_COLOUR: [f64; 3] = [0.9, 0.3, 0.05];

/// The most frames one animation renders.
pub const MAX_FRAMES: u32 = 100_000;

/// What recording a movie took: its frames, size and rate, the frames' render time and the wall time
/// of the whole (their ratio is what encoding beside rendering cost).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Recording {
    pub frames: u32,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    pub render_ms: f64,
    pub wall_ms: f64,
}

/// Record into the movie at `path` (`Movie`: MP4, animated PNG or a PNG sequence, by its name) the
/// `frames` frames of `options`' size that `animate` hands its sink (`animate` or `animate_series`),
/// at `fps`. The movie is opened before anything renders, so a missing ffmpeg or an unwritable path
/// is told at once; each frame's 8-bit pixels (its legend where `options` draw one) are made on the
/// encoder's thread while the next frame renders.
pub fn record(path: &std::path::Path, options: &RenderOptions, frames: u32, fps: f64, animate: impl FnOnce(&mut dyn FnMut(AnimationFrame) -> Result<()>) -> Result<()>) -> Result<Recording> {
    let (width, height) = options.camera.size;
    let mut movie = crate::movie::Movie::create(path, width, height, frames, fps)?;
    let started = Instant::now();
    let mut render_ms = 0.0;
    let legend = options.legend;
    animate(&mut |f: AnimationFrame| {
        render_ms += f.render_ms;
        movie.push(move || f.rgb8(legend))
    })?;
    movie.finish()?;
    Ok(Recording { frames, width, height, fps, render_ms, wall_ms: ms_since(started) })
}

/// The camera turned by `degrees` about its up vector through its target (Rodrigues' rotation).
pub fn orbit(camera: &Camera, degrees: f64) -> Camera {
    let axis = camera.up.normalize();
    let (sin, cos) = degrees.to_radians().sin_cos();
    let v = camera.eye - camera.target;
    let turned = v * cos + axis.cross(v) * sin + axis * axis.dot(v) * (1.0 - cos);
    Camera { eye: camera.target + turned, ..*camera }
}

/// Render `motion` of `scene` with `options`, handing each frame to `sink` in order; `progress`
/// is told of each finished frame (1 each) and may cancel between frames.
pub fn animate(scene: &Scene, options: &RenderOptions, backend: &Backend, motion: &Motion, progress: &dyn Progress, sink: &mut dyn FnMut(AnimationFrame) -> Result<()>) -> Result<()> {
    let count = motion.frames();
    check_frames(count)?;
    match *motion {
        Motion::Orbit { degrees, frames } => {
            check_finite("--orbit", degrees)?;
            let renderer = Renderer::new(scene, options, backend)?;
            let camera = renderer.camera()?;
            // A whole turn (or more) steps by degrees / frames; a part turn ends at its last degree.
            let step = if degrees.abs() >= 360.0 || frames == 1 { degrees / frames as f64 } else { degrees / (frames - 1) as f64 };
            for index in 0..frames {
                let start = Instant::now();
                let frame = renderer.render(&orbit(&camera, step * index as f64), &crate::progress::Quiet)?;
                finish(progress, sink, AnimationFrame { index, count, frame, caption: None, render_ms: ms_since(start) })?;
            }
        }
        Motion::IsoSweep { from, to, frames } => {
            check_finite("--iso-sweep", from)?;
            check_finite("--iso-sweep", to)?;
            let colour = scene.isosurfaces.first().map_or((SWEEP_COLOUR, 1.0), |i| (i.color, i.opacity));
            let camera = options.camera.camera(scene.mesh().bounds())?;
            for index in 0..frames {
                let start = Instant::now();
                let value = if frames == 1 { from } else { from + (to - from) * index as f64 / (frames - 1) as f64 };
                let swept = scene.with_layers(Some(vec![IsoLayer { value, color: colour.0, opacity: colour.1 }]), Some(scene.context));
                let frame = Renderer::new(&swept, options, backend)?.render(&camera, &crate::progress::Quiet)?;
                let caption = Some(format!("{} = {}", scene.field, crate::legend::label(value)));
                finish(progress, sink, AnimationFrame { index, count, frame, caption, render_ms: ms_since(start) })?;
            }
        }
    }
    Ok(())
}

/// The steps of a time series (`times`, `load(k)` reading step k), each rendered with `options`:
/// the colour range is `scene_options`' or the union of every step's (found first, reading each
/// step once more, and the legend says so), the opacity unit and the camera the first step's.
pub fn animate_series(load: &dyn Fn(usize) -> Result<Input>, times: &[f64], scene_options: &SceneOptions, options: &RenderOptions, backend: &Backend, progress: &dyn Progress, sink: &mut dyn FnMut(AnimationFrame) -> Result<()>) -> Result<()> {
    if times.len() < 2 {
        return Err(Error::Usage(format!("the file holds {} time step{}: --series needs a time series (.pvd, Exodus, OpenFOAM, EnSight) of two or more", times.len(), if times.len() == 1 { "" } else { "s" })));
    }
    let count = u32::try_from(times.len()).unwrap_or(u32::MAX);
    check_frames(count)?;
    let union = match scene_options.range {
        Some(_) if !uses_percentiles(scene_options) => None,
        _ => Some(union_of_ranges(load, times.len(), scene_options)?),
    };
    let first = Scene::new(load(0)?, &SceneOptions { range: union.or(scene_options.range), ..scene_options.clone() })?;
    let fixed = SceneOptions { range: union.or(scene_options.range), opacity_unit: Some(first.opacity_unit), ..scene_options.clone() };
    let camera = options.camera.camera(first.mesh().bounds())?;
    // The legend says when its range is the steps' union.
    let title = union.map(|_| format!("{} (all {} steps)", first.field, times.len()));
    for (k, &time) in times.iter().enumerate() {
        let start = Instant::now();
        let scene = if k == 0 { Scene::new(first.input.clone(), &fixed)? } else { Scene::new(load(k)?, &fixed)? };
        let mut frame = Renderer::new(&scene, options, backend)?.render(&camera, &crate::progress::Quiet)?;
        if let Some(title) = &title {
            frame.retitle_legend(title.clone());
        }
        let caption = format!("t = {} (step {} of {})", crate::legend::label(time), k + 1, times.len());
        finish(progress, sink, AnimationFrame { index: k as u32, count, frame, caption: Some(caption), render_ms: ms_since(start) })?;
    }
    Ok(())
}

/// A percentile range resolves per step, so a series takes the union of its steps' resolutions.
fn uses_percentiles(options: &SceneOptions) -> bool {
    options.range.is_some_and(|(a, b)| matches!(a, RangeEnd::Percentile(_)) || matches!(b, RangeEnd::Percentile(_)))
}

/// The union of every step's colour range (resolved as one scene would), as field values.
fn union_of_ranges(load: &dyn Fn(usize) -> Result<Input>, steps: usize, options: &SceneOptions) -> Result<(RangeEnd, RangeEnd)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut log = false;
    for k in 0..steps {
        let mut input = load(k)?;
        let (field, on_log) = derive_fields(&mut input, options)?;
        let (a, b) = resolve_range(options.range, input.mesh.field(&field)?, on_log)?;
        (lo, hi, log) = (lo.min(a), hi.max(b), on_log);
    }
    // The scene takes a log range in the field's own units.
    let to_field = |v: f64| if log { 10f64.powf(v) } else { v };
    Ok((RangeEnd::Value(to_field(lo)), RangeEnd::Value(to_field(hi))))
}

fn finish(progress: &dyn Progress, sink: &mut dyn FnMut(AnimationFrame) -> Result<()>, frame: AnimationFrame) -> Result<()> {
    sink(frame)?;
    progress.advance(1);
    if progress.cancelled() {
        return Err(Error::Cancelled);
    }
    Ok(())
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn check_frames(frames: u32) -> Result<()> {
    if frames == 0 || frames > MAX_FRAMES {
        return Err(Error::Usage(format!("{frames} frames: an animation has 1 to {MAX_FRAMES}")));
    }
    Ok(())
}

fn check_finite(flag: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return Err(Error::Usage(format!("{flag} {v}: give a finite number")));
    }
    Ok(())
}

/// `caption` at the image's top-left corner, in the legend's ink for `background`.
fn draw_caption(image: &mut Image, caption: &str, background: [f32; 3], size: Option<f32>) {
    let size = size.unwrap_or_else(|| crate::text::size_for(image.height));
    let margin = (size * 0.8).round();
    let luminance = 0.2126 * background[0] + 0.7152 * background[1] + 0.0722 * background[2];
    let ink = if luminance > 0.2 { [0.02; 3] } else { [0.9; 3] };
    let (text, size) = crate::text::fit(caption, size, image.width as f32 - 2.0 * margin);
    crate::text::draw(image, (margin, margin), &text, size, ink, background);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;
    use glam::DVec3;

    #[test]
    fn an_orbit_turns_the_eye_about_the_up_vector_keeping_its_distance() {
        let camera = Camera { eye: DVec3::new(3.0, 0.0, 1.0), target: DVec3::new(0.0, 0.0, 1.0), up: DVec3::Z, projection: Projection::Perspective { fov_y_deg: 30.0 }, width: 8, height: 8 };
        let quarter = orbit(&camera, 90.0);
        assert!((quarter.eye - DVec3::new(0.0, 3.0, 1.0)).length() < 1e-12, "{}", quarter.eye);
        assert_eq!((quarter.target, quarter.up), (camera.target, camera.up));
        let whole = orbit(&camera, 360.0);
        assert!((whole.eye - camera.eye).length() < 1e-12);
    }
}
