//! The window: winit's event loop, a wgpu surface, egui drawn through egui-wgpu. It shows the newest
//! frame the render thread sent, asks for the next one when the view changes (at a reduced resolution
//! while it moves, at full resolution once it stops) and replays a `--script`.

use super::panel::{self, Command, QualityEdit, Status};
use super::script::{self, Action, Effect};
use super::state::View;
use super::worker::{Reply, Request, Shown};
use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

/// How long after the last camera change the view counts as still moving (previews until then).
const SETTLE: Duration = Duration::from_millis(200);

/// The frame time a preview aims at while the view moves, in ms.
const PREVIEW_MS: f64 = 40.0;

/// The surface, the device that draws the UI, and egui's two halves.
struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    egui_winit: egui_winit::State,
    renderer: egui_wgpu::Renderer,
    adapter: String,
    /// Texture changes not yet applied (kept over a frame the surface could not give).
    textures: egui::TexturesDelta,
}

/// What the window knows of the frame on screen.
pub struct OnScreen {
    pub shown: Shown,
    pub texture: egui::TextureHandle,
}

pub struct App {
    view: View,
    label: String,
    requests: Sender<Request>,
    replies: Receiver<Reply>,
    egui: egui::Context,
    gfx: Option<Gfx>,
    on_screen: Option<OnScreen>,
    /// The request the render thread is working on: (revision, scale, asked at).
    in_flight: Option<(u64, u32, Instant)>,
    /// A revision that failed to render, not asked for again until the view changes.
    failed: Option<u64>,
    last_motion: Option<Instant>,
    dragging: bool,
    /// The last full-resolution frame's time in the render thread, ms (sets the preview's scale).
    full_ms: f64,
    wanted_screenshot: bool,
    wanted_measure: bool,
    message: String,
    quality: QualityEdit,
    script: VecDeque<Action>,
    /// The script waits for this before its next action.
    waiting: Option<Effect>,
    /// The script's `sleep` ends then.
    sleep_until: Option<Instant>,
    /// When the window redraws next by itself (`next_wake`).
    wake_at: Option<Instant>,
    /// The script's error, reported as the command's exit.
    pub error: Option<anyhow::Error>,
    /// (when, scale, ms) of every frame shown: the frame rate, and the summary on exit.
    shown: Vec<(Instant, u32, f64)>,
}

impl App {
    pub fn new(view: View, label: String, requests: Sender<Request>, replies: Receiver<Reply>, script: Vec<Action>) -> App {
        App {
            view,
            label,
            requests,
            replies,
            egui: egui::Context::default(),
            gfx: None,
            on_screen: None,
            in_flight: None,
            failed: None,
            last_motion: None,
            dragging: false,
            full_ms: 0.0,
            wanted_screenshot: false,
            wanted_measure: false,
            message: String::new(),
            quality: QualityEdit::default(),
            script: script.into(),
            waiting: None,
            sleep_until: None,
            wake_at: None,
            error: None,
            shown: Vec::new(),
        }
    }

    fn moving(&self) -> bool {
        self.dragging || self.last_motion.is_some_and(|t| t.elapsed() < SETTLE)
    }

    /// The preview's scale: 1/n per axis so that a frame takes about `PREVIEW_MS`.
    fn preview_scale(&self) -> u32 {
        ((self.full_ms / PREVIEW_MS).sqrt().ceil() as u32).clamp(1, 8)
    }

    /// Ask for the frame the view needs, unless one is being rendered.
    fn ask(&mut self) {
        if self.in_flight.is_some() {
            return;
        }
        let revision = self.view.revision();
        let scale = if self.moving() { self.preview_scale() } else { 1 };
        let (screenshot, measure) = (self.wanted_screenshot && scale == 1, self.wanted_measure && scale == 1);
        let current = self.on_screen.as_ref().is_some_and(|s| s.shown.revision == revision && s.shown.scale <= scale);
        if (current || self.failed == Some(revision)) && !screenshot && !measure {
            return;
        }
        let request = Request { revision, args: self.view.frame_args(), quality: self.view.quality().cloned(), scale, measure, screenshot };
        if self.requests.send(request).is_ok() {
            self.in_flight = Some((revision, scale, Instant::now()));
            (self.wanted_screenshot, self.wanted_measure) = (self.wanted_screenshot && !screenshot, self.wanted_measure && !measure);
        }
    }

