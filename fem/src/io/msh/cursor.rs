//! A byte cursor over a whole Gmsh file with ASCII tokens and binary reads, tracking the
//! line (ASCII files) or byte offset (binary files) for error messages.

use super::{Location, MshError};

/// Position-tracking reader over the bytes of one file.
pub(crate) struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    /// 1-based line of `pos`, meaningful while only ASCII has been read.
    line: usize,
    file: &'a str,
    /// Once a file is known to be binary, locations are byte offsets.
    pub(crate) binary: bool,
    pub(crate) big_endian: bool,
}

/// Shorten and escape a token for an error message.
pub(crate) fn show(bytes: &[u8]) -> String {
    const MAX: usize = 40;
    let s: String = String::from_utf8_lossy(&bytes[..bytes.len().min(MAX)])
        .chars()
        .flat_map(char::escape_default)
        .collect();
    if bytes.len() > MAX {
        format!("\"{s}...\"")
    } else {
        format!("\"{s}\"")
    }
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(data: &'a [u8], file: &'a str) -> Self {
        Cursor {
            data,
            pos: 0,
            line: 1,
            file,
            binary: false,
            big_endian: false,
        }
    }

    pub(crate) fn file(&self) -> &str {
        self.file
    }

    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// The location of the next token (skips whitespace in ASCII files; binary data is
    /// not touched).
    pub(crate) fn here(&mut self) -> Location {
        if !self.binary {
            self.skip_ws();
        }
        self.location()
    }

    pub(crate) fn location(&self) -> Location {
        if self.binary {
            Location::Offset(self.pos)
        } else {
            Location::Line(self.line)
        }
    }

    fn location_at(&self, pos: usize, line: usize) -> Location {
        if self.binary {
            Location::Offset(pos)
        } else {
            Location::Line(line)
        }
    }

    pub(crate) fn syntax_at(&self, loc: Location, expected: &str, found: String) -> MshError {
        MshError::Syntax {
            file: self.file.to_string(),
            location: loc,
            expected: expected.to_string(),
            found,
        }
    }

    pub(crate) fn invalid(&self, loc: Location, message: String) -> MshError {
        MshError::Invalid {
            file: self.file.to_string(),
            location: loc,
            message,
        }
    }

    fn skip_ws(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            match b {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                b' ' | b'\t' | b'\r' | b'\x0c' | b'\x0b' => self.pos += 1,
                _ => break,
            }
        }
    }

    /// Next whitespace-separated token and where it starts; `None` at end of file.
    pub(crate) fn token(&mut self) -> Option<(&'a [u8], Location)> {
        self.skip_ws();
        let start = self.pos;
        let loc = self.location_at(start, self.line);
        while let Some(&b) = self.data.get(self.pos) {
            if b.is_ascii_whitespace() || b == b'\x0b' {
                break;
            }
            self.pos += 1;
        }
        if self.pos == start {
            None
        } else {
            Some((&self.data[start..self.pos], loc))
        }
    }

    /// Next token, or an error saying what was expected at the end of the file.
    pub(crate) fn expect_token(&mut self, what: &str) -> Result<(&'a [u8], Location), MshError> {
        match self.token() {
            Some(t) => Ok(t),
            None => Err(self.syntax_at(self.location(), what, "end of file".into())),
        }
    }

    /// The next token must be exactly `word` (a section marker such as `$EndNodes`).
    pub(crate) fn expect_word(&mut self, word: &str) -> Result<(), MshError> {
        let (t, loc) = self.expect_token(word)?;
        if t == word.as_bytes() {
            Ok(())
        } else {
            Err(self.syntax_at(loc, word, show(t)))
        }
    }

    /// An ASCII integer token.
    pub(crate) fn ascii_int(&mut self, what: &str) -> Result<i64, MshError> {
        let (t, loc) = self.expect_token(what)?;
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<i64>().ok())
            .ok_or_else(|| self.syntax_at(loc, &format!("{what} (an integer)"), show(t)))
    }

    /// An ASCII non-negative integer token.
    pub(crate) fn ascii_count(&mut self, what: &str) -> Result<u64, MshError> {
        let (t, loc) = self.expect_token(what)?;
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<u64>().ok())
            .ok_or_else(|| {
                self.syntax_at(loc, &format!("{what} (a non-negative integer)"), show(t))
            })
    }

    /// An ASCII floating-point token.
    pub(crate) fn ascii_float(&mut self, what: &str) -> Result<f64, MshError> {
        let (t, loc) = self.expect_token(what)?;
        std::str::from_utf8(t)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| self.syntax_at(loc, &format!("{what} (a number)"), show(t)))
    }

    /// Skip the rest of the current line, including its newline.
    pub(crate) fn skip_line(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                self.line += 1;
                return;
            }
        }
    }

    /// Consume the line end (optional `\r`, then `\n`) that precedes binary data.
    pub(crate) fn line_end(&mut self) -> Result<(), MshError> {
        // Gmsh writes the header line then '\n'; allow trailing spaces and '\r'.
        while let Some(&b) = self.data.get(self.pos) {
            match b {
                b' ' | b'\t' | b'\r' => self.pos += 1,
                b'\n' => {
                    self.pos += 1;
                    self.line += 1;
                    return Ok(());
                }
                _ => {
                    return Err(self.syntax_at(
                        self.location(),
                        "end of line before binary data",
                        show(&self.data[self.pos..(self.pos + 1).min(self.data.len())]),
                    ));
                }
            }
        }
        Err(self.syntax_at(
            self.location(),
            "end of line before binary data",
            "end of file".into(),
        ))
    }

    /// A double-quoted string on the current line (for `$PhysicalNames`).
    pub(crate) fn quoted(&mut self, what: &str) -> Result<String, MshError> {
        self.skip_ws();
        let loc = self.location();
        if self.data.get(self.pos) != Some(&b'"') {
            let found = match self.token() {
                Some((t, _)) => show(t),
                None => "end of file".into(),
            };
            return Err(self.syntax_at(loc, &format!("{what} (a name in double quotes)"), found));
        }
        self.pos += 1;
        let start = self.pos;
        while let Some(&b) = self.data.get(self.pos) {
            if b == b'"' {
                let s = String::from_utf8_lossy(&self.data[start..self.pos]).into_owned();
                self.pos += 1;
                return Ok(s);
            }
            if b == b'\n' {
                break;
            }
            self.pos += 1;
        }
        Err(self.syntax_at(
            loc,
            &format!("{what} with a closing double quote on the same line"),
            show(&self.data[start..self.pos]),
        ))
    }

    /// Move to just after the next occurrence of `marker` that starts a line, for skipping
    /// unknown sections. Returns false if not found.
    pub(crate) fn skip_past_marker(&mut self, marker: &[u8]) -> bool {
        let mut i = self.pos;
        while i + marker.len() <= self.data.len() {
            if &self.data[i..i + marker.len()] == marker && (i == 0 || self.data[i - 1] == b'\n') {
                if !self.binary {
                    self.line += self.data[self.pos..i]
                        .iter()
                        .filter(|&&b| b == b'\n')
                        .count();
                }
                self.pos = i + marker.len();
                return true;
            }
            i += 1;
        }
        false
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], MshError> {
        if self.remaining() < n {
            return Err(self.syntax_at(
                self.location(),
                &format!("{what} ({n} bytes)"),
                format!("end of file after {} bytes", self.remaining()),
            ));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// A binary 4-byte signed integer in the file's byte order.
    pub(crate) fn bin_i32(&mut self, what: &str) -> Result<i32, MshError> {
        let b: [u8; 4] = self.take(4, what)?.try_into().expect("4 bytes");
        Ok(if self.big_endian {
            i32::from_be_bytes(b)
        } else {
            i32::from_le_bytes(b)
        })
    }

    /// A binary 8-byte unsigned integer (`size_t` with data-size 8).
    pub(crate) fn bin_u64(&mut self, what: &str) -> Result<u64, MshError> {
        let b: [u8; 8] = self.take(8, what)?.try_into().expect("8 bytes");
        Ok(if self.big_endian {
            u64::from_be_bytes(b)
        } else {
            u64::from_le_bytes(b)
        })
    }

    /// A binary 8-byte IEEE double.
    pub(crate) fn bin_f64(&mut self, what: &str) -> Result<f64, MshError> {
        let b: [u8; 8] = self.take(8, what)?.try_into().expect("8 bytes");
        Ok(if self.big_endian {
            f64::from_be_bytes(b)
        } else {
            f64::from_le_bytes(b)
        })
    }

    /// Raw 4 bytes (for the endianness check).
    pub(crate) fn raw4(&mut self, what: &str) -> Result<[u8; 4], MshError> {
        Ok(self.take(4, what)?.try_into().expect("4 bytes"))
    }
}

/// Reads the numbers of a section in either encoding, so one parser serves ASCII and
/// binary MSH 4.1 (whose sections have the same layout, with `int`, `size_t` and `double`
/// fields).
pub(crate) trait Fields<'a> {
    /// A C `int`.
    fn int(&mut self, what: &str) -> Result<i64, MshError>;
    /// A `size_t` (counts and tags).
    fn size(&mut self, what: &str) -> Result<u64, MshError>;
    /// A `double`.
    fn float(&mut self, what: &str) -> Result<f64, MshError>;
    /// The cursor, for locations and markers.
    fn cursor(&mut self) -> &mut Cursor<'a>;
    /// Whether fields are ASCII tokens.
    fn is_ascii(&self) -> bool;
}

