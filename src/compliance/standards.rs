//! Lighting-class tables as data: the model, the line-based parser and the built-in editions.
//!
//! Built-in tables live in `tables/standards/*.tsv` (one file per standard edition, embedded with
//! `include_str!`); their values are transcribed from STANDARDS.md §6 and each file's header
//! names its source. The same parser reads user-posted criteria sets ([`parse_criteria_set`]);
//! [`Standard::from_parts`] builds one from plain values (the API calls it after JSON decoding).
//!
//! File format (TAB-separated, `#` starts a comment, blank lines ignored):
//!
//! ```text
//! @id      en13201-2_2015          (required, once)
//! @title   EN 13201-2:2015         (required, once)
//! @source  STANDARDS.md §6.1       (any number)
//! @note    free text               (any number)
//! class  family  symbol  unit  op  value  confidence  kind  note
//! M1     M       Lav     cd/m2 >=  2.00   H           req   §6.1
//! P7     P       -       -     -   -      H           -     performance not determined
//! ```
//!
//! `kind` is `req` (required), `facial` (additional requirement when facial recognition is
//! needed, EN 13201-2 P classes) or `advisory` (reported, never fails the class). A row whose
//! symbol is `-` declares a class whose performance is not determined (P7, HS4).

use std::fmt;
use std::sync::OnceLock;

/// A quality characteristic a criterion can constrain (STANDARDS.md §5, §6.8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// Average carriageway luminance L̄, cd/m² (§5).
    Lav,
    /// Overall luminance uniformity L_min/L̄ (§5).
    Uo,
    /// Longitudinal uniformity, lowest lane (§5).
    Ul,
    /// Threshold increment fTI, % (§5).
    Ti,
    /// Edge illuminance ratio REI/EIR, lower edge (§5).
    Eir,
    /// Surround ratio SR (CIE 140-2000 / EN 13201-2:2003, §5).
    Sr,
    /// Average horizontal illuminance Ē, lx.
    Eav,
    /// Minimum horizontal illuminance, lx.
    Emin,
    /// Illuminance uniformity E_min/Ē (C classes' "Uo").
    UoE,
    /// Average hemispherical illuminance Ē_hs, lx.
    EhsAv,
    /// Hemispherical illuminance uniformity.
    UoHs,
    /// Minimum semi-cylindrical illuminance, lx.
    EscMin,
    /// Minimum vertical illuminance, lx.
    EvMin,
    /// RP-8 average luminance (RP-8 moving observer), cd/m² (§6.8).
    Rp8Lavg,
    /// RP-8 Lavg/Lmin (§6.8).
    Rp8LavgLmin,
    /// RP-8 Lmax/Lmin (§6.8).
    Rp8LmaxLmin,
    /// RP-8 veiling-luminance ratio Lv,max/Lavg (§6.8).
    Rp8LvMaxLavg,
}

impl Metric {
    /// Every metric, in a stable order (also the index order of `MetricValues`).
    pub const ALL: [Metric; 17] = [
        Metric::Lav,
        Metric::Uo,
        Metric::Ul,
        Metric::Ti,
        Metric::Eir,
        Metric::Sr,
        Metric::Eav,
        Metric::Emin,
        Metric::UoE,
        Metric::EhsAv,
        Metric::UoHs,
        Metric::EscMin,
        Metric::EvMin,
        Metric::Rp8Lavg,
        Metric::Rp8LavgLmin,
        Metric::Rp8LmaxLmin,
        Metric::Rp8LvMaxLavg,
    ];

