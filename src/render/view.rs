//! The observer's view: a perspective picture of the road luminance as the EN 13201-3
//! observer sees it (eye at the observer's position, 1.5 m high and 60 m before the field by
//! default, STANDARDS.md §4.5), looking along the lane at the field's centre. Each pixel's ray
//! meets the road plane z = 0 at (x, y); L there is the engine's own luminance
//! (`Calculator::luminance`: r at α = 1° as EN 13201-3 defines it, maintained, the same window
//! of luminaires, STANDARDS.md §2, §4.4) for that observer. Pixels whose ray misses the road
//! (sky, beyond `MAX_DISTANCE_M`) or lands on a strip without a surface are 0.

use rayon::prelude::*;

use crate::calc::{Calculator, Control, Evaluation, Observer};
use crate::render::colormap::{ColorMap, Scale};
use crate::render::plan::{PlanError, strip_index};
use crate::render::svg::{self, n, text};
use crate::scheme::{Direction, Scheme};

/// Largest picture, pixels.
pub const MAX_VIEW_PIXELS: usize = 4_194_304;
/// Largest side, pixels.
pub const MAX_VIEW_SIDE: usize = 4096;
/// Rays meeting the road farther than this (m) are sky.
pub const MAX_DISTANCE_M: f64 = 2000.0;

/// Which view: the observer `observer` (None = lowest Uo) of carriageway `area`.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewSpec {
    pub area: String,
    pub observer: Option<usize>,
    pub width: usize,
    pub height: usize,
    /// Full horizontal field of view, degrees.
    pub fov_deg: f64,
}

impl Default for ViewSpec {
    fn default() -> Self {
        Self {
            area: String::new(),
            observer: None,
            width: 640,
            height: 360,
            fov_deg: 12.0,
        }
    }
}

/// A computed view: luminance per pixel (cd/m², row-major, top row first) and its camera.
#[derive(Debug, Clone)]
pub struct View {
    pub width: usize,
    pub height: usize,
    pub luminance: Vec<f64>,
    /// Whether the pixel's ray lands on a carriageway (the luminance is the engine's there).
    pub on_road: Vec<bool>,
    pub eye: [f64; 3],
    pub dir: [f64; 3],
    pub fov_h_deg: f64,
    pub fov_v_deg: f64,
    pub title: String,
}

/// The camera of a view: unit forward, right and up vectors and the half-angle tangents.
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    pub eye: [f64; 3],
    pub f: [f64; 3],
    pub r: [f64; 3],
    pub u: [f64; 3],
    pub th: f64,
    pub tv: f64,
}

impl Camera {
    /// The EN observer's camera: looking along its direction at the field's centre line point.
    pub fn of(obs: &Observer, target_x: f64, spec: &ViewSpec) -> Self {
        let s = obs.direction.sign();
        let dist = (target_x - obs.x).abs().max(1.0);
        let pitch = (obs.z / dist).atan();
        let f = [s * pitch.cos(), 0.0, -pitch.sin()];
        let r = [0.0, -s, 0.0];
        let u = cross(r, f);
        let th = (spec.fov_deg.to_radians() / 2.0).tan();
        Camera {
            eye: [obs.x, obs.y, obs.z],
            f,
            r,
            u,
            th,
            tv: th * spec.height as f64 / spec.width as f64,
        }
    }

    /// The ray through the centre of pixel (i, j), j from the top (Radiance's `viewray` for
    /// `-vtv`: image plane at tan of the half angles).
    pub fn ray(&self, i: usize, j: usize, w: usize, h: usize) -> [f64; 3] {
        let a = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * self.th;
        let b = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * self.tv;
        [
            self.f[0] + a * self.r[0] + b * self.u[0],
            self.f[1] + a * self.r[1] + b * self.u[1],
            self.f[2] + a * self.r[2] + b * self.u[2],
        ]
    }

    /// Where a ray meets the road plane z = 0, if ahead and within [`MAX_DISTANCE_M`].
    pub fn road_point(&self, d: [f64; 3]) -> Option<(f64, f64)> {
        if d[2] >= 0.0 {
            return None;
        }
        let t = -self.eye[2] / d[2];
        let (x, y) = (self.eye[0] + t * d[0], self.eye[1] + t * d[1]);
        let dist = ((x - self.eye[0]).powi(2) + (y - self.eye[1]).powi(2)).sqrt();
        (dist <= MAX_DISTANCE_M).then_some((x, y))
    }

