//! Compliance and energy parts of the scheme request and the result: a user's own criteria
//! set, compliance options, the EN 13201-5 operating profile, and the energy and RP-8 figures.
//! Conversion to and from `compliance` engine types lives here too (only `api` serializes).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::error::FieldError;
use crate::compliance::energy::{
    ArrangementEnergyInput, EnergyInput, EnergyReport, LitArea, OperatingProfile, Period,
    PowerModel,
};
use crate::compliance::{
    ClassParts, CriteriaSet, CriteriaSetParts, CriterionParts, Rp8Result, Standard,
};

/// One criterion of a user class: `symbol op value`, e.g. `Lav >= 1.0`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"symbol": "Lav", "op": ">=", "value": 1.0}))]
pub struct CriterionPartsDto {
    /// Quantity symbol as in `GET /v1/classes` (`Lav`, `Uo`, `Ul`, `TI`, `EIR`, `Eav`, `Emin`,
    /// `Uo_E`, `Ehs_av`, `Esc_min`, `Ev_min` …).
    pub symbol: String,
    /// Unit; when given it must be the quantity's unit (cd/m², lx, %, 1).
    #[serde(default)]
    pub unit: Option<String>,
    /// `>=` or `<=`.
    pub op: String,
    /// Required value in the quantity's unit.
    pub value: f64,
    /// `H`, `M` or `L` (default `M`: a user's table is one source, not a checked transcription).
    #[serde(default)]
    pub confidence: Option<String>,
    /// `req` (counts, default) or an advisory kind as listed by `GET /v1/classes`.
    #[serde(default)]
    pub kind: Option<String>,
    #[serde(default)]
    pub note: Option<String>,
}

/// One class of a user criteria set.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ClassPartsDto {
    /// Class name used in `profile[].class`.
    pub name: String,
    /// Family (`M`, `C`, `P`, `HS`, `SC`, `EV`, …) — decides which strips may carry it.
    pub family: String,
    /// Criteria; empty = "performance not determined".
    #[serde(default)]
    pub criteria: Vec<CriterionPartsDto>,
    #[serde(default)]
    pub note: Option<String>,
}

/// A user-posted criteria set (national annex, tender specification). Class names in
/// `profile[].class` are looked up here first, then in `standard`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "tender-2026-17", "title": "Tender 17: M4 with a stricter Ul",
    "classes": [{"name": "M4T", "family": "M", "criteria": [
        {"symbol": "Lav", "op": ">=", "value": 0.75}, {"symbol": "Uo", "op": ">=", "value": 0.4},
        {"symbol": "Ul", "op": ">=", "value": 0.7}, {"symbol": "TI", "op": "<=", "value": 15.0}]}]}))]
pub struct CriteriaSetDto {
    pub id: String,
    pub title: String,
    #[serde(default)]
    pub sources: Vec<String>,
    #[serde(default)]
    pub notes: Vec<String>,
    pub classes: Vec<ClassPartsDto>,
}

impl CriteriaSetDto {
    /// Validated engine criteria set, or every problem with its JSON path under `criteria_set`.
    pub fn to_engine(&self) -> Result<CriteriaSet, Vec<FieldError>> {
        let parts = CriteriaSetParts {
            id: self.id.clone(),
            title: self.title.clone(),
            sources: self.sources.clone(),
            notes: self.notes.clone(),
            classes: self
                .classes
                .iter()
                .map(|c| ClassParts {
                    name: c.name.clone(),
                    family: c.family.clone(),
                    criteria: c
                        .criteria
                        .iter()
                        .map(|k| CriterionParts {
                            symbol: k.symbol.clone(),
                            unit: k.unit.clone(),
                            op: k.op.clone(),
                            value: k.value,
                            confidence: k.confidence.clone(),
                            kind: k.kind.clone(),
                            note: k.note.clone(),
                        })
                        .collect(),
                    note: c.note.clone(),
                })
                .collect(),
        };
        Standard::from_parts(parts).map_err(|e| {
            e.problems
                .into_iter()
                .map(|p| FieldError::new(format!("criteria_set.{}", p.path), p.message))
                .collect()
        })
    }
}

