//! Calibrated HDR photographs → luminance readings (docs/SURFACE-FIT.md § Images).
//!
//! A Radiance picture (RGBE or XYZE, flat or run-length encoded) gives, per pixel, the
//! luminance L = 179 × (0.265 R + 0.670 G + 0.065 B) / EXPOSURE (Radiance's definition: the
//! white efficacy of 179 lm/W and its RGB primaries; every `EXPOSURE=` line of the header
//! multiplies the stored values, so the product is divided out). Its camera is a Radiance
//! perspective view (`-vtv -vp … -vd … -vu … -vh … -vv … -vs … -vl …`, Radiance's
//! `viewray`): the ray through each pixel's centre meets the road plane z = 0 at the point P
//! the pixel sees. Pixels whose ray misses the road, lands off the chosen carriageway, is
//! masked out or reads no light give no reading; the others are readings (eye, P, L).

use crate::fit::{MIN_READINGS_PER_PLANE, Reading};
use crate::render::hdr;
use crate::scheme::Scheme;

/// Largest picture read, pixels (2048 × 2048): checked before the pixels are allocated.
pub const MAX_IMAGE_PIXELS: usize = 4_194_304;
/// Fewest road pixels an image must give (the fewest readings a plane is fitted from).
pub const MIN_ROAD_PIXELS: usize = MIN_READINGS_PER_PLANE;
/// Pixels at or above this luminance (cd/m²) are not road readings (a lamp's reflection).
pub const MAX_ROAD_LUMINANCE: f64 = 1.0e6;
/// Road points farther from the eye than this (m) are not used: the ray is nearly grazing.
pub const MAX_DISTANCE_M: f64 = 2000.0;

/// A problem with an image, a view or a mask: which part (`header`, `scanline 7 of 120`,
/// `view -vd`, `mask`) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageError {
    pub part: String,
    pub message: String,
}

impl ImageError {
    fn new(part: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            part: part.into(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for ImageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.part, self.message)
    }
}
impl std::error::Error for ImageError {}

/// A decoded luminance picture.
#[derive(Debug, Clone)]
pub struct LuminanceImage {
    pub width: usize,
    pub height: usize,
    /// cd/m², row-major, top row first, EXPOSURE divided out.
    pub luminance: Vec<f64>,
    /// The product of the header's `EXPOSURE=` values (1 when none).
    pub exposure: f64,
    /// The header's last `VIEW=` options, if any.
    pub view: Option<String>,
}

/// Reads a Radiance picture into luminances (module doc). Refuses what is not a Radiance
/// picture, an unknown FORMAT, a bad EXPOSURE, and a truncated or corrupt pixel stream
/// (naming the scanline).
pub fn read_hdr(data: &[u8]) -> Result<LuminanceImage, ImageError> {
    if !(data.starts_with(b"#?RADIANCE") || data.starts_with(b"#?RGBE")) {
        return Err(ImageError::new(
            "header",
            "not a Radiance picture: it must start with `#?RADIANCE` (or `#?RGBE`)",
        ));
    }
    let end = data
        .windows(2)
        .position(|w| w == b"\n\n")
        .ok_or_else(|| ImageError::new("header", "no end of header (an empty line)"))?;
    let (xyz, exposure, view) = header_fields(&String::from_utf8_lossy(&data[..end]))?;
    let pic = hdr::read_limited(data, MAX_IMAGE_PIXELS).map_err(|e| {
        let part = if e.starts_with("scanline") {
            e.split(':').next().unwrap_or("pixels").to_string()
        } else if e.contains("header") {
            "header".to_string()
        } else {
            "resolution line".to_string()
        };
        let msg = e.split_once(": ").map(|x| x.1).unwrap_or(&e).to_string();
        let msg = if msg == "picture ends early" {
            "the picture ends early (truncated file)".to_string()
        } else {
            msg
        };
        ImageError::new(part, msg)
    })?;
    let luminance = pic
        .pixels
        .iter()
        .map(|p| {
            let c = hdr::channels(*p);
            let l = if xyz {
                hdr::WHITE_EFFICACY * c[1]
            } else {
                hdr::luminance(c)
            };
            l / exposure
        })
        .collect();
    Ok(LuminanceImage {
        width: pic.width,
        height: pic.height,
        luminance,
        exposure,
        view,
    })
}

