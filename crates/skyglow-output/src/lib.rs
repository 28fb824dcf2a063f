//! # skyglow-output
//!
//! skyglow's pictures, apart from the model: the false-colour map of mag/arcsec² (public, so that
//! the viewer's window and the exported PNG draw the same colours), the false-colour PNG with its
//! legend, PNG writing and the font that legends and plots are drawn with. The luminance itself
//! (OpenEXR) is written by `skyglow_core::render::output`.

pub mod names;

use skyglow_core::OutputError;
use skyglow_core::render::Image;
use skyglow_core::render::output::{check_image, write_atomically};
use skyglow_model::units::cd_m2_to_mag_arcsec2;
use std::path::Path;

/// Matplotlib's "magma" colour map, sampled at 9 stops (dark to bright).
const MAGMA: [[f32; 3]; 9] = [
    [0.0, 0.0, 4.0],
    [28.0, 16.0, 68.0],
    [79.0, 18.0, 123.0],
    [129.0, 37.0, 129.0],
    [181.0, 54.0, 122.0],
    [229.0, 80.0, 100.0],
    [251.0, 135.0, 97.0],
    [254.0, 194.0, 135.0],
    [252.0, 253.0, 191.0],
];

/// The false-colour map: the colour of brightness `t` in [0, 1] (1 = brightest, 0 = faintest),
/// linear between the stops of matplotlib's "magma".
pub fn magma(t: f64) -> [u8; 3] {
    let x = t.clamp(0.0, 1.0) * (MAGMA.len() - 1) as f64;
    let i = (x.floor() as usize).min(MAGMA.len() - 2);
    let f = (x - i as f64) as f32;
    let mut rgb = [0u8; 3];
    for (c, out) in rgb.iter_mut().enumerate() {
        *out = (MAGMA[i][c] * (1.0 - f) + MAGMA[i + 1][c] * f).round() as u8;
    }
    rgb
}

/// The mag/arcsec² range of a false-colour map: bright end and faint end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagnitudeRange {
    /// Brightest level (smallest magnitude), drawn brightest.
    pub bright: f64,
    /// Faintest level, drawn black.
    pub faint: f64,
}

impl MagnitudeRange {
    /// A range that covers the image from its brightest 0.1 % to its faintest 0.5 % of sky pixels,
    /// in whole magnitudes, from 4 to 10 mag wide.
    pub fn covering(image: &Image) -> Self {
        let mut mags: Vec<f64> = image
            .luminance_cd_m2
            .iter()
            .zip(&image.in_sky)
            .filter(|(_, s)| **s)
            .filter_map(|(l, _)| cd_m2_to_mag_arcsec2(*l as f64))
            .collect();
        if mags.is_empty() {
            return MagnitudeRange {
                bright: 16.0,
                faint: 26.0,
            };
        }
        mags.sort_by(f64::total_cmp);
        let bright = mags[(mags.len() as f64 * 0.001) as usize].floor();
        let faint = mags[((mags.len() as f64 * 0.995) as usize).min(mags.len() - 1)]
            .ceil()
            .clamp(bright + 4.0, bright + 10.0);
        MagnitudeRange { bright, faint }
    }
}

/// Whether the font of plots, legends and labels ([`register_font`]) has a glyph for `c`.
fn font_has_glyph(c: char) -> bool {
    use ab_glyph::Font;
    static FONT: std::sync::OnceLock<Option<ab_glyph::FontRef<'static>>> =
        std::sync::OnceLock::new();
    FONT.get_or_init(|| ab_glyph::FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).ok())
        .as_ref()
        .is_some_and(|font| font.glyph_id(c).0 != 0)
}

/// `text` as a picture draws it: characters the font lacks shown by their code points
/// ([`names::display_text`]), not as boxes.
pub fn drawable_text(text: &str) -> String {
    names::display_text(text, font_has_glyph).into_owned()
}

/// Register the font that plots and legends are drawn with (once).
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// A name to draw on a picture, pointing at a point of the image.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The text.
    pub text: String,
    /// Where it points, image pixels (x right, y down; continuous, as `Camera::position`).
    pub x: f64,
    /// See `x`.
    pub y: f64,
}

