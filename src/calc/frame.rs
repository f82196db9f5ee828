//! Conventions of the whole engine, stated once (STANDARDS.md §1; the recipe in words and
//! pictures: docs/FRAME.md):
//!
//! * World frame: x along the road in the observers' viewing direction, y across the road,
//!   z up, road surface z = 0, y = 0 at the first strip's outer edge. Lengths in m.
//! * Photometric frame (type C): C counter-clockwise seen from above in the file's own frame,
//!   γ from nadir (0° straight down). `c_street` is the C of the luminaire's street side
//!   (90° for EULUMDAT, detected for IES, or given).
//! * The attitude is three rotations applied in this order to the luminaire's own, already
//!   turned frame (STANDARDS.md §1.2; AGi32 / IES LM-72 order orient → tilt → roll):
//!   1. rotation ψ about the vertical: the file's C0 direction points at azimuth ψ from +x;
//!      the street side then points at azimuth ψ + c_street. A row "facing" +y/−y gets
//!      ψ = 90° − c_street / 270° − c_street.
//!   2. tilt δ (= tilt in application − tilt during measurement) right-handed about the
//!      horizontal axis at C = c_street − 90° (perpendicular to the street side): positive δ
//!      raises the street side, so the beam moves across the road.
//!   3. roll ρ right-handed about the (tilted) street-side axis: positive ρ raises the
//!      C = c_street + 90° side.
//! * Angle recipe: with ψ' = ψ + c_street − 90° (the azimuth of the street-aligned C0,
//!   for which the street side is C90) and θ = c_street − 90°, the street-aligned frame is
//!   R' = R_z(ψ')·R_x(δ)·R_y(ρ) and the file's frame R = R'·R_z(−θ). Its C0, C90 and nadir
//!   axes in the world are e_C0 = R·x̂, e_C90 = R·ŷ, n = −R·ẑ; for v = P − L:
//!   γ = ∠(v, n), C = atan2(v·e_C90, v·e_C0) mod 360°. For c_street = 90° and ρ = 0 this is
//!   STANDARDS.md §1.2's e_C0 = (cos ψ, sin ψ, 0), e_C90 = (−sin ψ cos δ, cos ψ cos δ, sin δ),
//!   n = (−sin ψ sin δ, cos ψ sin δ, −cos δ), bit for bit (but for the sign of a zero).
//! * Road-surface angles (STANDARDS.md §1.3): tan ε = horizontal distance luminaire foot →
//!   point / H; β = plan angle between observer → point and point → luminaire foot
//!   (β = 0 when the luminaire is straight beyond the point), folded into [0°, 180°].

/// The conventions as one text, carried in every result.
pub const CONVENTIONS: &str = "x along the road in the observers' viewing direction, y across, z up, \
road z = 0, y = 0 at the first strip's outer edge; photometric C counter-clockwise seen from above in \
the file's own frame, γ from nadir; street_side_c = C of the luminaire's street side (90° for \
EULUMDAT, detected for IES, or given); rotation ψ turns the luminaire counter-clockwise seen from \
above (the file's C0 at azimuth ψ, the street side at ψ + street_side_c); positive tilt raises the \
street side (tilt about the horizontal axis at C = street_side_c − 90°, so the beam moves across the \
road); roll turns about the street-side axis, positive roll raises the C = street_side_c + 90° side; \
order rotation → tilt → roll; tilt used = tilt in application − tilt during measurement; \
tan ε = horizontal distance / H; β = plan angle between observer→point and point→luminaire foot \
(0° = luminaire beyond the point), folded to 0…180°; r-table at α = 1° unless stated 'informative \
real α'";

