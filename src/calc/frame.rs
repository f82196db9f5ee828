//! Conventions of the whole engine, stated once (issue 4 §1; STANDARDS.md §1):
//!
//! * World frame: x along the road in the observers' viewing direction, y across the road,
//!   z up, road surface z = 0, y = 0 at the first strip's outer edge. Lengths in m.
//! * Photometric frame (type C): C = 0° along +x and C = 90° towards +y for an unrotated,
//!   untilted luminaire; C counter-clockwise seen from above; γ from nadir (0° straight down).
//! * `rotation` ψ turns the luminaire counter-clockwise seen from above: the C0 direction points
//!   at azimuth ψ from +x. A row "facing" +y/−y gets ψ = 90° − C_street / 270° − C_street.
//! * Tilt δ (= tilt in application − tilt during measurement) turns the luminaire about its
//!   C0–C180 axis; positive δ raises the C90 side (the beam moves across the road towards C90).
//! * Angle recipe (STANDARDS.md §1.2): e_C0 = (cos ψ, sin ψ, 0),
//!   e_C90 = (−sin ψ cos δ, cos ψ cos δ, sin δ), n = (−sin ψ sin δ, cos ψ sin δ, −cos δ);
//!   for v = P − L: γ = ∠(v, n), C = atan2(v·e_C90, v·e_C0) mod 360°.
//! * Road-surface angles (STANDARDS.md §1.3): tan ε = horizontal distance luminaire foot →
//!   point / H; β = plan angle between observer → point and point → luminaire foot
//!   (β = 0 when the luminaire is straight beyond the point), folded into [0°, 180°].

/// The conventions as one text, carried in every result.
pub const CONVENTIONS: &str = "x along the road in the observers' viewing direction, y across, z up, \
road z = 0, y = 0 at the first strip's outer edge; photometric C = 0° along +x, C = 90° towards +y, \
counter-clockwise seen from above, γ from nadir; rotation ψ turns the luminaire counter-clockwise \
seen from above (C0 at azimuth ψ); positive tilt raises the C90 side; tilt used = tilt in \
application − tilt during measurement; tan ε = horizontal distance / H; β = plan angle between \
observer→point and point→luminaire foot (0° = luminaire beyond the point), folded to 0…180°; \
r-table at α = 1° unless stated 'informative real α'";

/// atan(k/8), k = 0…8 (correctly rounded).
const ATAN_EIGHTHS: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    std::f64::consts::FRAC_PI_4,
];

/// atan2(y, x) in degrees, (−180°, 180°], for the hot path: [`atan2_deg_lanes`] with one lane.
#[inline(always)]
pub fn atan2_deg(y: f64, x: f64) -> f64 {
    atan2_deg_lanes([y], [x])[0]
}