    /// Take the render thread's replies: show the newest frame, report failures.
    fn receive(&mut self) {
        while let Ok(reply) = self.replies.try_recv() {
            self.in_flight = None;
            match reply {
                Reply::Shown(shown) => {
                    if shown.scale == 1 && shown.measured.is_none() && shown.saved.is_none() {
                        self.full_ms = shown.ms;
                    }
                    if let Some(s) = &shown.saved {
                        println!("tetvr view: {s}; the same view: {}", self.view.command_line());
                        self.message = s.clone();
                        self.settle(&Effect::Screenshot);
                    }
                    if let Some(m) = shown.measured {
                        println!("tetvr view: against the f64 reference: RMSE {:.3e}, max {:.3e} (reference {:.0} ms); the view: {}", m.rmse, m.max_abs, m.reference_ms, self.view.command_line());
                        self.settle(&Effect::Measure);
                    }
                    self.shown.push((Instant::now(), shown.scale, shown.ms));
                    let image = egui::ColorImage::from_rgba_unmultiplied([shown.width as usize, shown.height as usize], &shown.rgba);
                    let options = egui::TextureOptions::LINEAR;
                    let texture = match self.on_screen.take() {
                        Some(mut s) => {
                            s.texture.set(image, options);
                            s.texture
                        }
                        None => self.egui.load_texture("frame", image, options),
                    };
                    self.on_screen = Some(OnScreen { shown: Shown { rgba: Vec::new(), ..*shown }, texture });
                    self.failed = None;
                }
                Reply::Failed { revision, message } => {
                    self.failed = Some(revision);
                    self.message = message.clone();
                    eprintln!("tetvr view: {message}");
                    if self.waiting.is_some() {
                        self.error = Some(anyhow::anyhow!("the script stopped: {message}"));
                        self.script.clear();
                        self.script.push_back(Action::Quit);
                        self.waiting = None;
                    }
                }
            }
        }
    }

    /// The script's wait for `effect` is over.
    fn settle(&mut self, effect: &Effect) {
        if self.waiting.as_ref() == Some(effect) {
            self.waiting = None;
        }
    }

    /// Run the script's actions up to the next one that waits; true when it asks to quit.
    fn step_script(&mut self) -> bool {
        if self.wait_ready() && !self.moving() {
            self.waiting = None;
        }
        if self.sleep_until.is_some_and(|t| Instant::now() < t) {
            return false;
        }
        self.sleep_until = None;
        while self.waiting.is_none() && self.sleep_until.is_none() {
            let Some(action) = self.script.pop_front() else { return false };
            if let Action::Quality(p) = &action {
                self.quality.follow(p.as_ref());
            }
            match script::apply(&mut self.view, &action) {
                Effect::None => {
                    if matches!(action, Action::Orbit(..) | Action::Pan(..) | Action::Dolly(..)) {
                        self.last_motion = Some(Instant::now());
                    }
                }
                Effect::Quit => return true,
                Effect::Flags(path) => {
                    let text: String = self.view.command_words().iter().map(|w| format!("{w}\n")).collect();
                    if let Err(e) = std::fs::write(&path, text) {
                        self.error = Some(anyhow::anyhow!("{}: cannot write the flags: {e}", path.display()));
                        return true;
                    }
                }
                Effect::Screenshot => {
                    self.wanted_screenshot = true;
                    self.waiting = Some(Effect::Screenshot);
                }
                Effect::Measure => {
                    self.wanted_measure = true;
                    self.waiting = Some(Effect::Measure);
                }
                Effect::Wait => self.waiting = Some(Effect::Wait),
                Effect::Sleep(d) => self.sleep_until = Some(Instant::now() + d),
            }
        }
        false
    }

