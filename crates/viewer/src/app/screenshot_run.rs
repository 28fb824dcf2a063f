//! The screenshot runs (`--screenshot`, `--exit-after-render`): wait for the full-resolution
//! frame, let it settle, capture the window, save it with its sidecar, and report the outcome
//! (and close) as the command line asked.

use super::ViewerApp;
use crate::screenshot::{self, Sidecar};
use crate::state::MessageKind;
use eframe::egui::{self, ColorImage};
use std::sync::{Arc, Mutex};
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ShotPhase {
    /// Waiting for the full-resolution frame of the current view.
    Waiting,
    /// It is on screen; let a few frames be painted first.
    Settling(u32),
    /// Asked egui for the screenshot.
    Requested,
    /// Finished.
    Done,
}

type Captured = Arc<Mutex<Option<Arc<ColorImage>>>>;

pub(super) struct ShotJob {
    phase: ShotPhase,
    started: Instant,
    captured: Captured,
    sidecar: Option<Sidecar>,
}

impl ShotJob {
    /// A run waiting for the full-resolution frame, its timeout counted from now.
    pub(super) fn new() -> Self {
        ShotJob {
            phase: ShotPhase::Waiting,
            started: Instant::now(),
            captured: Arc::default(),
            sidecar: None,
        }
    }
}

impl ViewerApp {
    pub(super) fn screenshot_step(&mut self, ctx: &egui::Context) {
        let Some(mut job) = self.shot.take() else {
            return;
        };
        ctx.request_repaint();
        if job.phase != ShotPhase::Done && job.started.elapsed() > self.options.timeout {
            self.finish(
                ctx,
                Err(format!(
                    "no full-resolution frame within {} s",
                    self.options.timeout.as_secs()
                )),
            );
            job.phase = ShotPhase::Done;
        }
        match job.phase {
            ShotPhase::Waiting => {
                if self.current_frame_is_final() && !self.state.render.image_changed {
                    job.phase = ShotPhase::Settling(0);
                }
            }
            ShotPhase::Settling(n) if n < 3 => job.phase = ShotPhase::Settling(n + 1),
            ShotPhase::Settling(_) => match &self.options.screenshot {
                None => {
                    self.finish(ctx, Ok("the full-resolution frame is on screen".into()));
                    job.phase = ShotPhase::Done;
                }
                Some(_) => {
                    job.sidecar = self.sidecar(ctx);
                    let captured = job.captured.clone();
                    let repaint = ctx.clone();
                    ctx.request_screenshot(move |image| {
                        if let Ok(mut slot) = captured.lock() {
                            *slot = Some(image);
                        }
                        repaint.request_repaint();
                    });
                    job.phase = ShotPhase::Requested;
                }
            },
            ShotPhase::Requested => {
                let image = job.captured.lock().ok().and_then(|mut slot| slot.take());
                if let (Some(image), Some(plan)) = (image, self.options.screenshot.clone()) {
                    let result = match &mut job.sidecar {
                        Some(sidecar) => {
                            sidecar.image_size = image.size;
                            let rgba: Vec<u8> =
                                image.pixels.iter().flat_map(|c| c.to_array()).collect();
                            screenshot::save(&plan, image.size, &rgba, sidecar)
                        }
                        None => Err("the sky view was not drawn".into()),
                    };
                    self.finish(ctx, result);
                    job.phase = ShotPhase::Done;
                }
            }
            ShotPhase::Done => {}
        }
        self.shot = Some(job);
    }

    fn finish(&mut self, ctx: &egui::Context, result: Result<String, String>) {
        match &result {
            Ok(m) => self.state.push_message(MessageKind::Info, m.clone()),
            Err(m) => self.state.push_message(MessageKind::Error, m.clone()),
        }
        if let Ok(mut slot) = self.options.outcome.lock() {
            *slot = Some(result);
        }
        if self.options.exit_after_render {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn sidecar(&self, ctx: &egui::Context) -> Option<Sidecar> {
        let (rect, _) = self.sky?;
        let shown = self.state.render.shown.as_ref()?;
        let plan = self.options.screenshot.as_ref()?;
        let ppp = ctx.pixels_per_point();
        let rect_px = [
            f64::from(rect.min.x * ppp),
            f64::from(rect.min.y * ppp),
            f64::from(rect.width() * ppp),
            f64::from(rect.height() * ppp),
        ];
        let scene = self.state.scene();
        let found = screenshot::bright_and_opposite(scene, shown);
        let (bright_city, toward, away) = match found {
            Some((name, [t, a])) => (Some(name), Some(t.locate(rect_px)), Some(a.locate(rect_px))),
            None => (None, None, None),
        };
        Some(Sidecar {
            screenshot: plan.path.display().to_string(),
            image_size: [0, 0],
            pixels_per_point: ppp,
            sky_rect: rect_px,
            camera: self.state.view.kind.name().to_string(),
            display: self.state.display.mode.name().to_string(),
            method: shown.method.clone(),
            backend: shown.backend.clone(),
            renderer: self.options.renderer.clone(),
            scene: self.state.scene_name().to_string(),
            frame_size: [shown.image.width, shown.image.height],
            render_ms: shown.render_time.as_secs_f64() * 1e3,
            since_request_ms: shown.since_request.as_secs_f64() * 1e3,
            bright_city,
            toward,
            away,
            ui_frames: self.timing.frames,
            ui_longest_frame_ms: self.timing.longest_ui.as_secs_f64() * 1e3,
            ui_longest_gap_ms: self.timing.longest_gap.as_secs_f64() * 1e3,
        })
    }
}