/// Text of labels, pixels.
const LABEL_FONT_PX: u32 = 12;

/// Where label `text` of size (w, h) goes for a point at (x, y): a tick from the point and the
/// text centred on it (kept inside the image's width), `row` lines above the point (0, 1, 2), or
/// below it for negative rows (−1, −2, −3: where there is no room above, as at the top of an
/// all-sky picture).
fn label_box(x: f64, y: f64, (w, h): (u32, u32), row: i32, image_w: u32) -> [i32; 4] {
    let line = h as i32 + 2;
    let left = (x.round() as i32 - w as i32 / 2).clamp(0, image_w.saturating_sub(w) as i32);
    if row >= 0 {
        let bottom = y.round() as i32 - 6 - row * line;
        [left, bottom - h as i32, left + w as i32, bottom]
    } else {
        let top = y.round() as i32 + 6 + (-row - 1) * line;
        [left, top, left + w as i32, top + h as i32]
    }
}

/// The rows a label tries, in order: above the point, then below it.
const LABEL_ROWS: [i32; 6] = [0, 1, 2, -1, -2, -3];

fn overlaps(a: &[i32; 4], b: &[i32; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// Draw `labels` on an RGB buffer `width` wide holding an image of `image_w` × `image_h`: the
/// first label first, each a tick and its text, one to three rows up to avoid the labels already
/// drawn (or below the point, where there is no room above), left out if it still overlaps one
/// or leaves the image. The indices of those drawn.
fn draw_labels(
    buffer: &mut [u8],
    (width, height): (u32, u32),
    (image_w, image_h): (u32, u32),
    labels: &[Label],
) -> Vec<usize> {
    use plotters::prelude::*;
    register_font();
    let root = BitMapBackend::with_buffer(buffer, (width, height)).into_drawing_area();
    let style = ("sans-serif", LABEL_FONT_PX).into_font().color(&WHITE);
    let tick = RGBColor(120, 220, 255);
    let mut boxes: Vec<[i32; 4]> = Vec::new();
    let mut drawn = Vec::new();
    for (i, label) in labels.iter().enumerate() {
        let text = drawable_text(&label.text);
        let Ok(size) = root.estimate_text_size(&text, &style) else {
            continue;
        };
        let place = LABEL_ROWS
            .iter()
            .map(|&row| (row, label_box(label.x, label.y, size, row, image_w)))
            .find(|(_, b)| {
                b[1] >= 0 && b[3] <= image_h as i32 && boxes.iter().all(|o| !overlaps(o, b))
            });
        let Some((_, b)) = place else {
            continue;
        };
        let (x, y) = (label.x.round() as i32, label.y.round() as i32);
        let end = if b[3] <= y { b[3] + 1 } else { b[1] - 1 };
        let _ = root.draw(&PathElement::new(vec![(x, y), (x, end)], tick));
        let _ = root.draw(&Text::new(text, (b[0], b[1]), style.clone()));
        boxes.push(b);
        drawn.push(i);
    }
    let _ = root.present();
    drawn
}

/// Draw `image` in false colour (mag/arcsec² of the artificial light alone) with a legend, as RGB.
pub fn false_colour_rgb(image: &Image, range: MagnitudeRange, title: &str) -> (Vec<u8>, u32, u32) {
    false_colour_rgb_labelled(image, range, title, &[]).0
}

/// [`false_colour_rgb`] with `labels` drawn on the image (most important first; see
/// [`Label`]); also the indices of the labels drawn (one that would overlap another in every row
/// it may take is left out).
pub fn false_colour_rgb_labelled(
    image: &Image,
    range: MagnitudeRange,
    title: &str,
    labels: &[Label],
) -> ((Vec<u8>, u32, u32), Vec<usize>) {
    let (mut buffer, total_w, total_h) = false_colour_base(image, range, title);
    let size = (image.width as u32, image.height as u32);
    let drawn = draw_labels(&mut buffer, (total_w, total_h), size, labels);
    ((buffer, total_w, total_h), drawn)
}

fn false_colour_base(image: &Image, range: MagnitudeRange, title: &str) -> (Vec<u8>, u32, u32) {
    use plotters::prelude::*;
    register_font();
    let legend = 110u32;
    let (w, h) = (image.width as u32, image.height as u32);
    let total_w = w + legend;
    let total_h = h.max(160);
    let mut buffer = vec![0u8; (total_w * total_h * 3) as usize];
    for y in 0..image.height {
        for x in 0..image.width {
            let i = y * image.width + x;
            let rgb = if !image.in_sky[i] {
                [40, 40, 40]
            } else {
                match cd_m2_to_mag_arcsec2(image.luminance_cd_m2[i] as f64) {
                    Some(m) => magma((range.faint - m) / (range.faint - range.bright)),
                    None => magma(0.0),
                }
            };
            let o = ((y as u32 * total_w + x as u32) * 3) as usize;
            buffer[o..o + 3].copy_from_slice(&rgb);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (total_w, total_h)).into_drawing_area();
        let (_, panel) = root.split_horizontally(w);
        let _ = panel.fill(&RGBColor(24, 24, 24));
        let bar_top = 34i32;
        let bar_bottom = total_h as i32 - 24;
        let bar_x = 12i32;
        let bar_w = 22i32;
        for py in bar_top..bar_bottom {
            let t = 1.0 - (py - bar_top) as f64 / (bar_bottom - bar_top) as f64;
            let [r, g, b] = magma(t);
            let _ = panel.draw(&Rectangle::new(
                [(bar_x, py), (bar_x + bar_w, py + 1)],
                RGBColor(r, g, b).filled(),
            ));
        }
        let style = ("sans-serif", 13).into_font().color(&WHITE);
        let _ = panel.draw(&Text::new("mag/arcsec²", (6, 6), style.clone()));
        let small = ("sans-serif", 11)
            .into_font()
            .color(&RGBColor(200, 200, 200));
        let _ = panel.draw(&Text::new(title.to_string(), (6, 20), small));
        let span = range.faint - range.bright;
        let step = if span > 12.0 { 2.0 } else { 1.0 };
        let mut m = range.bright;
        while m <= range.faint + 1e-9 {
            let t = (range.faint - m) / span;
            let py = bar_bottom - (t * (bar_bottom - bar_top) as f64) as i32;
            let _ = panel.draw(&PathElement::new(
                vec![(bar_x + bar_w, py), (bar_x + bar_w + 5, py)],
                WHITE,
            ));
            let _ = panel.draw(&Text::new(
                format!("{m:.0}"),
                (bar_x + bar_w + 8, py - 6),
                style.clone(),
            ));
            m += step;
        }
        let _ = root.present();
    }
    (buffer, total_w, total_h)
}

/// Write the false-colour PNG of `image` (see [`false_colour_rgb`]).
pub fn write_false_colour_png(
    path: &Path,
    image: &Image,
    range: MagnitudeRange,
    title: &str,
) -> Result<(), OutputError> {
    write_false_colour_png_labelled(path, image, range, title, &[], &[]).map(|_| ())
}

/// Write the false-colour PNG of `image` with `labels` (see [`false_colour_rgb_labelled`]) and
/// `text` (see [`write_png_rgb_with_text`]); the indices of the labels drawn.
pub fn write_false_colour_png_labelled(
    path: &Path,
    image: &Image,
    range: MagnitudeRange,
    title: &str,
    labels: &[Label],
    text: &[(&str, String)],
) -> Result<Vec<usize>, OutputError> {
    check_image(path, image)?;
    let ((rgb, w, h), drawn) = false_colour_rgb_labelled(image, range, title, labels);
    let mut text = text.to_vec();
    text.push(("Title", title.to_string()));
    write_png_rgb_with_text(path, &rgb, w, h, &text)?;
    Ok(drawn)
}

/// Write an RGB8 buffer as a PNG.
pub fn write_png_rgb(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), OutputError> {
    write_png_rgb_with_text(path, rgb, width, height, &[])
}

/// Text longer than this goes into its chunk compressed (a plan lists every city).
const COMPRESS_TEXT_BYTES: usize = 1024;

/// Write an RGB8 buffer as a PNG with `text` as international text chunks (iTXt: UTF-8, so that
/// names in any script survive), each keyword `skyglow.NAME` as in the EXR's attributes, and a
/// `Software` chunk. A keyword that PNG cannot hold (1 to 79 Latin-1 characters) is refused.
pub fn write_png_rgb_with_text(
    path: &Path,
    rgb: &[u8],
    width: u32,
    height: u32,
    text: &[(&str, String)],
) -> Result<(), OutputError> {
    let mut chunks = vec![png::text_metadata::ITXtChunk::new(
        "Software",
        concat!("skyglow ", env!("CARGO_PKG_VERSION")),
    )];
    for (name, value) in text {
        let keyword = match *name {
            "Title" | "Comment" | "Description" => name.to_string(),
            _ => format!("skyglow.{name}"),
        };
        let mut chunk = png::text_metadata::ITXtChunk::new(keyword, value.clone());
        if value.len() > COMPRESS_TEXT_BYTES {
            chunk.compress_text().map_err(|e| OutputError::Write {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        }
        chunks.push(chunk);
    }
    write_atomically(path, |w| {
        let mut info = png::Info::with_size(width, height);
        info.color_type = png::ColorType::Rgb;
        info.bit_depth = png::BitDepth::Eight;
        info.utf8_text = chunks;
        let encoder = png::Encoder::with_info(w, info).map_err(|e| e.to_string())?;
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())
    })
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(linear: f64) -> f64 {
    let v = linear.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The tone map of the colour PNG, for one pixel of luminance `y_cd_m2` and linear sRGB `rgb`
/// (in the cd/m² scale of Y): the pixel's brightness is logarithmic in its luminance over `range`
/// (the false-colour PNG's range: the faint end black, the bright end white), its chromaticity is
/// the light's own (rgb / Y), scaled down as a whole where a channel would pass 1 (so hues stay),
/// then sRGB-encoded. Night-sky light is far too faint for a linear picture: a logarithmic
/// brightness shows the domes and the zenith at once, as the eye adapting to each would.
pub fn colour_tone_map(y_cd_m2: f64, rgb: [f64; 3], range: MagnitudeRange) -> [u8; 3] {
    let Some(mag) = cd_m2_to_mag_arcsec2(y_cd_m2) else {
        return [0, 0, 0];
    };
    let brightness = ((range.faint - mag) / (range.faint - range.bright)).clamp(0.0, 1.0);
    let mut c = rgb.map(|v| v / y_cd_m2 * brightness);
    let peak = c.iter().cloned().fold(0.0, f64::max);
    if peak > 1.0 {
        c = c.map(|v| v / peak);
    }
    c.map(|v| (srgb_encode(v) * 255.0).round() as u8)
}

/// Write the colour PNG of an image: `rgb` is its linear sRGB (three values per pixel, the
/// cd/m² scale of the image's luminance), tone-mapped by [`colour_tone_map`] over the image's
/// [`MagnitudeRange::covering`]; pixels off the sky are dark grey, as in the false-colour PNG.
pub fn write_colour_png(path: &Path, image: &Image, rgb: &[[f32; 3]]) -> Result<(), OutputError> {
    write_colour_png_with_text(path, image, rgb, &[])
}

/// [`write_colour_png`] with `text` chunks ([`write_png_rgb_with_text`]).
pub fn write_colour_png_with_text(
    path: &Path,
    image: &Image,
    rgb: &[[f32; 3]],
    text: &[(&str, String)],
) -> Result<(), OutputError> {
    check_image(path, image)?;
    if rgb.len() != image.luminance_cd_m2.len() {
        return Err(OutputError::BadImage {
            path: path.display().to_string(),
            message: "the colour channels are not of the image's size".to_string(),
        });
    }
    let range = MagnitudeRange::covering(image);
    let mut buffer = Vec::with_capacity(rgb.len() * 3);
    for ((y, c), in_sky) in image.luminance_cd_m2.iter().zip(rgb).zip(&image.in_sky) {
        let pixel = if *in_sky {
            colour_tone_map(f64::from(*y), c.map(f64::from), range)
        } else {
            [40, 40, 40]
        };
        buffer.extend_from_slice(&pixel);
    }
    write_png_rgb_with_text(path, &buffer, image.width as u32, image.height as u32, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The labels' font draws Latin, Greek and Cyrillic; a name in another script is drawn by
    /// its code points, never as boxes.
    #[test]
    fn a_label_in_a_script_the_font_lacks_is_drawn_by_its_code_points() {
        for name in ["Kēōkea", "Sáric", "Москва", "Αθήνα"] {
            assert_eq!(drawable_text(name), name);
        }
        assert_eq!(drawable_text("東京"), "[U+6771 U+4EAC]");
        // Ubuntu Light has "à" but not "ộ".
        assert_eq!(drawable_text("Hà Nội"), "Hà N[U+1ED9]i");
        assert!(drawable_text("القاهرة").starts_with("[U+0627"));
    }

    /// The columns of the image part where a label's white text was drawn.
    fn ink_columns(rgb: &[u8], total_w: u32, image_w: u32, image_h: u32) -> Vec<u32> {
        (0..image_w)
            .filter(|&x| {
                (0..image_h).any(|y| {
                    let o = ((y * total_w + x) * 3) as usize;
                    // White text on the dark sky (the tick is cyan: little red).
                    rgb[o] > 150 && rgb[o + 1] > 150 && rgb[o + 2] > 150
                })
            })
            .collect()
    }

    fn dark(width: usize, height: usize) -> Image {
        Image {
            width,
            height,
            luminance_cd_m2: vec![0.0; width * height],
            in_sky: vec![true; width * height],
        }
    }

    #[test]
    fn a_label_is_drawn_centred_on_its_point_and_overlapping_ones_are_left_out() {
        let image = dark(400, 100);
        let range = MagnitudeRange {
            bright: 16.0,
            faint: 26.0,
        };
        let labels = [
            Label {
                text: "Tucson".into(),
                x: 120.0,
                y: 99.0,
            },
            Label {
                text: "Phoenix".into(),
                x: 300.0,
                y: 99.0,
            },
        ];
        let ((rgb, w, _), drawn) = false_colour_rgb_labelled(&image, range, "t", &labels[..1]);
        assert_eq!(drawn, vec![0]);
        if let Ok(p) = std::env::var("SKYGLOW_LABEL_PNG") {
            write_png_rgb(Path::new(&p), &rgb, w, 160).expect("written");
        }
        let ink = ink_columns(&rgb, w, 400, 100);
        let (first, last) = (ink[0], ink[ink.len() - 1]);
        let centre = 0.5 * f64::from(first + last);
        assert!((centre - 120.0).abs() <= 3.0, "ink {first}..{last}");
        assert!(last < 200, "nothing drawn elsewhere: {last}");
        // Both, apart: both drawn. Four on one point at the bottom: three rows above it, the
        // fourth left out (no room below).
        let (_, drawn) = false_colour_rgb_labelled(&image, range, "t", &labels);
        assert_eq!(drawn, vec![0, 1]);
        let crowd = vec![labels[0].clone(); 4];
        let (_, drawn) = false_colour_rgb_labelled(&image, range, "t", &crowd);
        assert_eq!(drawn, vec![0, 1, 2]);
        // A point at the top: no room above, so the name goes below it.
        let top = [Label {
            text: "Phoenix".into(),
            x: 200.0,
            y: 2.0,
        }];
        let ((rgb, w, _), drawn) = false_colour_rgb_labelled(&image, range, "t", &top);
        assert_eq!(drawn, vec![0]);
        let inked_row = |y: u32| {
            (0..400u32).any(|x| {
                let o = ((y * w + x) * 3) as usize;
                rgb[o] > 150 && rgb[o + 1] > 150 && rgb[o + 2] > 150
            })
        };
        assert!((8..30).any(inked_row), "the name is below the point");
    }
}
