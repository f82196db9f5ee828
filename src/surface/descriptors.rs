//! Road-surface descriptors (STANDARDS.md §8.1 [H]) and classes (§8.2): S1 = r(0, 2)/r(0, 0),
//! S2 = Q0/r(0, 0), Q0 by the CIE weighting of `tables/q0_weights.csv`, the class by S1.

use std::sync::OnceLock;

use super::csv::read_grid;
use super::rtable::{STANDARD_BETA, STANDARD_TAN_EPS};
use super::{ClassSystem, LookupOptions, RTable};

/// The CIE Q0 weights w on the standard 29 × 20 grid, tan-ε-major (`tables/q0_weights.csv`,
/// CIE 144 / CIE 30.2 via mouride44/StageM1; see `tables/SOURCES.md`).
static Q0_WEIGHTS_CSV: &str = include_str!("../../tables/q0_weights.csv");

/// Normalising constant of the weighting: Q0 = Σ tan ε · w · R / (10⁴ · 9936).
pub const Q0_WEIGHT_DIVISOR: f64 = 9936.0;

/// The Q0 weights, tan-ε-major on [`STANDARD_TAN_EPS`] × [`STANDARD_BETA`].
pub fn q0_weights() -> &'static [f64] {
    static W: OnceLock<Vec<f64>> = OnceLock::new();
    W.get_or_init(|| {
        // Embedded, checked by tests: a failure here is a build defect, not bad input.
        let g = read_grid(Q0_WEIGHTS_CSV, true).expect("tables/q0_weights.csv parses");
        assert!(
            g.tan == STANDARD_TAN_EPS && g.beta == STANDARD_BETA && g.planes.len() == 1,
            "tables/q0_weights.csv is on the standard 29 × 20 grid"
        );
        g.planes.into_iter().next().map(|p| p.1).unwrap_or_default()
    })
}

/// What describes a surface (STANDARDS.md §8.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Descriptors {
    /// Average luminance coefficient Q0, sr⁻¹, by the CIE weights:
    /// Q0 = Σᵢ Σⱼ tan εᵢ · wᵢⱼ · Rᵢⱼ / (10⁴ · 9936), R = r × 10⁴ (`tables/SOURCES.md`).
    pub q0: f64,
    /// Specular factor S1 = r(β = 0, tan ε = 2) / r(0, 0). NaN when r(0, 0) = 0.
    pub s1: f64,
    /// S2 = Q0 / r(0, 0). NaN when r(0, 0) = 0.
    pub s2: f64,
    /// r(0, 0), sr⁻¹.
    pub r00: f64,
    /// The system the class is taken in (the table's, see [`RTable::system`]).
    pub system: ClassSystem,
    /// Class by the S1 limits of §8.2 in that system ("R3", "C2", "W4", …); `None` when S1 is
    /// outside every class of the system (W above 12) or not a number.
    pub class: Option<&'static str>,
    /// False when the table is not on the standard grid: the weights were then applied to the
    /// table bilinearly sampled at the standard nodes.
    pub q0_on_table_nodes: bool,
    /// Observation angle α (degrees) of the plane described.
    pub alpha_deg: f64,
}

/// Descriptors of the reference (α ≈ 1°) plane.
pub fn descriptors(t: &RTable) -> Descriptors {
    descriptors_at_alpha(t, t.reference_plane().alpha_deg)
}

/// Descriptors of the table at observation angle α (degrees), via [`RTable::r_alpha`].
pub fn descriptors_at_alpha(t: &RTable, alpha_deg: f64) -> Descriptors {
    let r = |b: f64, te: f64| t.r_alpha_with(b, te, alpha_deg, &LookupOptions::default());
    let w = q0_weights();
    let nb = STANDARD_BETA.len();
    let mut sum = 0.0;
    for (i, &te) in STANDARD_TAN_EPS.iter().enumerate() {
        for (j, &b) in STANDARD_BETA.iter().enumerate() {
            sum += te * w[i * nb + j] * r(b, te);
        }
    }
    // Σ tan·w·R/(10⁴·9936) with R = r·10⁴.
    let q0 = sum / Q0_WEIGHT_DIVISOR;
    let r00 = r(0.0, 0.0);
    let (s1, s2) = if r00 > 0.0 {
        (r(0.0, 2.0) / r00, q0 / r00)
    } else {
        (f64::NAN, f64::NAN)
    };
    let system = t.system();
    Descriptors {
        q0,
        s1,
        s2,
        r00,
        system,
        class: classify(system, s1),
        q0_on_table_nodes: t.is_standard_grid(),
        alpha_deg,
    }
}

/// The class of a surface with specular factor S1 in `system` (STANDARDS.md §8.2, lower limit
/// inclusive): R: <0.42 R1, <0.85 R2, <1.35 R3, else R4; C: <0.40 C1, else C2;
/// N: <0.28 N1, <0.60 N2, <1.30 N3, else N4; W: <4.5 W1, <7.2 W2, <9.8 W3, <12.0 W4.
pub fn classify(system: ClassSystem, s1: f64) -> Option<&'static str> {
    if !(s1.is_finite() && s1 >= 0.0) {
        return None;
    }
    let pick = |limits: &[f64], names: &[&'static str]| -> Option<&'static str> {
        for (k, lim) in limits.iter().enumerate() {
            if s1 < *lim {
                return Some(names[k]);
            }
        }
        names.get(limits.len()).copied()
    };
    match system {
        ClassSystem::R => pick(&[0.42, 0.85, 1.35], &["R1", "R2", "R3", "R4"]),
        ClassSystem::C => pick(&[0.40], &["C1", "C2"]),
        ClassSystem::N => pick(&[0.28, 0.60, 1.30], &["N1", "N2", "N3", "N4"]),
        ClassSystem::W => pick(&[4.5, 7.2, 9.8, 12.0], &["W1", "W2", "W3", "W4"]),
    }
}

/// The standard Q0 of a class (STANDARDS.md §8.2), sr⁻¹, for "R1" … "W4" (case-insensitive).
pub fn standard_q0(class: &str) -> Option<f64> {
    Some(match class.to_ascii_uppercase().as_str() {
        "R1" | "C1" | "N1" => 0.10,
        "R2" | "R3" | "C2" | "N2" | "N3" => 0.07,
        "R4" | "N4" => 0.08,
        "W1" => 0.114,
        "W2" => 0.150,
        "W3" => 0.196,
        "W4" => 0.247,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_limits_are_lower_inclusive() {
        assert_eq!(classify(ClassSystem::R, 0.4199), Some("R1"));
        assert_eq!(classify(ClassSystem::R, 0.42), Some("R2"));
        assert_eq!(classify(ClassSystem::R, 0.85), Some("R3"));
        assert_eq!(classify(ClassSystem::R, 1.35), Some("R4"));
        assert_eq!(classify(ClassSystem::C, 0.40), Some("C2"));
        assert_eq!(classify(ClassSystem::N, 0.28), Some("N2"));
        assert_eq!(classify(ClassSystem::W, 12.0), None);
        assert_eq!(classify(ClassSystem::W, f64::NAN), None);
    }

    #[test]
    fn weights_give_0_9966_q_for_a_lambertian_table() {
        // tables/SOURCES.md: "for a constant q it returns 0.9966 q".
        let t = RTable::lambertian(0.05).unwrap();
        let d = descriptors(&t);
        assert!((d.q0 / 0.05 - 0.9966).abs() < 5e-5, "{}", d.q0 / 0.05);
        assert_eq!(d.s1, 1.0 / 5f64.powf(1.5));
    }
}