/// atan2(yₗ, xₗ) in degrees, (−180°, 180°], for N independent lanes at once. With
/// a = min(|x|, |y|), b = max(|x|, |y|), t = a/b and k = nearest integer to 8t:
/// atan(t) = atan(k/8) + atan(u), u = (a − (k/8)·b)/(b + (k/8)·a), |u| ≤ 1/16, and atan(u)
/// is its Taylor series to u¹³ (remainder < 1e-18·|u|) in Estrin's scheme; then the quadrant.
///
/// Why lanes: on this hot path the cost is the latency of that chain (two dependent
/// divisions, the polynomial), not the number of operations; each step is written as a loop
/// over the lanes, which the compiler turns into SSE2 vector operations (2 lanes per
/// instruction, baseline x86-64), so 2 or 4 arc tangents cost little more than one.
/// Every lane goes through the same IEEE operations whatever N, so a lane's value does not
/// depend on N or on its neighbours (tested), on the machine or on the thread. Agrees with
/// `f64::atan2` to a few ulp (tested). If any lane has a zero, infinite or NaN argument pair
/// the lanes are done one by one, with `f64::atan2` for those.
#[inline(always)]
pub fn atan2_deg_lanes<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    let mut regular = true;
    for l in 0..N {
        let (ax, ay) = (x[l].abs(), y[l].abs());
        regular &= (ax > 0.0 || ay > 0.0) & ax.is_finite() & ay.is_finite();
    }
    if !regular {
        let mut r = [0.0; N];
        for l in 0..N {
            let (ax, ay) = (x[l].abs(), y[l].abs());
            r[l] = if (ax > 0.0 || ay > 0.0) && ax.is_finite() && ay.is_finite() {
                atan2_deg_lanes([y[l]], [x[l]])[0]
            } else {
                y[l].atan2(x[l]).to_degrees()
            };
        }
        return r;
    }
    let (mut a, mut b) = ([0.0; N], [0.0; N]);
    for l in 0..N {
        let (ax, ay) = (x[l].abs(), y[l].abs());
        a[l] = ax.min(ay);
        b[l] = ax.max(ay);
    }
    let (mut c, mut base) = ([0.0; N], [0.0; N]);
    for l in 0..N {
        let k = (a[l] / b[l] * 8.0 + 0.5) as i32; // 0..=8
        c[l] = k as f64 * 0.125;
        base[l] = ATAN_EIGHTHS[k as usize & 15];
    }
    let mut r = [0.0; N];
    for l in 0..N {
        let u = (a[l] - c[l] * b[l]) / (b[l] + c[l] * a[l]);
        let z = u * u;
        let z2 = z * z;
        let z4 = z2 * z2;
        let q = (1.0 + z * (-1.0 / 3.0))
            + z2 * (1.0 / 5.0 + z * (-1.0 / 7.0))
            + z4 * ((1.0 / 9.0 + z * (-1.0 / 11.0)) + z2 * (1.0 / 13.0));
        r[l] = base[l] + u * q;
    }
    for l in 0..N {
        let mut v = r[l];
        v = if y[l].abs() > x[l].abs() {
            std::f64::consts::FRAC_PI_2 - v
        } else {
            v
        };
        v = if x[l] < 0.0 {
            std::f64::consts::PI - v
        } else {
            v
        };
        r[l] = v.copysign(y[l]).to_degrees();
    }
    r
}

/// The attitude of one luminaire row as three unit vectors (STANDARDS.md §1.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// C0 direction (horizontal).
    pub e0: [f64; 3],
    /// C90 direction.
    pub e90: [f64; 3],
    /// Downward axis (nadir).
    pub n: [f64; 3],
}

impl Attitude {
    /// Attitude for rotation ψ and tilt δ, both in degrees.
    pub fn new(rotation_deg: f64, tilt_deg: f64) -> Self {
        let (sp, cp) = rotation_deg.to_radians().sin_cos();
        let (sd, cd) = tilt_deg.to_radians().sin_cos();
        Self {
            e0: [cp, sp, 0.0],
            e90: [-sp * cd, cp * cd, sd],
            n: [-sp * sd, cp * sd, -cd],
        }
    }

    /// Photometric (C, γ) in degrees of the direction v = P − L (any length > 0).
    /// A zero vector gives (0, 0): never NaN.
    #[inline]
    pub fn c_gamma(&self, v: [f64; 3]) -> (f64, f64) {
        let a = v[0] * self.e0[0] + v[1] * self.e0[1] + v[2] * self.e0[2];
        let b = v[0] * self.e90[0] + v[1] * self.e90[1] + v[2] * self.e90[2];
        let down = v[0] * self.n[0] + v[1] * self.n[1] + v[2] * self.n[2];
        let horiz = (a * a + b * b).sqrt();
        // atan2 form of ∠(v, n): exact near 0° and 180° where acos loses digits
        let gamma = atan2_deg(horiz, down);
        let mut c = atan2_deg(b, a);
        if c < 0.0 {
            c += 360.0;
        }
        (c, gamma)
    }
}

