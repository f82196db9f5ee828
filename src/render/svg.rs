//! Small helpers for writing SVG text: escaping, compact numbers, nice steps.

use std::fmt::Write;

/// `s` with the five XML special characters escaped.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// A coordinate with two decimals, trailing zeros dropped (`12.5`, `3`, `-0.25`).
pub fn n(v: f64) -> String {
    let mut s = format!("{:.2}", v);
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".into() } else { s }
}

/// A value for a label with `sig` significant digits (at least 0 and at most 4 decimals).
pub fn label(v: f64, sig: i32) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let dec = (sig - 1 - mag).clamp(0, 4) as usize;
    format!("{v:.dec$}")
}

/// Number of decimals that shows a step `step` exactly (0–4).
pub fn decimals_of(step: f64) -> usize {
    for d in 0..=4usize {
        let k = step * 10f64.powi(d as i32);
        if (k - k.round()).abs() < 1e-6 * k.abs().max(1.0) {
            return d;
        }
    }
    4
}

/// `v` with as many decimals as the step `step` needs (isoline and legend labels).
pub fn label_fixed(v: f64, step: f64) -> String {
    let d = decimals_of(step);
    format!("{v:.d$}")
}

/// A round step (1, 2, 2.5 or 5 × 10^k) near `span / target` intervals.
pub fn nice_step(span: f64, target: f64) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / target.max(1.0);
    let p = 10f64.powf(raw.log10().floor());
    let f = raw / p;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * p
}

/// Round levels strictly inside (lo, hi): multiples of a nice step, about `target` of them.
pub fn levels_between(lo: f64, hi: f64, target: f64) -> (Vec<f64>, f64) {
    let step = nice_step(hi - lo, target);
    let mut v = Vec::new();
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return (v, step);
    }
    let mut k = (lo / step).floor() as i64 + 1;
    loop {
        let x = k as f64 * step;
        let eps = 1e-9 * step;
        if x >= hi - eps || v.len() > 64 {
            break;
        }
        if x > lo + eps {
            v.push(x);
        }
        k += 1;
    }
    (v, step)
}

/// The opening `<svg>` tag of a drawing `w` × `h` user units (1 unit = 1 px = 0.75 pt), with
/// the embedded font as default family.
pub fn open(out: &mut String, w: f64, h: f64) {
    let _ = write!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" \
         font-family=\"DejaVu Sans\" font-size=\"12\">",
        n(w),
        n(h),
        n(w),
        n(h)
    );
}

/// A text element.
pub fn text(out: &mut String, x: f64, y: f64, size: f64, anchor: &str, s: &str) {
    let _ = write!(
        out,
        "<text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"{anchor}\">{}</text>",
        n(x),
        n(y),
        n(size),
        esc(s)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_are_round() {
        assert_eq!(nice_step(10.0, 10.0), 1.0);
        assert_eq!(nice_step(7.0, 10.0), 1.0);
        assert_eq!(nice_step(0.23, 10.0), 0.025);
        assert_eq!(nice_step(35.0, 8.0), 5.0);
        let (l, s) = levels_between(0.3, 1.05, 8.0);
        assert_eq!(s, 0.1);
        assert_eq!(l.len(), 7);
        assert!((l[0] - 0.4).abs() < 1e-12);
    }

    #[test]
    fn numbers_and_escapes() {
        assert_eq!(n(12.500), "12.5");
        assert_eq!(n(-0.001), "0");
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(decimals_of(0.25), 2);
        assert_eq!(label(0.4567, 2), "0.46");
    }
}
