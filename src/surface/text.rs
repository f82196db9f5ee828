//! Shared text handling of the readers: line splitting (LF, CRLF and bare CR — the Radiance
//! fixtures mix them), whitespace tokens with their line numbers, number parsing and formatting.

use super::SurfaceParseError;

/// The lines of `text` with 1-based numbers. A line ends at LF, CRLF or a lone CR.
pub(crate) fn lines(text: &str) -> Vec<(usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let (mut start, mut i, mut line) = (0usize, 0usize, 1usize);
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => {
                out.push((line, &text[start..i]));
                line += 1;
                i += 1;
                start = i;
            }
            b'\r' => {
                out.push((line, &text[start..i]));
                line += 1;
                i += if bytes.get(i + 1) == Some(&b'\n') {
                    2
                } else {
                    1
                };
                start = i;
            }
            _ => i += 1,
        }
    }
    if start < bytes.len() {
        out.push((line, &text[start..]));
    }
    out
}

/// A whitespace-separated token and the line it is on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Token<'a> {
    pub line: usize,
    pub text: &'a str,
}

/// Tokens of the given lines; with `comments`, everything from `#` to the end of a line is skipped.
pub(crate) fn tokens<'a>(lines: &[(usize, &'a str)], comments: bool) -> Vec<Token<'a>> {
    let mut out = Vec::new();
    for (k, &(line, l)) in lines.iter().enumerate() {
        // a cancelled read stops here (crate::cancel); the cursor then reports it
        if k.is_multiple_of(crate::cancel::EVERY) && crate::cancel::cancelled() {
            break;
        }
        let l = if comments {
            l.split('#').next().unwrap_or("")
        } else {
            l
        };
        out.extend(l.split_whitespace().map(|text| Token { line, text }));
    }
    out
}

/// A cursor over tokens that reports the line of whatever it failed on.
pub(crate) struct Cursor<'a> {
    toks: Vec<Token<'a>>,
    pos: usize,
    /// Line reported when the input ends early.
    last_line: usize,
}

impl<'a> Cursor<'a> {
    pub fn new(toks: Vec<Token<'a>>, last_line: usize) -> Self {
        Self {
            toks,
            pos: 0,
            last_line,
        }
    }

    pub fn remaining(&self) -> usize {
        self.toks.len() - self.pos
    }

    /// Line of the next token (or of the end of the input).
    pub fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .map(|t| t.line)
            .unwrap_or(self.last_line)
    }

    pub fn next(&mut self, what: &str) -> Result<Token<'a>, SurfaceParseError> {
        self.next_with(|| what.to_string())
    }

    /// Like [`Self::next`]; the description is only built when it is needed for an error.
    pub fn next_with(
        &mut self,
        what: impl FnOnce() -> String,
    ) -> Result<Token<'a>, SurfaceParseError> {
        if self.pos.is_multiple_of(crate::cancel::EVERY) && crate::cancel::cancelled() {
            return Err(SurfaceParseError::new(
                self.toks.get(self.pos).map_or(self.last_line, |t| t.line),
                "reading was cancelled (the request's time limit passed or the client left)",
            ));
        }
        match self.toks.get(self.pos) {
            Some(t) => {
                self.pos += 1;
                Ok(*t)
            }
            None => Err(SurfaceParseError::new(
                self.last_line,
                format!("the file ends where {} was expected", what()),
            )),
        }
    }

    pub fn number(&mut self, what: &str) -> Result<(f64, Token<'a>), SurfaceParseError> {
        self.number_with(|| what.to_string())
    }

    /// Like [`Self::number`] with a lazily built description (no allocation per value).
    pub fn number_with(
        &mut self,
        what: impl Fn() -> String,
    ) -> Result<(f64, Token<'a>), SurfaceParseError> {
        let t = self.next_with(&what)?;
        Ok((parse_number_with(t.text, t.line, what)?, t))
    }

    pub fn count(
        &mut self,
        what: &str,
        max: usize,
    ) -> Result<(usize, Token<'a>), SurfaceParseError> {
        let t = self.next(what)?;
        let n: usize = t.text.parse().map_err(|_| {
            SurfaceParseError::new(
                t.line,
                format!("{what} must be a whole number, found `{}`", shorten(t.text)),
            )
        })?;
        if n == 0 || n > max {
            return Err(SurfaceParseError::new(
                t.line,
                format!("{what} must be between 1 and {max}, found {n}"),
            ));
        }
        Ok((n, t))
    }

    /// Fail if anything is left.
    pub fn finish(&self, what: &str) -> Result<(), SurfaceParseError> {
        match self.toks.get(self.pos) {
            None => Ok(()),
            Some(t) => Err(SurfaceParseError::new(
                t.line,
                format!(
                    "unexpected `{}` after the {what} ({} extra value(s))",
                    shorten(t.text),
                    self.remaining()
                ),
            )),
        }
    }
}

/// A finite decimal number.
pub(crate) fn parse_number(s: &str, line: usize, what: &str) -> Result<f64, SurfaceParseError> {
    parse_number_with(s, line, || what.to_string())
}

/// [`parse_number`] with a description built only on error.
pub(crate) fn parse_number_with(
    s: &str,
    line: usize,
    what: impl FnOnce() -> String,
) -> Result<f64, SurfaceParseError> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(SurfaceParseError::new(
            line,
            format!("{}: `{}` is not a finite number", what(), shorten(s)),
        )),
    }
}

/// At most 40 characters of a token for an error message.
pub(crate) fn shorten(s: &str) -> String {
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(40).collect();
        t.push('…');
        t
    }
}

/// A number with at most `decimals` decimals, trailing zeros trimmed ("329", "2.4", "0.25").
/// Values that came from a decimal text with ≤ `decimals` decimals print back to that text.
pub(crate) fn fmt_trim(x: f64, decimals: usize) -> String {
    let mut s = format!("{x:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

/// r (sr⁻¹) as the tables print it: r × 10⁴ with up to 6 decimals (10⁻¹⁰ sr⁻¹ resolution).
pub(crate) fn fmt_e4(r: f64) -> String {
    fmt_trim(r * 1e4, 6)
}
