//! The evaluation pipeline shared by POST /v1/evaluate, POST /v1/jobs and `roadlux evaluate`:
//! request → engine spec → validated scheme → evaluation → compliance → result DTO; and the
//! Radiance export of the same validated scheme.
//! Runs on the calculation pool (never on a tokio worker).

use std::sync::Arc;

use crate::api::dto::compliance::{EnergyAssumptions, EnergyDto, Rp8Dto};
use crate::api::dto::photometry::PhotometrySummary;
use crate::api::dto::result::{self, ComplianceDto, CriterionDto, EvaluationResult};
use crate::api::dto::scheme::{IncludePart, Resolver, SchemeRequest, json_path_of_engine, to_spec};
use crate::api::error::FieldError;
use crate::api::inline_cache::{InlineParse, InlinePhotometryCache};
use crate::api::store::LruStore;
use crate::calc::{self, Control};
use crate::compliance::{self, AssessOptions, CriteriaSet};
use crate::config::Limits;
use crate::jobs::Ctl;
use crate::photometry::{ParseFailure, ParseOptions, Photometry};
use crate::radiance;
use crate::scheme::{self, Scheme, StripKind};
use crate::surface::{self, RTable, Surface};

pub struct StoredPhotometry {
    pub photometry: Arc<Photometry>,
    pub summary: PhotometrySummary,
}

impl StoredPhotometry {
    /// Bytes the photometry store counts for this entry: the parsed table it holds (often
    /// many times the source text) plus the summary's text. The one rule for a fresh upload
    /// and for an entry read back from the durable store.
    pub fn held_bytes(&self) -> usize {
        self.photometry.heap_bytes() + 256 * self.summary.warnings.len() + 1024
    }
}

pub struct StoredSurface {
    pub table: Arc<RTable>,
}

impl StoredSurface {
    /// Bytes the surface store counts for this entry: the parsed table it holds (its look-up
    /// indices can be many times the source text), for a fresh upload and for an entry read
    /// back from the durable store alike.
    pub fn held_bytes(&self) -> usize {
        self.table.heap_bytes() + 1024
    }
}

/// Uploaded photometry and r-tables (bounded, LRU) plus the built-in tables.
pub struct Catalog {
    pub photometry: LruStore<StoredPhotometry>,
    pub surfaces: LruStore<StoredSurface>,
    /// Where uploads are kept beyond this process (None: in memory only); the LRU stores
    /// above are then its cache (see `api::durable`).
    pub durable: Option<Arc<dyn crate::persist::Durable>>,
    /// Parsed inline photometry texts (bounded, LRU; see `api::inline_cache`).
    pub inline: InlinePhotometryCache,
}

impl Catalog {
    pub fn new(limits: &Limits) -> Self {
        Catalog {
            photometry: LruStore::new(limits.photometry_store_max, limits.photometry_store_bytes),
            surfaces: LruStore::new(limits.surface_store_max, limits.surface_store_bytes),
            durable: None,
            inline: InlinePhotometryCache::default(),
        }
    }

    /// A built-in table by name, else an uploaded one by id.
    pub fn table(&self, name: &str) -> Option<Arc<RTable>> {
        surface::builtin(name).or_else(|| self.surface_entry(name).map(|s| s.table.clone()))
    }
}

impl Resolver for Catalog {
    fn photometry(&self, id: &str) -> Option<Arc<Photometry>> {
        self.photometry_entry(id).map(|s| s.photometry.clone())
    }

    fn surface(&self, name: &str) -> Option<Surface> {
        self.table(name).map(Surface::Table)
    }

    fn inline_photometry(
        &self,
        text: &str,
        opts: &ParseOptions,
    ) -> Result<Arc<InlineParse>, ParseFailure> {
        self.inline.parse(text, opts)
    }
}

/// Why an evaluation gave no result.
#[derive(Debug)]
pub enum EvalFailure {
    /// The scheme is invalid (each error has its JSON path).
    Invalid(Vec<FieldError>),
    Cancelled,
}

/// A validated scheme, ready to evaluate.
pub struct Prepared {
    pub scheme: Scheme,
    pub standard: Option<String>,
    pub name: Option<String>,
    pub include_grids: bool,
    /// Include every position of the moving TI observer (`include` of the request).
    pub include_ti_positions: bool,
    /// The user's own criteria set, validated.
    pub criteria_set: Option<CriteriaSet>,
    pub facial_recognition: bool,
    pub ti_relaxation_pp: f64,
    /// EN 13201-5 operating profile (default when the request has none).
    pub energy: EnergyAssumptions,
}

impl Prepared {
    /// Compliance options of this request (STANDARDS §6).
    pub fn assess_options(&self) -> AssessOptions<'_> {
        AssessOptions {
            standard: self.standard.clone(),
            criteria_set: self.criteria_set.as_ref(),
            facial_recognition: self.facial_recognition,
            ti_relaxation_pp: self.ti_relaxation_pp,
            ..AssessOptions::default()
        }
    }
}