    /// The Radiance view options of this camera (`rpict -vf`, the picture's `VIEW=`).
    pub fn radiance_view(&self, spec: &ViewSpec) -> String {
        let vv = 2.0 * self.tv.atan().to_degrees();
        format!(
            "-vtv -vp {} {} {} -vd {} {} {} -vu 0 0 1 -vh {} -vv {} -vs 0 -vl 0",
            self.eye[0],
            self.eye[1],
            self.eye[2],
            self.f[0],
            self.f[1],
            self.f[2],
            spec.fov_deg,
            vv
        )
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Checks the picture parameters (the parameter at fault named).
pub fn check(spec: &ViewSpec) -> Result<(), PlanError> {
    for (name, v) in [("width", spec.width), ("height", spec.height)] {
        if !(16..=MAX_VIEW_SIDE).contains(&v) {
            return Err(PlanError::new(
                name,
                format!("must be 16 … {MAX_VIEW_SIDE} pixels, got {v}"),
            ));
        }
    }
    if spec.width * spec.height > MAX_VIEW_PIXELS {
        return Err(PlanError::new(
            "width",
            format!(
                "{} × {} pixels is more than the {MAX_VIEW_PIXELS} a view may have",
                spec.width, spec.height
            ),
        ));
    }
    if !(spec.fov_deg.is_finite() && (0.5..=120.0).contains(&spec.fov_deg)) {
        return Err(PlanError::new(
            "fov_deg",
            format!("must be 0.5 … 120 degrees, got {}", spec.fov_deg),
        ));
    }
    Ok(())
}

/// The observer and camera of `spec`.
pub fn camera(
    scheme: &Scheme,
    ev: &Evaluation,
    spec: &ViewSpec,
) -> Result<(Observer, usize, Camera), PlanError> {
    check(spec)?;
    let strip = strip_index(scheme, &spec.area)?;
    let cw = ev
        .carriageways
        .iter()
        .find(|c| c.strip == strip)
        .ok_or_else(|| {
            PlanError::new(
                "area",
                format!("`{}` is not a carriageway: it has no observer", spec.area),
            )
        })?;
    let o = spec.observer.unwrap_or(cw.worst.uo_observer);
    let Some(ob) = cw.observers.get(o) else {
        return Err(PlanError::new(
            "observer",
            format!(
                "observer {o} does not exist: `{}` has {} observers",
                spec.area,
                cw.observers.len()
            ),
        ));
    };
    let f = &scheme.field;
    let target = (f.x0 + f.x1()) / 2.0;
    Ok((ob.observer, o, Camera::of(&ob.observer, target, spec)))
}

/// Computes the view (parallel over picture rows; stops when `control` is cancelled).
pub fn observer_view(
    scheme: &Scheme,
    ev: &Evaluation,
    spec: &ViewSpec,
    control: &Control<'_>,
) -> Result<Option<View>, PlanError> {
    let (obs, o, cam) = camera(scheme, ev, spec)?;
    let calc = Calculator::new(scheme);
    let (w, h) = (spec.width, spec.height);
    let mut lum = vec![0.0; w * h];
    let mut road = vec![false; w * h];
    lum.par_chunks_mut(w)
        .zip(road.par_chunks_mut(w))
        .enumerate()
        .for_each(|(j, (row, on))| {
            if control.cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return;
            }
            for i in 0..w {
                let Some((x, y)) = cam.road_point(cam.ray(i, j, w, h)) else {
                    continue;
                };
                let Some(st) = scheme
                    .strips
                    .iter()
                    .find(|s| s.contains(y) && s.kind == crate::scheme::StripKind::Carriageway)
                else {
                    continue;
                };
                if let Some((_, surface)) = &st.surface {
                    row[i] = calc.luminance(surface, x, y, &obs)[1];
                    on[i] = true;
                }
            }
        });
    if control.cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Ok(None);
    }
    let dir = match obs.direction {
        Direction::PosX => "+x",
        Direction::NegX => "−x",
    };
    Ok(Some(View {
        width: w,
        height: h,
        luminance: lum,
        on_road: road,
        eye: cam.eye,
        dir: cam.f,
        fov_h_deg: spec.fov_deg,
        fov_v_deg: 2.0 * cam.tv.atan().to_degrees(),
        title: format!(
            "{}: observer {o}, eye ({}, {}, {}) m looking {dir}, field of view {}° × {:.1}°",
            spec.area,
            svg::n(obs.x),
            svg::n(obs.y),
            svg::n(obs.z),
            svg::n(spec.fov_deg),
            2.0 * cam.tv.atan().to_degrees()
        ),
    }))
}

/// The colour scale of a view: 0 … the largest road luminance, viridis.
pub fn scale_of(v: &View) -> Scale {
    let hi = v
        .luminance
        .iter()
        .zip(&v.on_road)
        .filter(|(_, r)| **r)
        .map(|(l, _)| *l)
        .fold(0.0, f64::max);
    Scale::new(ColorMap::Viridis, 0.0, hi.max(1e-6), 8.0)
}

/// False-colour RGB of the view; off-road pixels dark grey.
pub fn rgb(v: &View, scale: &Scale) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.luminance.len() * 3);
    for (l, r) in v.luminance.iter().zip(&v.on_road) {
        if *r {
            out.extend_from_slice(&scale.rgb(*l));
        } else {
            out.extend_from_slice(&[40, 40, 40]);
        }
    }
    out
}

