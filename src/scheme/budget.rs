//! The cost model of an evaluation, checked before any work or allocation: how many
//! calculation points (grid points × observers, plus TI observer positions × observers) and
//! how many luminaire·point contributions (the evaluation time is linear in them) a validated
//! scheme asks for, and which input is to blame when a limit is exceeded.
//!
//! Every count here is formed with saturating arithmetic from the validated strips, rows and
//! rules, in time linear in their number; nothing is allocated per point. The grid rules
//! counted are those of STANDARDS.md §4.2–§4.6 (N, points across, EIR strips, TI positions).

use std::fmt;

use super::{Field, Limits, Row, Rules, SchemeError, Strip, StripKind, illuminance_n_across};

/// The JSON path of the input a factor comes from, formed as text only when an error names it.
#[derive(Debug, Clone, Copy)]
enum Path<'a> {
    /// A fixed path (`rules.n`).
    Fixed(&'static str),
    /// `profile[i].width`.
    Width(usize),
    /// `profile[i].lanes`.
    Lanes(usize),
    /// `rules.observers.<strip id>`.
    Observers(&'a str),
    /// `<row origin>.spacing`.
    Spacing(&'a str),
}

impl fmt::Display for Path<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Path::Fixed(p) => f.write_str(p),
            Path::Width(i) => write!(f, "profile[{i}].width"),
            Path::Lanes(i) => write!(f, "profile[{i}].lanes"),
            Path::Observers(id) => write!(f, "rules.observers.{id}"),
            Path::Spacing(origin) => write!(f, "{origin}.spacing"),
        }
    }
}

/// One factor of a count, with the JSON path of the input it comes from and a typical value
/// (the default of that rule) used to tell which factor of a product is out of proportion.
#[derive(Debug, Clone, Copy)]
struct Factor<'a> {
    value: usize,
    typical: usize,
    path: Path<'a>,
}

impl<'a> Factor<'a> {
    fn new(value: usize, typical: usize, path: Path<'a>) -> Self {
        Self {
            value,
            typical: typical.max(1),
            path,
        }
    }

    /// How far the value lies above its typical size.
    fn excess(&self) -> f64 {
        self.value as f64 / self.typical as f64
    }
}

/// A product of factors: its value and the factor most out of proportion.
#[derive(Debug, Clone)]
struct Term<'a> {
    value: usize,
    blame: Factor<'a>,
    /// TI observer positions (their luminaires are those within the TI distance).
    ti: bool,
}

fn term<'a>(factors: &[Factor<'a>]) -> Term<'a> {
    let value = factors
        .iter()
        .fold(1usize, |a, f| a.saturating_mul(f.value));
    let blame = *factors
        .iter()
        .max_by(|a, b| a.excess().total_cmp(&b.excess()))
        .expect("a term has at least one factor");
    Term {
        value,
        blame,
        ti: false,
    }
}

fn sum(terms: &[Term<'_>]) -> usize {
    terms.iter().fold(0usize, |a, t| a.saturating_add(t.value))
}

/// The term with the largest value (the one to blame for a sum over a limit).
fn largest<'t, 'a>(terms: &'t [Term<'a>]) -> Option<&'t Term<'a>> {
    terms.iter().max_by_key(|t| t.value)
}

/// Where N (longitudinal points, STANDARDS.md §4.2) comes from.
fn n_factor<'a>(field: &Field, rules: &Rules, reference_origin: &'a str) -> Factor<'a> {
    let d = Rules::default();
    let path = if rules.n.is_some() {
        Path::Fixed("rules.n")
    } else if rules.d_m.is_some() {
        Path::Fixed("rules.d")
    } else if field.length <= rules.n_threshold_m + 1e-12 {
        Path::Fixed("rules.n_default")
    } else if rules.d_max_m < d.d_max_m {
        Path::Fixed("rules.d_max")
    } else if rules.field_length_m.is_some() {
        Path::Fixed("rules.field_length")
    } else {
        Path::Spacing(reference_origin)
    };
    Factor::new(field.n, d.n_default, path)
}