/// sin and cos of an angle in degrees, exact at multiples of 90° (where `to_radians` would
/// leave 6e-17 for cos 90°), so a luminaire turned by a quarter turn keeps exact axes.
pub fn sin_cos_deg(deg: f64) -> (f64, f64) {
    let r = deg.rem_euclid(360.0);
    if r == 0.0 {
        (0.0, 1.0)
    } else if r == 90.0 {
        (1.0, 0.0)
    } else if r == 180.0 {
        (0.0, -1.0)
    } else if r == 270.0 {
        (-1.0, 0.0)
    } else {
        deg.to_radians().sin_cos()
    }
}

/// The coefficients c₀ … c₁₈ of atan(s) = s + s·t·Σᵢ cᵢ·tⁱ, t = s², s in [0, 1]: SLEEF's
/// `atan2k` (sleefdp.c, Boost Software License 1.0), a minimax fit of degree 39 in s whose
/// error, with the rounding of the evaluation, is within 2 ulp of atan (checked here against
/// `f64::atan` and `f64::atan2`, not taken on trust: `the_polynomial_is_within_two_ulp_on_its_interval`,
/// `fast_atan2_agrees_with_std`).
#[allow(clippy::excessive_precision)] // the digits as SLEEF publishes them (rounded to f64 here)
const ATAN_POLY: [f64; 19] = [
    -0.333_333_333_333_311_110_369_124,
    0.199_999_999_996_591_265_594_148,
    -0.142_857_142_667_713_293_837_65,
    0.111_111_105_648_261_418_443_745,
    -0.090_908_995_008_245_008_229_153,
    0.076_921_953_831_176_961_835_502_9,
    -0.066_657_357_936_108_052_598_456_2,
    0.058_766_639_292_667_358_085_431_3,
    -0.052_367_485_230_348_245_761_611_3,
    0.046_666_715_007_784_062_563_267_5,
    -0.040_762_919_127_683_650_000_193_4,
    0.033_785_258_000_135_306_999_389_7,
    -0.025_451_762_493_231_264_161_686_1,
    0.016_599_329_773_529_201_970_117,
    -0.008_898_961_958_876_554_917_408_09,
    0.003_700_267_441_887_131_192_324_03,
    -0.001_106_118_314_866_724_825_634_71,
    0.000_209_850_076_645_816_976_906_797,
    -1.887_960_084_630_734_965_637_46e-5,
];

/// atan(s) in radians for s in [0, 1]: s + s·t·P(t), t = s², P the polynomial of degree 18
/// of [`ATAN_POLY`] in Estrin's scheme (the powers t², t⁴, t⁸, t¹⁶ alongside the pairs, so
/// the chain is short). Within 2 ulp of `f64::atan` there
/// (`the_polynomial_is_within_two_ulp_on_its_interval`).
#[inline(always)]
fn atan_unit(s: f64) -> f64 {
    let c = &ATAN_POLY;
    let t = s * s;
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let t16 = t8 * t8;
    let e = |i: usize| c[i] + t * c[i + 1];
    let p = ((e(0) + t2 * e(2)) + t4 * (e(4) + t2 * e(6)))
        + t8 * ((e(8) + t2 * e(10)) + t4 * (e(12) + t2 * e(14)))
        + t16 * (e(16) + t2 * c[18]);
    p * (t * s) + s
}

/// atan2(y, x) in degrees, (−180°, 180°], for the hot path: [`atan2_deg_lanes`] with one lane.
#[inline(always)]
pub fn atan2_deg(y: f64, x: f64) -> f64 {
    atan2_deg_lanes([y], [x])[0]
}