/// Options of the compliance check.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ComplianceOptionsDto {
    /// Also check the P-class facial-recognition criteria E_v,min and E_sc,min
    /// (EN 13201-2 Table 3, STANDARDS §6.3). Default false.
    #[serde(default)]
    pub facial_recognition: bool,
    /// Relaxation of the TI limit in percentage points where the standard allows it for low
    /// luminance sources (STANDARDS §6.1 footnote, [L]); 0 = off (default).
    #[serde(default)]
    pub ti_relaxation_pp: f64,
}

/// One period of the operating profile.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PeriodDto {
    /// Duration per year t_j, h.
    pub hours: f64,
    /// Power during the period as a fraction of full power, 0..1 (0.5 = dimmed to half).
    pub power_fraction: f64,
}

/// EN 13201-5 assumptions for the energy indicators D_P and D_E (STANDARDS §7).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"periods": [{"hours": 2000, "power_fraction": 1.0},
    {"hours": 2000, "power_fraction": 0.5}], "standby_power_w": 0.5}))]
pub struct EnergyProfileDto {
    /// Lit periods per year (default one period of 4 000 h at full power).
    #[serde(default = "default_periods")]
    pub periods: Vec<PeriodDto>,
    /// Standby (quiescent) power per luminaire, W, drawn the rest of the year (default 0).
    #[serde(default)]
    pub standby_power_w: f64,
    /// Hours in the year (default 8 760).
    #[serde(default = "default_year_hours")]
    pub year_hours: f64,
    /// Luminaires sharing one pole, for poles/km (default 1; 2 for twin-central arms).
    #[serde(default = "one")]
    pub luminaires_per_pole: f64,
    /// How the power drawn follows `rows[].flux_factor`; `rows[].power_w` is the system power
    /// at flux factor 1 (default `proportional_to_flux`, as in optimisations).
    #[serde(default)]
    pub power_model: Option<PowerModelDto>,
}

/// How the system power follows the flux factor. `power_w` is always the system power (incl.
/// control gear) at flux factor 1; the same rule and default in evaluations and optimisations.
#[derive(Debug, Clone, Copy, Deserialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PowerModelDto {
    /// Power drawn = power_w × flux_factor (default: a dimmed LED driver draws roughly in
    /// proportion to its light output).
    ProportionalToFlux,
    /// Power drawn = power_w, whatever the flux factor.
    Fixed,
}

impl PowerModelDto {
    /// The engine's model; `None` = the default (`proportional_to_flux`).
    pub fn engine(m: Option<PowerModelDto>) -> PowerModel {
        match m {
            Some(PowerModelDto::Fixed) => PowerModel::Fixed,
            Some(PowerModelDto::ProportionalToFlux) | None => PowerModel::ProportionalToFlux,
        }
    }
}

/// Default annual operating time at full power, h (a common EN 13201-5 Annex example
/// figure; echoed in every result as an assumption).
pub const DEFAULT_LIT_HOURS: f64 = 4000.0;

fn default_periods() -> Vec<PeriodDto> {
    vec![PeriodDto {
        hours: DEFAULT_LIT_HOURS,
        power_fraction: 1.0,
    }]
}
fn default_year_hours() -> f64 {
    8760.0
}
fn one() -> f64 {
    1.0
}

impl Default for EnergyProfileDto {
    fn default() -> Self {
        EnergyProfileDto {
            periods: default_periods(),
            standby_power_w: 0.0,
            year_hours: default_year_hours(),
            luminaires_per_pole: 1.0,
            power_model: None,
        }
    }
}

/// A validated operating profile plus the pole assumption.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyAssumptions {
    pub profile: OperatingProfile,
    pub luminaires_per_pole: f64,
    pub power_model: PowerModel,
}

