//! One call from an evaluation to per-area compliance: each classed strip's class resolved,
//! its metrics gathered from the [`Evaluation`], checked.

use crate::calc::{CarriagewayResult, Evaluation, IlluminanceMetrics, Worst};
use crate::scheme::{self, Scheme};

use super::check::{ClassCheck, MetricValues, check};
use super::rp8::{self, Rp8Params, Rp8Result};
use super::standards::{
    Class, ClassError, CriteriaSet, Family, Metric, Problem, StripKind, find_class, find_class_in,
};

impl From<scheme::StripKind> for StripKind {
    fn from(k: scheme::StripKind) -> Self {
        match k {
            scheme::StripKind::Carriageway => StripKind::Carriageway,
            scheme::StripKind::Footway => StripKind::Footway,
            scheme::StripKind::CycleTrack => StripKind::CycleTrack,
            scheme::StripKind::Median => StripKind::Median,
            scheme::StripKind::Verge => StripKind::Verge,
            scheme::StripKind::ParkingLane => StripKind::ParkingLane,
        }
    }
}

/// A class for a strip given outside the scheme (replaces the strip's own class).
#[derive(Debug, Clone, PartialEq)]
pub struct StripClass {
    pub strip_id: String,
    /// Standard edition id; `None` = [`AssessOptions::standard`].
    pub standard: Option<String>,
    pub class: String,
}

/// Choices of the caller; `Default` = EN 13201-2:2015, strip classes from the scheme.
#[derive(Debug, Clone, Default)]
pub struct AssessOptions<'a> {
    /// Standard edition for strip classes (`None` = EN 13201-2:2015).
    pub standard: Option<String>,
    /// A user-posted criteria set; class names are looked up here first.
    pub criteria_set: Option<&'a CriteriaSet>,
    /// Per-strip class overrides.
    pub classes: Vec<StripClass>,
    /// Check the P-class facial-recognition criteria (STANDARDS §6.3).
    pub facial_recognition: bool,
    /// fTI relaxation in percentage points (STANDARDS §6.1 footnote [L]); 0 = off.
    pub ti_relaxation_pp: f64,
    /// RP-8 evaluation parameters (used for RP-8 classes).
    pub rp8: Rp8Params,
}

/// A strip with its resolved class.
#[derive(Debug, Clone, Copy)]
pub struct ResolvedClass<'a> {
    pub strip: usize,
    pub class: &'a Class,
}

/// Compliance of one strip.
#[derive(Debug, Clone, PartialEq)]
pub struct AreaCompliance {
    /// Index into the scheme's strips, and its id and kind.
    pub strip: usize,
    pub strip_id: String,
    pub kind: StripKind,
    pub standard_id: String,
    pub class: String,
    pub check: ClassCheck,
    /// The values that were checked (observer indices refer to the carriageway's observers).
    pub values: MetricValues,
    /// RP-8 details when the class is an RP-8 class.
    pub rp8: Option<Rp8Result>,
}

fn resolve_one<'a>(
    opts: &AssessOptions<'a>,
    standard: Option<&str>,
    class: &str,
) -> Result<&'a Class, ClassError> {
    if standard.is_none()
        && let Some(set) = opts.criteria_set
        && let Ok(c) = find_class_in(set, class)
    {
        return Ok(c);
    }
    if let (Some(set), Some(sid)) = (opts.criteria_set, standard)
        && set.id.eq_ignore_ascii_case(sid)
    {
        return find_class_in(set, class);
    }
    find_class(standard.or(opts.standard.as_deref()), class)
}

/// The part of a strip that class resolution needs: its id, kind and class name.
#[derive(Debug, Clone, Copy)]
pub struct ClassedStrip<'s> {
    pub id: &'s str,
    pub kind: scheme::StripKind,
    pub class: Option<&'s str>,
}

impl<'s> ClassedStrip<'s> {
    /// The strips of a profile as given (before the scheme is validated), in profile order.
    pub fn of_profile(profile: &'s [scheme::StripSpec]) -> Vec<ClassedStrip<'s>> {
        profile
            .iter()
            .map(|s| ClassedStrip {
                id: &s.id,
                kind: s.kind,
                class: s.class.as_deref(),
            })
            .collect()
    }
}

/// Resolves every strip's class (scheme class or override) and checks it fits the strip
/// kind. Call it before evaluating to reject a scheme early; every problem has a path
/// (`profile[2].class`, `classes[0].strip_id`).
pub fn resolve_classes<'a>(
    scheme: &Scheme,
    opts: &AssessOptions<'a>,
) -> Result<Vec<ResolvedClass<'a>>, Vec<Problem>> {
    let strips: Vec<ClassedStrip<'_>> = scheme
        .strips
        .iter()
        .map(|s| ClassedStrip {
            id: &s.id,
            kind: s.kind,
            class: s.class.as_deref(),
        })
        .collect();
    resolve_strip_classes(&strips, opts)
}

