//! Columns of the command's tables measured as a terminal shows them: by display width (a CJK
//! character takes two columns, a combining mark none), not by bytes or by `char`s as `{:<24}`
//! pads, so that names in any script keep the columns after them in line.

use unicode_width::UnicodeWidthStr;

/// `text` in a column `width` wide, padded with spaces on the right. A wider text is kept whole
/// (a name is never cut): its row's later columns move right, as `{:<24}` does.
pub fn left(text: &str, width: usize) -> String {
    let pad = width.saturating_sub(text.width());
    format!("{text}{}", " ".repeat(pad))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names in eight scripts, each in a column of 22: every cell is 22 columns wide on a
    /// terminal, where `{:<22}` would make the wide scripts' cells wider.
    #[test]
    fn cells_are_as_wide_as_the_column_in_every_script() {
        for name in [
            "Kēōkea",
            "東京",
            "Москва",
            "القاهرة",
            "תל אביב",
            "서울특별시",
            "ราชบุรี",
            "Thành phố Hồ Chí Minh",
        ] {
            let cell = left(name, 22);
            assert_eq!(cell.width(), 22, "{name:?} -> {cell:?}");
        }
        assert_eq!(left("東京", 6), "東京  ");
        assert_eq!(format!("{:<6}", "東京").width(), 8);
        // Wider than its column: whole.
        assert_eq!(left("Thành phố Hồ Chí Minh", 8), "Thành phố Hồ Chí Minh");
    }
}