impl EnergyProfileDto {
    /// Validated profile, or every problem with its JSON path under `energy`.
    pub fn to_engine(&self) -> Result<EnergyAssumptions, Vec<FieldError>> {
        let profile = OperatingProfile {
            periods: self
                .periods
                .iter()
                .map(|p| Period {
                    hours: p.hours,
                    power_fraction: p.power_fraction,
                })
                .collect(),
            standby_power_w: self.standby_power_w,
            year_hours: self.year_hours,
        };
        let mut errors = Vec::new();
        if !(self.luminaires_per_pole.is_finite() && self.luminaires_per_pole >= 1.0) {
            errors.push(FieldError::new(
                "energy.luminaires_per_pole",
                format!("must be a number ≥ 1, got {}", self.luminaires_per_pole),
            ));
        }
        // The engine validates the profile; a unit arrangement makes the rest valid.
        let probe = EnergyInput {
            arrangements: vec![ArrangementEnergyInput {
                name: "probe".into(),
                spacing_m: 1.0,
                luminaires_per_spacing: 1.0,
                poles_per_spacing: 1.0,
                luminaire_power_w: 1.0,
                areas: vec![LitArea {
                    name: "probe".into(),
                    width_m: 1.0,
                    eav_lx: 1.0,
                }],
            }],
            profile: profile.clone(),
        };
        if let Err(e) = crate::compliance::energy(&probe) {
            for p in e.problems {
                let path = p.path.strip_prefix("profile.").unwrap_or(&p.path);
                errors.push(FieldError::new(format!("energy.{path}"), p.message));
            }
        }
        if errors.is_empty() {
            Ok(EnergyAssumptions {
                profile,
                luminaires_per_pole: self.luminaires_per_pole,
                power_model: PowerModelDto::engine(self.power_model),
            })
        } else {
            Err(errors)
        }
    }
}

/// A lit area counted in the energy indicators.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EnergyAreaDto {
    /// Strip id.
    pub id: String,
    /// A_i = width × spacing of the repeat unit, m².
    pub area_m2: f64,
    /// Maintained average horizontal illuminance Ē_i, lx (horizontal also on luminance-designed
    /// carriageways, EN 13201-5).
    pub eav_lx: f64,
}

/// Period of the operating profile as used.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PeriodUsedDto {
    /// h per year.
    pub hours: f64,
    /// Fraction of full power.
    pub power_fraction: f64,
}

/// EN 13201-5 energy performance indicators of the installation (STANDARDS §7), per repeat
/// unit of the layout (one field length) and per km of road, with every assumption echoed.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EnergyDto {
    /// Power density indicator D_P = P / Σ(Ē_i·A_i), W/(lx·m²).
    pub dp_w_per_lx_m2: f64,
    /// Annual energy consumption indicator D_E = Σ(P_j·t_j) / A, Wh/m² per year.
    pub de_wh_per_m2: f64,
    /// System power per km of road, W/km.
    pub w_per_km: f64,
    pub poles_per_km: f64,
    pub luminaires_per_km: f64,
    /// Annual energy per km incl. standby, kWh/(km·yr).
    pub kwh_per_km_year: f64,
    /// Repeat unit (field) length, m; luminaires and system power in it, W.
    pub repeat_length_m: f64,
    pub luminaires_per_repeat: f64,
    pub system_power_w: f64,
    /// A = Σ A_i of the repeat unit, m².
    pub area_m2: f64,
    /// Σ P_j·t_j of the repeat unit incl. standby, Wh per year.
    pub annual_energy_wh: f64,
    /// Areas counted: the strips with a lighting class (every strip when none has one).
    pub areas: Vec<EnergyAreaDto>,
    /// Operating profile used.
    pub periods: Vec<PeriodUsedDto>,
    pub standby_power_w: f64,
    pub year_hours: f64,
    pub lit_hours: f64,
    pub standby_hours: f64,
    pub luminaires_per_pole: f64,
    /// Power model used: `proportional_to_flux` (power drawn = rows[].power_w × flux_factor)
    /// or `fixed` (power drawn = rows[].power_w).
    pub power_model: String,
    /// Assumptions and remarks (the power rule, one luminaire per pole …).
    pub notes: Vec<String>,
}