/// FORMAT (RGBE or XYZE), the product of the EXPOSURE lines, the last VIEW.
fn header_fields(header: &str) -> Result<(bool, f64, Option<String>), ImageError> {
    let (mut xyz, mut exposure, mut view) = (false, 1.0, None);
    for line in header.lines() {
        let line = line.trim();
        if let Some(f) = line.strip_prefix("FORMAT=") {
            match f.trim() {
                "32-bit_rle_rgbe" => xyz = false,
                "32-bit_rle_xyze" => xyz = true,
                other => {
                    return Err(ImageError::new(
                        "header FORMAT",
                        format!("`{other}`: only 32-bit_rle_rgbe and 32-bit_rle_xyze are read"),
                    ));
                }
            }
        } else if let Some(e) = line.strip_prefix("EXPOSURE=") {
            match e.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => exposure *= v,
                _ => {
                    return Err(ImageError::new(
                        "header EXPOSURE",
                        format!("`{}` is not a positive number", e.trim()),
                    ));
                }
            }
        } else if let Some(v) = line.strip_prefix("VIEW=") {
            view = Some(v.trim().to_string());
        }
    }
    if !(exposure.is_finite() && exposure > 0.0) {
        return Err(ImageError::new(
            "header EXPOSURE",
            "the product of the EXPOSURE lines is not a positive finite number",
        ));
    }
    Ok((xyz, exposure, view))
}

/// A Radiance perspective view (`-vtv`), the options `viewray` uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    /// Eye, m (`-vp`).
    pub vp: [f64; 3],
    /// Viewing direction (`-vd`), not necessarily unit.
    pub vd: [f64; 3],
    /// Up vector (`-vu`, default 0 0 1).
    pub vu: [f64; 3],
    /// Full horizontal and vertical angles, degrees (`-vh`, `-vv`, defaults 45).
    pub vh: f64,
    pub vv: f64,
    /// Shift and lift, in image widths and heights (`-vs`, `-vl`, default 0).
    pub vs: f64,
    pub vl: f64,
}

impl Default for CameraView {
    fn default() -> Self {
        // rpict's defaults
        Self {
            vp: [0.0; 3],
            vd: [0.0, 1.0, 0.0],
            vu: [0.0, 0.0, 1.0],
            vh: 45.0,
            vv: 45.0,
            vs: 0.0,
            vl: 0.0,
        }
    }
}

/// Parses a Radiance view string (`rpict -v…` options or a `VIEW=` line). Only the
/// perspective type `-vtv` is accepted; `-vo`/`-va` (clipping) are read and ignored; a bare
/// `rvu`/`rpict` word at the start is skipped. Each error names the option.
pub fn parse_view(s: &str) -> Result<CameraView, ImageError> {
    let mut v = CameraView::default();
    let words: Vec<&str> = s.split_whitespace().collect();
    let num = |k: usize, opt: &str| -> Result<f64, ImageError> {
        let w = words
            .get(k)
            .ok_or_else(|| ImageError::new(format!("view {opt}"), "a number is missing"))?;
        match w.parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() <= 1.0e5 => Ok(x),
            _ => Err(ImageError::new(
                format!("view {opt}"),
                format!("`{w}` is not a finite number within ±1e5"),
            )),
        }
    };
    let mut k = 0;
    let mut typed = false;
    while k < words.len() {
        let w = words[k];
        let vec3 = |k: usize| -> Result<[f64; 3], ImageError> {
            Ok([num(k + 1, w)?, num(k + 2, w)?, num(k + 3, w)?])
        };
        match w {
            "rvu" | "rpict" | "rtrace" if k == 0 => k += 1,
            "-vtv" => {
                typed = true;
                k += 1;
            }
            t if t.starts_with("-vt") => {
                return Err(ImageError::new(
                    "view -vt",
                    format!("`{t}`: only perspective views (-vtv) are supported"),
                ));
            }
            "-vp" => {
                v.vp = vec3(k)?;
                k += 4;
            }
            "-vd" => {
                v.vd = vec3(k)?;
                k += 4;
            }
            "-vu" => {
                v.vu = vec3(k)?;
                k += 4;
            }
            "-vh" | "-vv" | "-vs" | "-vl" | "-vo" | "-va" => {
                let x = num(k + 1, w)?;
                match w {
                    "-vh" => v.vh = x,
                    "-vv" => v.vv = x,
                    "-vs" => v.vs = x,
                    "-vl" => v.vl = x,
                    _ => {}
                }
                k += 2;
            }
            other => {
                return Err(ImageError::new(
                    "view",
                    format!("unknown option `{other}` (expected -vtv -vp -vd -vu -vh -vv -vs -vl)"),
                ));
            }
        }
    }
    if !typed {
        return Err(ImageError::new(
            "view -vtv",
            "the view type must be given as -vtv (perspective)",
        ));
    }
    for (name, a) in [("-vh", v.vh), ("-vv", v.vv)] {
        if !(a > 0.0 && a < 180.0) {
            return Err(ImageError::new(
                format!("view {name}"),
                format!("a perspective angle must lie in (0°, 180°), got {a}"),
            ));
        }
    }
    if norm(v.vd) < 1e-9 {
        return Err(ImageError::new("view -vd", "the direction is zero"));
    }
    if norm(cross(v.vd, v.vu)) < 1e-9 * norm(v.vd) * norm(v.vu).max(1e-300) {
        return Err(ImageError::new(
            "view -vu",
            "the up vector is zero or parallel to the view direction",
        ));
    }
    Ok(v)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

