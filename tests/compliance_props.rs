//! Properties of the criteria parser and the check.

use proptest::prelude::*;
use roadlux::compliance::{self, Metric, MetricValues, Op};

#[test]
fn builtin_standards_round_trip_through_text() {
    for s in compliance::standards() {
        let back = compliance::parse_criteria_set(&s.to_text())
            .unwrap_or_else(|e| panic!("{}: {e}", s.id));
        assert_eq!(&back, s);
    }
}

proptest! {
    /// Arbitrary text never panics the parser; an error always names at least one problem.
    #[test]
    fn parser_never_panics(text in "(?s).{0,400}") {
        if let Err(e) = compliance::parse_criteria_set(&text) {
            prop_assert!(!e.problems.is_empty());
        }
    }

    /// Lines built from plausible tokens: either a valid set or errors that name a line.
    #[test]
    fn tokenised_lines_fail_with_line_numbers(
        rows in proptest::collection::vec(
            (
                prop::sample::select(vec!["A1", "B2", "", "-"]),
                prop::sample::select(vec!["M", "P", "Q", ""]),
                prop::sample::select(vec!["Lav", "Uo", "TI", "Eav", "foo", "-"]),
                prop::sample::select(vec!["cd/m2", "1", "%", "lx", "-"]),
                prop::sample::select(vec![">=", "<=", ">", "-"]),
                prop::sample::select(vec!["1.0", "0.4", "-3", "x", "NaN", "-"]),
                prop::sample::select(vec!["H", "M", "L", "Z", "-"]),
                prop::sample::select(vec!["req", "facial", "advisory", "maybe", "-"]),
            ),
            0..8,
        )
    ) {
        let mut text = String::from("@id\tp\n@title\tP\n");
        for r in &rows {
            text += &format!("{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\tn\n", r.0, r.1, r.2, r.3, r.4, r.5, r.6, r.7);
        }
        if let Err(e) = compliance::parse_criteria_set(&text) {
            for p in &e.problems {
                prop_assert!(p.path.starts_with("line "), "{p}");
            }
        }
    }

    /// margin ≥ 0 exactly when the criterion passes, for both comparisons.
    #[test]
    fn margin_sign_matches_pass(value in 0.0f64..100.0, pick in 0usize..6) {
        let (class, metric) = [
            ("M3", Metric::Lav), ("M3", Metric::Uo), ("M3", Metric::Ti),
            ("C2", Metric::Eav), ("P4", Metric::Emin), ("M1", Metric::Eir),
        ][pick];
        let c = compliance::find_class(None, class).unwrap();
        let r = compliance::check(c, &MetricValues::new().with(metric, value));
        let k = r.criteria.iter().find(|k| k.metric == metric).unwrap();
        prop_assert_eq!(k.pass, k.margin.unwrap() >= 0.0);
        let expected = match k.op {
            Op::AtLeast => (value - k.required) / k.required,
            Op::AtMost => (k.required - value) / k.required,
        };
        prop_assert_eq!(k.margin.unwrap(), expected);
    }
}
