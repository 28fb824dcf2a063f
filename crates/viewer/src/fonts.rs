//! City names in every script. GeoNames' names, and a scene's, can be in any script; egui's
//! built-in fonts draw Latin, Greek and Cyrillic only. At start-up the viewer adds the well-known
//! system fonts it finds ([`SYSTEM_FONTS`]) as fallbacks, and a name with characters that no
//! loaded font has is drawn with each run of them as its code points in brackets
//! ([`display_text`]) rather than as boxes, with the whole name in its hover text.

use eframe::egui::{
    self, Color32, FontData, FontFamily, FontId, FontInsert, FontPriority, Galley, InsertFontFamily,
};
pub use skyglow_output::names::display_text;
use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

/// System fonts that draw scripts egui's own fonts lack, with the face to use in a collection
/// (`.ttc`): a short list of well-known files on Linux (Debian, Ubuntu, Fedora, Arch), macOS and
/// Windows. Those present are added, in this order, after egui's fonts.
pub const SYSTEM_FONTS: &[(&str, u32)] = &[
    // Latin, Greek, Cyrillic, Armenian, Georgian, Hebrew, Arabic.
    ("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", 0),
    ("/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf", 0),
    ("/usr/share/fonts/TTF/DejaVuSans.ttf", 0),
    ("/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf", 0),
    (
        "/usr/share/fonts/truetype/noto/NotoSansArabic-Regular.ttf",
        0,
    ),
    (
        "/usr/share/fonts/truetype/noto/NotoSansHebrew-Regular.ttf",
        0,
    ),
    ("/usr/share/fonts/truetype/noto/NotoSansThai-Regular.ttf", 0),
    (
        "/usr/share/fonts/truetype/noto/NotoSansDevanagari-Regular.ttf",
        0,
    ),
    (
        "/usr/share/fonts/truetype/noto/NotoSansBengali-Regular.ttf",
        0,
    ),
    (
        "/usr/share/fonts/truetype/noto/NotoSansTamil-Regular.ttf",
        0,
    ),
    (
        "/usr/share/fonts/truetype/noto/NotoSansEthiopic-Regular.ttf",
        0,
    ),
    (
        "/usr/share/fonts/truetype/noto/NotoSansKhmer-Regular.ttf",
        0,
    ),
    (
        "/usr/share/fonts/truetype/noto/NotoSansMyanmar-Regular.ttf",
        0,
    ),
    // Chinese, Japanese and Korean (face 0: Noto Sans CJK JP, which has the Hangul too).
    ("/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc", 0),
    (
        "/usr/share/fonts/google-noto-cjk/NotoSansCJK-Regular.ttc",
        0,
    ),
    ("/usr/share/fonts/noto-cjk/NotoSansCJK-Regular.ttc", 0),
    // Nearly every script of the Basic Multilingual Plane, as a last resort.
    ("/usr/share/fonts/opentype/unifont/unifont.otf", 0),
    // macOS.
    ("/System/Library/Fonts/Supplemental/Arial Unicode.ttf", 0),
    ("/Library/Fonts/Arial Unicode.ttf", 0),
    ("/System/Library/Fonts/Hiragino Sans GB.ttc", 0),
    ("/System/Library/Fonts/AppleSDGothicNeo.ttc", 0),
    // Windows.
    ("C:\\Windows\\Fonts\\segoeui.ttf", 0),
    ("C:\\Windows\\Fonts\\msyh.ttc", 0),
    ("C:\\Windows\\Fonts\\malgun.ttf", 0),
    ("C:\\Windows\\Fonts\\LeelawUI.ttf", 0),
    ("C:\\Windows\\Fonts\\Nirmala.ttf", 0),
    ("C:\\Windows\\Fonts\\ebrima.ttf", 0),
];

