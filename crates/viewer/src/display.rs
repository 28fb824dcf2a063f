//! How an image of luminance becomes pixels: false colour in mag/arcsec² (skyglow-output's colour
//! map, so the window and the exported PNG agree), a tone-mapped luminance view, or the sky's
//! colour from the lamp spectra (skyglow-output's `colour_tone_map`, the `--colour-png` one).

use skyglow_core::Image;
use skyglow_core::products::colour::BandValues;
use skyglow_model::units::{cd_m2_to_mag_arcsec2, mag_arcsec2_to_cd_m2};
use skyglow_output::{MagnitudeRange, colour_tone_map, magma};

/// The ways of showing the sky.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DisplayMode {
    /// mag/arcsec² of the artificial light, in skyglow-output's false-colour map.
    FalseColour,
    /// Luminance, tone-mapped to grey (Reinhard's x / (1 + x) after an exposure).
    ToneMapped,
    /// The colour of the light (linear sRGB from the lamp spectra and the spectral atmosphere),
    /// brightness logarithmic over a magnitude range, as `skyglow render --colour-png`.
    Colour,
}

impl DisplayMode {
    /// Every mode, in the order the window lists them.
    pub const ALL: [DisplayMode; 3] = [
        DisplayMode::FalseColour,
        DisplayMode::ToneMapped,
        DisplayMode::Colour,
    ];

    /// The label in the window.
    pub fn label(self) -> &'static str {
        match self {
            DisplayMode::FalseColour => "false colour (mag/arcsec²)",
            DisplayMode::ToneMapped => "luminance (tone-mapped)",
            DisplayMode::Colour => "colour (lamp spectra)",
        }
    }

    /// The name used in the screenshot's sidecar.
    pub fn name(self) -> &'static str {
        match self {
            DisplayMode::FalseColour => "false-colour",
            DisplayMode::ToneMapped => "tone-mapped",
            DisplayMode::Colour => "colour",
        }
    }

    /// The mode called `name` (as [`DisplayMode::name`] gives it).
    pub fn from_name(name: &str) -> Option<DisplayMode> {
        DisplayMode::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// Display settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplaySettings {
    /// The mode.
    pub mode: DisplayMode,
    /// False colour: fit the range to each image (the core's `MagnitudeRange::covering`).
    pub auto_range: bool,
    /// False colour: the range when it is not automatic.
    pub range: MagnitudeRange,
    /// Tone map: exposure in stops relative to the automatic exposure.
    pub exposure_ev: f64,
}

impl Default for DisplaySettings {
    fn default() -> Self {
        DisplaySettings {
            mode: DisplayMode::FalseColour,
            auto_range: true,
            range: MagnitudeRange {
                bright: 17.0,
                faint: 24.0,
            },
            exposure_ev: 0.0,
        }
    }
}

/// Colour of pixels that do not look at the sky (transparent: the panel shows through).
pub const OFF_SKY: [u8; 4] = [0, 0, 0, 0];

/// The colour of `mag_arcsec2` in `range`: skyglow-output's false-colour map, the PNG's own.
pub fn colour_of_mag(mag_arcsec2: f64, range: MagnitudeRange) -> [u8; 3] {
    magma((range.faint - mag_arcsec2) / (range.faint - range.bright))
}

/// How an image was mapped to colours, for the legend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scale {
    /// False colour over this range.
    Magnitudes(MagnitudeRange),
    /// Tone map: display value x / (1 + x) of x = luminance · `exposure_per_cd_m2`.
    ToneMap {
        /// The exposure, 1 / (cd/m²).
        exposure_per_cd_m2: f64,
    },
    /// Colour: brightness logarithmic over this range (`colour_tone_map`), hue the light's own.
    Colour(MagnitudeRange),
}

impl Scale {
    /// Luminance (cd/m²) shown at display level `t` in (0, 1) of a tone map.
    pub fn tone_map_luminance(exposure_per_cd_m2: f64, t: f64) -> f64 {
        t / (1.0 - t) / exposure_per_cd_m2
    }
}

/// The exposure that puts the log-average luminance of the sky at 0.18 (Reinhard et al. 2002).
pub fn auto_exposure(image: &Image) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for (l, sky) in image.luminance_cd_m2.iter().zip(&image.in_sky) {
        if *sky && *l > 0.0 {
            sum += f64::from(*l).ln();
            n += 1;
        }
    }
    if n == 0 {
        return 1.0;
    }
    0.18 / (sum / n as f64).exp()
}