/// atan2(yₗ, xₗ) in degrees, (−180°, 180°], for N independent lanes at once. With
/// a = min(|x|, |y|), b = max(|x|, |y|) and s = a/b in [0, 1]: atan(s) = s + s·t·P(t),
/// t = s², P the polynomial of [`ATAN_POLY`] in Estrin's scheme; then the octant and the
/// quadrant. Within 2 ulp of `f64::atan` on [0, 1] (the unit test checks 10⁶ samples; a
/// one-off run of 10⁸ found none worse).
///
/// Why this form: on this hot path the cost is the latency of the chain, not the number
/// of operations. One division and a polynomial of degree 18 in t (its powers t², t⁴, t⁸,
/// t¹⁶ in parallel with the pairs) is a shorter chain than the table reduction used before
/// (k = round(8s), atan(k/8) + atan(u), u = (a − (k/8)·b)/(b + (k/8)·a): two dependent
/// divisions and a table read between them), though more instructions
/// (docs/PERFORMANCE.md "Fourteenth session"). Each step is written as a loop over the
/// lanes, which the compiler turns into vector operations (2 lanes per SSE2 instruction,
/// 4 per AVX2 one). Every lane goes through the same IEEE operations whatever N, so a
/// lane's value does not depend on N or on its neighbours (tested), on the machine or on
/// the thread. Agrees with `f64::atan2` to a few ulp (tested).
///
/// The lanes are computed without a test first; a lane whose argument pair is zero,
/// infinite or NaN comes out NaN in a probe built from its result and b·0, and only such
/// lanes are then replaced by `f64::atan2` (so the test is one vector compare per call, and
/// a lane's value still does not depend on its neighbours). Finite pairs of any size keep
/// the fast path (s ≤ 1 and t ≤ 1: nothing overflows), subnormal ones included (a/b is
/// correctly rounded for them too; tested). Where some power of t is subnormal (s around
/// 1e-10, a direction about 1e-8° from an axis) the multiplications may take the
/// processor's slow path for subnormals: slower, the same numbers.
#[inline(always)]
pub fn atan2_deg_lanes<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    atan2_deg_lanes_in::<N, true>(y, x)
}

/// [`atan2_deg_lanes`] for lanes with y ≥ +0 and x > 0 (a γ = atan2(horizontal distance,
/// height above the point)), without the steps of the other quadrants: there they change
/// nothing (x < 0 is false; the angle and y are ≥ +0, so copying y's sign keeps it), so the
/// same numbers bit for bit. The caller guarantees the quadrant (debug builds assert it);
/// a lane outside it would get a wrong angle, except irregular ones (NaN, zero, infinite
/// pairs), which take `f64::atan2` as in [`atan2_deg_lanes`].
#[inline(always)]
pub fn atan2_deg_lanes_first_quadrant<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    debug_assert!((0..N).all(|l| {
        y[l].is_nan() || x[l].is_nan() || (y[l] >= 0.0 && y[l].is_sign_positive() && x[l] > 0.0)
    }));
    atan2_deg_lanes_in::<N, false>(y, x)
}