/// Converts and validates a request: every problem (JSON path + message), or a scheme
/// that can be evaluated. Unknown classes are rejected here, before any calculation.
pub fn prepare(
    req: &SchemeRequest,
    catalog: &dyn Resolver,
    limits: &Limits,
) -> Result<Prepared, Vec<FieldError>> {
    let (spec, mut errors) = to_spec(req, catalog);
    let criteria_set = match req.criteria_set.as_ref().map(|c| c.to_engine()) {
        Some(Ok(set)) => Some(set),
        Some(Err(es)) => {
            errors.extend(es);
            None
        }
        None => None,
    };
    let energy = match req.energy.clone().unwrap_or_default().to_engine() {
        Ok(e) => Some(e),
        Err(es) => {
            errors.extend(es);
            None
        }
    };
    let ti = req.compliance.ti_relaxation_pp;
    if !(ti.is_finite() && (0.0..=15.0).contains(&ti)) {
        errors.push(FieldError::new(
            "compliance.ti_relaxation_pp",
            format!("must be between 0 and 15 percentage points, got {ti}"),
        ));
    }
    let engine_limits = limits.scheme_limits();
    // A criteria set with problems of its own cannot tell which class names it defines.
    if req.criteria_set.is_none() || criteria_set.is_some() {
        errors.extend(class_problems(&spec, req, criteria_set.as_ref()));
    }
    let resolve = |name: &str| catalog.surface(name);
    match Scheme::new_with(spec, engine_limits, &resolve) {
        Err(errs) => errors.extend(
            errs.into_iter()
                .map(|e| FieldError::new(json_path_of_engine(&e.path), e.message)),
        ),
        Ok(scheme) => {
            if errors.is_empty()
                && let Some(energy) = energy
            {
                return Ok(Prepared {
                    scheme,
                    standard: req.standard.clone(),
                    name: req.name.clone(),
                    include_grids: req.include_grids.unwrap_or(true)
                        && includes(req, IncludePart::Grids),
                    include_ti_positions: includes(req, IncludePart::TiPositions),
                    criteria_set,
                    facial_recognition: req.compliance.facial_recognition,
                    ti_relaxation_pp: ti,
                    energy,
                });
            }
        }
    }
    Err(errors)
}

/// The strips' classes resolved against the request's standard and criteria set, from the
/// profile as given: reported together with the scheme's own problems, not after them.
fn class_problems(
    spec: &scheme::SchemeSpec,
    req: &SchemeRequest,
    criteria_set: Option<&CriteriaSet>,
) -> Vec<FieldError> {
    let opts = AssessOptions {
        standard: req.standard.clone(),
        criteria_set,
        ..AssessOptions::default()
    };
    let strips = compliance::ClassedStrip::of_profile(&spec.profile);
    match compliance::resolve_strip_classes(&strips, &opts) {
        Ok(_) => Vec::new(),
        Err(ps) => ps
            .into_iter()
            .map(|p| FieldError::new(p.path, p.message))
            .collect(),
    }
}

/// Evaluates a prepared scheme. `ctl` carries the cancel flag (checked inside the engine's
/// parallel loops) and the progress counter.
pub fn run(p: &Prepared, ctl: &Ctl) -> Result<EvaluationResult, EvalFailure> {
    ctl.set_total(expected_points(&p.scheme));
    let control = Control {
        cancel: ctl.cancel_flag(),
        progress: Some(ctl.done_counter()),
    };
    run_with(p, &control)
}

/// [`run`] with an engine control of the caller's (a batch item: cancel flag only).
pub fn run_with(p: &Prepared, control: &Control<'_>) -> Result<EvaluationResult, EvalFailure> {
    let parts = compute(p, control)?;
    Ok(to_result(p, &parts))
}

/// The engine's answer to one scheme, before it becomes a DTO: the evaluation, the compliance
/// of every classed area and the EN 13201-5 indicators. The result DTO, the pictures, the CSV
/// and the report are all made from these same structs.
pub struct Parts {
    pub ev: calc::Evaluation,
    /// Compliance per classed area, or why it was not checked.
    pub compliance: Result<Vec<compliance::AreaCompliance>, Vec<compliance::Problem>>,
    /// EN 13201-5 indicators, or why they were not formed.
    pub energy: Result<compliance::EnergyReport, Vec<String>>,
}

/// Evaluation, compliance and energy of a prepared scheme.
pub fn compute(p: &Prepared, control: &Control<'_>) -> Result<Parts, EvalFailure> {
    let ev = calc::evaluate(&p.scheme, control).map_err(|_| EvalFailure::Cancelled)?;
    let compliance = compliance::assess(&p.scheme, &ev, &p.assess_options());
    // EN 13201-5 indicators (STANDARDS §7) from the rows' power (at flux factor 1, mapped by
    // the power model) and the strips' maintained Ē.
    let mut input =
        compliance::energy::installation_from_scheme(&p.scheme, &ev, p.energy.power_model);
    input.poles_per_spacing = input.luminaires_per_spacing / p.energy.luminaires_per_pole;
    let energy_input = compliance::EnergyInput {
        arrangements: vec![input],
        profile: p.energy.profile.clone(),
    };
    let energy = match compliance::energy(&energy_input) {
        Ok(report) if !energy_finite(&report) => Err(vec![
            "energy indicators not formed: the maintained illuminance is 0 (every row off, \
             flux_factor 0), so D_P = P/(Ē·A) and D_E are not defined"
                .into(),
        ]),
        Ok(report) => Ok(report),
        Err(e) => Err(e
            .problems
            .iter()
            .map(|pr| format!("energy indicators not formed: {}: {}", pr.path, pr.message))
            .collect()),
    };
    Ok(Parts {
        ev,
        compliance,
        energy,
    })
}

