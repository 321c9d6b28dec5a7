//! The winit window: a surface refreshed at the screen's rate (FIFO presentation), window-level
//! keys and mouse orbiting, everything else forwarded to the [`WindowApp`].

use super::frame::FrameRenderer;
use super::gpu::{self, Gpu};
use super::offscreen::check_size;
use super::{Camera, DroneVisual, RenderError, RenderOptions, Scene};
use glam::Vec3;
use std::ffi::OsString;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// The message of [`RenderError::NoDisplay`].
pub const DISPLAY_HINT: &str =
    "no display: set DISPLAY or WAYLAND_DISPLAY, or render offscreen with `swarmcade record`";

/// What a window shows and how it reacts: the game side of [`run_window`]. The renderer asks
/// for the drones at each displayed instant and never calls back into the game otherwise.
pub trait WindowApp {
    /// The window title.
    fn title(&self) -> String;
    /// The drones at `now` (seconds since the window opened, wall clock) and the app's overlay
    /// lines (planning time, misses, tree size, hidden drones, input latency, …). Called once per
    /// displayed frame, at the screen's refresh rate.
    fn scene(&mut self, now: f64) -> (Vec<DroneVisual>, Vec<String>);
    /// How long the window took to draw the frame it just showed (acquire, encode, submit,
    /// present; seconds), after each frame.
    fn drawn(&mut self, _seconds: f64) {}
    /// A key press not handled by the window: "Left", "Right", "Up", "Down", "Space", "Enter",
    /// "Backspace", "A".."Z", "0".."9" (P for pause and R for restart arrive here too).
    fn key(&mut self, key: &str);
    /// The display's bounds, which the audience camera frames.
    fn bounds(&self) -> (Vec3, Vec3);
}

/// Whether the environment `get` describes has a display (`DISPLAY` or `WAYLAND_DISPLAY` set
/// and not empty).
pub fn display_in(get: impl Fn(&str) -> Option<OsString>) -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|k| get(k).is_some_and(|v| !v.is_empty()))
}

/// Whether this process can open a window (see [`display_in`]).
pub fn display_available() -> bool {
    display_in(|k| std::env::var_os(k))
}