impl CameraView {
    /// The ray through the centre of pixel (i, j), j from the top, of a w × h picture:
    /// Radiance's `viewray` for -vtv (hvec = ‖vd × vu‖·2 tan(vh/2), vvec = ‖hvec × vd‖·2 tan(vv/2),
    /// d = vd + (x − ½ + vs)·hvec + (y − ½ + vl)·vvec with x, y the pixel centre in [0, 1],
    /// y from the bottom).
    pub fn ray(&self, i: usize, j: usize, w: usize, h: usize) -> [f64; 3] {
        let d = unit(self.vd);
        let hn = 2.0 * (self.vh.to_radians() / 2.0).tan();
        let vn = 2.0 * (self.vv.to_radians() / 2.0).tan();
        let hv = unit(cross(d, self.vu));
        let vv = unit(cross(hv, d));
        let x = (i as f64 + 0.5) / w as f64 - 0.5 + self.vs;
        let y = 1.0 - (j as f64 + 0.5) / h as f64 - 0.5 + self.vl;
        [
            d[0] + x * hn * hv[0] + y * vn * vv[0],
            d[1] + x * hn * hv[1] + y * vn * vv[1],
            d[2] + x * hn * hv[2] + y * vn * vv[2],
        ]
    }

    /// Where a ray meets the road plane z = 0, when the eye is above it, the ray goes down
    /// and the point is within [`MAX_DISTANCE_M`].
    pub fn road_point(&self, d: [f64; 3]) -> Option<[f64; 2]> {
        if self.vp[2] <= 0.0 || d[2] >= 0.0 {
            return None;
        }
        let t = -self.vp[2] / d[2];
        let p = [self.vp[0] + t * d[0], self.vp[1] + t * d[1]];
        let dist = ((p[0] - self.vp[0]).powi(2) + (p[1] - self.vp[1]).powi(2)).sqrt();
        (dist <= MAX_DISTANCE_M).then_some(p)
    }
}

/// How an image's pixels were used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PixelCounts {
    pub total: usize,
    /// Pixels whose ray meets the road plane.
    pub on_road_plane: usize,
    /// … on the chosen carriageway.
    pub on_carriageway: usize,
    /// … and not masked out, with a positive luminance below [`MAX_ROAD_LUMINANCE`]: the
    /// readings.
    pub used: usize,
}