/// Whether `bytes` hold font face `index` as egui can open it: a table directory of TrueType,
/// CFF or Apple outlines whose records fit in the file, alone (face 0) or in a collection
/// (`ttcf`). egui panics on a font it cannot parse; a file that fails this check is left out.
pub fn has_face(bytes: &[u8], index: u32) -> bool {
    let u16_at = |at: usize| Some(u16::from_be_bytes(bytes.get(at..at + 2)?.try_into().ok()?));
    let u32_at = |at: usize| Some(u32::from_be_bytes(bytes.get(at..at + 4)?.try_into().ok()?));
    let directory_at = |at: usize| {
        let version = u32_at(at);
        let tables = u16_at(at + 4).map(usize::from);
        matches!(version, Some(0x0001_0000 | 0x4F54_544F | 0x7472_7565))
            && tables.is_some_and(|n| at + 12 + 16 * n <= bytes.len())
    };
    if u32_at(0) == Some(0x7474_6366) {
        let faces = u32_at(8).unwrap_or(0);
        index < faces
            && u32_at(12 + 4 * index as usize).is_some_and(|offset| directory_at(offset as usize))
    } else {
        index == 0 && directory_at(0)
    }
}

/// The fonts of `candidates` (path, face) that can be read and opened, each with its path as its
/// name; files that are missing or are not fonts are left out.
pub fn read_fonts(candidates: &[(&str, u32)]) -> Vec<(String, FontData)> {
    candidates
        .iter()
        .filter_map(|&(path, index)| {
            let bytes = std::fs::read(path).ok()?;
            has_face(&bytes, index).then(|| {
                let mut data = FontData::from_owned(bytes);
                data.index = index;
                (path.to_string(), data)
            })
        })
        .collect()
}

/// Add the fonts of `candidates` that can be read to `ctx` as the last fallbacks of its
/// proportional and monospace families; a line for the window's messages saying what was added.
/// Never fails: with no system font, the viewer draws with egui's own fonts.
pub fn install_fallbacks(ctx: &egui::Context, candidates: &[(&str, u32)]) -> String {
    let fonts = read_fonts(candidates);
    let added: Vec<String> = fonts
        .iter()
        .map(|(path, _)| {
            Path::new(path)
                .file_name()
                .map_or(path.clone(), |f| f.to_string_lossy().into_owned())
        })
        .collect();
    for (name, data) in fonts {
        let families = [FontFamily::Proportional, FontFamily::Monospace]
            .map(|family| InsertFontFamily {
                family,
                priority: FontPriority::Lowest,
            })
            .to_vec();
        ctx.add_font(FontInsert::new(&name, data, families));
    }
    let fallback = "characters that no font has are shown as [U+…] (the name in full on hover)";
    if added.is_empty() {
        format!(
            "names: no system font found beside egui's own (Latin, Greek, Cyrillic); {fallback}"
        )
    } else {
        format!("names: also drawn with {}; {fallback}", added.join(", "))
    }
}

/// The hover text's name: `name` itself, with what is drawn in its place where that differs.
pub fn hover_name(name: &str, shown: &str) -> String {
    if name == shown {
        name.to_string()
    } else {
        format!("{name} (shown as {shown}: no installed font has some of its characters)")
    }
}

/// [`display_text`] of `name` in `font`, asking `ctx`'s fonts (during a pass).
pub fn shown_name<'a>(ctx: &egui::Context, font: &FontId, name: &'a str) -> Cow<'a, str> {
    // egui's own fonts draw every printable ASCII character.
    if name.bytes().all(|b| (0x20..0x7F).contains(&b)) {
        return Cow::Borrowed(name);
    }
    ctx.fonts_mut(|f| display_text(name, |c| f.has_glyph(font, c)))
}

/// A city's name laid out to be drawn in `font`, as [`shown_name`] shows it.
pub fn name_galley(
    painter: &egui::Painter,
    name: &str,
    font: &FontId,
    colour: Color32,
) -> Arc<Galley> {
    let shown = shown_name(painter.ctx(), font, name).into_owned();
    painter.layout_no_wrap(shown, font.clone(), colour)
}

/// [`hover_name`] of `name` in the body font.
pub fn name_for_hover(ctx: &egui::Context, name: &str) -> String {
    hover_name(name, &shown_name(ctx, &FontId::default(), name))
}

