//! The bench's ladder: every method at a ladder of its settings, timed on whole frames and
//! compared with a tight-tolerance reference render, pixel by pixel.

use rayon::prelude::*;
use skyglow_core::Cpu;
use skyglow_core::job::render_sky;
use skyglow_core::render::compare::{ERROR_FLOOR_CD_M2, ErrorStats};
use skyglow_core::render::{Image, never_cancelled, no_progress};
use skyglow_core::{Camera, Frame, Sky};
use skyglow_model::methods::{
    FastParams, Method, PaperParams, ReferenceParams, UniformParams, UpperEnd,
};
use std::sync::Arc;
use std::time::Instant;

/// Which pixels are compared.
#[derive(Debug, Clone, PartialEq)]
pub struct PixelSet {
    /// Indices into the image, row-major.
    pub indices: Vec<usize>,
    /// Every k-th pixel in x and y (1 = all).
    pub stride: usize,
}

impl PixelSet {
    /// Every sky pixel of a width × height image of `camera`, or every `stride`-th in x and y.
    pub fn stratified(camera: &Camera, width: usize, height: usize, stride: usize) -> Self {
        let stride = stride.max(1);
        let offset = stride / 2;
        let mut indices = Vec::new();
        for y in (offset..height).step_by(stride) {
            for x in (offset..width).step_by(stride) {
                if camera
                    .direction(x, y, width, height)
                    .is_some_and(|d| d.is_above_horizon())
                {
                    indices.push(y * width + x);
                }
            }
        }
        PixelSet { indices, stride }
    }
}

/// One rung of a method's ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The method's name.
    pub method: &'static str,
    /// The setting, in words.
    pub label: String,
    /// The method with that setting.
    pub value: Method,
    /// Whether this is the paper's own published setting.
    pub paper_setting: bool,
}

/// The ladder of settings for every method (`quick`: a short one for CI).
pub fn ladder(quick: bool) -> Vec<Setting> {
    let mut out = Vec::new();
    let uniform_counts: &[usize] = if quick {
        &[30, 120]
    } else {
        &[10, 30, 100, 300, 1000]
    };
    for &n in uniform_counts {
        out.push(Setting {
            method: "uniform",
            label: format!("{n} samples, D/20"),
            value: Method::Uniform(UniformParams {
                samples: n,
                ..UniformParams::default()
            }),
            paper_setting: n == 30,
        });
    }
    if !quick {
        for &n in &[100usize, 1000] {
            // The same sample counts spread over the paper's range (to 60 km of height).
            out.push(Setting {
                method: "uniform",
                label: format!("{n} samples to h = 60 km"),
                value: Method::Uniform(UniformParams {
                    samples: n,
                    spread_to: Some(UpperEnd::HeightKm(60.0)),
                    ..UniformParams::default()
                }),
                paper_setting: false,
            });
        }
    }
    let thresholds: &[f64] = if quick {
        &[0.30]
    } else {
        &[0.50, 0.30, 0.10, 0.03]
    };
    for &t in thresholds {
        for horizon in [true, false] {
            if quick && !horizon {
                continue;
            }
            out.push(Setting {
                method: "paper",
                label: format!(
                    "{:.0}% test, horizon rule {}",
                    t * 100.0,
                    if horizon { "on" } else { "off" }
                ),
                value: Method::Paper(PaperParams {
                    threshold: t,
                    horizon_rule: horizon,
                    ..PaperParams::default()
                }),
                paper_setting: horizon && (t - 0.30).abs() < 1e-9,
            });
        }
    }
    out.push(Setting {
        method: "paper",
        label: "30% test, horizon rule on, unsplit midpoints dropped (the literal reading)".into(),
        value: Method::Paper(PaperParams {
            midpoint_kept: false,
            ..PaperParams::default()
        }),
        paper_setting: false,
    });
    if !quick {
        out.push(Setting {
            method: "paper",
            label: "30% test, range 1.45 D (the baseline's)".into(),
            value: Method::Paper(PaperParams {
                upper_end: UpperEnd::DistanceMultiple(1.45),
                ..PaperParams::default()
            }),
            paper_setting: false,
        });
    }
    let reference_tols: &[f64] = if quick { &[1e-3] } else { &[1e-2, 1e-3, 1e-4] };
    for &t in reference_tols {
        out.push(Setting {
            method: "reference",
            label: format!("rel_tol {t:e}"),
            value: Method::Reference(ReferenceParams { rel_tol: t }),
            paper_setting: false,
        });
    }
    let fast_tols: &[f64] = if quick {
        &[0.05, 0.01]
    } else {
        &[0.1, 0.05, 0.02, 0.01, 0.003, 0.001, 3e-4]
    };
    for &t in fast_tols {
        out.push(Setting {
            method: "fast",
            label: format!("tolerance {t}"),
            value: Method::Fast(FastParams { tolerance: t }),
            paper_setting: false,
        });
    }
    out
}

