//! EN 13201-2 / CIE 115 / RP-8 compliance (standards as data) and EN 13201-5 energy indicators.
//!
//! * [`standards`] / [`find_class`]: the built-in class tables (`tables/standards/*.tsv`,
//!   STANDARDS.md §6), parsed once; [`parse_criteria_set`] / [`Standard::from_parts`] for
//!   user-posted criteria sets.
//! * [`check`]: computed [`MetricValues`] of one area against one [`Class`].
//! * [`energy`]: EN 13201-5 D_P, D_E, W/km, poles/km (STANDARDS §7).
//! * [`rp8::evaluate`]: RP-8 luminance metrics with the RP-8 moving observer (§6.8); STV and
//!   the RP-8 surround ratio stay out (listed in every result).
//! * [`assess`]: an [`crate::calc::Evaluation`] of a scheme → per-strip [`AreaCompliance`].

pub mod assess;
pub mod check;
pub mod energy;
pub mod rp8;
pub mod standards;

pub use assess::{
    AreaCompliance, AssessOptions, ClassedStrip, ResolvedClass, StripClass, assess,
    assess_resolved, resolve_classes, resolve_strip_classes, set_worst_values,
};
pub use check::{ClassCheck, CriterionCheck, MetricValue, MetricValues, check, margin, verdict};
pub use energy::{
    AreaEnergy, ArrangementEnergy, ArrangementEnergyInput, EnergyError, EnergyInput, EnergyReport,
    EnergyTotals, LitArea, OperatingProfile, Period, PowerModel, energy,
};
pub use rp8::{Rp8Error, Rp8Params, Rp8Point, Rp8Result};
pub use standards::{
    Class, ClassError, ClassParts, Confidence, CriteriaError, CriteriaSet, CriteriaSetParts,
    Criterion, CriterionKind, CriterionParts, DEFAULT_STANDARD, Family, Metric, Op, Problem,
    Standard, StripKind, builtin_load_errors, find_class, find_class_for_strip, find_class_in,
    find_standard, parse_criteria_set, standards,
};