/// True when the request's `include` names `part` (or is absent: everything is included).
fn includes(req: &SchemeRequest, part: IncludePart) -> bool {
    req.include.as_ref().is_none_or(|v| v.contains(&part))
}

/// The result DTO of [`compute`]'s parts.
pub fn to_result(p: &Prepared, parts: &Parts) -> EvaluationResult {
    let mut out = result::from_evaluation(
        p.name.clone(),
        &p.scheme,
        &parts.ev,
        (p.include_grids, p.include_ti_positions),
    );
    match &parts.compliance {
        Ok(list) => {
            for a in list {
                if let Some(area) = out.areas.get_mut(a.strip) {
                    area.compliance = Some(compliance_dto(a));
                }
            }
        }
        Err(ps) => {
            for p in ps {
                out.warnings
                    .push(format!("compliance not checked: {}: {}", p.path, p.message));
            }
        }
    }
    match &parts.energy {
        Ok(report) => out.energy = EnergyDto::from_report(report, &p.energy),
        Err(ws) => out.warnings.extend(ws.iter().cloned()),
    }
    out
}

/// Whether every EN 13201-5 indicator of `r` is a finite number (D_P and D_E divide by Ē·A).
fn energy_finite(r: &compliance::EnergyReport) -> bool {
    let t = &r.total;
    let totals = [
        t.dp,
        t.de,
        t.w_per_km,
        t.poles_per_km,
        t.luminaires_per_km,
        t.kwh_per_km_year,
    ];
    let each = r.arrangements.iter().flat_map(|a| {
        [
            a.dp,
            a.de,
            a.w_per_km,
            a.system_power_w,
            a.annual_energy_wh,
            a.area_m2,
        ]
    });
    totals.into_iter().chain(each).all(f64::is_finite)
}

/// Both steps.
pub fn evaluate(
    req: &SchemeRequest,
    catalog: &dyn Resolver,
    limits: &Limits,
    ctl: &Ctl,
) -> Result<EvaluationResult, EvalFailure> {
    let p = prepare(req, catalog, limits).map_err(EvalFailure::Invalid)?;
    run(&p, ctl)
}

pub fn compliance_dto(a: &compliance::AreaCompliance) -> ComplianceDto {
    let c = &a.check;
    ComplianceDto {
        standard: c.standard_id.clone(),
        class: c.class.clone(),
        pass: c.pass,
        performance_determined: c.performance_determined,
        criteria: c
            .criteria
            .iter()
            .map(|k| CriterionDto {
                metric: k.criterion.to_string(),
                op: k.op.symbol().to_string(),
                required: k.required,
                value: k.value,
                unit: k.unit.to_string(),
                pass: k.pass,
                margin: k.margin,
                worst_observer: k.worst_observer,
                counts: k.counts,
                confidence: k.confidence.as_str().to_string(),
                note: k.note.clone(),
            })
            .collect(),
        notes: c.notes.clone(),
        rp8: a.rp8.as_ref().map(Rp8Dto::from),
    }
}

/// Points the engine counts on its progress counter (luminance points once each, illuminance
/// points of every strip, and the EIR strips); an estimate used only for `progress`.
fn expected_points(s: &Scheme) -> usize {
    let n = s.field.n;
    let mut total = 0usize;
    for strip in &s.strips {
        total += n * scheme::illuminance_n_across(strip.width(), &s.rules);
        if strip.kind == StripKind::Carriageway {
            total += n * calc::luminance_points_across(strip, &s.rules).len();
            let eir_w = s.rules.eir_width_m(strip.width());
            total += 4 * n * scheme::illuminance_n_across(eir_w, &s.rules);
        }
    }
    total
}

/// Root directory of the archive of POST /v1/export/radiance.
pub const RADIANCE_ARCHIVE_ROOT: &str = "roadlux-radiance";

/// The Radiance scene of a scheme (issue 7; `radiance::export` with the default options: the
/// maintained EN grids and the engine's windows), shared by POST /v1/export/radiance and
/// `roadlux export-radiance`. The scheme goes through the same [`prepare`] as an evaluation,
/// so a photometry, surface or class error is refused with the same JSON paths.
pub fn export_radiance(
    req: &SchemeRequest,
    catalog: &dyn Resolver,
    limits: &Limits,
) -> Result<Vec<(String, Vec<u8>)>, Vec<FieldError>> {
    let p = prepare(req, catalog, limits)?;
    radiance::export(&p.scheme, &radiance::ExportOptions::default()).map_err(|e| {
        vec![FieldError::new(
            json_path_of_engine(&e.path),
            e.message.clone(),
        )]
    })
}
