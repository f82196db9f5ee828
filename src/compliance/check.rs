//! Checking computed quality characteristics against a lighting class.

use super::standards::{Class, Criterion, CriterionKind, Family, Metric, Op};

/// A computed metric value and, for observer-based metrics, the observer that gave the worst
/// value (index into the evaluation's observer list).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricValue {
    pub value: f64,
    pub worst_observer: Option<usize>,
}

/// Computed values of one area, one optional slot per [`Metric`], plus the context flags the
/// class tables depend on.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricValues {
    values: [Option<MetricValue>; Metric::ALL.len()],
    /// EIR (and SR) are checked only where no lit area with its own requirement adjoins the
    /// carriageway (EN 13201-2:2015 footnote, STANDARDS §5 REI row, §6.1). Default `true`.
    pub eir_applies: bool,
    /// Check the P-class additional E_v,min / E_sc,min criteria for facial recognition
    /// (STANDARDS §6.3 [M]). Default `false`.
    pub facial_recognition: bool,
    /// Relaxation of the fTI maximum in percentage points, e.g. 5 for low-luminance light
    /// sources (EN 13201-2 footnote from memory, STANDARDS §6.1 [L]). Default 0 (off).
    pub ti_relaxation_pp: f64,
}

impl Default for MetricValues {
    fn default() -> Self {
        MetricValues {
            values: [None; Metric::ALL.len()],
            eir_applies: true,
            facial_recognition: false,
            ti_relaxation_pp: 0.0,
        }
    }
}

impl MetricValues {
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets a value without observer attribution (area metrics such as Ē).
    pub fn set(&mut self, metric: Metric, value: f64) -> &mut Self {
        self.values[metric.index()] = Some(MetricValue {
            value,
            worst_observer: None,
        });
        self
    }

    /// Sets a value and the observer that gave it (the worst over all observers).
    pub fn set_worst(&mut self, metric: Metric, value: f64, observer: usize) -> &mut Self {
        self.values[metric.index()] = Some(MetricValue {
            value,
            worst_observer: Some(observer),
        });
        self
    }

    /// Builder form of [`set`](Self::set).
    pub fn with(mut self, metric: Metric, value: f64) -> Self {
        self.set(metric, value);
        self
    }

    pub fn get(&self, metric: Metric) -> Option<f64> {
        self.values[metric.index()].map(|v| v.value)
    }

    pub fn entry(&self, metric: Metric) -> Option<MetricValue> {
        self.values[metric.index()]
    }

    pub fn clear(&mut self, metric: Metric) {
        self.values[metric.index()] = None;
    }
}

/// Result of one criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct CriterionCheck {
    pub metric: Metric,
    /// The metric's symbol (`Lav`, `Uo_E`, `Lavg/Lmin`).
    pub criterion: &'static str,
    /// Computed value; `None` when the evaluation did not produce it (the criterion fails).
    pub value: Option<f64>,
    /// Required value (after any configured relaxation).
    pub required: f64,
    pub op: Op,
    pub pass: bool,
    /// Signed relative distance to the limit, positive = on the good side:
    /// `(value − required)/required` for `>=`, `(required − value)/required` for `<=`.
    /// E.g. Lav 0.90 against ≥ 1.00 gives −0.10; TI 12 % against ≤ 15 % gives +0.20.
    pub margin: Option<f64>,
    pub unit: &'static str,
    pub worst_observer: Option<usize>,
    pub kind: CriterionKind,
    /// `false` for advisory criteria: they never fail the class.
    pub counts: bool,
    pub confidence: super::standards::Confidence,
    pub note: String,
}

/// Result of checking one class.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassCheck {
    pub standard_id: String,
    pub class: String,
    pub family: Family,
    pub criteria: Vec<CriterionCheck>,
    /// All counting criteria pass (true for classes whose performance is not determined).
    pub pass: bool,
    pub performance_determined: bool,
    /// Skipped criteria, relaxations, advisories that fired, values the tables mark [M]/[L].
    pub notes: Vec<String>,
}

impl ClassCheck {
    /// Criteria that count and fail.
    pub fn failures(&self) -> impl Iterator<Item = &CriterionCheck> {
        self.criteria.iter().filter(|c| c.counts && !c.pass)
    }
}