/// The arc tangents of [`atan2_deg_lanes`]; `ANY_QUADRANT` false leaves out the steps of
/// the quadrants other than the first ([`atan2_deg_lanes_first_quadrant`]).
#[inline(always)]
fn atan2_deg_lanes_in<const N: usize, const ANY_QUADRANT: bool>(
    y: [f64; N],
    x: [f64; N],
) -> [f64; N] {
    let (mut a, mut b) = ([0.0; N], [0.0; N]);
    for l in 0..N {
        let (ax, ay) = (x[l].abs(), y[l].abs());
        // min and max by a select each, the compare-and-select of x86's minpd and maxpd:
        // a = ax < ay ? ax : ay and b = ay > ax ? ay : ax (which is ax < ay ? ay : ax). A
        // NaN lane takes the other operand on one side and shows up in the probe below
        a[l] = if ax < ay { ax } else { ay };
        b[l] = if ay > ax { ay } else { ax };
    }
    let mut r = [0.0; N];
    for l in 0..N {
        // s = a/b is in [0, 1] on a regular lane
        r[l] = atan_unit(a[l] / b[l]);
    }
    // The probe: NaN when r is (0/0 for a zero pair, ∞/∞ for two infinities, a NaN
    // argument) or when b = ∞ (0·∞ = NaN; s = 0 there, and `f64::atan2` gives the exact
    // limits). Otherwise r itself, a finite number in [0, π/4].
    let mut probe = [0.0; N];
    for l in 0..N {
        probe[l] = r[l] + b[l] * 0.0;
    }
    // the probes summed pairwise, halves first (whole-vector additions): finite probes give
    // a finite sum (at most N·π/4), a NaN gives NaN (no probe is infinite), so one test
    // covers every lane
    let mut w = N;
    while w > 1 {
        let half = w / 2;
        for l in 0..half {
            probe[l] += probe[l + half];
        }
        if w % 2 == 1 {
            probe[0] += probe[w - 1];
        }
        w = half;
    }
    let irregular = probe[0].is_nan();
    for l in 0..N {
        let mut v = r[l];
        // |y| > |x| written as b ≠ |x| (b = |y| exactly then, |x| otherwise; a NaN lane is
        // NaN either way): a compare of its own, so that the min and max above stay one
        // instruction each (sharing their compare made the compiler shuffle half-vectors)
        v = if b[l] != x[l].abs() {
            std::f64::consts::FRAC_PI_2 - v
        } else {
            v
        };
        if ANY_QUADRANT {
            v = if x[l] < 0.0 {
                std::f64::consts::PI - v
            } else {
                v
            };
            v = v.copysign(y[l]);
        }
        r[l] = v.to_degrees();
    }
    if irregular {
        for l in 0..N {
            if (r[l] + b[l] * 0.0).is_nan() {
                r[l] = y[l].atan2(x[l]).to_degrees();
            }
        }
    }
    r
}

/// The attitude of one luminaire row as three unit vectors in the world frame: the file's
/// C0 and C90 axes and the nadir (STANDARDS.md §1.2; recipe in the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// C0 direction of the file's frame.
    pub e0: [f64; 3],
    /// C90 direction of the file's frame.
    pub e90: [f64; 3],
    /// Downward axis (nadir).
    pub n: [f64; 3],
}

/// Orientation of one luminaire in degrees: rotation ψ (azimuth of the file's C0 from +x),
/// the street side's C in the file's frame, tilt δ about the axis at C = c_street − 90°
/// (positive raises the street side) and roll ρ about the street-side axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aim {
    pub rotation_deg: f64,
    pub street_side_c_deg: f64,
    pub tilt_deg: f64,
    pub roll_deg: f64,
}

impl Aim {
    /// The aim of a validated row: its rotation, street side, tilt applied and roll.
    pub fn of_row(r: &crate::scheme::Row) -> Self {
        Self {
            rotation_deg: r.rotation_deg,
            street_side_c_deg: r.street_side_c_deg,
            tilt_deg: r.tilt_delta_deg,
            roll_deg: r.roll_deg,
        }
    }
    /// Azimuth ψ' = ψ + c_street − 90° (degrees, in [0°, 360°)) of the street-aligned C0: the
    /// frame in which the street side is C90 and the tilt turns about C0–C180.
    pub fn street_aligned_rotation_deg(&self) -> f64 {
        (self.rotation_deg + (self.street_side_c_deg - 90.0)).rem_euclid(360.0)
    }
    /// Azimuth (degrees from +x, in [0°, 360°)) of the tilt axis, seen from above: the
    /// horizontal direction at C = c_street − 90°, which is the street-aligned C0 (so the
    /// same angle as [`Aim::street_aligned_rotation_deg`]). Right-handed tilt about it raises
    /// the street side.
    pub fn tilt_axis_azimuth_deg(&self) -> f64 {
        self.street_aligned_rotation_deg()
    }
    /// Azimuth (degrees from +x, in [0°, 360°)) the street side points to before the tilt.
    pub fn street_side_azimuth_deg(&self) -> f64 {
        (self.rotation_deg + self.street_side_c_deg).rem_euclid(360.0)
    }
}