/// β in degrees, in [0°, 180°]: plan angle between `a` = observer → point and
/// `b` = point → luminaire foot (STANDARDS.md §1.3). Zero vectors give 0.
#[inline]
pub fn beta_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    let cross = a[0] * b[1] - a[1] * b[0];
    let dot = a[0] * b[0] + a[1] * b[1];
    atan2_deg(cross.abs(), dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untilted_unrotated_frame() {
        let a = Attitude::new(0.0, 0.0);
        let (c, g) = a.c_gamma([1.0, 0.0, -1.0]);
        assert!((c - 0.0).abs() < 1e-12 && (g - 45.0).abs() < 1e-12);
        let (c, g) = a.c_gamma([0.0, 1.0, -1.0]);
        assert!((c - 90.0).abs() < 1e-12 && (g - 45.0).abs() < 1e-12);
        let (c, _) = a.c_gamma([0.0, -1.0, -1.0]);
        assert!((c - 270.0).abs() < 1e-12);
        assert_eq!(a.c_gamma([0.0, 0.0, 0.0]), (0.0, 0.0));
    }

    #[test]
    fn rotation_turns_c0_counter_clockwise() {
        // ψ = 90°: C0 now points to +y, so a point at +y is seen at C = 0
        let a = Attitude::new(90.0, 0.0);
        let (c, _) = a.c_gamma([0.0, 5.0, -10.0]);
        assert!(c.abs() < 1e-9 || (c - 360.0).abs() < 1e-9);
        // ψ = 180°: a point at −y is on the C90 side
        let a = Attitude::new(180.0, 0.0);
        let (c, _) = a.c_gamma([0.0, -5.0, -10.0]);
        assert!((c - 90.0).abs() < 1e-9);
    }

    #[test]
    fn positive_tilt_raises_c90_side() {
        // a point across the road at +y is closer to the tilted nadir → smaller γ
        let a = Attitude::new(0.0, 15.0);
        let (_, g) = a.c_gamma([0.0, 10.0 * 15f64.to_radians().tan(), -10.0]);
        assert!(g.abs() < 1e-9);
    }

    #[test]
    fn fast_atan2_agrees_with_std() {
        let mut seed = 987_654_321u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for i in 0..200_000i32 {
            let scale = 10f64.powi(i % 13 - 6);
            let (y, x) = ((next() - 0.5) * scale, (next() - 0.5) * 7.0);
            let (a, b) = (atan2_deg(y, x), y.atan2(x).to_degrees());
            worst = worst.max((a - b).abs() / b.abs().max(1e-300));
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300),
                "atan2({y}, {x}): {a} vs {b}"
            );
        }
        assert!(worst < 1e-15);
        for (y, x) in [
            (0.0, 1.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (-0.0, -1.0),
            (1.0, -1.0),
            (3.0, 4.0),
        ] {
            let (a, b) = (atan2_deg(y, x), f64::atan2(y, x).to_degrees());
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs(),
                "atan2({y}, {x}): {a} vs {b}"
            );
        }
        assert_eq!(atan2_deg(10.0, 10.0), 45.0);
        assert_eq!(atan2_deg(1.0, 0.0), 90.0);
    }

    /// A lane's value is the same whatever the number of lanes and the other lanes' values
    /// (the kernels rely on it for results that do not depend on how luminaires are batched).
    #[test]
    fn lanes_agree_with_one_lane_bit_for_bit() {
        let vals = [
            -50.0, -30.5, -7.25, -1.0, -1e-9, 0.0, -0.0, 3e-12, 0.4, 1.0, 2.5, 9.0, 120.0,
        ];
        for &y in &vals {
            for &x in &vals {
                let one = atan2_deg(y, x);
                for other in [(1.0, 2.0), (0.0, 0.0), (-3.0, f64::NAN)] {
                    let two = atan2_deg_lanes([other.0, y], [other.1, x]);
                    let four = atan2_deg_lanes([y, other.0, 7.0, -2.0], [x, other.1, -1.0, 5.0]);
                    assert_eq!(two[1].to_bits(), one.to_bits(), "atan2({y}, {x})");
                    assert_eq!(four[0].to_bits(), one.to_bits(), "atan2({y}, {x})");
                }
            }
        }
    }

    #[test]
    fn beta_cases() {
        assert!((beta_deg([50.0, 0.0], [10.0, 0.0])).abs() < 1e-12);
        assert!((beta_deg([50.0, 0.0], [-10.0, 0.0]) - 180.0).abs() < 1e-12);
        assert!((beta_deg([60.0, 0.0], [0.0, -10.0]) - 90.0).abs() < 1e-12);
        assert_eq!(beta_deg([1.0, 0.0], [0.0, 0.0]), 0.0);
    }
}