/// Signed relative margin (see [`CriterionCheck::margin`]). `required` is > 0 by validation.
pub fn margin(op: Op, value: f64, required: f64) -> f64 {
    match op {
        Op::AtLeast => (value - required) / required,
        Op::AtMost => (required - value) / required,
    }
}

fn compare(op: Op, value: f64, required: f64) -> bool {
    match op {
        Op::AtLeast => value >= required,
        Op::AtMost => value <= required,
    }
}

/// Checks `values` against every criterion of `class`.
///
/// Comparison is on the unrounded values. EIR/SR criteria are skipped (with a note) when
/// `values.eir_applies` is false; facial-recognition criteria only run when requested;
/// advisory criteria are listed with `counts = false`. A missing value fails its criterion.
pub fn check(class: &Class, values: &MetricValues) -> ClassCheck {
    let mut notes = Vec::new();
    let mut criteria = Vec::new();
    if !class.performance_determined {
        notes.push(format!(
            "{}: performance not determined — no criteria to check{}",
            class.name,
            if class.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", class.note)
            }
        ));
    }
    let mut skipped_facial = false;
    for c in &class.criteria {
        match skipped(c, values) {
            Some(Skip::Eir) => notes.push(format!(
                "{} not checked: a lit area with its own requirement adjoins the carriageway",
                c.metric
            )),
            Some(Skip::Facial) => skipped_facial = true,
            None => criteria.push(check_one(c, values, &mut notes)),
        }
    }
    if skipped_facial {
        notes.push(format!(
            "additional facial-recognition criteria of {} (Ev_min, Esc_min) not requested",
            class.name
        ));
    }
    let uncertain: Vec<&str> = criteria
        .iter()
        .filter(|c| c.confidence != super::standards::Confidence::H)
        .map(|c| c.criterion)
        .collect();
    if !uncertain.is_empty() {
        notes.push(format!(
            "values of {} in {} are tagged [M]/[L] (not verified against the standard text)",
            uncertain.join(", "),
            class.name
        ));
    }
    let pass = criteria.iter().all(|c| !c.counts || c.pass);
    ClassCheck {
        standard_id: class.standard_id.clone(),
        class: class.name.clone(),
        family: class.family,
        criteria,
        pass,
        performance_determined: class.performance_determined,
        notes,
    }
}

/// Why [`check`] leaves a criterion out.
enum Skip {
    /// EIR or SR where a lit area with its own requirement adjoins the carriageway.
    Eir,
    /// A facial-recognition criterion that was not requested.
    Facial,
}

fn skipped(c: &Criterion, values: &MetricValues) -> Option<Skip> {
    if matches!(c.metric, Metric::Eir | Metric::Sr) && !values.eir_applies {
        Some(Skip::Eir)
    } else if c.kind == CriterionKind::FacialRecognition && !values.facial_recognition {
        Some(Skip::Facial)
    } else {
        None
    }
}

/// Whether the configured fTI relaxation applies to `c` (STANDARDS §6.1 [L]).
fn relaxed(c: &Criterion, values: &MetricValues) -> bool {
    c.metric == Metric::Ti && c.op == Op::AtMost && values.ti_relaxation_pp > 0.0
}

/// The required value of `c`, after the configured relaxation.
fn required_of(c: &Criterion, values: &MetricValues) -> f64 {
    if relaxed(c, values) {
        c.value + values.ti_relaxation_pp
    } else {
        c.value
    }
}

/// Value, verdict and margin of `c` for the computed `entry`: a non-finite value fails, a
/// missing one fails a counting criterion.
fn judge(
    c: &Criterion,
    entry: Option<MetricValue>,
    required: f64,
) -> (Option<f64>, bool, Option<f64>) {
    match entry {
        Some(v) if v.value.is_finite() => (
            Some(v.value),
            compare(c.op, v.value, required),
            Some(margin(c.op, v.value, required)),
        ),
        Some(_) => (None, false, None),
        None => (None, c.kind == CriterionKind::Advisory, None),
    }
}