/// Pixels sampled for the automatic range: the core sorts every sky pixel, which takes the
/// window tens of milliseconds on a large view; a regular sample of this many finds the same
/// whole-magnitude range.
const RANGE_SAMPLES: usize = 20_000;

/// The core's `MagnitudeRange::covering` of a regular sample of `image` (all of a small one).
pub fn covering_range(image: &Image) -> MagnitudeRange {
    let n = image.luminance_cd_m2.len();
    let step = n.div_ceil(RANGE_SAMPLES).max(1);
    if step == 1 {
        return MagnitudeRange::covering(image);
    }
    let sample = Image {
        width: n.div_ceil(step),
        height: 1,
        luminance_cd_m2: image
            .luminance_cd_m2
            .iter()
            .step_by(step)
            .copied()
            .collect(),
        in_sky: image.in_sky.iter().step_by(step).copied().collect(),
    };
    MagnitudeRange::covering(&sample)
}

/// The magnitude range of false colour and colour: fitted to `image`, or the fixed one.
fn range_of(image: &Image, settings: &DisplaySettings) -> MagnitudeRange {
    if settings.auto_range {
        covering_range(image)
    } else {
        settings.range
    }
}

/// A colour frame as RGBA pixels: `bands` (one per pixel of `image`, its photopic luminance)
/// through skyglow-output's `colour_tone_map` over the display's range; `None` for the bands
/// shows the luminance alone as grey light (while the colour frame is on its way).
pub fn colourize_colour(
    image: &Image,
    bands: Option<&[BandValues]>,
    settings: &DisplaySettings,
) -> (Vec<u8>, Scale) {
    let range = range_of(image, settings);
    let mut rgba = Vec::with_capacity(image.luminance_cd_m2.len() * 4);
    for (i, (l, sky)) in image.luminance_cd_m2.iter().zip(&image.in_sky).enumerate() {
        if !*sky {
            rgba.extend_from_slice(&OFF_SKY);
            continue;
        }
        let y = f64::from(*l);
        let rgb = match bands.and_then(|b| b.get(i)) {
            Some(b) => b.linear_srgb(),
            None => [y; 3],
        };
        let [r, g, b] = colour_tone_map(y, rgb, range);
        rgba.extend_from_slice(&[r, g, b, 255]);
    }
    (rgba, Scale::Colour(range))
}

/// The grey the colour mode draws white light of brightness `t` in [0, 1] of `range` with (for
/// the legend): `colour_tone_map` of the luminance there.
pub fn colour_legend_grey(t: f64, range: MagnitudeRange) -> u8 {
    let y = mag_arcsec2_to_cd_m2(range.faint - t * (range.faint - range.bright));
    colour_tone_map(y, [y; 3], range)[0]
}

/// The image as RGBA pixels (row-major, top-left first) and the scale used.
pub fn colourize(image: &Image, settings: &DisplaySettings) -> (Vec<u8>, Scale) {
    let mut rgba = Vec::with_capacity(image.luminance_cd_m2.len() * 4);
    match settings.mode {
        DisplayMode::Colour => colourize_colour(image, None, settings),
        DisplayMode::FalseColour => {
            let range = range_of(image, settings);
            for (l, sky) in image.luminance_cd_m2.iter().zip(&image.in_sky) {
                if !*sky {
                    rgba.extend_from_slice(&OFF_SKY);
                    continue;
                }
                let [r, g, b] = match cd_m2_to_mag_arcsec2(f64::from(*l)) {
                    Some(m) => colour_of_mag(m, range),
                    None => magma(0.0),
                };
                rgba.extend_from_slice(&[r, g, b, 255]);
            }
            (rgba, Scale::Magnitudes(range))
        }
        DisplayMode::ToneMapped => {
            let exposure = auto_exposure(image) * 2f64.powf(settings.exposure_ev);
            for (l, sky) in image.luminance_cd_m2.iter().zip(&image.in_sky) {
                if !*sky {
                    rgba.extend_from_slice(&OFF_SKY);
                    continue;
                }
                let v = tone_map(f64::from(*l) * exposure);
                rgba.extend_from_slice(&[v, v, v, 255]);
            }
            (
                rgba,
                Scale::ToneMap {
                    exposure_per_cd_m2: exposure,
                },
            )
        }
    }
}

