//! Line splitting and number tokens with line numbers, shared by both readers.

use super::validate::Issue;

/// A line of the input with its 1-based number. Line ends: `\n`, `\r\n` or a lone `\r`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Line<'a> {
    pub no: usize,
    pub text: &'a str,
}

pub(crate) fn split_lines(text: &str) -> Vec<Line<'_>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut start = 0;
    let mut i = 0;
    let mut no = 1;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => {
                out.push(Line {
                    no,
                    text: &text[start..i],
                });
                no += 1;
                i += 1;
                start = i;
            }
            b'\r' => {
                out.push(Line {
                    no,
                    text: &text[start..i],
                });
                no += 1;
                i += 1;
                if i < bytes.len() && bytes[i] == b'\n' {
                    i += 1;
                }
                start = i;
            }
            _ => i += 1,
        }
    }
    if start < bytes.len() {
        out.push(Line {
            no,
            text: &text[start..],
        });
    }
    out
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Tok<'a> {
    pub s: &'a str,
    pub line: usize,
}

/// Whitespace- (and comma-) separated tokens of `lines`.
pub(crate) fn tokens<'a>(lines: &[Line<'a>]) -> Vec<Tok<'a>> {
    let mut out = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        // a cancelled read stops here; the cursor then reports it at its first token
        if k.is_multiple_of(crate::cancel::EVERY) && crate::cancel::cancelled() {
            break;
        }
        for s in l.text.split(|c: char| c.is_whitespace() || c == ',') {
            if !s.is_empty() {
                out.push(Tok { s, line: l.no });
            }
        }
    }
    out
}

/// Parse a number; `None` when it is not a number at all (Rust syntax plus a decimal comma).
pub(crate) fn parse_f64(s: &str) -> Option<f64> {
    let s = s.trim();
    if let Ok(v) = s.parse::<f64>() {
        return Some(v);
    }
    // Fortran-style exponents and European decimal commas appear in hand-edited files.
    if s.contains(['d', 'D'])
        && let Ok(v) = s.replace(['d', 'D'], "e").parse::<f64>()
    {
        return Some(v);
    }
    if s.matches(',').count() == 1 && !s.contains('.') {
        return s.replace(',', ".").parse::<f64>().ok();
    }
    None
}

/// A stream of number tokens.
pub(crate) struct Cursor<'a> {
    toks: Vec<Tok<'a>>,
    pos: usize,
    /// Line reported when the stream ends early.
    pub end_line: usize,
}

impl<'a> Cursor<'a> {
    pub fn new(toks: Vec<Tok<'a>>, end_line: usize) -> Self {
        Self {
            toks,
            pos: 0,
            end_line,
        }
    }
    pub fn remaining(&self) -> usize {
        self.toks.len() - self.pos
    }
    /// Line of the next token (or the last line when the stream is exhausted).
    pub fn line(&self) -> usize {
        self.toks.get(self.pos).map_or(self.end_line, |t| t.line)
    }

    /// Next token as a number, which may be non-finite (`nan`, `inf`).
    pub fn raw(&mut self, field: &str) -> Result<(f64, usize), Issue> {
        if self.pos.is_multiple_of(crate::cancel::EVERY) && crate::cancel::cancelled() {
            return Err(Issue::new(
                None,
                field,
                "reading was cancelled (the request's time limit passed or the client left)",
            ));
        }
        let Some(t) = self.toks.get(self.pos).copied() else {
            return Err(Issue::new(
                Some(self.end_line),
                field,
                format!("the file ends before the {field}; expected a number"),
            ));
        };
        self.pos += 1;
        match parse_f64(t.s) {
            Some(v) => Ok((v, t.line)),
            None => Err(Issue::new(
                Some(t.line),
                field,
                format!(
                    "expected a number for the {field}, found \"{}\"",
                    shorten(t.s)
                ),
            )),
        }
    }

    /// Next token as a finite number.
    pub fn num(&mut self, field: &str) -> Result<(f64, usize), Issue> {
        let (v, line) = self.raw(field)?;
        if !v.is_finite() {
            return Err(Issue::new(
                Some(line),
                field,
                format!("expected a finite number for the {field}, found {v}"),
            ));
        }
        Ok((v, line))
    }

    /// Next token as an integer (a value like `37.0` is accepted).
    pub fn int(&mut self, field: &str) -> Result<(i64, usize), Issue> {
        let (v, line) = self.num(field)?;
        to_int(v, line, field).map(|i| (i, line))
    }
}

pub(crate) fn to_int(v: f64, line: usize, field: &str) -> Result<i64, Issue> {
    if v.fract() != 0.0 || v.abs() > 1e12 {
        return Err(Issue::new(
            Some(line),
            field,
            format!("expected a whole number for the {field}, found {v}"),
        ));
    }
    Ok(v as i64)
}

pub(crate) fn shorten(s: &str) -> String {
    if s.chars().count() > 40 {
        let mut t: String = s.chars().take(40).collect();
        t.push('…');
        t
    } else {
        s.to_string()
    }
}

/// If `text` is a `TILT=…` line, the part after `=` (trimmed).
pub(crate) fn tilt_value(text: &str) -> Option<&str> {
    let t = text.trim_start();
    let head = t.get(..4)?;
    if !head.eq_ignore_ascii_case("TILT") {
        return None;
    }
    let rest = t[4..].trim_start();
    rest.strip_prefix('=').map(str::trim)
}

/// Check an angle list: finite, inside `[lo, hi]`, no duplicates. When not ascending, returns
/// the sorting permutation (the caller reorders the data and warns).
pub(crate) fn check_axis(
    vals: &[(f64, usize)],
    field: &str,
    lo: f64,
    hi: f64,
) -> Result<Option<Vec<usize>>, Issue> {
    for &(v, line) in vals {
        if !(v >= lo - 1e-9 && v <= hi + 1e-9) {
            return Err(Issue::new(
                Some(line),
                field,
                format!("{field} {v}° is outside the allowed range {lo}°–{hi}°"),
            ));
        }
    }
    if vals.windows(2).all(|w| w[1].0 > w[0].0) {
        return Ok(None);
    }
    let mut perm: Vec<usize> = (0..vals.len()).collect();
    perm.sort_by(|&a, &b| vals[a].0.total_cmp(&vals[b].0));
    for w in perm.windows(2) {
        if (vals[w[1]].0 - vals[w[0]].0).abs() < 1e-9 {
            return Err(Issue::new(
                Some(vals[w[1]].1),
                field,
                format!(
                    "{field} {}° appears twice; each angle must be listed once",
                    vals[w[1]].0
                ),
            ));
        }
    }
    Ok(Some(perm))
}