/// The legend and title drawn over the picture (transparent SVG, same size as the view).
pub fn overlay_svg(v: &View, scale: &Scale) -> String {
    let (w, h) = (v.width as f64, v.height as f64);
    let k = (w / 640.0).clamp(0.5, 3.0);
    let mut o = String::new();
    svg::open(&mut o, w, h);
    let bw = (w * 0.45).min(420.0 * k);
    let (x0, y0) = (10.0 * k, h - 34.0 * k);
    let _ = std::fmt::Write::write_fmt(
        &mut o,
        format_args!(
            "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#000000\" fill-opacity=\"0.55\"/>\
             <rect x=\"0\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#000000\" fill-opacity=\"0.55\"/>",
            n(w),
            n(20.0 * k),
            n(h - 46.0 * k),
            n(bw + 130.0 * k),
            n(46.0 * k)
        ),
    );
    o.push_str("<g fill=\"#ffffff\">");
    text(&mut o, 6.0 * k, 14.0 * k, 11.0 * k, "start", &v.title);
    o.push_str("</g>");
    for s in 0..100 {
        let val = scale.hi * (s as f64 + 0.5) / 100.0;
        let _ = std::fmt::Write::write_fmt(
            &mut o,
            format_args!(
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                n(x0 + bw * s as f64 / 100.0),
                n(y0),
                n(bw / 100.0 + 0.05),
                n(10.0 * k),
                scale.hex(val)
            ),
        );
    }
    o.push_str("<g fill=\"#ffffff\">");
    text(&mut o, x0, y0 + 22.0 * k, 10.0 * k, "start", "0");
    text(
        &mut o,
        x0 + bw,
        y0 + 22.0 * k,
        10.0 * k,
        "end",
        &svg::label(scale.hi, 3),
    );
    text(
        &mut o,
        x0 + bw + 8.0 * k,
        y0 + 9.0 * k,
        10.0 * k,
        "start",
        "L (cd/m²), maintained",
    );
    o.push_str("</g></svg>");
    o
}

/// The view as a PNG: false colour with the legend drawn over it.
pub fn png(v: &View) -> Result<Vec<u8>, crate::render::raster::RasterError> {
    use resvg::tiny_skia;
    let scale = scale_of(v);
    let rgb = rgb(v, &scale);
    let mut pm = tiny_skia::Pixmap::new(v.width as u32, v.height as u32)
        .ok_or_else(|| crate::render::raster::RasterError("empty picture".into()))?;
    for (px, c) in pm.pixels_mut().iter_mut().zip(rgb.chunks_exact(3)) {
        *px = tiny_skia::PremultipliedColorU8::from_rgba(c[0], c[1], c[2], 255)
            .unwrap_or(tiny_skia::PremultipliedColorU8::TRANSPARENT);
    }
    let t = crate::render::raster::tree(&overlay_svg(v, &scale))?;
    resvg::render(&t, tiny_skia::Transform::identity(), &mut pm.as_mut());
    pm.encode_png()
        .map_err(|e| crate::render::raster::RasterError(format!("PNG: {e}")))
}

/// The view as a Radiance picture of absolute luminance.
pub fn hdr(v: &View, view_options: &str) -> Vec<u8> {
    crate::render::hdr::write(v.width, v.height, &v.luminance, view_options)
}

/// The view as SVG (for the report): colour runs of each row merged into one rectangle.
pub fn svg(v: &View) -> String {
    let scale = scale_of(v);
    let (w, h) = (v.width as f64, v.height as f64);
    let mut o = String::new();
    svg::open(&mut o, w, h);
    o.push_str("<g shape-rendering=\"crispEdges\">");
    // 48 colour steps, so that runs of a row merge (a vector picture of a few thousand rects)
    let q = |l: f64| scale.hi * (((scale.t(l) * 48.0).floor().min(47.0)) + 0.5) / 48.0;
    let mut rgb = Vec::with_capacity(v.luminance.len() * 3);
    for (l, r) in v.luminance.iter().zip(&v.on_road) {
        rgb.extend_from_slice(&if *r { scale.rgb(q(*l)) } else { [40, 40, 40] });
    }
    for j in 0..v.height {
        let mut i = 0;
        while i < v.width {
            let c = &rgb[(j * v.width + i) * 3..(j * v.width + i) * 3 + 3];
            let mut e = i + 1;
            while e < v.width && &rgb[(j * v.width + e) * 3..(j * v.width + e) * 3 + 3] == c {
                e += 1;
            }
            let _ = std::fmt::Write::write_fmt(
                &mut o,
                format_args!(
                    "<rect x=\"{i}\" y=\"{j}\" width=\"{}\" height=\"1.05\" fill=\"#{:02x}{:02x}{:02x}\"/>",
                    e - i,
                    c[0],
                    c[1],
                    c[2]
                ),
            );
            i = e;
        }
    }
    o.push_str("</g>");
    let ov = overlay_svg(v, &scale);
    // the overlay's content without its own <svg> wrapper
    if let (Some(a), Some(b)) = (ov.find('>'), ov.rfind("</svg>")) {
        o.push_str(&ov[a + 1..b]);
    }
    o.push_str("</svg>");
    o
}