    fn command(&mut self, command: Command) {
        match command {
            Command::Screenshot => self.wanted_screenshot = true,
            Command::Measure => self.wanted_measure = true,
            Command::PrintFlags => {
                let line = self.view.command_line();
                println!("{line}");
                self.egui.copy_text(line);
                self.message = "the view's render command: printed and copied".into();
            }
            Command::Moved => self.last_motion = Some(Instant::now()),
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        self.receive();
        if self.step_script() {
            event_loop.exit();
            return;
        }
        let Some(mut gfx) = self.gfx.take() else { return };
        let input = gfx.egui_winit.take_egui_input(&gfx.window);
        let fps = self.shown.iter().rev().take_while(|f| f.0.elapsed() <= Duration::from_secs(1)).count() as f64;
        let status = Status {
            label: &self.label,
            adapter: &gfx.adapter,
            on_screen: self.on_screen.as_ref(),
            message: &self.message,
            frames_per_s: fps,
            rendering: self.in_flight.map(|(_, scale, at)| (scale, at.elapsed().as_secs_f64())),
        };
        let (view, quality) = (&mut self.view, &mut self.quality);
        let mut commands = Vec::new();
        let mut dragging = false;
        let output = self.egui.run_ui(input, |ui| {
            let (c, d) = panel::show(ui, view, quality, &status);
            commands = c;
            dragging = d;
        });
        self.dragging = dragging;
        for c in commands {
            self.command(c);
        }
        gfx.egui_winit.handle_platform_output(&gfx.window, output.platform_output);
        let pixels_per_point = output.pixels_per_point;
        let jobs = self.egui.tessellate(output.shapes, pixels_per_point);
        gfx.textures.append(output.textures_delta);
        paint(&mut gfx, &jobs, pixels_per_point);
        self.gfx = Some(gfx);
        self.ask();
        let repaint = output.viewport_output.get(&egui::ViewportId::ROOT).map(|v| v.repaint_delay).unwrap_or(Duration::MAX);
        self.wake_at = self.next_wake(repaint);
        event_loop.set_control_flow(match self.wake_at {
            Some(t) => ControlFlow::WaitUntil(t),
            None => ControlFlow::Wait,
        });
    }

    /// When the window must next redraw by itself: at once while the script has actions to run, when
    /// a sleep ends, when a moving view settles (for its full-resolution frame), when egui asks, and
    /// twice a second while a frame renders (its progress line). A frame that arrives wakes it too, so
    /// it never redraws in a loop while waiting: on a software driver the window's redraws would take
    /// the CPU from the render.
    fn next_wake(&self, repaint: Duration) -> Option<Instant> {
        let now = Instant::now();
        // Due: the view's full-resolution frame (or a screenshot or measurement) is still to be asked
        // for, when the view settles, or at once if it has. Taken from the time, not from `moving()`
        // as `ask` saw it: the view may have settled between the two.
        let settled = self.last_motion.map_or(now, |t| (t + SETTLE).max(now));
        let full_frame_due = self.in_flight.is_none() && (!self.frame_is_final() || self.wanted_screenshot || self.wanted_measure);
        // The script's next action: at once, or for a `wait` whose frame is there, once the view settles.
        let script = match (self.script.is_empty() || self.sleep_until.is_some(), self.waiting.is_none(), self.wait_ready()) {
            (false, true, _) => Some(now),
            (false, false, true) => Some(settled),
            _ => None,
        };
        let egui = (repaint < Duration::from_secs(3600)).then(|| now + repaint);
        let progress = self.in_flight.map(|_| now + Duration::from_millis(500));
        [script, self.sleep_until, full_frame_due.then_some(settled), egui, progress].into_iter().flatten().min()
    }

    /// The script's `wait` has its frame (it ends once the view has also settled).
    fn wait_ready(&self) -> bool {
        self.waiting == Some(Effect::Wait) && self.in_flight.is_none() && self.frame_is_final()
    }

    /// The frame on screen is the view's full-resolution frame, or the view failed to render.
    fn frame_is_final(&self) -> bool {
        let revision = self.view.revision();
        self.failed == Some(revision) || self.on_screen.as_ref().is_some_and(|s| s.shown.revision == revision && s.shown.scale == 1)
    }
}

/// Draw egui's output to the surface.
fn paint(gfx: &mut Gfx, jobs: &[egui::ClippedPrimitive], pixels_per_point: f32) {
    let frame = match gfx.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            gfx.surface.configure(&gfx.device, &gfx.config);
            gfx.window.request_redraw();
            return;
        }
        _ => return,
    };
    for (id, deltas) in gfx.textures.set.drain() {
        for delta in deltas {
            gfx.renderer.update_texture(&gfx.device, &gfx.queue, id, &delta);
        }
    }
    let screen = egui_wgpu::ScreenDescriptor { size_in_pixels: [gfx.config.width, gfx.config.height], pixels_per_point };
    let mut encoder = gfx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("egui") });
    let extra = gfx.renderer.update_buffers(&gfx.device, &gfx.queue, &mut encoder, jobs, &screen);
    let target = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
    {
        let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("egui"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.1, g: 0.1, b: 0.1, a: 1.0 }), store: wgpu::StoreOp::Store },
                depth_slice: None,
            })],
            ..Default::default()
        });
        gfx.renderer.render(&mut pass.forget_lifetime(), jobs, &screen);
    }
    gfx.queue.submit(extra.into_iter().chain([encoder.finish()]));
    gfx.queue.present(frame);
    for id in gfx.textures.free.drain() {
        gfx.renderer.free_texture(&id);
    }
}