/// The verdict [`check`] gives (`ClassCheck::pass`) and the smallest margin of the counting
/// criteria it lists (`None` when one of them has no value; +∞ when there are none): the same
/// criteria, required values and comparisons, without the notes and the per-criterion
/// report. The optimiser's early rejection decides with it (docs/OPTIMISE.md).
pub fn verdict(class: &Class, values: &MetricValues) -> (bool, Option<f64>) {
    let mut pass = true;
    let mut least = Some(f64::INFINITY);
    for c in &class.criteria {
        if skipped(c, values).is_some() || c.kind == CriterionKind::Advisory {
            continue;
        }
        let (_, ok, m) = judge(c, values.entry(c.metric), required_of(c, values));
        pass &= ok;
        least = least.zip(m).map(|(a, b)| a.min(b));
    }
    (pass, least)
}

fn check_one(c: &Criterion, values: &MetricValues, notes: &mut Vec<String>) -> CriterionCheck {
    let required = required_of(c, values);
    if relaxed(c, values) {
        notes.push(format!(
            "TI maximum relaxed by {} percentage points to {}",
            values.ti_relaxation_pp, required
        ));
    }
    let entry = values.entry(c.metric);
    let counts = c.kind != CriterionKind::Advisory;
    let (value, pass, margin_v) = judge(c, entry, required);
    let worst = entry.and_then(|v| v.worst_observer);
    match entry {
        Some(v) if !v.value.is_finite() => {
            notes.push(format!("{} is not a finite number ({})", c.metric, v.value));
        }
        None if counts => notes.push(format!(
            "{} was not computed; its criterion fails",
            c.metric
        )),
        _ => {}
    }
    if c.kind == CriterionKind::Advisory
        && let (Some(v), false) = (value, pass)
    {
        notes.push(format!(
            "advisory: {} = {v} {} {} {} fails ({})",
            c.metric,
            c.metric.unit(),
            c.op.symbol(),
            required,
            c.note
        ));
    }
    CriterionCheck {
        metric: c.metric,
        criterion: c.metric.symbol(),
        value,
        required,
        op: c.op,
        pass,
        margin: margin_v,
        unit: c.metric.unit(),
        worst_observer: worst,
        kind: c.kind,
        counts,
        confidence: c.confidence,
        note: c.note.clone(),
    }
}

#[cfg(test)]
mod verdict_tests {
    use super::*;
    use crate::compliance::find_class;

    /// The smallest margin of the counting criteria `check` lists (`None` when one has none).
    fn least_margin(c: &ClassCheck) -> Option<f64> {
        let mut least = Some(f64::INFINITY);
        for cr in c.criteria.iter().filter(|c| c.counts) {
            least = least.zip(cr.margin).map(|(a, b)| a.min(b));
        }
        least
    }

    /// `verdict` gives `check`'s pass and least counting margin, bit for bit, over classes of
    /// every family of EN 13201-2 (M, C, P with their facial-recognition rows), values on
    /// both sides of the limits, missing and non-finite values, EIR not applying, and an fTI
    /// relaxation that turns a failing TI into a pass.
    #[test]
    fn verdict_equals_check() {
        let classes = ["M1", "M3", "M4", "M6", "C2", "C5", "P1", "P4", "P6"];
        let mut seen = (0, 0);
        for name in classes {
            let class = find_class(None, name).unwrap();
            for scale in [0.5, 0.99, 1.0, 1.01, 2.0, f64::NAN] {
                for flags in 0..16u32 {
                    let mut v = MetricValues::new();
                    v.eir_applies = flags & 1 == 0;
                    v.facial_recognition = flags & 2 != 0;
                    v.ti_relaxation_pp = if flags & 4 != 0 { 5.0 } else { 0.0 };
                    for c in &class.criteria {
                        // every criterion at `scale` of its limit; the last one missing
                        // when flag 8 is set
                        v.set(c.metric, c.value * scale);
                    }
                    if flags & 8 != 0
                        && let Some(c) = class.criteria.last()
                    {
                        v.clear(c.metric);
                    }
                    let full = check(class, &v);
                    let (pass, least) = verdict(class, &v);
                    assert_eq!(pass, full.pass, "{name} × {scale}, flags {flags}");
                    assert_eq!(
                        least.map(f64::to_bits),
                        least_margin(&full).map(f64::to_bits),
                        "{name} × {scale}, flags {flags}"
                    );
                    if full.pass {
                        seen.0 += 1;
                    } else {
                        seen.1 += 1;
                    }
                }
            }
        }
        assert!(seen.0 > 20 && seen.1 > 20, "passes and failures: {seen:?}");
    }
}