/// Opens a window and runs `app` in it until the user quits. Keys handled here: Escape or Q
/// quit, H toggles dark (hidden) drones, F1 or Tab toggles the stats overlay (the app's lines
/// plus fps), C returns to the audience camera; dragging with the mouse orbits the camera and the
/// wheel zooms. All other keys go to [`WindowApp::key`].
///
/// Fails fast with [`RenderError::NoDisplay`] when there is no display.
pub fn run_window(app: Box<dyn WindowApp>, options: RenderOptions) -> Result<(), RenderError> {
    if !display_available() {
        return Err(RenderError::NoDisplay);
    }
    let mut builder = EventLoop::builder();
    // Allow a window from a thread other than the main one (tests run on worker threads).
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        use winit::platform::x11::EventLoopBuilderExtX11;
        builder.with_any_thread(true);
    }
    let event_loop = builder.build().map_err(|e| RenderError::Window {
        detail: e.to_string(),
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut handler = Handler {
        app,
        options,
        state: None,
        error: None,
        start: Instant::now(),
        last_frame: None,
        fps: 0.0,
        show_overlay: false,
        orbit: None,
        drag: None,
        cursor: None,
    };
    event_loop
        .run_app(&mut handler)
        .map_err(|e| RenderError::Window {
            detail: e.to_string(),
        })?;
    match handler.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Orbit camera parameters.
#[derive(Copy, Clone, Debug)]
struct Orbit {
    target: Vec3,
    distance: f32,
    yaw: f32,
    pitch: f32,
}

struct WindowState {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    frame: FrameRenderer,
    _instance: wgpu::Instance,
}

struct Handler {
    app: Box<dyn WindowApp>,
    options: RenderOptions,
    state: Option<WindowState>,
    error: Option<RenderError>,
    start: Instant,
    last_frame: Option<Instant>,
    fps: f64,
    show_overlay: bool,
    orbit: Option<Orbit>,
    drag: Option<(f64, f64)>,
    cursor: Option<(f64, f64)>,
}

/// The name [`WindowApp::key`] gets for a key, if it has one.
fn key_name(key: &Key) -> Option<String> {
    let named = |n: &str| Some(n.to_string());
    match key {
        Key::Named(NamedKey::ArrowLeft) => named("Left"),
        Key::Named(NamedKey::ArrowRight) => named("Right"),
        Key::Named(NamedKey::ArrowUp) => named("Up"),
        Key::Named(NamedKey::ArrowDown) => named("Down"),
        Key::Named(NamedKey::Space) => named("Space"),
        Key::Named(NamedKey::Enter) => named("Enter"),
        Key::Named(NamedKey::Escape) => named("Escape"),
        Key::Named(NamedKey::Tab) => named("Tab"),
        Key::Named(NamedKey::Backspace) => named("Backspace"),
        Key::Named(NamedKey::F1) => named("F1"),
        Key::Character(s) => {
            let mut chars = s.chars();
            match (chars.next(), chars.next()) {
                (Some(' '), None) => named("Space"),
                (Some(c), None) if c.is_ascii_alphanumeric() => {
                    Some(c.to_ascii_uppercase().to_string())
                }
                _ => None,
            }
        }
        _ => None,
    }
}

impl Handler {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: RenderError) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<WindowState, RenderError> {
        let window_error = |e: &dyn std::fmt::Display| RenderError::Window {
            detail: e.to_string(),
        };
        let attributes = Window::default_attributes()
            .with_title(self.app.title())
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 720.0));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| window_error(&e))?,
        );
        let candidates = gpu::backend_candidates();
        for &backends in &candidates {
            let desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
                event_loop.owned_display_handle(),
            ));
            let instance = gpu::instance(backends, desc);
            let Ok(surface) = instance.create_surface(Arc::clone(&window)) else {
                continue;
            };
            let Some(gpu) = Gpu::on(&instance, Some(&surface)) else {
                continue;
            };
            let gpu = gpu?;
            let caps = surface.get_capabilities(&gpu.adapter);
            let Some(&first) = caps.formats.first() else {
                continue;
            };
            let format = caps
                .formats
                .iter()
                .copied()
                .find(|f| f.is_srgb())
                .unwrap_or(first);
            let size = window.inner_size();
            let (width, height) = (size.width.max(1), size.height.max(1));
            let max = gpu.device.limits().max_texture_dimension_2d;
            check_size(width, height, max)?;
            let config = wgpu::SurfaceConfiguration {
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                format,
                color_space: Default::default(),
                width,
                height,
                present_mode: wgpu::PresentMode::Fifo,
                desired_maximum_frame_latency: 2,
                alpha_mode: caps
                    .alpha_modes
                    .first()
                    .copied()
                    .unwrap_or(wgpu::CompositeAlphaMode::Auto),
                view_formats: vec![],
            };
            surface.configure(&gpu.device, &config);
            let frame = FrameRenderer::new(&gpu, format, width, height, self.options);
            gpu.take_error()?;
            return Ok(WindowState {
                window,
                surface,
                config,
                gpu,
                frame,
                _instance: instance,
            });
        }
        Err(RenderError::NoAdapter {
            tried: gpu::describe(&candidates),
        })
    }

    fn camera(&self) -> Camera {
        match self.orbit {
            Some(o) => Camera::orbit(o.target, o.distance, o.yaw, o.pitch),
            None => {
                let (lo, hi) = self.app.bounds();
                Camera::audience(lo, hi)
            }
        }
    }

    /// The orbit state, starting from the audience view around the display's centre.
    fn orbit_mut(&mut self) -> &mut Orbit {
        if self.orbit.is_none() {
            let (lo, hi) = self.app.bounds();
            let target = (lo + hi) * 0.5;
            let audience = Camera::audience(lo, hi);
            let (distance, yaw, pitch) = Camera { target, ..audience }.orbit_params();
            self.orbit = Some(Orbit {
                target,
                distance: distance.max(5.0),
                yaw,
                pitch,
            });
        }
        self.orbit.as_mut().expect("set above")
    }

    fn key(&mut self, event_loop: &ActiveEventLoop, name: &str, repeat: bool) {
        match name {
            "Escape" | "Q" if !repeat => event_loop.exit(),
            "H" if !repeat => {
                self.options.show_dark = !self.options.show_dark;
                if let Some(s) = &mut self.state {
                    s.frame.set_options(self.options);
                }
            }
            "F1" | "Tab" if !repeat => self.show_overlay = !self.show_overlay,
            "C" if !repeat => self.orbit = None,
            "Escape" | "Q" | "H" | "F1" | "Tab" | "C" => {}
            _ => self.app.key(name),
        }
    }

    fn redraw(&mut self) -> Result<(), RenderError> {
        let now = Instant::now();
        if let Some(last) = self.last_frame {
            let dt = now.duration_since(last).as_secs_f64().max(1e-6);
            self.fps = if self.fps == 0.0 {
                1.0 / dt
            } else {
                self.fps * 0.9 + 0.1 / dt
            };
            if let Some(s) = &mut self.state {
                s.frame.set_frame_interval(dt);
            }
        }
        self.last_frame = Some(now);
        let t = now.duration_since(self.start).as_secs_f64();
        let (drones, lines) = self.app.scene(t);
        let drawing = Instant::now();
        let drawn = self.draw(drones, lines);
        self.app.drawn(drawing.elapsed().as_secs_f64());
        drawn
    }

    /// Draws one frame: the drones with the overlay's `lines` (and the window's own, when
    /// the overlay is on).
    fn draw(
        &mut self,
        drones: Vec<DroneVisual>,
        mut lines: Vec<String>,
    ) -> Result<(), RenderError> {
        let camera = self.camera();
        let show_overlay = self.show_overlay;
        let fps = self.fps;
        let options = self.options;
        let Some(s) = &mut self.state else {
            return Ok(());
        };
        if show_overlay {
            let hidden = drones.iter().filter(|d| d.color.is_dark()).count();
            lines.push(format!(
                "fps {fps:.1}  dark drones {hidden} ({})",
                if options.show_dark { "shown" } else { "hidden" }
            ));
            lines.push(s.gpu.describe_adapter());
            lines.push("Esc quit  H dark  Tab stats  C camera  drag orbit".into());
        } else {
            lines.clear();
        }
        let texture = match s.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                s.surface.configure(&s.gpu.device, &s.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                return s.gpu.take_error().and(Err(RenderError::Window {
                    detail: "the surface texture could not be acquired".into(),
                }));
            }
        };
        let view = texture
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = s.gpu.device.create_command_encoder(&Default::default());
        let scene = Scene {
            drones: &drones,
            camera,
            overlay: &lines,
        };
        s.frame.encode(&s.gpu, &mut encoder, &view, &scene)?;
        s.gpu.queue.submit([encoder.finish()]);
        s.window.pre_present_notify();
        s.gpu.queue.present(texture);
        s.gpu.take_error()
    }
}