impl Attitude {
    /// Attitude for rotation ψ and tilt δ (degrees) of a luminaire whose street side is C90
    /// and that is not rolled: the recipe of STANDARDS.md §1.2 as printed there.
    pub fn new(rotation_deg: f64, tilt_deg: f64) -> Self {
        Self::aimed(Aim {
            rotation_deg,
            street_side_c_deg: 90.0,
            tilt_deg,
            roll_deg: 0.0,
        })
    }

    /// Attitude of an [`Aim`]: R = R_z(ψ')·R_x(δ)·R_y(ρ)·R_z(−θ) with ψ' = ψ + c_street − 90°
    /// and θ = c_street − 90° (module doc). Quarter turns are exact ([`sin_cos_deg`]).
    pub fn aimed(a: Aim) -> Self {
        // c_street − 90° first: exactly 0 for c_street = 90°, so ψ' = ψ bit for bit
        let (sp, cp) = sin_cos_deg(a.rotation_deg + (a.street_side_c_deg - 90.0));
        let (sd, cd) = sin_cos_deg(a.tilt_deg);
        let (sr, cr) = sin_cos_deg(a.roll_deg);
        let (st, ct) = sin_cos_deg(a.street_side_c_deg - 90.0);
        // street-aligned axes R'·x̂, R'·ŷ, −R'·ẑ (R' = R_z(ψ')·R_x(δ)·R_y(ρ)); "+ 0.0" keeps a
        // zero component +0 so that an unrolled luminaire has the printed recipe's vectors
        let a0 = [
            cr * cp - sr * sd * sp,
            cr * sp + sr * sd * cp,
            -(sr * cd) + 0.0,
        ];
        let a90 = [-sp * cd, cp * cd, sd];
        let n = [
            -(sr * cp) + -(cr * sd * sp),
            -(sr * sp) + cr * sd * cp,
            -(cr * cd),
        ];
        // the file's axes: C0 at C' = −θ, C90 at C' = 90° − θ of the street-aligned frame
        let mix = |u: f64, v: f64| -> [f64; 3] {
            [
                u * a0[0] + v * a90[0],
                u * a0[1] + v * a90[1],
                u * a0[2] + v * a90[2],
            ]
        };
        if st == 0.0 && ct == 1.0 {
            // street side at C90: the file's frame is the street-aligned one
            return Self {
                e0: a0,
                e90: a90,
                n,
            };
        }
        Self {
            e0: mix(ct, -st),
            e90: mix(st, ct),
            n,
        }
    }

    /// v's components along the file's C0 and C90 axes and the nadir.
    #[inline(always)]
    pub fn components(&self, v: [f64; 3]) -> (f64, f64, f64) {
        (
            v[0] * self.e0[0] + v[1] * self.e0[1] + v[2] * self.e0[2],
            v[0] * self.e90[0] + v[1] * self.e90[1] + v[2] * self.e90[2],
            v[0] * self.n[0] + v[1] * self.n[1] + v[2] * self.n[2],
        )
    }

