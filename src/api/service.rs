//! The evaluation pipeline shared by POST /v1/evaluate, POST /v1/jobs and `roadlux evaluate`:
//! request → engine spec → validated scheme → evaluation → compliance → result DTO.
//! Runs on the calculation pool (never on a tokio worker).

use std::sync::Arc;

use crate::api::dto::photometry::PhotometrySummary;
use crate::api::dto::result::{self, ComplianceDto, CriterionDto, EvaluationResult};
use crate::api::dto::scheme::{Resolver, SchemeRequest, json_path_of_engine, to_spec};
use crate::api::error::FieldError;
use crate::api::store::LruStore;
use crate::calc::{self, Control};
use crate::compliance::{self, AssessOptions};
use crate::config::Limits;
use crate::jobs::Ctl;
use crate::photometry::Photometry;
use crate::scheme::{self, Scheme, StripKind};
use crate::surface::{self, RTable, Surface};

pub struct StoredPhotometry {
    pub photometry: Arc<Photometry>,
    pub summary: PhotometrySummary,
}

pub struct StoredSurface {
    pub table: Arc<RTable>,
}

/// Uploaded photometry and r-tables (bounded, LRU) plus the built-in tables.
pub struct Catalog {
    pub photometry: LruStore<StoredPhotometry>,
    pub surfaces: LruStore<StoredSurface>,
}

impl Catalog {
    pub fn new(limits: &Limits) -> Self {
        Catalog {
            photometry: LruStore::new(limits.photometry_store_max, limits.photometry_store_bytes),
            surfaces: LruStore::new(limits.surface_store_max, limits.surface_store_bytes),
        }
    }

    /// A built-in table by name, else an uploaded one by id.
    pub fn table(&self, name: &str) -> Option<Arc<RTable>> {
        surface::builtin(name).or_else(|| self.surfaces.get(name).map(|s| s.table.clone()))
    }
}

impl Resolver for Catalog {
    fn photometry(&self, id: &str) -> Option<Arc<Photometry>> {
        self.photometry.get(id).map(|s| s.photometry.clone())
    }

    fn surface(&self, name: &str) -> Option<Surface> {
        self.table(name).map(Surface::Table)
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
}

/// Converts and validates a request: every problem (JSON path + message), or a scheme
/// that can be evaluated. Unknown classes are rejected here, before any calculation.
pub fn prepare(
    req: &SchemeRequest,
    catalog: &dyn Resolver,
    limits: &Limits,
) -> Result<Prepared, Vec<FieldError>> {
    let (spec, mut errors) = to_spec(req, catalog);
    let engine_limits = scheme::Limits {
        max_points: limits.max_points,
        max_luminaires: limits.max_luminaires,
    };
    let resolve = |name: &str| catalog.surface(name);
    match Scheme::new_with(spec, engine_limits, &resolve) {
        Err(errs) => errors.extend(
            errs.into_iter()
                .map(|e| FieldError::new(json_path_of_engine(&e.path), e.message)),
        ),
        Ok(scheme) => {
            let opts = AssessOptions {
                standard: req.standard.clone(),
                ..AssessOptions::default()
            };
            if let Err(ps) = compliance::resolve_classes(&scheme, &opts) {
                errors.extend(ps.into_iter().map(|p| FieldError::new(p.path, p.message)));
            }
            if errors.is_empty() {
                return Ok(Prepared {
                    scheme,
                    standard: req.standard.clone(),
                    name: req.name.clone(),
                    include_grids: req.include_grids.unwrap_or(true),
                });
            }
        }
    }
    Err(errors)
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
    let ev = calc::evaluate(&p.scheme, control).map_err(|_| EvalFailure::Cancelled)?;
    let mut out = result::from_evaluation(p.name.clone(), &p.scheme, &ev, p.include_grids);
    let opts = AssessOptions {
        standard: p.standard.clone(),
        ..AssessOptions::default()
    };
    match compliance::assess(&p.scheme, &ev, &opts) {
        Ok(list) => {
            for a in list {
                if let Some(area) = out.areas.get_mut(a.strip) {
                    area.compliance = Some(compliance_dto(&a));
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
    Ok(out)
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
            let eir_w = s.rules.eir_max_width_m.min(strip.width() / 2.0);
            total += 4 * n * scheme::illuminance_n_across(eir_w, &s.rules);
        }
    }
    total
}
