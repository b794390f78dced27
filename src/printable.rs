//! Text that is safe to print on a terminal. A scenario may hold any character in a string
//! (TOML's `\u001b` escape), a file name or a command-line argument may too, and a terminal
//! takes some of them as commands (an escape sequence can recolour, retitle or clear it).
//! Every control character but newline and tab is printed as its TOML/JSON escape `\u001b`:
//! C0 (U+0000-U+001F), DEL (U+007F) and C1 (U+0080-U+009F). JSON stays valid JSON that
//! decodes to the same strings, since inside a JSON string the escape means the character.

use std::borrow::Cow;
use std::io::Write;

fn needs_escape(c: char) -> bool {
    c.is_control() && c != '\n' && c != '\t'
}

/// `text` with its control characters (but newline and tab) escaped.
pub fn printable(text: &str) -> Cow<'_, str> {
    if !text.contains(needs_escape) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if needs_escape(c) {
            out.push_str(&format!("\\u{:04x}", u32::from(c)));
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A writer that escapes control characters (but newline and tab) in UTF-8 text on its way
/// through. A C1 character is two bytes in UTF-8 (0xC2, 0x80-0x9F), and may be split between
/// two writes.
pub struct PrintableWriter<W: Write> {
    inner: W,
    /// A 0xC2 byte at the end of the last write, not yet known to start a C1 character.
    held: bool,
}

impl<W: Write> PrintableWriter<W> {
    pub fn new(inner: W) -> Self {
        Self { inner, held: false }
    }

    fn escape(&mut self, code: u8) -> std::io::Result<()> {
        write!(self.inner, "\\u{code:04x}")
    }
}

impl<W: Write> Write for PrintableWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut start = 0;
        let mut i = 0;
        if self.held && !buf.is_empty() {
            self.held = false;
            if (0x80..=0x9f).contains(&buf[0]) {
                self.escape(buf[0])?;
                start = 1;
                i = 1;
            } else {
                self.inner.write_all(&[0xc2])?;
            }
        }
        while i < buf.len() {
            let b = buf[i];
            let c0 = (b < 0x20 && b != b'\n' && b != b'\t') || b == 0x7f;
            if c0 {
                self.inner.write_all(&buf[start..i])?;
                self.escape(b)?;
                i += 1;
                start = i;
            } else if b == 0xc2 {
                match buf.get(i + 1) {
                    Some(&next) if (0x80..=0x9f).contains(&next) => {
                        self.inner.write_all(&buf[start..i])?;
                        self.escape(next)?;
                        i += 2;
                        start = i;
                    }
                    Some(_) => i += 1,
                    None => {
                        self.inner.write_all(&buf[start..i])?;
                        self.held = true;
                        i += 1;
                        start = i;
                    }
                }
            } else {
                i += 1;
            }
        }
        self.inner.write_all(&buf[start..])?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if std::mem::take(&mut self.held) {
            self.inner.write_all(&[0xc2])?;
        }
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn through_writer(chunks: &[&[u8]]) -> String {
        let mut out = Vec::new();
        let mut w = PrintableWriter::new(&mut out);
        for c in chunks {
            w.write_all(c).unwrap();
        }
        w.flush().unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn the_writer_and_the_string_function_agree_however_the_text_is_split() {
        let text = "a\u{1b}[31mred\u{9b}2J\tb\nc\u{7f}é\u{85}ü\u{0}";
        let expected = printable(text).into_owned();
        assert_eq!(
            expected,
            "a\\u001b[31mred\\u009b2J\tb\nc\\u007fé\\u0085ü\\u0000"
        );
        let bytes = text.as_bytes();
        for cut in 0..=bytes.len() {
            let (a, b) = bytes.split_at(cut);
            assert_eq!(through_writer(&[a, b]), expected, "cut at {cut}");
        }
    }

    #[test]
    fn escaped_json_decodes_to_the_original_string() {
        let original = "x\u{9b}y\u{7f}";
        let json = serde_json::to_string(original).unwrap();
        let escaped = through_writer(&[json.as_bytes()]);
        assert!(!escaped.contains(needs_escape), "{escaped}");
        let back: String = serde_json::from_str(&escaped).unwrap();
        assert_eq!(back, original);
    }
}