/// Open the window and its surface on the adapter that can present to it.
fn open(event_loop: &ActiveEventLoop, egui: &egui::Context, title: &str, size: (u32, u32)) -> anyhow::Result<Gfx> {
    // The image at its own size beside the panel, within a 1600 x 1000 screen.
    let (w, h) = ((size.0 + panel::WIDTH as u32 + 24).min(1600), (size.1 + 130).clamp(820, 1000));
    let attributes = Window::default_attributes().with_title(title).with_inner_size(winit::dpi::LogicalSize::new(w, h));
    let window = Arc::new(event_loop.create_window(attributes).map_err(|e| anyhow::anyhow!("cannot open a window: {e}"))?);
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(event_loop.owned_display_handle())));
    let surface = instance.create_surface(window.clone()).map_err(|e| anyhow::anyhow!("cannot draw into the window: {e}"))?;
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions { compatible_surface: Some(&surface), ..Default::default() }))
        .map_err(|e| anyhow::anyhow!("no GPU adapter can draw into the window ({e}): install a Vulkan driver (Debian: mesa-vulkan-drivers) or use `tetvr render`"))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor { label: Some("tetvr view"), ..Default::default() }))?;
    let caps = surface.get_capabilities(&adapter);
    // egui writes sRGB values: a surface format without sRGB encoding shows them as they are.
    let format = caps.formats.iter().copied().find(|f| !f.is_srgb()).or(caps.formats.first().copied()).ok_or_else(|| anyhow::anyhow!("the window's surface offers no format"))?;
    let inner = window.inner_size();
    let config = wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        format,
        color_space: wgpu::SurfaceColorSpace::Auto,
        width: inner.width.max(1),
        height: inner.height.max(1),
        present_mode: wgpu::PresentMode::AutoVsync,
        desired_maximum_frame_latency: 2,
        alpha_mode: caps.alpha_modes[0],
        view_formats: Vec::new(),
    };
    surface.configure(&device, &config);
    let renderer = egui_wgpu::Renderer::new(&device, format, egui_wgpu::RendererOptions::default());
    let egui_winit = egui_winit::State::new(egui.clone(), egui::ViewportId::ROOT, &window, Some(window.scale_factor() as f32), None, Some(device.limits().max_texture_dimension_2d as usize));
    let adapter = tetvr::gpu::describe_adapter(&adapter.get_info());
    Ok(Gfx { window, surface, device, queue, config, egui_winit, renderer, adapter, textures: Default::default() })
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        panel::install_fonts(&self.egui);
        let title = format!("tetvr view: {}", self.label);
        match open(event_loop, &self.egui, &title, self.view.args().scene.view.size) {
            Ok(gfx) => {
                gfx.window.request_redraw();
                self.gfx = Some(gfx);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(gfx) = self.gfx.as_mut() else { return };
        let response = gfx.egui_winit.on_window_event(&gfx.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                (gfx.config.width, gfx.config.height) = (size.width.max(1), size.height.max(1));
                gfx.surface.configure(&gfx.device, &gfx.config);
                gfx.window.request_redraw();
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ if response.repaint => gfx.window.request_redraw(),
            _ => {}
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, (): ()) {
        if let Some(gfx) = &self.gfx {
            gfx.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let (true, Some(gfx)) = (self.wake_at.is_some_and(|t| t <= Instant::now()), &self.gfx) {
            gfx.window.request_redraw();
        }
    }
}

/// Run the window until it closes (or the script quits), then end the render thread: the window's
/// device and the renderer's are released in order, not torn down by the process's exit under a
/// thread still using the driver (which crashed lavapipe at exit).
pub fn run(mut app: App, event_loop: EventLoop<()>, renderer: std::thread::JoinHandle<()>) -> anyhow::Result<()> {
    let ran = event_loop.run_app(&mut app).map_err(|e| anyhow::anyhow!("the window's event loop failed: {e}"));
    if let Some(line) = frame_summary(&app.shown) {
        eprintln!("tetvr view: {line}");
    }
    let error = app.error.take();
    // Dropping the app closes the request channel: the render thread finishes its frame and ends.
    drop(app);
    let _ = renderer.join();
    ran?;
    match error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// One line on the frames shown: how many at each scale and their times in the render thread.
fn frame_summary(frames: &[(Instant, u32, f64)]) -> Option<String> {
    let mut scales: Vec<u32> = frames.iter().map(|f| f.1).collect();
    scales.sort_unstable();
    scales.dedup();
    let parts: Vec<String> = scales
        .iter()
        .map(|&s| {
            let mut ms: Vec<f64> = frames.iter().filter(|f| f.1 == s).map(|f| f.2).collect();
            ms.sort_by(f64::total_cmp);
            let what = if s == 1 { "at full resolution".to_string() } else { format!("previews at 1/{s}") };
            format!("{} {what} (median {:.1} ms, fastest {:.1}, slowest {:.1})", ms.len(), ms[ms.len() / 2], ms[0], ms[ms.len() - 1])
        })
        .collect();
    (!parts.is_empty()).then(|| format!("frames shown: {}", parts.join(", ")))
}