    /// The symbol used in the data files and in check results.
    pub fn symbol(self) -> &'static str {
        match self {
            Metric::Lav => "Lav",
            Metric::Uo => "Uo",
            Metric::Ul => "Ul",
            Metric::Ti => "TI",
            Metric::Eir => "EIR",
            Metric::Sr => "SR",
            Metric::Eav => "Eav",
            Metric::Emin => "Emin",
            Metric::UoE => "Uo_E",
            Metric::EhsAv => "Ehs_av",
            Metric::UoHs => "Uo_hs",
            Metric::EscMin => "Esc_min",
            Metric::EvMin => "Ev_min",
            Metric::Rp8Lavg => "Lavg",
            Metric::Rp8LavgLmin => "Lavg/Lmin",
            Metric::Rp8LmaxLmin => "Lmax/Lmin",
            Metric::Rp8LvMaxLavg => "Lv_max/Lavg",
        }
    }

    /// SI unit of the metric: `cd/m2`, `lx`, `%` or `1` (dimensionless ratio).
    pub fn unit(self) -> &'static str {
        match self {
            Metric::Lav | Metric::Rp8Lavg => "cd/m2",
            Metric::Ti => "%",
            Metric::Eav | Metric::Emin | Metric::EhsAv | Metric::EscMin | Metric::EvMin => "lx",
            Metric::Uo
            | Metric::Ul
            | Metric::Eir
            | Metric::Sr
            | Metric::UoE
            | Metric::UoHs
            | Metric::Rp8LavgLmin
            | Metric::Rp8LmaxLmin
            | Metric::Rp8LvMaxLavg => "1",
        }
    }

    /// Looks a symbol up (case-sensitive: `Uo` and `UO` are not the same thing in a table).
    pub fn from_symbol(s: &str) -> Option<Metric> {
        Metric::ALL.iter().copied().find(|m| m.symbol() == s)
    }

    pub(crate) fn index(self) -> usize {
        Metric::ALL.iter().position(|m| *m == self).unwrap_or(0)
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// Comparison of a criterion: the metric must be `>=` (a minimum) or `<=` (a maximum) the value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    AtLeast,
    AtMost,
}

impl Op {
    pub fn symbol(self) -> &'static str {
        match self {
            Op::AtLeast => ">=",
            Op::AtMost => "<=",
        }
    }

    pub fn parse(s: &str) -> Option<Op> {
        match s {
            ">=" => Some(Op::AtLeast),
            "<=" => Some(Op::AtMost),
            _ => None,
        }
    }
}

/// Confidence tag of a transcribed value (STANDARDS.md §0): H confirmed, M one secondary
/// source or recollection, L placeholder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Confidence {
    H,
    M,
    L,
}

impl Confidence {
    pub fn as_str(self) -> &'static str {
        match self {
            Confidence::H => "H",
            Confidence::M => "M",
            Confidence::L => "L",
        }
    }

    pub fn parse(s: &str) -> Option<Confidence> {
        match s {
            "H" => Some(Confidence::H),
            "M" => Some(Confidence::M),
            "L" => Some(Confidence::L),
            _ => None,
        }
    }
}

/// How a criterion enters the overall verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CriterionKind {
    /// Must be met for the class to pass.
    Required,
    /// Additional requirement when facial recognition is needed (EN 13201-2:2015 P classes,
    /// STANDARDS §6.3); checked only when `MetricValues::facial_recognition` is set.
    FacialRecognition,
    /// Reported with pass/margin but never fails the class (e.g. over-lighting, §6.3).
    Advisory,
}

impl CriterionKind {
    pub fn as_str(self) -> &'static str {
        match self {
            CriterionKind::Required => "req",
            CriterionKind::FacialRecognition => "facial",
            CriterionKind::Advisory => "advisory",
        }
    }

    pub fn parse(s: &str) -> Option<CriterionKind> {
        match s {
            "req" => Some(CriterionKind::Required),
            "facial" => Some(CriterionKind::FacialRecognition),
            "advisory" => Some(CriterionKind::Advisory),
            _ => None,
        }
    }
}

/// Class family; decides which kinds of strip a class may be applied to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// EN 13201-2:2015 / CIE 115 luminance classes for motorised traffic.
    M,
    /// Conflict areas (horizontal illuminance).
    C,
    /// Pedestrian and low-speed areas.
    P,
    /// Hemispherical illuminance.
    HS,
    /// Semi-cylindrical illuminance.
    SC,
    /// Vertical plane illuminance.
    EV,
    /// EN 13201-2:2003 luminance classes.
    ME,
    /// EN 13201-2:2003 conflict-area classes.
    CE,
    /// EN 13201-2:2003 pedestrian classes.
    S,
    /// IES RP-8 luminance criteria (STANDARDS §6.8).
    RP8,
}

