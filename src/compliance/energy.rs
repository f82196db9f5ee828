//! EN 13201-5:2015 energy performance indicators (STANDARDS.md §7).
//!
//! * Power density indicator D_P = P / Σ_i(Ē_i·A_i), W/(lx·m²).
//! * Annual energy consumption indicator D_E = Σ_j(P_j·t_j) / A, Wh/m² per year.
//!
//! Per arrangement everything is computed for one repeat unit of length `spacing_m`
//! (the luminaires of one spacing light the areas `width_i × spacing`); totals over several
//! arrangements are formed per metre of road so that different spacings combine correctly.
//! Each area should be assigned to exactly one arrangement (no double counting).

use super::standards::Problem;
use std::fmt;

/// How the system power of a luminaire follows its flux factor f_Φ. The one rule for every
/// energy figure (evaluation and optimiser alike): `power_w` of a row is the system power
/// (incl. control gear, STANDARDS §7 "P") at f_Φ = 1, and the power model maps the dimming
/// to the power drawn [M: a modelling choice, echoed in every result].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PowerModel {
    /// Power drawn = `power_w × f_Φ` [default]: a dimmed (or up-rated) LED driver draws
    /// approximately in proportion to the light output.
    #[default]
    ProportionalToFlux,
    /// Power drawn = `power_w` whatever f_Φ (f_Φ models e.g. a different lumen package
    /// rated at the same power).
    Fixed,
}

impl PowerModel {
    /// System power drawn by one luminaire, W, from its power at f_Φ = 1 (`power_w`, W) and
    /// its flux factor f_Φ.
    pub fn system_power_w(self, power_w: f64, flux_factor: f64) -> f64 {
        match self {
            PowerModel::ProportionalToFlux => power_w * flux_factor,
            PowerModel::Fixed => power_w,
        }
    }

    /// The name used in requests and results (`proportional_to_flux`, `fixed`).
    pub fn name(self) -> &'static str {
        match self {
            PowerModel::ProportionalToFlux => "proportional_to_flux",
            PowerModel::Fixed => "fixed",
        }
    }
}

/// One period of the operating profile: `hours` per year at `power_fraction` × full power.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    /// Annual duration t_j, h.
    pub hours: f64,
    /// P_j / P_full, in [0, 1] (1 = full power, 0.5 = dimmed to half).
    pub power_fraction: f64,
}

/// Operating profile (EN 13201-5 Annex D, STANDARDS §7): lit periods plus a quiescent
/// (standby) period covering the rest of the year.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingProfile {
    pub periods: Vec<Period>,
    /// Standby (quiescent) power per luminaire, W, drawn for `year_hours − Σ hours`.
    pub standby_power_w: f64,
    /// Hours in the year, default 8760.
    pub year_hours: f64,
}

impl OperatingProfile {
    /// `hours` per year at full power, no standby consumption.
    pub fn full_power(hours: f64) -> Self {
        OperatingProfile {
            periods: vec![Period {
                hours,
                power_fraction: 1.0,
            }],
            standby_power_w: 0.0,
            year_hours: 8760.0,
        }
    }

    /// Σ t_j of the lit periods, h.
    pub fn lit_hours(&self) -> f64 {
        self.periods.iter().map(|p| p.hours).sum()
    }

    /// Hours in standby = year_hours − lit hours.
    pub fn standby_hours(&self) -> f64 {
        self.year_hours - self.lit_hours()
    }
}

/// A sub-area lit by an arrangement: width across the road (m) and its maintained average
/// horizontal illuminance Ē_i (lx) — horizontal even for luminance-designed areas (§7).
#[derive(Debug, Clone, PartialEq)]
pub struct LitArea {
    pub name: String,
    pub width_m: f64,
    pub eav_lx: f64,
}

