//! The window's loop: input in, frames out. Rendering runs on a thread of its own so that the
//! window keeps answering while a frame is made; the loop asks for a quick preview while the
//! mouse moves the view and for each rung of the refinement ladder while it rests, and shows
//! a frame only if it is of the view as it now is.

use super::look::{Action, EnvChoice, Look, HELP};
use super::orbit::{sphere, Orbit};
use super::{free_name, ladder, ViewArgs, DEFAULT_SPP};
use crate::overlay::{draw_lines_bottom, pack, upscale, RED, WHITE};
use crate::scene_args::{guides, prepare};
use crate::{display, Ctx};
use anyhow::{anyhow, Context, Result};
use minifb::{Key, MouseButton, MouseMode, Window, WindowOptions};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};
use tessera::io::scene::{SceneDescription, UpAxis};
use tessera::output::{ColorSpace, Rgb8Frame};
use tessera::render::RenderSettings;
use tessera::scene::{DrawList, PlacedCamera};
use tessera::texture::Environment;

/// Largest window the viewer opens at first (the scene's size is scaled down to fit).
const MAX_START: (u32, u32) = (1600, 1000);
/// A preview while the view moves should take about this long (ms); it is made at a lower
/// resolution when a full-resolution frame takes longer.
const PREVIEW_MS: f64 = 30.0;
/// How often `--watch` looks at the input's modification time.
const WATCH_EVERY: Duration = Duration::from_millis(250);
/// How long a message stays on screen (errors stay until the next good load).
const NOTE_FOR: Duration = Duration::from_secs(4);

/// One frame to make.
struct Job {
    /// The view it is of: frames of older views are dropped.
    view: u64,
    draw: Arc<DrawList>,
    camera: PlacedCamera,
    settings: RenderSettings,
    color_space: ColorSpace,
    /// The preview's pixel size in window pixels (1: full resolution).
    scale: u32,
}

/// A frame made.
struct Done {
    view: u64,
    frame: Result<Rgb8Frame, String>,
    ms: f64,
    spp: u32,
    scale: u32,
}

/// The frame on screen and what it is.
struct Shown {
    frame: Rgb8Frame,
    /// The view it shows (older views stay up while a newer one is made).
    view: u64,
    spp: u32,
    /// 1: full resolution; k: a preview of k × k window pixels per frame pixel.
    scale: u32,
    ms: f64,
}

/// The scene with the look's environment and guides, and its bounds.
fn draw_for(
    scene: &SceneDescription,
    look: &Look,
    sky: Option<&Arc<Environment>>,
    up: UpAxis,
) -> DrawList {
    let mut draw = scene.draw.clone();
    draw.environment = match look.env {
        EnvChoice::Own => scene.draw.environment.clone(),
        EnvChoice::Sky => sky.cloned(),
        EnvChoice::Off => None,
    };
    let extra = guides(&draw, up, look.grid, look.axes);
    draw.lines.extend(extra);
    draw
}

/// Keys as they are typed, gathered by the window's input callback: every press counts,
/// however short (polling the key state once a frame would miss a tap between two frames).
#[derive(Default)]
struct Typed(std::rc::Rc<std::cell::RefCell<Vec<char>>>);

impl minifb::InputCallback for Typed {
    fn add_char(&mut self, c: u32) {
        if let Some(c) = char::from_u32(c).filter(|c| !c.is_control()) {
            self.0.borrow_mut().push(c);
        }
    }

    /// The keys that type no character: F1, F12 and Escape, as the private codes
    /// `Look::key` takes.
    fn set_key_state(&mut self, key: Key, down: bool) {
        let code = match key {
            Key::F1 => '\u{f1}',
            Key::F12 => '\u{f12}',
            Key::Escape => '\u{1b}',
            _ => return,
        };
        if down {
            self.0.borrow_mut().push(code);
        }
    }
}

fn modified(path: Option<&std::path::Path>) -> Option<SystemTime> {
    std::fs::metadata(path?).and_then(|m| m.modified()).ok()
}