impl Family {
    pub const ALL: [Family; 10] = [
        Family::M,
        Family::C,
        Family::P,
        Family::HS,
        Family::SC,
        Family::EV,
        Family::ME,
        Family::CE,
        Family::S,
        Family::RP8,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Family::M => "M",
            Family::C => "C",
            Family::P => "P",
            Family::HS => "HS",
            Family::SC => "SC",
            Family::EV => "EV",
            Family::ME => "ME",
            Family::CE => "CE",
            Family::S => "S",
            Family::RP8 => "RP8",
        }
    }

    pub fn parse(s: &str) -> Option<Family> {
        Family::ALL.iter().copied().find(|f| f.as_str() == s)
    }

    /// Strip kinds a class of this family may be applied to.
    ///
    /// Luminance classes (M, ME, RP-8) presuppose a carriageway and a driver's view
    /// (EN 13201-3 observer, §4.5); conflict-area classes (C, CE) apply to carriageways and
    /// conflict areas; pedestrian / low-speed classes (P, S, HS, SC, EV) apply to footways,
    /// cycle tracks, parking, verges, medians and also to the carriageway of low-speed
    /// residential roads, for which EN 13201-1 selects P classes.
    pub fn strip_kinds(self) -> &'static [StripKind] {
        use StripKind::*;
        match self {
            Family::M | Family::ME | Family::RP8 => &[Carriageway],
            Family::C | Family::CE => &[Carriageway, ConflictArea],
            Family::P | Family::S | Family::HS | Family::SC | Family::EV => &[
                Carriageway,
                Footway,
                CycleTrack,
                ParkingLane,
                Verge,
                Median,
                ConflictArea,
            ],
        }
    }

    /// Whether the family is judged on luminance (needs the observer-based metrics).
    pub fn is_luminance(self) -> bool {
        matches!(self, Family::M | Family::ME | Family::RP8)
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Kind of cross-section strip, as far as class applicability is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StripKind {
    Carriageway,
    Footway,
    CycleTrack,
    Median,
    Verge,
    ParkingLane,
    ConflictArea,
}

impl StripKind {
    pub const ALL: [StripKind; 7] = [
        StripKind::Carriageway,
        StripKind::Footway,
        StripKind::CycleTrack,
        StripKind::Median,
        StripKind::Verge,
        StripKind::ParkingLane,
        StripKind::ConflictArea,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            StripKind::Carriageway => "carriageway",
            StripKind::Footway => "footway",
            StripKind::CycleTrack => "cycle_track",
            StripKind::Median => "median",
            StripKind::Verge => "verge",
            StripKind::ParkingLane => "parking_lane",
            StripKind::ConflictArea => "conflict_area",
        }
    }

    pub fn parse(s: &str) -> Option<StripKind> {
        StripKind::ALL.iter().copied().find(|k| k.as_str() == s)
    }
}