    /// Photometric (C, γ) in degrees of the direction v = P − L (any length > 0).
    /// A zero vector gives (0, 0): never NaN.
    #[inline(always)]
    pub fn c_gamma(&self, v: [f64; 3]) -> (f64, f64) {
        let (a, b, down) = self.components(v);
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

    fn aim(rotation_deg: f64, street_side_c_deg: f64, tilt_deg: f64, roll_deg: f64) -> Attitude {
        Attitude::aimed(Aim {
            rotation_deg,
            street_side_c_deg,
            tilt_deg,
            roll_deg,
        })
    }

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn positive_tilt_raises_c90_side() {
        // a point across the road at +y is closer to the tilted nadir → smaller γ
        let a = Attitude::new(0.0, 15.0);
        let (_, g) = a.c_gamma([0.0, 10.0 * 15f64.to_radians().tan(), -10.0]);
        assert!(g.abs() < 1e-9);
    }

    /// Whatever C the street side has, a luminaire facing +y (ψ = 90° − c_street) tilted by δ
    /// points its nadir across the road at +y: the street side is raised (STANDARDS.md §1.2
    /// step 2). The old recipe (tilt about C0–C180 for every file) fails this for c_street
    /// 0°, 180° and 270°.
    #[test]
    fn positive_tilt_raises_the_street_side_for_every_c_street() {
        for c_street in [0.0f64, 90.0, 180.0, 270.0, 37.5, 312.0] {
            for tilt in [5.0, 15.0, -5.0] {
                let psi = (90.0 - c_street).rem_euclid(360.0);
                let a = aim(psi, c_street, tilt, 0.0);
                let t: f64 = f64::to_radians(tilt).tan();
                let (_, g) = a.c_gamma([0.0, 10.0 * t, -10.0]);
                assert!(g.abs() < 1e-9, "c_street {c_street}, tilt {tilt}: γ {g}");
                // the street side is still seen at C = c_street, straight across the road
                let (c, _) = a.c_gamma([0.0, 10.0, -10.0 * t]);
                assert!(
                    ((c - c_street + 540.0) % 360.0 - 180.0).abs() < 1e-9,
                    "c_street {c_street}, tilt {tilt}: C {c}"
                );
            }
        }
    }

    /// Positive roll turns about the street-side axis and raises the C = c_street + 90° side:
    /// the nadir swings towards that side.
    #[test]
    fn positive_roll_raises_the_side_at_c_street_plus_90() {
        for c_street in [0.0f64, 90.0, 270.0] {
            let psi = (90.0 - c_street).rem_euclid(360.0);
            let a = aim(psi, c_street, 0.0, 10.0);
            // c_street + 90° points along −x for a luminaire facing +y
            let t: f64 = 10f64.to_radians().tan();
            let (_, g) = a.c_gamma([-10.0 * t, 0.0, -10.0]);
            assert!(g.abs() < 1e-9, "c_street {c_street}: γ {g}");
        }
    }

    /// For c_street = 90° and no roll the general recipe is STANDARDS.md §1.2's printed one,
    /// bit for bit up to the sign of a zero component (so schemes with EULUMDAT files keep
    /// their numbers).
    #[test]
    fn street_side_at_c90_is_the_printed_recipe_bit_for_bit() {
        for psi in [0.0, 12.5, 33.0, 141.0, 200.25, 359.0] {
            for delta in [0.0, 5.0, -7.5, 15.0, 40.0] {
                let (sp, cp) = f64::to_radians(psi).sin_cos();
                let (sd, cd) = f64::to_radians(delta).sin_cos();
                let old = Attitude {
                    e0: [cp, sp, 0.0],
                    e90: [-sp * cd, cp * cd, sd],
                    n: [-sp * sd, cp * sd, -cd],
                };
                let new = aim(psi, 90.0, delta, 0.0);
                for (x, y) in [(old.e0, new.e0), (old.e90, new.e90), (old.n, new.n)] {
                    for k in 0..3 {
                        // bit for bit, but for the sign of a zero component
                        let same = x[k].to_bits() == y[k].to_bits() || (x[k] == 0.0 && y[k] == 0.0);
                        assert!(same, "ψ {psi} δ {delta}: {x:?} vs {y:?}");
                    }
                }
            }
        }
    }

    /// Re-indexing a file by +Δ (C → C + Δ) moves its street side to c_street + Δ and its C0
    /// to azimuth ψ − Δ: the same luminaire, so every direction keeps its γ and gets C + Δ.
    #[test]
    fn re_indexing_the_file_moves_c_only() {
        let dirs = [
            [3.0, 4.0, -10.0],
            [-20.0, 1.5, -8.0],
            [0.5, -7.0, -2.0],
            [12.0, 9.0, 3.0],
        ];
        for (c_street, psi) in [(90.0, 0.0), (0.0, 90.0), (270.0, 180.0), (33.0, 21.0)] {
            for (tilt, roll) in [(0.0, 0.0), (15.0, 0.0), (-5.0, 3.0), (5.0, -8.0)] {
                let a = aim(psi, c_street, tilt, roll);
                for delta in [90.0, 180.0, 270.0, 15.0] {
                    let b = aim(psi - delta, c_street + delta, tilt, roll);
                    for v in dirs {
                        let ((c1, g1), (c2, g2)) = (a.c_gamma(v), b.c_gamma(v));
                        assert!((g1 - g2).abs() < 1e-11, "γ {g1} vs {g2}");
                        let dc = (c2 - c1 - delta).rem_euclid(360.0);
                        assert!(dc.min(360.0 - dc) < 1e-10, "C {c1} + {delta} vs {c2}");
                    }
                }
            }
        }
    }

    #[test]
    fn attitude_axes_are_orthonormal() {
        for (psi, cs, d, r) in [
            (10.0, 0.0, 15.0, 5.0),
            (200.0, 270.0, -20.0, 30.0),
            (77.0, 13.0, 45.0, -60.0),
        ] {
            let a = aim(psi, cs, d, r);
            for (u, v, want) in [
                (a.e0, a.e0, 1.0),
                (a.e90, a.e90, 1.0),
                (a.n, a.n, 1.0),
                (a.e0, a.e90, 0.0),
                (a.e0, a.n, 0.0),
                (a.e90, a.n, 0.0),
            ] {
                assert!((dot(u, v) - want).abs() < 1e-14);
            }
            // right-handed in the sense of the untilted frame: e0 × e90 = −n (up)
            let x = [
                a.e0[1] * a.e90[2] - a.e0[2] * a.e90[1],
                a.e0[2] * a.e90[0] - a.e0[0] * a.e90[2],
                a.e0[0] * a.e90[1] - a.e0[1] * a.e90[0],
            ];
            assert!((dot(x, a.n) + 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn quarter_turns_are_exact() {
        assert_eq!(sin_cos_deg(90.0), (1.0, 0.0));
        assert_eq!(sin_cos_deg(-90.0), (-1.0, 0.0));
        assert_eq!(sin_cos_deg(540.0), (0.0, -1.0));
        assert_eq!(sin_cos_deg(30.0), 30f64.to_radians().sin_cos());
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

    /// The polynomial of [`ATAN_POLY`] is within 2 ulp of `f64::atan` on [0, 1]: uniform
    /// samples, samples crowded near 0 and near 1 (the ends of the fit), and the ends
    /// themselves. Fails with any one coefficient moved by 1e-8 of itself.
    #[test]
    fn the_polynomial_is_within_two_ulp_on_its_interval() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let ulp = |v: f64| f64::from_bits(v.to_bits() + 1) - v;
        for i in 0..1_000_000u32 {
            let u = next();
            let s = match i % 4 {
                0 => u,
                1 => 1.0 - u * 1e-3,
                2 => u * 1e-3,
                _ => u.powi(8),
            };
            let (got, want) = (atan_unit(s), s.atan());
            assert!(
                (got - want).abs() <= 2.0 * ulp(want),
                "atan({s}): {got} vs {want}"
            );
        }
        for s in [0.0, 1e-300, 1e-160, 1e-20, 0.5, 1.0] {
            let (got, want) = (atan_unit(s), s.atan());
            assert!(
                (got - want).abs() <= 2.0 * ulp(want),
                "atan({s}): {got} vs {want}"
            );
        }
        assert_eq!(atan2_deg(0.0, 1.0), 0.0);
        assert_eq!(atan2_deg(1.0, 1.0), 45.0);
    }

    /// Zero, infinite and NaN argument pairs: the probe sends them to `f64::atan2` (same
    /// bits), whatever the other lanes hold; finite pairs of any size stay on the fast path
    /// and agree to a few ulp.
    #[test]
    fn special_pairs_are_those_of_std() {
        let (inf, nan) = (f64::INFINITY, f64::NAN);
        let specials = [
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (inf, 1.0),
            (1.0, inf),
            (-1.0, -inf),
            (inf, -inf),
            (-inf, inf),
            (nan, 1.0),
            (1.0, nan),
            (nan, nan),
            (1e299, 3e298),
            (-1.7e308, 1e308),
            (f64::MAX, f64::MAX),
            (5e-324, 0.0),
        ];
        for (y, x) in specials {
            let want = y.atan2(x).to_degrees();
            for got in [
                atan2_deg(y, x),
                atan2_deg_lanes([1.0, y], [2.0, x])[1],
                atan2_deg_lanes([y, 0.5, -3.0, 4.0], [x, 1.0, 2.0, -1.0])[0],
            ] {
                if want.is_nan() {
                    assert!(got.is_nan(), "atan2({y}, {x}) = {got}");
                } else if x.is_finite() && y.is_finite() {
                    assert!((got - want).abs() <= 4.0 * f64::EPSILON * want.abs());
                } else {
                    assert_eq!(got.to_bits(), want.to_bits(), "atan2({y}, {x})");
                }
            }
        }
        // the neighbours of a special lane keep the fast path's value
        let fast = atan2_deg(0.5, 1.0);
        assert_eq!(
            atan2_deg_lanes([0.0, 0.5], [0.0, 1.0])[1].to_bits(),
            fast.to_bits()
        );
        assert_eq!(
            atan2_deg_lanes([nan, 0.5], [1.0, 1.0])[1].to_bits(),
            fast.to_bits()
        );
        for (y, x) in [
            (1e297, 3e296),
            (-1e297, 1e297),
            (1e-300, 3e-300),
            (1.7e308, -1e308),
        ] {
            let (got, want) = (atan2_deg(y, x), y.atan2(x).to_degrees());
            assert!(
                (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                "atan2({y}, {x})"
            );
        }
        // subnormal pairs: a/b is correctly rounded for them too
        for (y, x) in [(1e-310, 3e-310), (-3e-310, 1e-310), (5e-324, -1e-323)] {
            let (got, want) = (atan2_deg(y, x), y.atan2(x).to_degrees());
            assert!(
                (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                "atan2({y}, {x}): {got} vs {want}"
            );
        }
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

    /// The first-quadrant arc tangents are those of the general ones bit for bit where
    /// y ≥ +0 and x > 0: whole and fractional values, both ends of the reduction (y = 0,
    /// y = x, y ≫ x, y ≪ x), tiny, subnormal and huge ones (1e300, on the fast path) and an
    /// infinite y (sent to `f64::atan2` by the probe), mixed in one call and one by one.
    #[test]
    fn first_quadrant_lanes_equal_general_lanes() {
        let ys = [
            0.0,
            1e-310,
            3e-12,
            0.4,
            1.0,
            2.5,
            9.0,
            10.0,
            120.0,
            1e300,
            f64::INFINITY,
        ];
        let xs = [1e-310, 3e-12, 0.4, 1.0, 8.5, 10.0, 120.0, 1e300];
        for &y in &ys {
            for &x in &xs {
                let want = atan2_deg(y, x);
                let one = atan2_deg_lanes_first_quadrant([y], [x])[0];
                let four = atan2_deg_lanes_first_quadrant([0.5, y, 0.0, 7.0], [1.0, x, 2.0, 0.25]);
                assert_eq!(one.to_bits(), want.to_bits(), "atan2({y}, {x})");
                assert_eq!(four[1].to_bits(), want.to_bits(), "atan2({y}, {x})");
                assert_eq!(four[3].to_bits(), atan2_deg(7.0, 0.25).to_bits());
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