pub(super) fn run(args: ViewArgs, ctx: &Ctx) -> Result<()> {
    // The guides are the viewer's to draw (keys g and a), on top of the scene as loaded.
    let scene_args = &args.scene;
    let mut scene = prepare(scene_args, ctx, false, false)?;
    let (grid, axes) = (scene.output.grid, scene.output.axes);
    let target_spp = scene_args
        .spp
        .unwrap_or(DEFAULT_SPP.max(scene.settings.spp));
    let levels = ladder(target_spp);

    let (mut width, mut height) = (scene.settings.width, scene.settings.height);
    let fit = (MAX_START.0 as f32 / width as f32)
        .min(MAX_START.1 as f32 / height as f32)
        .min(1.0);
    (width, height) = (
        ((width as f32 * fit) as u32).max(1),
        ((height as f32 * fit) as u32).max(1),
    );
    let name = args
        .scene
        .input
        .as_deref()
        .map_or("the demo".to_string(), display);
    let mut window = Window::new(
        &format!("tessera view — {name}"),
        width as usize,
        height as usize,
        WindowOptions {
            resize: true,
            ..WindowOptions::default()
        },
    )
    .map_err(|e| {
        anyhow!(
            "cannot open a window: {e} (no display? `tessera render` writes images without one)"
        )
    })?;
    window.set_target_fps(60);
    let typed = Typed::default();
    let keys = typed.0.clone();
    window.set_input_callback(Box::new(typed));

    let (job_tx, job_rx) = mpsc::channel::<Job>();
    let (done_tx, done_rx) = mpsc::channel::<Done>();
    std::thread::spawn(move || {
        while let Ok(mut job) = job_rx.recv() {
            // Only the newest request matters.
            while let Ok(newer) = job_rx.try_recv() {
                job = newer;
            }
            let t = Instant::now();
            let mut frame = Rgb8Frame::default();
            let result = tessera::render::render_rgb8_into(
                &job.draw,
                &job.camera,
                &job.settings,
                job.color_space,
                None,
                &mut frame,
            );
            let done = Done {
                view: job.view,
                frame: result.map(|_| frame).map_err(|e| format!("{e:#}")),
                ms: t.elapsed().as_secs_f64() * 1e3,
                spp: job.settings.spp,
                scale: job.scale,
            };
            if done_tx.send(done).is_err() {
                break;
            }
        }
    });

    let mut look = Look::of(
        &scene.settings,
        scene.draw.environment.is_some(),
        grid,
        axes,
    );
    let mut sky: Option<Arc<Environment>> = None;
    let up_axis = scene_args
        .up_axis
        .or(scene.controls.up_axis)
        .unwrap_or_default();
    let mut draw = Arc::new(draw_for(&scene, &look, sky.as_ref(), up_axis));
    let start_camera = scene.camera.clone();
    let mut orbit = Orbit::from_camera(&start_camera, draw.bounds(), up_axis);
    // The scene's own camera, shown as it is (orthographic, say) until the view is moved.
    let mut moved = false;

    let mut view: u64 = 0;
    let mut level = 0usize;
    let mut in_flight = false;
    let mut failed: Option<u64> = None;
    let mut full_ms: Option<f64> = None;
    let mut shown: Option<Shown> = None;
    let mut pixels: Vec<u32> = Vec::new();
    let mut note: Option<(String, u32, Option<Instant>)> = None;
    let mut save_pending = false;
    let mut last_mouse: Option<(f32, f32)> = None;
    let mut moving_until = Instant::now();
    let mut watched = modified(args.scene.input.as_deref());
    let mut last_watch = Instant::now();
    let mut dirty_overlay = true;

    while window.is_open() {
        let mut changed = false;
        let mut look_changed = false;
        // The window's size is the frame's.
        let (w, h) = window.get_size();
        let (w, h) = ((w as u32).max(1), (h as u32).max(1));
        if (w, h) != (width, height) {
            (width, height) = (w, h);
            changed = true;
        }
        // Mouse: turn with the left button, pan with the right or middle one (or shift).
        let shift = window.is_key_down(Key::LeftShift) || window.is_key_down(Key::RightShift);
        let pos = window.get_mouse_pos(MouseMode::Pass);
        let left = window.get_mouse_down(MouseButton::Left);
        let pan =
            window.get_mouse_down(MouseButton::Right) || window.get_mouse_down(MouseButton::Middle);
        if let (Some((x, y)), true) = (pos, left || pan) {
            if let Some((x0, y0)) = last_mouse {
                let (dx, dy) = (x - x0, y - y0);
                if dx != 0.0 || dy != 0.0 {
                    if pan || shift {
                        orbit.pan(dx, dy, height as f32);
                    } else {
                        orbit.turn(dx, dy, height as f32);
                    }
                    changed = true;
                    moved = true;
                    moving_until = Instant::now() + Duration::from_millis(150);
                }
            }
            last_mouse = Some((x, y));
        } else {
            last_mouse = None;
        }
        if let Some((_, dy)) = window.get_scroll_wheel() {
            if dy != 0.0 {
                orbit.zoom(dy.signum());
                changed = true;
                moved = true;
                moving_until = Instant::now() + Duration::from_millis(150);
            }
        }
        // Keys.
        let pressed: Vec<char> = keys.borrow_mut().drain(..).collect();
        for c in pressed {
            match look.key(c) {
                Action::None => {}
                Action::Redraw => look_changed = true,
                Action::Overlay => dirty_overlay = true,
                Action::Reset => {
                    orbit = Orbit::from_camera(&start_camera, draw.bounds(), up_axis);
                    moved = false;
                    changed = true;
                }
                Action::Save => {
                    save_pending = true;
                    note = Some(("saving when refined …".into(), WHITE, None));
                    dirty_overlay = true;
                }
                Action::Print => {
                    println!("{}", orbit.as_options());
                    note = Some((orbit.as_options(), WHITE, Some(Instant::now())));
                    dirty_overlay = true;
                }
                Action::Quit => return Ok(()),
            }
        }
        // --watch: reload a changed input, keeping the view and the look.
        if args.watch && last_watch.elapsed() >= WATCH_EVERY {
            last_watch = Instant::now();
            let now = modified(args.scene.input.as_deref());
            if now != watched {
                watched = now;
                match prepare(scene_args, ctx, false, false) {
                    Ok(s) => {
                        scene = s;
                        look.has_own_env = scene.draw.environment.is_some();
                        look_changed = true;
                        eprintln!("reloaded {name}");
                        note = Some((format!("reloaded {name}"), WHITE, Some(Instant::now())));
                    }
                    Err(e) => {
                        eprintln!("error: {e:#}");
                        note = Some((format!("{e:#}"), RED, None));
                    }
                }
                dirty_overlay = true;
            }
        }
        if look_changed {
            if look.env == EnvChoice::Sky && sky.is_none() {
                let mut warnings = Vec::new();
                let env = tessera::io::scene::environment_from_image(
                    "sky",
                    1.0,
                    &ctx.limits,
                    &mut warnings,
                )?;
                sky = Some(Arc::new(env));
            }
            draw = Arc::new(draw_for(&scene, &look, sky.as_ref(), up_axis));
            (orbit.center, orbit.radius) = sphere(draw.bounds());
            changed = true;
        }
        if changed {
            view += 1;
            level = 0;
            failed = None;
        }
        // Frames made.
        while let Ok(done) = done_rx.try_recv() {
            in_flight = false;
            let current = done.view == view;
            match done.frame {
                Ok(frame) => {
                    if current && done.scale == 1 {
                        if done.spp == 1 {
                            full_ms = Some(done.ms);
                        }
                        level += 1;
                    }
                    // A frame of a view already left is still shown while the view moves,
                    // unless a newer one is up.
                    if shown.as_ref().is_none_or(|s| done.view >= s.view) {
                        shown = Some(Shown {
                            frame,
                            view: done.view,
                            spp: done.spp,
                            scale: done.scale,
                            ms: done.ms,
                        });
                        dirty_overlay = true;
                    }
                }
                Err(e) if current => {
                    failed = Some(view);
                    save_pending = false;
                    note = Some((e, RED, None));
                    dirty_overlay = true;
                }
                Err(_) => {}
            }
        }
        // The next frame to ask for: a preview while moving, else the ladder's next rung.
        if !in_flight && failed != Some(view) {
            let moving = Instant::now() < moving_until;
            let request = if moving {
                let scale =
                    full_ms.map_or(1, |ms| ((ms / PREVIEW_MS).sqrt().ceil() as u32).clamp(1, 8));
                let fresh = shown.as_ref().is_some_and(|s| s.view == view);
                (!fresh).then_some((1, scale))
            } else {
                levels.get(level).map(|&spp| (spp, 1))
            };
            if let Some((spp, scale)) = request {
                let mut settings = look.apply(&scene.settings);
                settings.width = width.div_ceil(scale);
                settings.height = height.div_ceil(scale);
                settings.spp = spp;
                let camera = if moved {
                    orbit.camera()
                } else {
                    start_camera.clone()
                };
                let job = Job {
                    view,
                    draw: draw.clone(),
                    camera,
                    settings,
                    color_space: scene.color_space,
                    scale,
                };
                in_flight = job_tx.send(job).is_ok();
            }
        }
        // A save waits for the view as it is, refined to the ladder's top.
        if save_pending {
            if let Some(Shown {
                frame,
                view: v,
                spp,
                scale: 1,
                ..
            }) = &shown
            {
                if *v == view && level >= levels.len() {
                    save_pending = false;
                    let path = free_name(&args.output);
                    let message = match tessera::output::write_rgb8_quality(
                        frame,
                        &path,
                        ctx.clobber,
                        tessera::output::JPEG_QUALITY,
                    )
                    .with_context(|| format!("cannot write {}", display(&path)))
                    {
                        Ok(()) => {
                            let m = format!(
                                "saved {} ({}×{}, {spp} spp)",
                                display(&path),
                                frame.width,
                                frame.height
                            );
                            eprintln!("{m}");
                            (m, WHITE, Some(Instant::now()))
                        }
                        Err(e) => {
                            eprintln!("error: {e:#}");
                            (format!("{e:#}"), RED, Some(Instant::now()))
                        }
                    };
                    note = Some(message);
                    dirty_overlay = true;
                }
            }
        }
        if let Some((_, _, Some(t))) = &note {
            if t.elapsed() > NOTE_FOR {
                note = None;
                dirty_overlay = true;
            }
        }
        // Show the frame with the text over it, or just keep the window answering.
        if dirty_overlay {
            if let Some(Shown {
                frame,
                spp,
                scale,
                ms,
                ..
            }) = &shown
            {
                pack(&frame.rgb, &mut pixels);
                let (fw, fh) = (frame.width as usize, frame.height as usize);
                let (ow, oh) = (
                    (fw * *scale as usize).min(width as usize),
                    (fh * *scale as usize).min(height as usize),
                );
                let mut buf = if *scale == 1 {
                    std::mem::take(&mut pixels)
                } else {
                    upscale(&pixels, fw, fh, *scale as usize, ow, oh)
                };
                let [first, second] = look.status(*ms, frame.width, frame.height, *spp);
                let mut lines = vec![(first, WHITE), (second, WHITE)];
                if let Some((text, color, _)) = &note {
                    lines.push((text.clone(), *color));
                }
                if look.help {
                    lines.extend(HELP.iter().rev().map(|l| (l.to_string(), WHITE)));
                }
                draw_lines_bottom(&mut buf, ow, &lines);
                window
                    .update_with_buffer(&buf, ow, oh)
                    .map_err(|e| anyhow!("cannot show the frame: {e}"))?;
                pixels = buf;
                dirty_overlay = false;
                continue;
            }
        }
        window.update();
    }
    Ok(())
}