impl fmt::Display for StripKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One requirement: `metric op value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Criterion {
    pub metric: Metric,
    pub op: Op,
    /// Required value in the metric's unit ([`Metric::unit`]).
    pub value: f64,
    pub confidence: Confidence,
    pub kind: CriterionKind,
    /// Source / remark from the table.
    pub note: String,
}

/// A lighting class of one standard edition.
#[derive(Debug, Clone, PartialEq)]
pub struct Class {
    /// Id of the standard edition the class belongs to (e.g. `en13201-2_2015`).
    pub standard_id: String,
    /// Class name as written in the standard (`M3`, `ME3a`, `Collector-High`).
    pub name: String,
    pub family: Family,
    /// Empty when the performance is not determined.
    pub criteria: Vec<Criterion>,
    /// `false` for classes such as P7 and HS4 ("performance not determined").
    pub performance_determined: bool,
    /// Remark of a "not determined" row.
    pub note: String,
}

impl Class {
    /// Strip kinds this class may be applied to (from its family).
    pub fn strip_kinds(&self) -> &'static [StripKind] {
        self.family.strip_kinds()
    }

    /// `Ok` if the class may be applied to a strip of this kind.
    pub fn check_strip_kind(&self, kind: StripKind) -> Result<(), ClassError> {
        if self.strip_kinds().contains(&kind) {
            Ok(())
        } else {
            Err(ClassError::WrongStripKind {
                class: self.name.clone(),
                family: self.family,
                kind,
                allowed: self.strip_kinds(),
            })
        }
    }

    /// Required value of the first required criterion on `metric`, if any.
    pub fn required(&self, metric: Metric) -> Option<f64> {
        self.criteria
            .iter()
            .find(|c| c.metric == metric && c.kind == CriterionKind::Required)
            .map(|c| c.value)
    }
}

/// One standard edition (built in) or a user-posted criteria set.
#[derive(Debug, Clone, PartialEq)]
pub struct Standard {
    pub id: String,
    pub title: String,
    pub sources: Vec<String>,
    pub notes: Vec<String>,
    pub classes: Vec<Class>,
}

/// A user-posted criteria set has the same shape as a built-in standard edition.
pub type CriteriaSet = Standard;

impl Standard {
    /// Class by name, case-insensitively (`m3` finds `M3`).
    pub fn class(&self, name: &str) -> Option<&Class> {
        self.classes
            .iter()
            .find(|c| c.name.eq_ignore_ascii_case(name.trim()))
    }
}

/// A problem in criteria data: where (`line 12` or a JSON-like path) and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    pub path: String,
    pub message: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

/// All problems found in a criteria set; nothing is built when there is any.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CriteriaError {
    pub problems: Vec<Problem>,
}

impl fmt::Display for CriteriaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid criteria set:")?;
        for p in &self.problems {
            write!(f, " {p};")?;
        }
        Ok(())
    }
}

impl std::error::Error for CriteriaError {}

impl Standard {
    /// Writes the set in the line-based format [`parse_criteria_set`] reads (round-trips).
    pub fn to_text(&self) -> String {
        let clean = |s: &str| s.replace(['\t', '\n', '\r'], " ");
        let mut out = format!("@id\t{}\n@title\t{}\n", clean(&self.id), clean(&self.title));
        for s in &self.sources {
            out += &format!("@source\t{}\n", clean(s));
        }
        for n in &self.notes {
            out += &format!("@note\t{}\n", clean(n));
        }
        for c in &self.classes {
            if !c.performance_determined {
                out += &format!(
                    "{}\t{}\t-\t-\t-\t-\tH\t-\t{}\n",
                    c.name,
                    c.family,
                    clean(&c.note)
                );
            }
            for k in &c.criteria {
                out += &format!(
                    "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n",
                    c.name,
                    c.family,
                    k.metric.symbol(),
                    k.metric.unit(),
                    k.op.symbol(),
                    k.value,
                    k.confidence.as_str(),
                    k.kind.as_str(),
                    clean(&k.note)
                );
            }
        }
        out
    }
}

/// Plain values of one criterion (what a JSON body carries). Defaults: `unit` = the metric's
/// unit (when given it must match), `confidence` = `M` (a user's table is one source, not a
/// confirmed transcription), `kind` = `req`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CriterionParts {
    pub symbol: String,
    pub unit: Option<String>,
    pub op: String,
    pub value: f64,
    pub confidence: Option<String>,
    pub kind: Option<String>,
    pub note: Option<String>,
}

/// Plain values of one class. An empty `criteria` list means "performance not determined".
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClassParts {
    pub name: String,
    pub family: String,
    pub criteria: Vec<CriterionParts>,
    pub note: Option<String>,
}

/// Plain values of a criteria set.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CriteriaSetParts {
    pub id: String,
    pub title: String,
    pub sources: Vec<String>,
    pub notes: Vec<String>,
    pub classes: Vec<ClassParts>,
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | ':' | '+'))
}

/// Validates one criterion's plain values; `path` prefixes the problems.
fn build_criterion(
    p: &CriterionParts,
    path: &str,
    problems: &mut Vec<Problem>,
) -> Option<Criterion> {
    let before = problems.len();
    let mut push = |field: &str, message: String| {
        problems.push(Problem {
            path: format!("{path}.{field}"),
            message,
        })
    };
    let metric = Metric::from_symbol(p.symbol.trim());
    if metric.is_none() {
        let known: Vec<&str> = Metric::ALL.iter().map(|m| m.symbol()).collect();
        push(
            "symbol",
            format!(
                "unknown symbol '{}' (known: {})",
                p.symbol,
                known.join(", ")
            ),
        );
    }
    if let (Some(m), Some(u)) = (metric, &p.unit)
        && u.trim() != m.unit()
    {
        push(
            "unit",
            format!(
                "unit '{}' does not match {} (expected '{}')",
                u,
                m,
                m.unit()
            ),
        );
    }
    let op = Op::parse(p.op.trim());
    if op.is_none() {
        push("op", format!("'{}' is not one of '>=', '<='", p.op));
    }
    if !p.value.is_finite() || p.value <= 0.0 {
        push(
            "value",
            format!("must be a finite number > 0, got {}", p.value),
        );
    }
    let confidence = match &p.confidence {
        None => Some(Confidence::M),
        Some(s) => {
            let c = Confidence::parse(s.trim());
            if c.is_none() {
                push("confidence", format!("'{s}' is not one of H, M, L"));
            }
            c
        }
    };
    let kind = match &p.kind {
        None => Some(CriterionKind::Required),
        Some(s) => {
            let k = CriterionKind::parse(s.trim());
            if k.is_none() {
                push("kind", format!("'{s}' is not one of req, facial, advisory"));
            }
            k
        }
    };
    if problems.len() > before {
        return None;
    }
    Some(Criterion {
        metric: metric?,
        op: op?,
        value: p.value,
        confidence: confidence?,
        kind: kind?,
        note: p.note.clone().unwrap_or_default(),
    })
}

impl Standard {
    /// Builds a criteria set from plain values, validating everything; every problem is
    /// returned with its path (`classes[1].criteria[0].op`). Nothing is built on error.
    pub fn from_parts(parts: CriteriaSetParts) -> Result<Standard, CriteriaError> {
        let mut problems = Vec::new();
        if !valid_name(parts.id.trim()) {
            problems.push(Problem {
                path: "id".into(),
                message: format!(
                    "'{}' must be 1–64 characters of A–Z a–z 0–9 - _ . : +",
                    parts.id
                ),
            });
        }
        if parts.title.trim().is_empty() {
            problems.push(Problem {
                path: "title".into(),
                message: "must not be empty".into(),
            });
        }
        if parts.classes.is_empty() {
            problems.push(Problem {
                path: "classes".into(),
                message: "a criteria set needs at least one class".into(),
            });
        }
        let mut classes: Vec<Class> = Vec::new();
        for (i, cp) in parts.classes.iter().enumerate() {
            let path = format!("classes[{i}]");
            let before = problems.len();
            let name = cp.name.trim();
            if !valid_name(name) {
                problems.push(Problem {
                    path: format!("{path}.name"),
                    message: format!(
                        "'{}' must be 1–64 characters of A–Z a–z 0–9 - _ . : +",
                        cp.name
                    ),
                });
            } else if let Some(j) = parts.classes[..i]
                .iter()
                .position(|o| o.name.trim().eq_ignore_ascii_case(name))
            {
                problems.push(Problem {
                    path: format!("{path}.name"),
                    message: format!("class '{name}' already defined at classes[{j}]"),
                });
            }
            let family = Family::parse(cp.family.trim());
            if family.is_none() {
                let known: Vec<&str> = Family::ALL.iter().map(|f| f.as_str()).collect();
                problems.push(Problem {
                    path: format!("{path}.family"),
                    message: format!(
                        "unknown family '{}' (known: {})",
                        cp.family,
                        known.join(", ")
                    ),
                });
            }
            let mut criteria = Vec::new();
            for (k, crit) in cp.criteria.iter().enumerate() {
                let cpath = format!("{path}.criteria[{k}]");
                if let Some(c) = build_criterion(crit, &cpath, &mut problems) {
                    if criteria.iter().any(|o: &Criterion| {
                        o.metric == c.metric && o.op == c.op && o.kind == c.kind
                    }) {
                        problems.push(Problem {
                            path: cpath,
                            message: format!(
                                "duplicate criterion {} {} ({}) in class '{}'",
                                c.metric,
                                c.op.symbol(),
                                c.kind.as_str(),
                                name
                            ),
                        });
                    } else {
                        criteria.push(c);
                    }
                }
            }
            if problems.len() == before
                && let Some(family) = family
            {
                classes.push(Class {
                    standard_id: parts.id.trim().to_string(),
                    name: name.to_string(),
                    family,
                    performance_determined: !criteria.is_empty(),
                    criteria,
                    note: cp.note.clone().unwrap_or_default(),
                });
            }
        }
        if !problems.is_empty() {
            return Err(CriteriaError { problems });
        }
        Ok(Standard {
            id: parts.id.trim().to_string(),
            title: parts.title.trim().to_string(),
            sources: parts.sources,
            notes: parts.notes,
            classes,
        })
    }
}

/// Parses a criteria set in the line-based format described in the module docs.
/// Problems name the line (`line 12: op: '>' is not one of '>=', '<='`); all are reported.
pub fn parse_criteria_set(text: &str) -> Result<Standard, CriteriaError> {
    let mut r = CriteriaReader::default();
    for (idx, raw) in text.lines().enumerate() {
        let line_no = idx + 1;
        let line = raw.trim_end_matches('\r');
        let content = line.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let outcome = match content.strip_prefix('@') {
            Some(rest) => r.directive(rest, line_no),
            None => r.criterion_row(line, line_no),
        };
        if let Err(message) = outcome {
            r.problems.push(Problem {
                path: format!("line {line_no}"),
                message,
            });
        }
    }
    r.finish(text.lines().count().max(1))
}

/// State of [`parse_criteria_set`] while it reads the lines.
#[derive(Default)]
struct CriteriaReader {
    problems: Vec<Problem>,
    id: Option<(String, usize)>,
    title: Option<(String, usize)>,
    sources: Vec<String>,
    notes: Vec<String>,
    /// (class, first line, declared "performance not determined"), grouping rows by class to
    /// catch contradictions.
    classes: Vec<(ClassParts, usize, bool)>,
    /// The line of each criterion row, per class, so `from_parts` paths map back to lines.
    lines_of: Vec<Vec<usize>>,
}

impl CriteriaReader {
    /// `@key<TAB>value`: @id and @title once each, @source and @note repeatable.
    fn directive(&mut self, rest: &str, line_no: usize) -> Result<(), String> {
        let (key, value) = match rest.split_once('\t') {
            Some((k, v)) => (k.trim(), v.trim()),
            None => (rest.trim(), ""),
        };
        if value.is_empty() {
            return Err(format!("directive '@{key}' needs a TAB and a value"));
        }
        match key {
            "id" | "title" => {
                let slot = if key == "id" {
                    &mut self.id
                } else {
                    &mut self.title
                };
                if let Some((_, first)) = slot {
                    return Err(format!("'@{key}' given twice (first on line {first})"));
                }
                *slot = Some((value.to_string(), line_no));
            }
            "source" => self.sources.push(value.to_string()),
            "note" => self.notes.push(value.to_string()),
            other => {
                return Err(format!(
                    "unknown directive '@{other}' (known: @id, @title, @source, @note)"
                ));
            }
        }
        Ok(())
    }

    /// A TAB-separated criterion row (class, family, symbol, unit, op, value, confidence,
    /// kind, note); symbol `-` declares the class "performance not determined".
    fn criterion_row(&mut self, line: &str, line_no: usize) -> Result<(), String> {
        let fields: Vec<&str> = line.split('\t').map(str::trim).collect();
        if fields.len() < 8 || fields.len() > 9 {
            return Err(format!(
                "expected 9 TAB-separated fields (class, family, symbol, unit, op, value, \
                 confidence, kind, note), found {}",
                fields.len()
            ));
        }
        let (class, family, symbol, unit, op, value, conf, kind) = (
            fields[0], fields[1], fields[2], fields[3], fields[4], fields[5], fields[6], fields[7],
        );
        let note = fields.get(8).copied().unwrap_or("");
        let slot = self.class_slot(class, family, line_no)?;
        if symbol == "-" {
            if !self.classes[slot].0.criteria.is_empty() {
                return Err(format!(
                    "class '{class}' is declared 'performance not determined' but has criteria"
                ));
            }
            self.classes[slot].2 = true;
            self.classes[slot].0.note = Some(note.to_string());
            return Ok(());
        }
        if self.classes[slot].2 {
            return Err(format!(
                "class '{class}' was declared 'performance not determined' on an earlier line"
            ));
        }
        let Ok(value_num) = value.parse::<f64>() else {
            return Err(format!("value: '{value}' is not a number"));
        };
        self.classes[slot].0.criteria.push(CriterionParts {
            symbol: symbol.to_string(),
            unit: Some(unit.to_string()),
            op: op.to_string(),
            value: value_num,
            confidence: Some(conf.to_string()),
            kind: Some(kind.to_string()),
            note: Some(note.to_string()),
        });
        self.lines_of[slot].push(line_no);
        Ok(())
    }

    /// The index of `class` (names compare case-insensitively), added on its first row; the
    /// family must stay the same on every row.
    fn class_slot(&mut self, class: &str, family: &str, line_no: usize) -> Result<usize, String> {
        if let Some(i) = self
            .classes
            .iter()
            .position(|(c, _, _)| c.name.eq_ignore_ascii_case(class))
        {
            if !self.classes[i].0.family.eq(family) {
                return Err(format!(
                    "class '{class}' has family '{family}' here but '{}' on line {}",
                    self.classes[i].0.family, self.classes[i].1
                ));
            }
            return Ok(i);
        }
        self.classes.push((
            ClassParts {
                name: class.to_string(),
                family: family.to_string(),
                criteria: Vec::new(),
                note: None,
            },
            line_no,
            false,
        ));
        self.lines_of.push(Vec::new());
        Ok(self.classes.len() - 1)
    }

    /// Missing directives, then the checks of [`Standard::from_parts`] with their paths mapped
    /// back to lines; all problems sorted by line.
    fn finish(self, last_line: usize) -> Result<Standard, CriteriaError> {
        let CriteriaReader {
            mut problems,
            id,
            title,
            sources,
            notes,
            classes,
            lines_of,
        } = self;
        for (given, key) in [(id.is_some(), "id"), (title.is_some(), "title")] {
            if !given {
                problems.push(Problem {
                    path: "line 1".into(),
                    message: format!("missing '@{key}' directive"),
                });
            }
        }
        let first_lines: Vec<usize> = classes.iter().map(|(_, l, _)| *l).collect();
        let id_line = id.as_ref().map_or(1, |(_, l)| *l);
        let title_line = title.as_ref().map_or(1, |(_, l)| *l);
        let parts = CriteriaSetParts {
            id: id.map(|(s, _)| s).unwrap_or_default(),
            title: title.map(|(s, _)| s).unwrap_or_default(),
            sources,
            notes,
            classes: classes.into_iter().map(|(c, _, _)| c).collect(),
        };
        let (id_missing, title_missing) = (parts.id.is_empty(), parts.title.is_empty());
        let directive_line = |path: &str| match path {
            "id" => Some(format!("line {id_line}, @id")),
            "title" => Some(format!("line {title_line}, @title")),
            "classes" => Some(format!("line {last_line}")),
            _ => None,
        };
        match Standard::from_parts(parts) {
            Ok(s) if problems.is_empty() => Ok(s),
            Ok(_) => Err(CriteriaError { problems }),
            Err(e) => {
                for p in e.problems {
                    // Already reported as a missing directive.
                    if (p.path == "id" && id_missing) || (p.path == "title" && title_missing) {
                        continue;
                    }
                    problems.push(Problem {
                        path: directive_line(&p.path)
                            .unwrap_or_else(|| map_path_to_line(&p.path, &first_lines, &lines_of)),
                        message: p.message,
                    });
                }
                problems.sort_by_key(|p| line_key(&p.path));
                Err(CriteriaError { problems })
            }
        }
    }
}

fn line_key(path: &str) -> usize {
    path.strip_prefix("line ")
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

/// `classes[2].criteria[1].op` → `line 17: op` (with the class/criterion's source line).
fn map_path_to_line(path: &str, first_lines: &[usize], lines_of: &[Vec<usize>]) -> String {
    let parse_idx = |s: &str, key: &str| -> Option<(usize, usize)> {
        let start = s.find(key)? + key.len();
        let end = s[start..].find(']')? + start;
        Some((s[start..end].parse().ok()?, end + 1))
    };
    if let Some((ci, after)) = parse_idx(path, "classes[") {
        let rest = &path[after..];
        if let Some((ki, after2)) = parse_idx(rest, ".criteria[") {
            let field = rest[after2..].trim_start_matches('.');
            if let Some(l) = lines_of.get(ci).and_then(|v| v.get(ki)) {
                return if field.is_empty() {
                    format!("line {l}")
                } else {
                    format!("line {l}, {field}")
                };
            }
        }
        let field = rest.trim_start_matches('.');
        if let Some(l) = first_lines.get(ci) {
            return if field.is_empty() {
                format!("line {l}")
            } else {
                format!("line {l}, {field}")
            };
        }
    }
    path.to_string()
}

/// The embedded standard editions (file name, text).
const BUILTIN: [(&str, &str); 4] = [
    (
        "en13201-2_2015.tsv",
        include_str!("../../tables/standards/en13201-2_2015.tsv"),
    ),
    (
        "en13201-2_2003.tsv",
        include_str!("../../tables/standards/en13201-2_2003.tsv"),
    ),
    (
        "cie115_2010.tsv",
        include_str!("../../tables/standards/cie115_2010.tsv"),
    ),
    (
        "ies_rp8_2025.tsv",
        include_str!("../../tables/standards/ies_rp8_2025.tsv"),
    ),
];

/// Id of the default standard edition (EN 13201-2:2015).
pub const DEFAULT_STANDARD: &str = "en13201-2_2015";

struct Loaded {
    standards: Vec<Standard>,
    errors: Vec<(String, CriteriaError)>,
}

fn loaded() -> &'static Loaded {
    static LOADED: OnceLock<Loaded> = OnceLock::new();
    LOADED.get_or_init(|| {
        let mut standards = Vec::new();
        let mut errors = Vec::new();
        for (file, text) in BUILTIN {
            match parse_criteria_set(text) {
                Ok(s) => standards.push(s),
                Err(e) => errors.push((file.to_string(), e)),
            }
        }
        Loaded { standards, errors }
    })
}

/// The built-in standard editions, parsed once on first use.
///
/// A built-in file that fails to parse is left out (never a panic) and reported by
/// [`builtin_load_errors`]; a test asserts that list is empty.
pub fn standards() -> &'static [Standard] {
    &loaded().standards
}

/// Parse errors of built-in files (file name, error); empty in a correct build.
pub fn builtin_load_errors() -> &'static [(String, CriteriaError)] {
    &loaded().errors
}

/// A built-in standard edition by id or title, case-insensitively
/// (`en13201-2_2015` or `EN 13201-2:2015`).
pub fn find_standard(id: &str) -> Option<&'static Standard> {
    let id = id.trim();
    standards()
        .iter()
        .find(|s| s.id.eq_ignore_ascii_case(id) || s.title.eq_ignore_ascii_case(id))
}

/// Why a class could not be resolved or applied.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClassError {
    UnknownStandard {
        standard: String,
        known: Vec<String>,
    },
    UnknownClass {
        standard: String,
        class: String,
        known: Vec<String>,
    },
    WrongStripKind {
        class: String,
        family: Family,
        kind: StripKind,
        allowed: &'static [StripKind],
    },
    UnknownStripKind {
        kind: String,
    },
}

impl fmt::Display for ClassError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ClassError::UnknownStandard { standard, known } => write!(
                f,
                "unknown standard '{standard}' (known: {})",
                known.join(", ")
            ),
            ClassError::UnknownClass {
                standard,
                class,
                known,
            } => write!(
                f,
                "unknown class '{class}' in {standard} (known: {})",
                known.join(", ")
            ),
            ClassError::WrongStripKind {
                class,
                family,
                kind,
                allowed,
            } => {
                let a: Vec<&str> = allowed.iter().map(|k| k.as_str()).collect();
                write!(
                    f,
                    "class '{class}' ({family} family) cannot be applied to a {kind} strip \
                     (allowed: {})",
                    a.join(", ")
                )
            }
            ClassError::UnknownStripKind { kind } => {
                let a: Vec<&str> = StripKind::ALL.iter().map(|k| k.as_str()).collect();
                write!(f, "unknown strip kind '{kind}' (known: {})", a.join(", "))
            }
        }
    }
}

impl std::error::Error for ClassError {}

/// Looks a class up in a built-in standard edition (default EN 13201-2:2015).
pub fn find_class(standard_id: Option<&str>, class: &str) -> Result<&'static Class, ClassError> {
    let sid = standard_id.unwrap_or(DEFAULT_STANDARD);
    let std = find_standard(sid).ok_or_else(|| ClassError::UnknownStandard {
        standard: sid.to_string(),
        known: standards().iter().map(|s| s.id.clone()).collect(),
    })?;
    find_class_in(std, class)
}

/// Looks a class up in any standard or user criteria set.
pub fn find_class_in<'a>(standard: &'a Standard, class: &str) -> Result<&'a Class, ClassError> {
    standard
        .class(class)
        .ok_or_else(|| ClassError::UnknownClass {
            standard: standard.id.clone(),
            class: class.to_string(),
            known: standard.classes.iter().map(|c| c.name.clone()).collect(),
        })
}

/// Looks a class up and checks that it may be applied to a strip of kind `kind`
/// (`"carriageway"`, `"footway"`, …).
pub fn find_class_for_strip(
    standard_id: Option<&str>,
    class: &str,
    kind: &str,
) -> Result<&'static Class, ClassError> {
    let c = find_class(standard_id, class)?;
    let k = StripKind::parse(kind.trim()).ok_or_else(|| ClassError::UnknownStripKind {
        kind: kind.to_string(),
    })?;
    c.check_strip_kind(k)?;
    Ok(c)
}