/// Points across a strip of width `w` at `width_path` (STANDARDS.md §4.3).
fn across_factor<'a>(w: f64, rules: &Rules, width_path: Path<'a>) -> Factor<'a> {
    let d = Rules::default();
    let n = illuminance_n_across(w, rules);
    let path = if rules.illum_points_across.is_some() {
        Path::Fixed("rules.illuminance_points_across")
    } else if rules.illum_n_min >= n {
        Path::Fixed("rules.illuminance_min_points")
    } else if rules.illum_d_max_m < d.illum_d_max_m {
        Path::Fixed("rules.illuminance_d_max")
    } else {
        width_path
    };
    Factor::new(n, d.illum_n_min, path)
}

/// Observers of a carriageway: placed by hand, or one per lane (STANDARDS.md §4.5). Of
/// observers given twice for one strip id, the last list counts.
fn observer_factor<'a>(s: &'a Strip, i: usize, rules: &Rules) -> Factor<'a> {
    match rules.observers.iter().rev().find(|(id, _)| *id == s.id) {
        Some((_, v)) => Factor::new(v.len(), 2, Path::Observers(&s.id)),
        None => Factor::new(s.lanes, 2, Path::Lanes(i)),
    }
}

/// Calculation points of the scheme, term by term: illuminance grids of every strip,
/// luminance grids × observers and the four EIR strips of every carriageway, TI positions ×
/// observers (STANDARDS.md §4.2–§4.6, §5).
fn point_terms<'a>(
    strips: &'a [Strip],
    rules: &Rules,
    field: &Field,
    reference_origin: &'a str,
) -> Vec<Term<'a>> {
    let n = n_factor(field, rules, reference_origin);
    let defaults = Rules::default();
    let mut terms = Vec::with_capacity(strips.len() * 4);
    for (i, s) in strips.iter().enumerate() {
        terms.push(term(&[n, across_factor(s.width(), rules, Path::Width(i))]));
        if s.kind != StripKind::Carriageway {
            continue;
        }
        let obs = observer_factor(s, i, rules);
        let lanes = Factor::new(s.lanes, 2, Path::Lanes(i));
        let ppl = Factor::new(
            rules.points_per_lane,
            defaults.points_per_lane,
            Path::Fixed("rules.points_per_lane"),
        );
        terms.push(term(&[n, lanes, ppl, obs]));
        let eir_w = rules.eir_width_m(s.width());
        let eir_path = Path::Fixed("rules.eir_max_width");
        terms.push(term(&[
            Factor::new(4, 4, eir_path),
            n,
            across_factor(eir_w, rules, eir_path),
        ]));
        if rules.ti.enabled {
            let positions = match rules.ti.positions {
                Some(p) => Factor::new(p, defaults.n_default, Path::Fixed("rules.ti.positions")),
                None => n,
            };
            terms.push(Term {
                ti: true,
                ..term(&[positions, obs])
            });
        }
    }
    terms
}

/// Luminaires of `row` within `reach` m of the field (index arithmetic, no scan).
fn in_reach(row: &Row, field: &Field, reach: f64) -> usize {
    let (k0, k1) = super::k_span(&row.spec, field.x0 - reach, field.x1() + reach);
    if k1 >= k0 {
        usize::try_from(k1 - k0 + 1).unwrap_or(usize::MAX)
    } else {
        0
    }
}

/// The furthest a luminaire of a row at height `h` can be from the field and still count:
/// the luminance and illuminance windows (multiples of H, STANDARDS.md §4.4) or the TI
/// observer's distance limit beyond the observer distance (§4.6).
fn reach_m(rules: &Rules, h: f64) -> f64 {
    let window = rules
        .window_beyond_h
        .max(rules.window_towards_h)
        .max(rules.illum_window_h)
        * h;
    let ti = if rules.ti.enabled {
        rules.ti.max_distance_m + rules.observer_distance_m
    } else {
        0.0
    };
    window.max(ti)
}

fn over(errors: &mut Vec<SchemeError>, path: String, message: String) {
    errors.push(SchemeError { path, message });
}