impl ApplicationHandler for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(state) => {
                state.window.request_redraw();
                self.state = Some(state);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(s) = &mut self.state
                    && size.width > 0
                    && size.height > 0
                {
                    let max = s.gpu.device.limits().max_texture_dimension_2d;
                    let (w, h) = (size.width.min(max), size.height.min(max));
                    s.config.width = w;
                    s.config.height = h;
                    s.surface.configure(&s.gpu.device, &s.config);
                    s.frame.resize(&s.gpu.device, w, h);
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                if event.state == ElementState::Pressed
                    && let Some(name) = key_name(&event.logical_key)
                {
                    self.key(event_loop, &name, event.repeat);
                }
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.drag = match state {
                    ElementState::Pressed => self.cursor,
                    ElementState::Released => None,
                };
            }
            WindowEvent::CursorMoved { position, .. } => {
                let p = (position.x, position.y);
                if let Some((x0, y0)) = self.drag {
                    let (dx, dy) = ((p.0 - x0) as f32, (p.1 - y0) as f32);
                    let o = self.orbit_mut();
                    o.yaw -= dx * 0.25;
                    o.pitch = (o.pitch + dy * 0.25).clamp(-5.0, 85.0);
                    self.drag = Some(p);
                }
                self.cursor = Some(p);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                let o = self.orbit_mut();
                o.distance = (o.distance * 0.9f32.powf(lines)).clamp(3.0, 5000.0);
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw() {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(s) = &self.state {
            s.window.request_redraw();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_check_reads_both_variables() {
        assert!(!display_in(|_| None));
        assert!(!display_in(|_| Some(OsString::new())));
        assert!(display_in(
            |k| (k == "WAYLAND_DISPLAY").then(|| "wayland-0".into())
        ));
        assert!(display_in(|k| (k == "DISPLAY").then(|| ":99".into())));
        assert_eq!(RenderError::NoDisplay.to_string(), DISPLAY_HINT);
    }

    #[test]
    fn key_names() {
        assert_eq!(key_name(&Key::Character("a".into())).as_deref(), Some("A"));
        assert_eq!(key_name(&Key::Character("7".into())).as_deref(), Some("7"));
        assert_eq!(
            key_name(&Key::Named(NamedKey::ArrowLeft)).as_deref(),
            Some("Left")
        );
        assert_eq!(
            key_name(&Key::Named(NamedKey::Space)).as_deref(),
            Some("Space")
        );
        assert_eq!(key_name(&Key::Character("é".into())), None);
    }
}