/// ASCII fields: every field is a token.
pub(crate) struct Ascii<'c, 'a>(pub(crate) &'c mut Cursor<'a>);
/// Binary fields: fixed-width little- or big-endian values.
pub(crate) struct Binary<'c, 'a>(pub(crate) &'c mut Cursor<'a>);

impl<'a> Fields<'a> for Ascii<'_, 'a> {
    fn int(&mut self, what: &str) -> Result<i64, MshError> {
        self.0.ascii_int(what)
    }
    fn size(&mut self, what: &str) -> Result<u64, MshError> {
        self.0.ascii_count(what)
    }
    fn float(&mut self, what: &str) -> Result<f64, MshError> {
        self.0.ascii_float(what)
    }
    fn cursor(&mut self) -> &mut Cursor<'a> {
        self.0
    }
    fn is_ascii(&self) -> bool {
        true
    }
}

impl<'a> Fields<'a> for Binary<'_, 'a> {
    fn int(&mut self, what: &str) -> Result<i64, MshError> {
        self.0.bin_i32(what).map(i64::from)
    }
    fn size(&mut self, what: &str) -> Result<u64, MshError> {
        self.0.bin_u64(what)
    }
    fn float(&mut self, what: &str) -> Result<f64, MshError> {
        self.0.bin_f64(what)
    }
    fn cursor(&mut self) -> &mut Cursor<'a> {
        self.0
    }
    fn is_ascii(&self) -> bool {
        false
    }
}