/// Checks the point budget, the luminaire budget, the (area, observer) combinations and the
/// predicted contributions against `limits`; every error names the input at fault and the
/// limit. Runs on a scheme whose fields are otherwise valid.
pub(crate) fn check(
    strips: &[Strip],
    rows: &[Row],
    rules: &Rules,
    field: &Field,
    limits: &Limits,
    errors: &mut Vec<SchemeError>,
) {
    let reference_origin = rows
        .get(rules.reference_row)
        .map_or("rows[0]", |r| r.origin.as_str());
    // (area, observer) combinations: every strip is an area; every observer of a carriageway
    // is one more combination
    let observers: Vec<Factor<'_>> = strips
        .iter()
        .enumerate()
        .filter(|(_, s)| s.kind == StripKind::Carriageway)
        .map(|(i, s)| observer_factor(s, i, rules))
        .collect();
    let combos = observers
        .iter()
        .fold(strips.len(), |a, f| a.saturating_add(f.value));
    if combos > limits.max_combinations {
        let path = observers
            .iter()
            .max_by_key(|f| f.value)
            .filter(|f| f.value >= strips.len())
            .map(|f| f.path.to_string())
            .unwrap_or_else(|| "profile".into());
        over(
            errors,
            path,
            format!(
                "{combos} (area, observer) combinations exceed the limit of {} \
                 (ROADLUX_MAX_COMBINATIONS)",
                limits.max_combinations
            ),
        );
        return;
    }

    let terms = point_terms(strips, rules, field, reference_origin);
    let points = sum(&terms);
    if points > limits.max_points {
        let blame = largest(&terms).map(|t| &t.blame);
        let (path, why) = match blame {
            Some(f) => (
                f.path.to_string(),
                format!(" ({} = {} is the largest factor)", f.path, f.value),
            ),
            None => ("rules".into(), String::new()),
        };
        over(
            errors,
            path,
            format!(
                "{points} calculation points (grid points × observers + TI positions × \
                 observers) exceed the limit of {} (ROADLUX_MAX_POINTS){why}",
                limits.max_points
            ),
        );
    }

    let per_row: Vec<usize> = rows
        .iter()
        .map(|r| in_reach(r, field, reach_m(rules, r.spec.height_m)))
        .collect();
    let luminaires = per_row.iter().fold(0usize, |a, &n| a.saturating_add(n));
    if luminaires > limits.max_luminaires {
        let worst = per_row
            .iter()
            .enumerate()
            .max_by_key(|(_, n)| **n)
            .map(|(i, _)| i)
            .unwrap_or(0);
        let path = rows
            .get(worst)
            .map(|r| format!("{}.spacing", r.origin))
            .unwrap_or_else(|| "rows".into());
        over(
            errors,
            path,
            format!(
                "{luminaires} luminaires in reach exceed the limit of {} \
                 (ROADLUX_MAX_LUMINAIRES): a larger spacing, fewer rows or a shorter TI \
                 distance (rules.ti.max_distance) brings them down",
                limits.max_luminaires
            ),
        );
    }

    let work = contributions(&terms, rows, rules, field);
    if points <= limits.max_points
        && luminaires <= limits.max_luminaires
        && work > limits.max_contributions
    {
        let path = largest(&terms)
            .map(|t| t.blame.path.to_string())
            .unwrap_or_else(|| "rules".into());
        over(
            errors,
            path,
            format!(
                "about {work} luminaire·point contributions exceed the limit of {} \
                 (ROADLUX_MAX_CONTRIBUTIONS): fewer points or fewer luminaires in reach",
                limits.max_contributions
            ),
        );
    }
}

/// Predicted luminaire·point contributions: every grid point × the luminaires of every row
/// within its widest window (STANDARDS.md §4.4), every TI position × the luminaires within
/// the TI distance (§4.6); per row never more than the luminaires in reach of the field.
fn contributions(terms: &[Term<'_>], rows: &[Row], rules: &Rules, field: &Field) -> usize {
    let (mut window, mut ti) = (0usize, 0usize);
    for r in rows {
        let (h, s) = (r.spec.height_m, r.spec.spacing_m);
        let cap = in_reach(r, field, reach_m(rules, h)) as f64;
        let w = rules
            .window_beyond_h
            .max(rules.window_towards_h)
            .max(rules.illum_window_h)
            * h;
        window = window.saturating_add(to_count(((2.0 * w / s).ceil() + 1.0).min(cap)));
        ti = ti.saturating_add(to_count(
            ((rules.ti.max_distance_m / s).ceil() + 1.0).min(cap),
        ));
    }
    terms.iter().fold(0usize, |a, t| {
        a.saturating_add(t.value.saturating_mul(if t.ti { ti } else { window }))
    })
}

/// A non-negative float count as `usize`, saturating (NaN → 0).
fn to_count(v: f64) -> usize {
    if v.is_nan() || v <= 0.0 {
        0
    } else if v >= usize::MAX as f64 {
        usize::MAX
    } else {
        v as usize
    }
}
