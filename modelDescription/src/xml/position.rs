//! Byte offsets as the line and column a person finds them at.

/// Line and column (both 1-based) of byte `offset` in `text`. Lines end at `\n` (so
/// CRLF counts once); the column counts characters (Unicode scalar values), not bytes.
/// An offset inside a character counts as that character; one past the end as the end.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn counts_from_one() {
        assert_eq!(line_column("", 0), (1, 1));
        assert_eq!(line_column("abc", 0), (1, 1));
        assert_eq!(line_column("abc", 2), (1, 3));
        assert_eq!(line_column("ab\ncd", 3), (2, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
    }

    #[test]
    fn columns_count_characters() {
        // "é" is 2 bytes, "€" 3, "𝄞" 4: each is one column.
        let text = "é€𝄞x";
        assert_eq!(line_column(text, 2), (1, 2));
        assert_eq!(line_column(text, 5), (1, 3));
        assert_eq!(line_column(text, 9), (1, 4));
        let text = "a\n\u{3bb}=1";
        assert_eq!(line_column(text, 4), (2, 2));
    }

    #[test]
    fn an_offset_inside_a_character_is_that_character() {
        let text = "a\n€b";
        // Bytes 2..5 are "€": every one of them is line 2, column 1.
        for offset in 2..5 {
            assert_eq!(line_column(text, offset), (2, 1), "offset {offset}");
        }
        assert_eq!(line_column(text, 5), (2, 2));
    }

    #[test]
    fn crlf_ends_a_line_once() {
        let text = "ab\r\ncd\r\n\r\nx";
        assert_eq!(line_column(text, 4), (2, 1));
        assert_eq!(line_column(text, 5), (2, 2));
        // The '\r' itself is the last column of its line.
        assert_eq!(line_column(text, 2), (1, 3));
        assert_eq!(line_column(text, 10), (4, 1));
    }

    #[test]
    fn past_the_end_is_the_end() {
        assert_eq!(line_column("ab\nc", 100), (2, 2));
    }
}