/// The readings of one image: every pixel whose ray meets carriageway strip `carriageway`
/// of `scheme`, that `mask` (same size; a pixel is used where its mask value is > 0) keeps,
/// and whose luminance is positive and finite, with each reading's pixel (row-major index).
/// Fewer than [`MIN_ROAD_PIXELS`] is an error saying how many are needed.
pub fn readings_from_image(
    scheme: &Scheme,
    carriageway: usize,
    image: &LuminanceImage,
    view: &CameraView,
    mask: Option<&LuminanceImage>,
) -> Result<(Vec<Reading>, Vec<usize>, PixelCounts), ImageError> {
    let Some(strip) = scheme.strips.get(carriageway) else {
        return Err(ImageError::new("carriageway", "no such strip"));
    };
    if let Some(m) = mask
        && (m.width, m.height) != (image.width, image.height)
    {
        return Err(ImageError::new(
            "mask",
            format!(
                "{} × {} pixels, the image is {} × {}",
                m.width, m.height, image.width, image.height
            ),
        ));
    }
    if view.vp[2] <= 0.0 {
        return Err(ImageError::new(
            "view -vp",
            format!(
                "the eye is at z = {} m: it must be above the road",
                view.vp[2]
            ),
        ));
    }
    let (w, h) = (image.width, image.height);
    let mut counts = PixelCounts {
        total: w * h,
        ..PixelCounts::default()
    };
    let (mut out, mut pixels) = (Vec::new(), Vec::new());
    for j in 0..h {
        for i in 0..w {
            let Some(p) = view.road_point(view.ray(i, j, w, h)) else {
                continue;
            };
            counts.on_road_plane += 1;
            if !strip.contains(p[1]) {
                continue;
            }
            counts.on_carriageway += 1;
            let k = j * w + i;
            if mask.is_some_and(|m| m.luminance[k] <= 0.0) {
                continue;
            }
            let l = image.luminance[k];
            // a lamp seen in a puddle is not road luminance (and beyond what a reading may be)
            if !(l.is_finite() && l > 0.0 && l < MAX_ROAD_LUMINANCE) {
                continue;
            }
            counts.used += 1;
            pixels.push(k);
            out.push(Reading {
                eye: view.vp,
                point: p,
                luminance: l,
            });
        }
    }
    if counts.used < MIN_ROAD_PIXELS {
        let what = if counts.on_road_plane == 0 {
            "the view does not see the road plane".to_string()
        } else if counts.on_carriageway == 0 {
            format!("the view does not see carriageway \"{}\"", strip.id)
        } else {
            format!(
                "{} pixels see carriageway \"{}\", {} of them usable (unmasked, lit)",
                counts.on_carriageway, strip.id, counts.used
            )
        };
        return Err(ImageError::new(
            "pixels",
            format!("{what}; at least {MIN_ROAD_PIXELS} road pixels are needed"),
        ));
    }
    Ok((out, pixels, counts))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_view_string_parses_with_defaults_and_names_bad_options() {
        let v = parse_view("-vtv -vp 1 2 1.5 -vd 1 0 -0.02 -vh 10 -vv 4").unwrap();
        assert_eq!(v.vp, [1.0, 2.0, 1.5]);
        assert_eq!(v.vu, [0.0, 0.0, 1.0]);
        assert_eq!((v.vh, v.vv, v.vs, v.vl), (10.0, 4.0, 0.0, 0.0));
        assert_eq!(parse_view("-vth -vp 0 0 1").unwrap_err().part, "view -vt");
        assert_eq!(parse_view("-vtv -vp 0 0").unwrap_err().part, "view -vp");
        assert_eq!(
            parse_view("-vtv -vd 0 0 1 -vu 0 0 2").unwrap_err().part,
            "view -vu"
        );
        assert_eq!(parse_view("-vtv -vh 190").unwrap_err().part, "view -vh");
        assert_eq!(parse_view("-vp 0 0 1").unwrap_err().part, "view -vtv");
    }

    /// The centre pixel's ray is the view direction; the right edge is tan(vh/2) to the right
    /// (vd × vu), the top edge tan(vv/2) up.
    #[test]
    fn rays_follow_radiance_viewray() {
        let v = parse_view("-vtv -vp 0 0 2 -vd 1 0 0 -vu 0 0 1 -vh 90 -vv 90").unwrap();
        let c = v.ray(1, 1, 3, 3);
        assert!((c[0] - 1.0).abs() < 1e-12 && c[1].abs() < 1e-12 && c[2].abs() < 1e-12);
        // pixel centre 2.5/3 across: x − ½ = 1/3 → 2·tan 45°/3 to the right (−y)
        let r = v.ray(2, 1, 3, 3);
        assert!((r[1] + 2.0 / 3.0).abs() < 1e-12, "{r:?}");
        let t = v.ray(1, 0, 3, 3);
        assert!((t[2] - 2.0 / 3.0).abs() < 1e-12, "{t:?}");
        let shifted = parse_view("-vtv -vd 1 0 0 -vh 90 -vv 90 -vs 0.5").unwrap();
        assert!((shifted.ray(1, 1, 3, 3)[1] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn exposure_is_divided_out_and_non_pictures_are_named() {
        let l = [10.0, 20.0, 0.0, 5.0];
        let mut data = hdr::write(2, 2, &l, "-vtv -vp 0 0 1.5 -vd 1 0 0");
        // the stored values are 4 × the luminance; EXPOSURE=2 twice says so
        let pic = hdr::write(2, 2, &l.map(|v| 4.0 * v), "-vtv");
        let end = pic.windows(2).position(|w| w == b"\n\n").unwrap();
        let mut with_exp = pic[..end + 1].to_vec();
        with_exp.extend_from_slice(b"EXPOSURE=2\nEXPOSURE=2.0\n");
        with_exp.extend_from_slice(&pic[end + 1..]);
        let a = read_hdr(&data).unwrap();
        let b = read_hdr(&with_exp).unwrap();
        assert_eq!(b.exposure, 4.0);
        for (k, want) in l.iter().enumerate() {
            assert!((a.luminance[k] - want).abs() <= want / 100.0);
            assert!((b.luminance[k] - want).abs() <= want / 100.0);
        }
        assert_eq!(a.view.as_deref(), Some("-vtv -vp 0 0 1.5 -vd 1 0 0"));
        assert_eq!(read_hdr(b"P6\n2 2\n255\n").unwrap_err().part, "header");
        data.truncate(data.len() - 3);
        let e = read_hdr(&data).unwrap_err();
        assert_eq!(e.part, "scanline 2 of 2", "{e}");
        assert!(e.message.contains("truncated"), "{e}");
        let at = with_exp.windows(3).position(|w| w == b"2.0").unwrap();
        let mut bad = with_exp.clone();
        bad.splice(at..at + 3, b"-1 ".iter().copied());
        assert_eq!(read_hdr(&bad).unwrap_err().part, "header EXPOSURE");
    }
}
