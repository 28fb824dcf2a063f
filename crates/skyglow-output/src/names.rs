//! A name drawn in a font that lacks some of its characters: each run of them shown as its code
//! points in brackets rather than as boxes ([`display_text`]). The viewer and the labels of the
//! PNG pictures both use it, each with its own fonts' coverage.

use std::borrow::Cow;

/// The most code points written out for a run of characters that no font has; the rest are
/// counted.
const CODES_SHOWN: usize = 2;

/// Characters no font draws (text layout shows them as nothing): controls, zero-width and direction marks.
fn draws_as_nothing(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{200B}'..='\u{200F}' | '\u{202A}'..='\u{202E}' | '\u{2060}'..='\u{206F}' | '\u{FEFF}')
}

/// The combining accents of the Latin, Greek and Cyrillic names (a text layout leaves out one it
/// cannot draw on a letter it can, or composes the pair: no box).
fn is_accent(c: char) -> bool {
    matches!(c, '\u{0300}'..='\u{036F}' | '\u{1AB0}'..='\u{1AFF}' | '\u{1DC0}'..='\u{1DFF}' | '\u{20D0}'..='\u{20FF}' | '\u{FE20}'..='\u{FE2F}')
}

/// The text that shows `name` without boxes, given which characters the fonts have: the name
/// itself when they have them all; otherwise each run of characters they lack becomes its code
/// points in brackets, at most two and a count of the rest ("東京" → "[U+6771 U+4EAC]",
/// "القاهرة" → "[U+0627 U+0644 +5]", "Hà Nội" → "Hà N[U+1ED9]i" where only "ộ" is missing). The
/// drawable part of a name stays readable, the brackets say plainly that something could not be
/// drawn (where a box looks like a broken font), and the code points tell the script.
pub fn display_text(name: &str, mut has_glyph: impl FnMut(char) -> bool) -> Cow<'_, str> {
    let mut out = String::with_capacity(name.len());
    let mut run: Vec<char> = Vec::new();
    let mut escaped = false;
    let flush = |run: &mut Vec<char>, out: &mut String| {
        if run.is_empty() {
            return;
        }
        let codes: Vec<String> = run
            .iter()
            .take(CODES_SHOWN)
            .map(|&c| format!("U+{:04X}", u32::from(c)))
            .collect();
        out.push('[');
        out.push_str(&codes.join(" "));
        if run.len() > CODES_SHOWN {
            out.push_str(&format!(" +{}", run.len() - CODES_SHOWN));
        }
        out.push(']');
        run.clear();
    };
    for c in name.chars() {
        if has_glyph(c) {
            flush(&mut run, &mut out);
            out.push(c);
        } else if draws_as_nothing(c) {
            // Inside a run it is part of what cannot be drawn; alone it shows as nothing.
            if run.is_empty() {
                out.push(c);
            }
        } else if is_accent(c) && run.is_empty() {
            out.push(c);
        } else {
            run.push(c);
            escaped = true;
        }
    }
    flush(&mut run, &mut out);
    if escaped {
        Cow::Owned(out)
    } else {
        Cow::Borrowed(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fonts of Latin, Greek, Cyrillic and Armenian only (below U+0530), without "ộ".
    fn european(c: char) -> bool {
        u32::from(c) < 0x0530 && c != 'ộ'
    }

    #[test]
    fn names_in_every_script_are_drawn_or_shown_by_their_code_points() {
        for name in ["Kēōkea", "Sáric", "Москва", "Αθήνα", "Sant Julià de Lòria"] {
            assert!(
                matches!(display_text(name, european), Cow::Borrowed(n) if n == name),
                "{name}"
            );
        }
        let cases = [
            ("東京", "[U+6771 U+4EAC]"),
            ("القاهرة", "[U+0627 U+0644 +5]"),
            ("תל אביב", "[U+05EA U+05DC] [U+05D0 U+05D1 +2]"),
            ("서울", "[U+C11C U+C6B8]"),
            ("Hà Nội", "Hà N[U+1ED9]i"),
            ("ราชบุรี", "[U+0E23 U+0E32 +5]"),
            ("मुंबई", "[U+092E U+0941 +3]"),
            (
                "Sidi Senoussi سيدي سنوسي",
                "Sidi Senoussi [U+0633 U+064A +2] [U+0633 U+0646 +3]",
            ),
        ];
        for (name, shown) in cases {
            assert_eq!(display_text(name, european), shown, "{name}");
        }
        // With a font for them all, every name is itself.
        for (name, _) in cases {
            assert_eq!(display_text(name, |_| true), name);
        }
    }

    #[test]
    fn accents_and_invisible_marks_never_become_code_points_on_their_own() {
        // "ǫ̀": an accent the fonts lack on a letter they have is left to the layout (no box).
        let no_grave = |c: char| european(c) && c != '\u{300}';
        assert_eq!(display_text("Behchokǫ̀", no_grave), "Behchokǫ̀");
        // A zero-width non-joiner inside a run of Persian letters is part of the run.
        assert_eq!(
            display_text("می\u{200C}رود", european),
            "[U+0645 U+06CC +3]"
        );
        assert_eq!(display_text("A\u{200E}B", european), "A\u{200E}B");
    }
}
