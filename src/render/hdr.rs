//! Radiance RGBE picture files (Ward, "Real pixels", Graphics Gems II, 1991; Radiance's
//! `color.c`): written flat (uncompressed scanlines, which every Radiance reader accepts),
//! read flat or run-length encoded (what `rpict` writes).

/// Radiance's luminous efficacy of its white, lm/W: luminance = 179·(0.265 R + 0.670 G + 0.065 B)
/// (Radiance `pvalue -o`, `falsecolor`). With R = G = B = L/179 the file reads back L in cd/m².
pub const WHITE_EFFICACY: f64 = 179.0;

/// One RGBE pixel of the grey value `v` (shared exponent, `frexp` as in `setcolr`).
pub fn rgbe(v: f64) -> [u8; 4] {
    if !(v.is_finite() && v > 1e-32) {
        return [0, 0, 0, 0];
    }
    let e = v.log2().floor() as i32 + 1; // v = m·2^e with m in [0.5, 1)
    let m = v / 2f64.powi(e);
    let (m, e) = if m >= 1.0 { (m / 2.0, e + 1) } else { (m, e) };
    let b = (m * 256.0) as u8;
    [b, b, b, (e + 128).clamp(0, 255) as u8]
}

/// The value of an RGBE pixel's channels (`colr_color`: (b + 0.5)·2^(e − 136)).
pub fn channels(p: [u8; 4]) -> [f64; 3] {
    if p[3] == 0 {
        return [0.0; 3];
    }
    let f = 2f64.powi(p[3] as i32 - 136);
    [
        (p[0] as f64 + 0.5) * f,
        (p[1] as f64 + 0.5) * f,
        (p[2] as f64 + 0.5) * f,
    ]
}

/// Radiance luminance of channels, cd/m².
pub fn luminance(c: [f64; 3]) -> f64 {
    WHITE_EFFICACY * (0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2])
}

/// A Radiance picture of luminances `l` (cd/m², row-major, top row first), with the view.
pub fn write(width: usize, height: usize, l: &[f64], view: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(width * height * 4 + 256);
    out.extend_from_slice(b"#?RADIANCE\n");
    out.extend_from_slice(b"# roadlux observer view: absolute luminance, R = G = B = L/179\n");
    out.extend_from_slice(format!("VIEW= {view}\n").as_bytes());
    out.extend_from_slice(b"FORMAT=32-bit_rle_rgbe\n\n");
    out.extend_from_slice(format!("-Y {height} +X {width}\n").as_bytes());
    for v in l {
        out.extend_from_slice(&rgbe(v / WHITE_EFFICACY));
    }
    out
}

/// A decoded Radiance picture: size and RGBE pixels, top row first.
pub struct Picture {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[u8; 4]>,
    pub header: String,
}

impl Picture {
    /// Radiance luminance of pixel (column i, row j from the top), cd/m².
    pub fn luminance(&self, i: usize, j: usize) -> f64 {
        luminance(channels(self.pixels[j * self.width + i]))
    }
}

/// Reads a Radiance picture (`-Y h +X w` orientation only), flat or run-length encoded.
pub fn read(data: &[u8]) -> Result<Picture, String> {
    read_limited(data, 64_000_000)
}

/// [`read`] refusing pictures of more than `max_pixels` before anything is allocated; a
/// short or corrupt scanline is named by its row (from the top).
pub fn read_limited(data: &[u8], max_pixels: usize) -> Result<Picture, String> {
    let end = data
        .windows(2)
        .position(|w| w == b"\n\n")
        .ok_or("no end of header")?;
    let header = String::from_utf8_lossy(&data[..end]).to_string();
    let rest = &data[end + 2..];
    let nl = rest
        .iter()
        .position(|&b| b == b'\n')
        .ok_or("no size line")?;
    let size = String::from_utf8_lossy(&rest[..nl]).to_string();
    let f: Vec<&str> = size.split_whitespace().collect();
    if f.len() != 4 || f[0] != "-Y" || f[2] != "+X" {
        return Err(format!("unsupported orientation {size}"));
    }
    let height: usize = f[1].parse().map_err(|_| "bad height")?;
    let width: usize = f[3].parse().map_err(|_| "bad width")?;
    if width.saturating_mul(height) > max_pixels {
        return Err(format!(
            "picture too large: {width} × {height} pixels, at most {max_pixels}"
        ));
    }
    let mut src = &rest[nl + 1..];
    let mut pixels = Vec::with_capacity(width * height);
    for j in 0..height {
        let line = scanline(&mut src, width)
            .map_err(|e| format!("scanline {} of {height}: {e}", j + 1))?;
        pixels.extend(line);
    }
    Ok(Picture {
        width,
        height,
        pixels,
        header,
    })
}

fn take<'a>(src: &mut &'a [u8], n: usize) -> Result<&'a [u8], String> {
    if src.len() < n {
        return Err("picture ends early".into());
    }
    let (a, b) = src.split_at(n);
    *src = b;
    Ok(a)
}

fn scanline(src: &mut &[u8], width: usize) -> Result<Vec<[u8; 4]>, String> {
    let rle = (8..0x8000).contains(&width)
        && src.len() >= 4
        && src[0] == 2
        && src[1] == 2
        && src[2] & 0x80 == 0;
    if !rle {
        let raw = take(src, 4 * width)?;
        return Ok(raw
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect());
    }
    let head = take(src, 4)?;
    if ((head[2] as usize) << 8 | head[3] as usize) != width {
        return Err("scanline width mismatch".into());
    }
    let mut line = vec![[0u8; 4]; width];
    for ch in 0..4 {
        let mut i = 0;
        while i < width {
            let c = take(src, 1)?[0] as usize;
            if c > 128 {
                let run = c - 128;
                let v = take(src, 1)?[0];
                if i + run > width {
                    return Err("run past the line".into());
                }
                for p in &mut line[i..i + run] {
                    p[ch] = v;
                }
                i += run;
            } else {
                if c == 0 || i + c > width {
                    return Err("bad literal run".into());
                }
                let v = take(src, c)?;
                for (k, b) in v.iter().enumerate() {
                    line[i + k][ch] = *b;
                }
                i += c;
            }
        }
    }
    Ok(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgbe_round_trips_within_its_mantissa() {
        for v in [1e-4, 0.0123, 0.5, 1.0, 2.75, 1234.5] {
            let back = channels(rgbe(v))[0];
            assert!((back - v).abs() <= v / 128.0, "{v} -> {back}");
        }
        assert_eq!(rgbe(0.0), [0, 0, 0, 0]);
    }

    #[test]
    fn a_written_picture_reads_back() {
        let l = [0.0, 1.0, 2.0, 179.0, 0.5, 3.0];
        let data = write(3, 2, &l, "-vtv");
        let p = read(&data).unwrap();
        assert_eq!((p.width, p.height), (3, 2));
        for (k, v) in l.iter().enumerate() {
            let got = p.luminance(k % 3, k / 3);
            assert!((got - v).abs() <= v / 100.0 + 1e-12, "{v} -> {got}");
        }
    }
}