/// [`resolve_classes`] on the strips of a profile, so that the class problems can be reported
/// together with the problems of a profile that does not validate yet.
pub fn resolve_strip_classes<'a>(
    strips: &[ClassedStrip<'_>],
    opts: &AssessOptions<'a>,
) -> Result<Vec<ResolvedClass<'a>>, Vec<Problem>> {
    let mut problems = override_problems(strips, opts);
    let mut out = Vec::new();
    for (i, s) in strips.iter().enumerate() {
        let over = opts
            .classes
            .iter()
            .enumerate()
            .rev()
            .find(|(_, o)| o.strip_id == s.id);
        let (path, standard, name) = match (over, s.class) {
            (Some((k, o)), _) => (
                format!("classes[{k}]"),
                o.standard.as_deref(),
                o.class.as_str(),
            ),
            (None, Some(c)) => (format!("profile[{i}]"), None, c),
            (None, None) => continue,
        };
        let resolved = resolve_one(opts, standard, name).and_then(|c| {
            c.check_strip_kind(s.kind.into())?;
            Ok(c)
        });
        match resolved {
            Ok(c) => out.push(ResolvedClass { strip: i, class: c }),
            Err(e) => problems.push(Problem {
                path: format!("{path}.class"),
                message: e.to_string(),
            }),
        }
    }
    if problems.is_empty() {
        Ok(out)
    } else {
        Err(problems)
    }
}