/// Reinhard's x / (1 + x), then sRGB-like gamma 1/2.2, to 8 bits.
pub fn tone_map(x: f64) -> u8 {
    let v = if x > 0.0 { x / (1.0 + x) } else { 0.0 };
    (v.powf(1.0 / 2.2) * 255.0).round().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp_image() -> Image {
        Image {
            width: 4,
            height: 1,
            luminance_cd_m2: vec![1e-4, 1e-3, 1e-2, 0.0],
            in_sky: vec![true, true, true, false],
        }
    }

    fn luma(p: &[u8]) -> f64 {
        0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2])
    }

    #[test]
    fn the_palette_runs_from_dark_to_bright_as_the_cores_png() {
        let lumas: Vec<f64> = (0..=10)
            .map(|i| luma(&magma(f64::from(i) / 10.0)))
            .collect();
        assert!(lumas.windows(2).all(|w| w[1] > w[0]), "{lumas:?}");
        assert!(lumas[0] < 10.0 && lumas[10] > 200.0, "{lumas:?}");
    }

    #[test]
    fn brighter_sky_is_drawn_brighter_in_both_modes() {
        for mode in DisplayMode::ALL {
            let settings = DisplaySettings {
                mode,
                ..DisplaySettings::default()
            };
            let (rgba, _) = colourize(&ramp_image(), &settings);
            let l: Vec<f64> = rgba.chunks(4).map(luma).collect();
            assert!(l[0] < l[1] && l[1] < l[2], "{mode:?}: {l:?}");
            assert_eq!(&rgba[12..16], &OFF_SKY, "below the horizon is transparent");
        }
    }

    #[test]
    fn the_colour_mode_shows_the_lights_hue_and_grey_while_the_bands_are_on_their_way() {
        use skyglow_core::products::colour::BANDS;
        let image = ramp_image();
        // A wide fixed range: no channel of these saturated colours is clipped at 1.
        let settings = DisplaySettings {
            mode: DisplayMode::Colour,
            auto_range: false,
            range: MagnitudeRange {
                bright: -24.0,
                faint: 24.0,
            },
            ..DisplaySettings::default()
        };
        // X, Y, Z of orange (sodium-like) light and of bluish-white light, at each pixel's Y.
        let light = |y: f32, xyz: [f64; 3]| {
            let mut b = [0.0; BANDS];
            b[..3].copy_from_slice(&xyz.map(|v| v * f64::from(y)));
            BandValues(b)
        };
        let orange: Vec<BandValues> = image
            .luminance_cd_m2
            .iter()
            .map(|&y| light(y, [1.25, 1.0, 0.15]))
            .collect();
        let blue: Vec<BandValues> = image
            .luminance_cd_m2
            .iter()
            .map(|&y| light(y, [0.95, 1.0, 1.25]))
            .collect();
        let (o, scale) = colourize_colour(&image, Some(&orange), &settings);
        let (b, _) = colourize_colour(&image, Some(&blue), &settings);
        let (g, _) = colourize(&image, &settings);
        for p in 0..3 {
            let (o, b, g) = (
                &o[4 * p..4 * p + 4],
                &b[4 * p..4 * p + 4],
                &g[4 * p..4 * p + 4],
            );
            assert!(o[0] > o[2] && b[2] > b[0], "orange {o:?}, blue {b:?}");
            assert!(g[0] == g[1] && g[1] == g[2], "grey {g:?}");
        }
        let l: Vec<f64> = o.chunks(4).map(luma).collect();
        assert!(l[0] < l[1] && l[1] < l[2], "brighter is brighter: {l:?}");
        assert_eq!(&o[12..16], &OFF_SKY);
        // The legend's grey is the grey light's colour.
        let Scale::Colour(range) = scale else {
            panic!("the colour mode's scale: {scale:?}")
        };
        let mag = cd_m2_to_mag_arcsec2(f64::from(image.luminance_cd_m2[1])).expect("light");
        let t = (range.faint - mag) / (range.faint - range.bright);
        assert_eq!(colour_legend_grey(t, range), g[4]);
    }

    #[test]
    fn the_sampled_range_matches_the_cores_on_a_large_image() {
        let (w, h) = (400, 300);
        let luminance: Vec<f32> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                1e-5 * (1.0 + 0.05 * x + 0.02 * y).powi(2)
            })
            .collect();
        let image = Image {
            width: w,
            height: h,
            luminance_cd_m2: luminance,
            in_sky: vec![true; w * h],
        };
        assert_eq!(covering_range(&image), MagnitudeRange::covering(&image));
    }

    #[test]
    fn tone_map_legend_inverts_the_tone_map() {
        let exposure = 250.0;
        let l = Scale::tone_map_luminance(exposure, 0.5);
        assert!(
            (l * exposure - 1.0).abs() < 1e-12,
            "x / (1 + x) = 0.5 at x = 1"
        );
    }
}