/// The measurements of one setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The setting.
    pub setting: Setting,
    /// Median seconds per whole frame (tables built inside the frame).
    pub seconds: f64,
    /// Frames timed (after one warm-up frame when the frame is short).
    pub runs: usize,
    /// Integrand evaluations per sky pixel (table building included).
    pub evaluations_per_pixel: f64,
    /// Errors against the reference.
    pub errors: ErrorStats,
}

/// What every setting is measured on: the sky, the frame, the compared pixels and the reference's
/// values at them.
#[derive(Debug, Clone, Copy)]
pub struct Target<'a> {
    /// The sky.
    pub sky: &'a Arc<Sky>,
    /// The whole frame rendered.
    pub frame: Frame,
    /// The pixels compared.
    pub pixels: &'a PixelSet,
    /// The reference at `pixels`, cd/m².
    pub reference: &'a [f64],
}

impl Target<'_> {
    /// The measurement of `setting` from one of its frames (`image`, with `evaluations` in all)
    /// and its frame times, seconds.
    pub fn measurement(
        &self,
        setting: &Setting,
        image: &Image,
        evaluations: u64,
        mut times: Vec<f64>,
    ) -> Measurement {
        times.sort_by(f64::total_cmp);
        let test: Vec<f64> = self
            .pixels
            .indices
            .iter()
            .map(|&i| f64::from(image.luminance_cd_m2[i]))
            .collect();
        let sky_pixels = image.in_sky.iter().filter(|&&s| s).count().max(1);
        Measurement {
            setting: setting.clone(),
            seconds: times[times.len() / 2],
            runs: times.len(),
            evaluations_per_pixel: evaluations as f64 / sky_pixels as f64,
            errors: ErrorStats::compare(&test, self.reference, ERROR_FLOOR_CD_M2),
        }
    }

    /// Time `setting` (median of `max_runs` frames after a warm-up, or one frame when a frame
    /// takes longer than `long_frame_s`) and compare it with the reference.
    pub fn measure(&self, setting: &Setting, max_runs: usize, long_frame_s: f64) -> Measurement {
        let (image, evaluations, first) = timed_frame(self.sky, &self.frame, &setting.value);
        let mut times = Vec::new();
        if first < long_frame_s {
            for _ in 0..max_runs.max(1) {
                times.push(timed_frame(self.sky, &self.frame, &setting.value).2);
            }
        } else {
            times.push(first);
        }
        self.measurement(setting, &image, evaluations, times)
    }
}

/// Render `frame` with `method` on the CPU, timed, tables built inside the timing.
pub fn timed_frame(sky: &Arc<Sky>, frame: &Frame, method: &Method) -> (Image, u64, f64) {
    let start = Instant::now();
    let cpu = Cpu::because("the bench times the CPU");
    let (rendered, _) = render_sky(&cpu, sky, method, frame, &no_progress, &never_cancelled)
        .expect("a CPU render that is never cancelled ends");
    (
        rendered.image,
        rendered.evaluations,
        start.elapsed().as_secs_f64(),
    )
}

/// The luminance of `pixels` of a width × height `camera` image with `method`, in parallel, and
/// the integrand evaluations it took.
pub fn render_pixels(
    sky: &Sky,
    camera: &Camera,
    width: usize,
    height: usize,
    method: &Method,
    pixels: &PixelSet,
) -> (Vec<f64>, u64) {
    let evaluated: Vec<(f64, u64)> = pixels
        .indices
        .par_iter()
        .map(|&i| {
            camera
                .direction(i % width, i / width, width, height)
                .map(|d| {
                    let e = sky.eval(d, method);
                    (e.luminance_cd_m2, e.evaluations)
                })
                .unwrap_or((0.0, 0))
        })
        .collect();
    let evaluations = evaluated.iter().map(|e| e.1).sum();
    (evaluated.into_iter().map(|e| e.0).collect(), evaluations)
}