/// Class overrides that name no strip of the profile.
fn override_problems(strips: &[ClassedStrip<'_>], opts: &AssessOptions<'_>) -> Vec<Problem> {
    let mut problems = Vec::new();
    for (k, o) in opts.classes.iter().enumerate() {
        if !strips.iter().any(|s| s.id == o.strip_id) {
            let known: Vec<&str> = strips.iter().map(|s| s.id).collect();
            problems.push(Problem {
                path: format!("classes[{k}].strip_id"),
                message: format!(
                    "no strip '{}' in the profile (strips: {})",
                    o.strip_id,
                    known.join(", ")
                ),
            });
        }
    }
    problems
}

/// Checks every classed strip of `scheme` against its class with the figures of
/// `evaluation` (which must come from this scheme). Values used: luminance figures are the
/// worst over the carriageway's observers (maintained L̄, Uo, Ul; fTI as configured), with
/// the observer that set them; illuminance figures are the strip's maintained grid figures;
/// EIR is the lower of the edges that do not adjoin a classed strip (skipped when both do,
/// STANDARDS §5), SR only when neither does; RP-8 classes are evaluated with [`rp8::evaluate`].
pub fn assess(
    scheme: &Scheme,
    evaluation: &Evaluation,
    opts: &AssessOptions<'_>,
) -> Result<Vec<AreaCompliance>, Vec<Problem>> {
    let resolved = resolve_classes(scheme, opts)?;
    assess_resolved(scheme, evaluation, opts, &resolved)
}

/// [`assess`] with the classes resolved already: `resolved` is [`resolve_classes`] of
/// `scheme` with `opts`, or [`resolve_strip_classes`] of the profile `scheme` was validated
/// from (the same ids, kinds and classes in the same order), so that an optimiser resolves
/// them once for all its layouts. The result is the same.
pub fn assess_resolved(
    scheme: &Scheme,
    evaluation: &Evaluation,
    opts: &AssessOptions<'_>,
    resolved: &[ResolvedClass<'_>],
) -> Result<Vec<AreaCompliance>, Vec<Problem>> {
    let mut out = Vec::with_capacity(resolved.len());
    let mut problems = Vec::new();
    for r in resolved {
        let strip = &scheme.strips[r.strip];
        let class = r.class;
        let mut values = MetricValues::new();
        values.facial_recognition = opts.facial_recognition;
        values.ti_relaxation_pp = opts.ti_relaxation_pp;
        let mut notes = Vec::new();

        if let Some(si) = evaluation.strips.iter().find(|x| x.strip == r.strip) {
            set_illuminance_values(&mut values, &si.metrics);
        }
        if let Some(cw) = evaluation.carriageways.iter().find(|c| c.strip == r.strip) {
            set_luminance_values(&mut values, class, cw, &mut notes);
            let adjoining = classed_neighbours(scheme, resolved, r.strip);
            set_eir_values(&mut values, class, cw, scheme, adjoining, &mut notes);
        } else if matches!(class.family, Family::M | Family::ME) {
            notes.push(format!(
                "no luminance results for '{}' (no road surface?)",
                strip.id
            ));
        }
        let mut rp8_result = None;
        if class.family == Family::RP8 {
            match rp8_values(scheme, r.strip, opts, &mut values, &mut notes) {
                Ok(res) => rp8_result = Some(res),
                Err(es) => {
                    problems.extend(es);
                    continue;
                }
            }
        }
        let mut c = check(class, &values);
        c.notes.extend(notes);
        out.push(AreaCompliance {
            strip: r.strip,
            strip_id: strip.id.clone(),
            kind: strip.kind.into(),
            standard_id: class.standard_id.clone(),
            class: class.name.clone(),
            check: c,
            values,
            rp8: rp8_result,
        });
    }
    if problems.is_empty() {
        Ok(out)
    } else {
        Err(problems)
    }
}

/// The illuminance metrics of a strip (STANDARDS.md §4).
fn set_illuminance_values(values: &mut MetricValues, m: &IlluminanceMetrics) {
    values
        .set(Metric::Eav, m.eav)
        .set(Metric::Emin, m.emin)
        .set(Metric::UoE, m.uo)
        .set(Metric::EhsAv, m.ehs_av)
        .set(Metric::UoHs, m.ehs_uo)
        .set(Metric::EscMin, m.esc_min)
        .set(Metric::EvMin, m.ev_min);
}

/// A carriageway's worst observer for Lav, Uo, Ul and TI (STANDARDS.md §3, §5); a note when
/// the class needs TI and it was not computed.
fn set_luminance_values(
    values: &mut MetricValues,
    class: &Class,
    cw: &CarriagewayResult,
    notes: &mut Vec<String>,
) {
    if !set_worst_values(values, &cw.worst) && class.required(Metric::Ti).is_some() {
        notes.push("TI was not computed (TI off or undefined)".to_string());
    }
}

/// The values [`assess`] checks for a carriageway whose worst observers are `w`: L̄, Uo, Ul
/// and fTI with the observer that set each (STANDARDS.md §3, §5); Ul and fTI only when
/// defined. `false` when fTI is not (then its criterion fails). The optimiser's early
/// rejection sets its values with this function too (docs/OPTIMISE.md).
pub fn set_worst_values(values: &mut MetricValues, w: &Worst) -> bool {
    values
        .set_worst(Metric::Lav, w.lav, w.lav_observer)
        .set_worst(Metric::Uo, w.uo, w.uo_observer);
    if let (Some(ul), Some(o)) = (w.ul, w.ul_observer) {
        values.set_worst(Metric::Ul, ul, o);
    }
    if let (Some(ti), Some(o)) = (w.ti, w.ti_observer) {
        values.set_worst(Metric::Ti, ti, o);
        true
    } else {
        false
    }
}

/// The strips on either side of `strip` (low y, high y) that carry a class of their own.
fn classed_neighbours(
    scheme: &Scheme,
    resolved: &[ResolvedClass<'_>],
    strip: usize,
) -> [Option<usize>; 2] {
    let classed = |i: Option<usize>| i.filter(|i| resolved.iter().any(|r| r.strip == *i));
    [
        classed(strip.checked_sub(1)),
        classed(Some(strip + 1).filter(|i| *i < scheme.strips.len())),
    ]
}

/// EIR (STANDARDS.md §6): the lower of the two edges, an edge that adjoins a strip with its
/// own class skipped (noted); SR and whether the EIR criterion applies.
fn set_eir_values(
    values: &mut MetricValues,
    class: &Class,
    cw: &CarriagewayResult,
    scheme: &Scheme,
    [low_adj, high_adj]: [Option<usize>; 2],
    notes: &mut Vec<String>,
) {
    let mut free = Vec::new();
    for (edge, adj, name) in [
        (&cw.eir.low_y, low_adj, "low-y"),
        (&cw.eir.high_y, high_adj, "high-y"),
    ] {
        match adj {
            Some(a) => notes.push(format!(
                "EIR {name} edge skipped: adjoins '{}' with its own class",
                scheme.strips[a].id
            )),
            None => free.push(edge.eir),
        }
    }
    if let Some(eir) = free.iter().copied().reduce(f64::min) {
        values.set(Metric::Eir, eir);
    }
    values.set(Metric::Sr, cw.eir.sr);
    values.eir_applies = if class.required(Metric::Sr).is_some() {
        low_adj.is_none() && high_adj.is_none()
    } else {
        !free.is_empty()
    };
}

/// ANSI/IES RP-8 metrics of a strip (compliance::rp8), with a note of what was not
/// evaluated; problems carry the strip's path.
fn rp8_values(
    scheme: &Scheme,
    strip: usize,
    opts: &AssessOptions<'_>,
    values: &mut MetricValues,
    notes: &mut Vec<String>,
) -> Result<rp8::Rp8Result, Vec<Problem>> {
    let res = rp8::evaluate(scheme, strip, &opts.rp8).map_err(|es| {
        es.into_iter()
            .map(|e| Problem {
                path: format!("profile[{strip}].{}", e.path),
                message: e.message,
            })
            .collect::<Vec<_>>()
    })?;
    for m in [
        Metric::Rp8Lavg,
        Metric::Rp8LavgLmin,
        Metric::Rp8LmaxLmin,
        Metric::Rp8LvMaxLavg,
    ] {
        if let Some(v) = res.metric_values().get(m) {
            values.set(m, v);
        }
    }
    notes.push(format!(
        "RP-8: not evaluated: {}",
        res.not_evaluated.join("; ")
    ));
    Ok(res)
}