/// A label of a city's name, as [`shown_name`] shows it, with the name in full on hover when they
/// differ.
pub fn name_label(ui: &mut egui::Ui, name: &str) -> egui::Response {
    let shown = shown_name(ui.ctx(), &FontId::default(), name);
    let differs = shown != name;
    let response = ui.label(shown.as_ref());
    if differs {
        response.on_hover_text(hover_name(name, &shown))
    } else {
        response
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hover_text_gives_the_name_and_what_is_drawn_for_it() {
        assert_eq!(hover_name("Tucson", "Tucson"), "Tucson");
        let h = hover_name("東京", "[U+6771 U+4EAC]");
        assert!(h.starts_with("東京 (shown as [U+6771 U+4EAC]"), "{h}");
    }

    /// A context that has run a pass (its fonts exist from then on).
    fn context_after_a_pass() -> egui::Context {
        let ctx = egui::Context::default();
        let _ = ctx.run_ui(egui::RawInput::default(), |ui| {
            ui.label("Москва 東京");
        });
        ctx
    }

    #[test]
    fn egui_s_own_fonts_draw_cyrillic_and_the_rest_is_shown_by_code_points() {
        let ctx = context_after_a_pass();
        let font = FontId::proportional(11.0);
        assert_eq!(shown_name(&ctx, &font, "Москва"), "Москва");
        assert_eq!(shown_name(&ctx, &font, "Tucson"), "Tucson");
        assert_eq!(shown_name(&ctx, &font, "東京"), "[U+6771 U+4EAC]");
    }

    #[test]
    fn start_up_never_fails_without_system_fonts_or_with_files_that_are_not_fonts() {
        let dir = tempfile::tempdir().expect("temp dir");
        let junk = dir.path().join("junk.ttf");
        std::fs::write(&junk, b"not a font at all").expect("written");
        let truncated = dir.path().join("truncated.ttc");
        // A collection header that promises a face past the end of the file.
        std::fs::write(&truncated, b"ttcf\0\x01\0\0\0\0\0\x01\0\0\0\x10").expect("written");
        let (junk, truncated) = (junk.display().to_string(), truncated.display().to_string());
        let candidates = [
            ("/nonexistent/skyglow/NoSuchFont.ttf", 0),
            (junk.as_str(), 0),
            (truncated.as_str(), 0),
            (dir.path().to_str().expect("utf-8"), 0),
        ];
        assert!(read_fonts(&candidates).is_empty());
        let ctx = egui::Context::default();
        let line = install_fallbacks(&ctx, &candidates);
        assert!(line.contains("no system font found"), "{line}");
        // The window still lays out text, and still shows what it cannot draw.
        let _ = ctx.run_ui(egui::RawInput::default(), |ui| {
            ui.label("Kēōkea 東京");
        });
        let font = FontId::proportional(11.0);
        assert_eq!(shown_name(&ctx, &font, "東京"), "[U+6771 U+4EAC]");
        assert!(!has_face(b"", 0));
        assert!(
            !has_face(b"OTTO\0\x05\0\0\0\0\0\0", 0),
            "five tables, none there"
        );
        assert!(has_face(b"OTTO\0\0\0\0\0\0\0\0", 0));
        assert!(!has_face(b"OTTO\0\0\0\0\0\0\0\0", 1));
    }

    #[test]
    fn a_system_font_that_is_there_draws_what_egui_s_own_fonts_cannot() {
        let dejavu = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
        if !Path::new(dejavu).is_file() {
            eprintln!("skipped: no {dejavu} here");
            return;
        }
        let ctx = egui::Context::default();
        let line = install_fallbacks(&ctx, &[(dejavu, 0)]);
        assert!(line.contains("DejaVuSans.ttf"), "{line}");
        let _ = ctx.run_ui(egui::RawInput::default(), |ui| {
            ui.label("תל אביב");
        });
        let font = FontId::proportional(11.0);
        assert_eq!(shown_name(&ctx, &font, "תל אביב"), "תל אביב");
        // DejaVu Sans has no CJK.
        assert_eq!(shown_name(&ctx, &font, "東京"), "[U+6771 U+4EAC]");
    }
}
