//! Colour maps of the false-colour pictures: viridis (perceptually uniform, the default) and a
//! stepped "classic" blue → red map as planning tools print it.

/// The colour map of a picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMap {
    /// Matplotlib's viridis (van der Walt & Smith 2015), perceptually uniform, continuous.
    #[default]
    Viridis,
    /// Stepped blue–cyan–green–yellow–red: one flat colour per band between isoline levels.
    Classic,
}

/// Viridis at t = 0, 0.1, …, 1 (matplotlib's published values, sRGB).
const VIRIDIS: [[u8; 3]; 11] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x24, 0x75],
    [0x41, 0x44, 0x87],
    [0x35, 0x5f, 0x8d],
    [0x2a, 0x78, 0x8e],
    [0x21, 0x91, 0x8c],
    [0x22, 0xa8, 0x84],
    [0x44, 0xbf, 0x70],
    [0x7a, 0xd1, 0x51],
    [0xbd, 0xdf, 0x26],
    [0xfd, 0xe7, 0x25],
];

/// The classic map's anchors (blue, cyan, green, yellow, red).
const CLASSIC: [[u8; 3]; 5] = [
    [0x1f, 0x3f, 0xd0],
    [0x20, 0xc8, 0xe8],
    [0x30, 0xc0, 0x40],
    [0xf0, 0xe0, 0x30],
    [0xe0, 0x30, 0x20],
];

fn lerp_table(table: &[[u8; 3]], t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * (table.len() - 1) as f64;
    let i = (f.floor() as usize).min(table.len() - 2);
    let u = f - i as f64;
    let (a, b) = (table[i], table[i + 1]);
    let mix = |k: usize| (a[k] as f64 + (b[k] as f64 - a[k] as f64) * u).round() as u8;
    [mix(0), mix(1), mix(2)]
}

impl ColorMap {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "viridis" => Some(Self::Viridis),
            "classic" => Some(Self::Classic),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Viridis => "viridis",
            Self::Classic => "classic",
        }
    }
}

/// A colour scale: a map over [lo, hi] with the isoline levels (the classic map's bands).
#[derive(Debug, Clone, PartialEq)]
pub struct Scale {
    pub map: ColorMap,
    pub lo: f64,
    pub hi: f64,
    /// Round levels strictly inside (lo, hi), ascending.
    pub levels: Vec<f64>,
    pub step: f64,
}

impl Scale {
    /// A scale over [lo, hi] with about `target` round levels.
    pub fn new(map: ColorMap, lo: f64, hi: f64, target: f64) -> Self {
        let (lo, hi) = if hi > lo { (lo, hi) } else { (lo, lo + 1.0) };
        let (levels, step) = crate::render::svg::levels_between(lo, hi, target);
        Scale {
            map,
            lo,
            hi,
            levels,
            step,
        }
    }

    /// Position of `v` on the scale, 0..1.
    pub fn t(&self, v: f64) -> f64 {
        ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
    }

    /// The colour of value `v` (sRGB).
    pub fn rgb(&self, v: f64) -> [u8; 3] {
        match self.map {
            ColorMap::Viridis => lerp_table(&VIRIDIS, self.t(v)),
            ColorMap::Classic => {
                let band = self.levels.iter().filter(|&&l| v >= l).count();
                let bands = self.levels.len() + 1;
                let t = if bands <= 1 {
                    0.5
                } else {
                    band as f64 / (bands - 1) as f64
                };
                lerp_table(&CLASSIC, t)
            }
        }
    }

    /// The colour of `v` as `#rrggbb`.
    pub fn hex(&self, v: f64) -> String {
        let [r, g, b] = self.rgb(v);
        format!("#{r:02x}{g:02x}{b:02x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_middle() {
        let s = Scale::new(ColorMap::Viridis, 0.0, 10.0, 10.0);
        assert_eq!(s.hex(0.0), "#440154");
        assert_eq!(s.hex(10.0), "#fde725");
        assert_eq!(s.hex(5.0), "#21918c");
        assert_eq!(s.hex(-3.0), "#440154");
    }

    #[test]
    fn classic_is_flat_within_a_band() {
        let s = Scale::new(ColorMap::Classic, 0.0, 10.0, 10.0);
        assert_eq!(s.levels.len(), 9);
        assert_eq!(s.hex(3.1), s.hex(3.9));
        assert_ne!(s.hex(3.9), s.hex(4.0));
        assert_eq!(s.hex(0.0), "#1f3fd0");
        assert_eq!(s.hex(10.0), "#e03020");
    }
}