impl EnergyDto {
    pub fn from_report(r: &EnergyReport, assumed: &EnergyAssumptions) -> Option<Self> {
        let a = r.arrangements.first()?;
        let input = r.assumptions.arrangements.first()?;
        let mut notes = r.notes.clone();
        notes.push(power_rule(assumed.power_model));
        notes.push("areas = strips with a lighting class".into());
        Some(EnergyDto {
            dp_w_per_lx_m2: a.dp,
            de_wh_per_m2: a.de,
            w_per_km: a.w_per_km,
            poles_per_km: a.poles_per_km,
            luminaires_per_km: a.luminaires_per_km,
            kwh_per_km_year: a.kwh_per_km_year,
            repeat_length_m: input.spacing_m,
            luminaires_per_repeat: input.luminaires_per_spacing,
            system_power_w: a.system_power_w,
            area_m2: a.area_m2,
            annual_energy_wh: a.annual_energy_wh,
            areas: a
                .areas
                .iter()
                .map(|x| EnergyAreaDto {
                    id: x.name.clone(),
                    area_m2: x.area_m2,
                    eav_lx: x.eav_lx,
                })
                .collect(),
            periods: r
                .assumptions
                .profile
                .periods
                .iter()
                .map(|p| PeriodUsedDto {
                    hours: p.hours,
                    power_fraction: p.power_fraction,
                })
                .collect(),
            standby_power_w: r.assumptions.profile.standby_power_w,
            year_hours: r.assumptions.profile.year_hours,
            lit_hours: r.lit_hours,
            standby_hours: r.standby_hours,
            luminaires_per_pole: assumed.luminaires_per_pole,
            power_model: assumed.power_model.name().into(),
            notes,
        })
    }
}

/// The power rule of the energy figures in words (stated in every evaluation and
/// optimisation result).
pub fn power_rule(model: PowerModel) -> String {
    let drawn = match model {
        PowerModel::ProportionalToFlux => "power_w × flux_factor",
        PowerModel::Fixed => "power_w, whatever the flux factor",
    };
    format!(
        "rows[].power_w is the system power per luminaire (incl. driver/ballast) at flux factor 1; \
         power model {}: power drawn = {drawn}",
        model.name()
    )
}

/// IES RP-8 luminance figures of a carriageway, computed the RP-8 way: one observer 83.07 m
/// before each point at 1.45 m eye height (STANDARDS §6.8). Luminances in cd/m².
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Rp8Dto {
    pub lavg: f64,
    pub lmin: f64,
    pub lmax: f64,
    /// Lavg/Lmin (null when Lmin = 0).
    pub lavg_lmin: Option<f64>,
    /// Lmax/Lmin (null when Lmin = 0).
    pub lmax_lmin: Option<f64>,
    /// Largest veiling luminance over the points' observers, cd/m².
    pub lv_max: f64,
    /// Veiling luminance ratio Lv,max/Lavg.
    pub lv_lavg: Option<f64>,
    /// Observer distance before each point, m, and eye height, m.
    pub observer_distance_m: f64,
    pub eye_height_m: f64,
    /// Points across each lane and along the field.
    pub points_per_lane: usize,
    pub points: usize,
    /// Parts of RP-8 that roadlux does not evaluate (e.g. STV).
    pub not_evaluated: Vec<String>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl From<&Rp8Result> for Rp8Dto {
    fn from(r: &Rp8Result) -> Self {
        Rp8Dto {
            lavg: r.lavg,
            lmin: r.lmin,
            lmax: r.lmax,
            lavg_lmin: finite(r.lavg_lmin),
            lmax_lmin: finite(r.lmax_lmin),
            lv_max: r.lv_max,
            lv_lavg: finite(r.lv_lavg),
            observer_distance_m: r.params.observer_distance_m,
            eye_height_m: r.params.eye_height_m,
            points_per_lane: r.params.points_per_lane,
            points: r.points.len(),
            not_evaluated: r.not_evaluated.iter().map(|s| s.to_string()).collect(),
        }
    }
}