/// One luminaire arrangement repeated every `spacing_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrangementEnergyInput {
    pub name: String,
    pub spacing_m: f64,
    /// Luminaires per spacing (2 for opposite or twin-central rows).
    pub luminaires_per_spacing: f64,
    /// Poles per spacing (2 for opposite, 1 for twin central).
    pub poles_per_spacing: f64,
    /// System power per luminaire incl. control gear, W (full power).
    pub luminaire_power_w: f64,
    pub areas: Vec<LitArea>,
}

/// Everything the calculation needs; echoed in the result as the assumptions.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyInput {
    pub arrangements: Vec<ArrangementEnergyInput>,
    pub profile: OperatingProfile,
}

#[derive(Debug, Clone, PartialEq)]
pub struct AreaEnergy {
    pub name: String,
    /// A_i = width × spacing, m².
    pub area_m2: f64,
    pub eav_lx: f64,
    /// Ē_i·A_i, lx·m² (= lm on the area).
    pub e_times_a: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ArrangementEnergy {
    pub name: String,
    pub areas: Vec<AreaEnergy>,
    /// P = luminaires_per_spacing × luminaire power, W per repeat unit.
    pub system_power_w: f64,
    /// A = Σ A_i per repeat unit, m².
    pub area_m2: f64,
    /// D_P, W/(lx·m²).
    pub dp: f64,
    /// Σ_j P_j·t_j per repeat unit incl. standby, Wh/yr.
    pub annual_energy_wh: f64,
    /// D_E, Wh/m² per year.
    pub de: f64,
    pub w_per_km: f64,
    pub poles_per_km: f64,
    pub luminaires_per_km: f64,
    pub kwh_per_km_year: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EnergyTotals {
    /// Σ P / Σ Ē·A over all arrangements (per metre of road), W/(lx·m²).
    pub dp: f64,
    /// Σ energy / Σ area (per metre of road), Wh/m² per year.
    pub de: f64,
    pub w_per_km: f64,
    pub poles_per_km: f64,
    pub luminaires_per_km: f64,
    pub kwh_per_km_year: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EnergyReport {
    /// The input, echoed (EN 13201-5 asks for the indicators together with all assumptions).
    pub assumptions: EnergyInput,
    pub lit_hours: f64,
    pub standby_hours: f64,
    pub arrangements: Vec<ArrangementEnergy>,
    pub total: EnergyTotals,
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnergyError {
    pub problems: Vec<Problem>,
}

impl fmt::Display for EnergyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid energy input:")?;
        for p in &self.problems {
            write!(f, " {p};")?;
        }
        Ok(())
    }
}

impl std::error::Error for EnergyError {}

fn validate(input: &EnergyInput) -> Vec<Problem> {
    let mut problems = Vec::new();
    let mut bad = |path: String, message: String| problems.push(Problem { path, message });
    let pos = |v: f64| v.is_finite() && v > 0.0;
    let nonneg = |v: f64| v.is_finite() && v >= 0.0;
    let p = &input.profile;
    if p.periods.is_empty() {
        bad(
            "profile.periods".into(),
            "needs at least one lit period".into(),
        );
    }
    for (j, per) in p.periods.iter().enumerate() {
        if !nonneg(per.hours) {
            bad(
                format!("profile.periods[{j}].hours"),
                format!("must be a finite number ≥ 0 h, got {}", per.hours),
            );
        }
        if !(per.power_fraction.is_finite() && (0.0..=1.0).contains(&per.power_fraction)) {
            bad(
                format!("profile.periods[{j}].power_fraction"),
                format!("must be in [0, 1], got {}", per.power_fraction),
            );
        }
    }
    if !nonneg(p.standby_power_w) {
        bad(
            "profile.standby_power_w".into(),
            format!("must be a finite number ≥ 0 W, got {}", p.standby_power_w),
        );
    }
    if !(p.year_hours.is_finite() && p.year_hours > 0.0 && p.year_hours <= 8784.0) {
        bad(
            "profile.year_hours".into(),
            format!("must be in (0, 8784] h, got {}", p.year_hours),
        );
    } else if p.lit_hours() > p.year_hours + 1e-9 {
        bad(
            "profile.periods".into(),
            format!(
                "lit hours sum to {} h, more than the {} h of the year",
                p.lit_hours(),
                p.year_hours
            ),
        );
    }
    if input.arrangements.is_empty() {
        bad(
            "arrangements".into(),
            "needs at least one arrangement".into(),
        );
    }
    for (k, a) in input.arrangements.iter().enumerate() {
        let path = format!("arrangements[{k}]");
        if !pos(a.spacing_m) {
            bad(
                format!("{path}.spacing_m"),
                format!("must be > 0 m, got {}", a.spacing_m),
            );
        }
        if !pos(a.luminaires_per_spacing) {
            bad(
                format!("{path}.luminaires_per_spacing"),
                format!("must be > 0, got {}", a.luminaires_per_spacing),
            );
        }
        if !nonneg(a.poles_per_spacing) {
            bad(
                format!("{path}.poles_per_spacing"),
                format!("must be ≥ 0, got {}", a.poles_per_spacing),
            );
        }
        if !nonneg(a.luminaire_power_w) {
            bad(
                format!("{path}.luminaire_power_w"),
                format!("must be ≥ 0 W, got {}", a.luminaire_power_w),
            );
        }
        if a.areas.is_empty() {
            bad(
                format!("{path}.areas"),
                "needs at least one lit area".into(),
            );
        }
        for (i, ar) in a.areas.iter().enumerate() {
            if !pos(ar.width_m) {
                bad(
                    format!("{path}.areas[{i}].width_m"),
                    format!("must be > 0 m, got {}", ar.width_m),
                );
            }
            if !pos(ar.eav_lx) {
                bad(
                    format!("{path}.areas[{i}].eav_lx"),
                    format!("must be > 0 lx (D_P divides by Σ Ē·A), got {}", ar.eav_lx),
                );
            }
        }
    }
    problems
}

/// Computes D_P, D_E, W/km and poles/km per arrangement and in total (STANDARDS §7,
/// EN 13201-5:2015 clauses 4–5 and Annex D). Units: W, h, m, lx; D_E in Wh/m² per year.
pub fn energy(input: &EnergyInput) -> Result<EnergyReport, EnergyError> {
    let problems = validate(input);
    if !problems.is_empty() {
        return Err(EnergyError { problems });
    }
    let prof = &input.profile;
    let standby_hours = prof.standby_hours().max(0.0);
    let mut arrangements = Vec::new();
    let (mut p_per_m, mut ea_per_m, mut wh_per_m, mut a_per_m) = (0.0, 0.0, 0.0, 0.0);
    let (mut poles_km, mut lum_km) = (0.0, 0.0);
    for a in &input.arrangements {
        let areas: Vec<AreaEnergy> = a
            .areas
            .iter()
            .map(|ar| {
                let area = ar.width_m * a.spacing_m;
                AreaEnergy {
                    name: ar.name.clone(),
                    area_m2: area,
                    eav_lx: ar.eav_lx,
                    e_times_a: ar.eav_lx * area,
                }
            })
            .collect();
        let p = a.luminaires_per_spacing * a.luminaire_power_w;
        let sum_ea: f64 = areas.iter().map(|x| x.e_times_a).sum();
        let area: f64 = areas.iter().map(|x| x.area_m2).sum();
        // Σ_j P_j·t_j: lit periods at their power fraction, then the standby period.
        let lit_wh: f64 = prof
            .periods
            .iter()
            .map(|per| p * per.power_fraction * per.hours)
            .sum();
        let standby_wh = a.luminaires_per_spacing * prof.standby_power_w * standby_hours;
        let wh = lit_wh + standby_wh;
        let per_km = 1000.0 / a.spacing_m;
        arrangements.push(ArrangementEnergy {
            name: a.name.clone(),
            system_power_w: p,
            area_m2: area,
            dp: p / sum_ea,
            annual_energy_wh: wh,
            de: wh / area,
            w_per_km: p * per_km,
            poles_per_km: a.poles_per_spacing * per_km,
            luminaires_per_km: a.luminaires_per_spacing * per_km,
            kwh_per_km_year: wh * per_km / 1000.0,
            areas,
        });
        p_per_m += p / a.spacing_m;
        ea_per_m += sum_ea / a.spacing_m;
        wh_per_m += wh / a.spacing_m;
        a_per_m += area / a.spacing_m;
        poles_km += a.poles_per_spacing * per_km;
        lum_km += a.luminaires_per_spacing * per_km;
    }
    let mut notes = vec![
        "D_P uses maintained average horizontal illuminance for every area, also M-class areas \
         (EN 13201-5, STANDARDS §7)"
            .to_string(),
    ];
    if prof.standby_power_w > 0.0 {
        notes.push(format!(
            "standby {} W per luminaire for {} h",
            prof.standby_power_w, standby_hours
        ));
    }
    if input.arrangements.len() > 1 {
        notes.push(
            "totals assume each area is lit by one arrangement and poles are not shared".into(),
        );
    }
    Ok(EnergyReport {
        assumptions: input.clone(),
        lit_hours: prof.lit_hours(),
        standby_hours,
        arrangements,
        total: EnergyTotals {
            dp: p_per_m / ea_per_m,
            de: wh_per_m / a_per_m,
            w_per_km: p_per_m * 1000.0,
            poles_per_km: poles_km,
            luminaires_per_km: lum_km,
            // Wh per metre-year × 1000 m/km ÷ 1000 Wh/kWh.
            kwh_per_km_year: wh_per_m,
        },
        notes,
    })
}

/// The whole installation of an evaluated scheme as one EN 13201-5 arrangement over one
/// luminaire cycle (the scheme's field length L):
///
/// * luminaires per cycle = Σ_rows L / S_row; system power per luminaire = Σ_rows P_row·L/S_row
///   divided by that count (so P of the cycle is exact even with mixed rows), where P_row is
///   the row's `power_w` (at f_Φ = 1) mapped by `model` to the power drawn at its flux factor;
/// * poles per cycle = luminaires per cycle, i.e. one luminaire per pole [assumption, echoed:
///   twin-central arms share a pole — the caller may overwrite `poles_per_spacing`];
/// * areas = the strips with a lighting class (or every strip when none has one), width ×
///   L, with their maintained average horizontal illuminance Ē from the evaluation (§7:
///   horizontal also for luminance-designed areas).
///
/// Rows with zero power make P = 0 (and D_P = D_E = 0) — set `RowSpec::power_w` for energy.
pub fn installation_from_scheme(
    scheme: &crate::scheme::Scheme,
    evaluation: &crate::calc::Evaluation,
    model: PowerModel,
) -> ArrangementEnergyInput {
    let cycle = scheme.field.length;
    let (mut count, mut power) = (0.0, 0.0);
    for r in &scheme.rows {
        let per_cycle = cycle / r.spec.spacing_m;
        count += per_cycle;
        power += model.system_power_w(r.spec.power_w, r.spec.flux_factor) * per_cycle;
    }
    let any_class = scheme.strips.iter().any(|s| s.class.is_some());
    let areas = scheme
        .strips
        .iter()
        .enumerate()
        .filter(|(_, s)| !any_class || s.class.is_some())
        .filter_map(|(i, s)| {
            let eav = evaluation.strips.iter().find(|x| x.strip == i)?.metrics.eav;
            Some(LitArea {
                name: s.id.clone(),
                width_m: s.width(),
                eav_lx: eav,
            })
        })
        .collect();
    ArrangementEnergyInput {
        name: "installation".into(),
        spacing_m: cycle,
        luminaires_per_spacing: count,
        poles_per_spacing: count,
        luminaire_power_w: if count > 0.0 { power / count } else { 0.0 },
        areas,
    }
}
