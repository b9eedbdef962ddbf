//! The render pipeline as a library: the one path the command line, the window and the Python
//! package take, so the same options give the same picture from each.
//!
//! An [`Input`] (a file, the built-in default scene, or a mesh made in code) and [`SceneOptions`]
//! make a [`Scene`]; a [`Scene`], [`RenderOptions`] and an opened [`Backend`] make a [`Renderer`],
//! which renders any number of cameras into [`Frame`]s (the image and its statistics, written as
//! `tetvr render` writes them by [`Frame::save`]). [`isosurface()`] extracts surfaces as `tetvr iso`
//! does.
//!
//! ```
//! use tetvr::mesh::generate::{structured_grid, GridSplit};
//! use tetvr::render::{Backend, Input, RenderOptions, Renderer, Scene, SceneOptions};
//! let mesh = structured_grid([8, 8, 8], GridSplit::Five, |p| p.length() as f32);
//! let scene = Scene::new(Input::from_mesh(mesh, "sphere"), &SceneOptions { tf: "cool-warm".into(), ..Default::default() })?;
//! let options = RenderOptions { camera: tetvr::render::CameraSpec { size: (48, 32), ..Default::default() }, ..Default::default() };
//! let backend = Backend::Cpu;
//! let renderer = Renderer::new(&scene, &options, &backend)?;
//! let frame = renderer.render(&renderer.camera()?, &tetvr::progress::Quiet)?;
//! assert_eq!(frame.stats.method, "raycast");
//! assert!(frame.image.pixels.iter().any(|p| p[3] > 0.1));
//! # Ok::<(), tetvr::Error>(())
//! ```

pub mod animation;
pub mod backend;
pub mod command;
pub mod deep;
pub mod input;
pub mod isosurface;
pub mod options;
pub mod renderer;
pub mod scene;

pub use backend::{Backend, Chosen, MethodStats};
pub use input::Input;
pub use isosurface::{isosurface, IsoOptions, IsoStats};
pub use options::{BackendChoice, CameraSpec, Compositing, Integration, Method, OpacityModel, RenderOptions, Scale};
pub use renderer::{CameraStats, Frame, FrameStats, Renderer};
pub use scene::{RangeEnd, Scene, SceneOptions};
