//! Shared builders of the optimiser tests and benchmark: the standard two-lane M-class case
//! (2 × 3.5 m lanes, 2 m footways, S 30 m, H 10 m, the AEC Italo 1 IES, R3).
#![allow(dead_code)]

use std::sync::Arc;

use roadlux::photometry::{ParseOptions, Photometry, parse};
use roadlux::scheme::{
    Arrangement, ArrangementKind, RowSpec, Rules, SchemeSpec, StripKind, StripSpec,
};

pub const ITALO: &str = "aec_italo1_5p5_s05_3.140-3m.ies";

pub fn photometry(name: &str) -> Arc<Photometry> {
    let path = format!(
        "{}/tests/fixtures/photometry/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Arc::new(parse(&text, &ParseOptions::default()).unwrap().photometry)
}

/// The standard case: footway 2 m | carriageway 7 m (2 lanes, R3, `class`) | footway 2 m,
/// one row on the low-y kerb (single-left arrangement, overhang 0.5 m), H 10 m, S 30 m,
/// MF 0.8, 76.7 W (the file's input watts).
pub fn standard(class: &str) -> SchemeSpec {
    let p = photometry(ITALO);
    let mut row = RowSpec::new(p, 0.0, 30.0, 10.0);
    row.maintenance_factor = 0.8;
    row.power_w = 76.7;
    let mut cw = StripSpec::carriageway("c", 7.0, 2, "R3");
    cw.class = Some(class.into());
    SchemeSpec {
        profile: vec![
            StripSpec::other("fw-left", StripKind::Footway, 2.0),
            cw,
            StripSpec::other("fw-right", StripKind::Footway, 2.0),
        ],
        rows: vec![],
        arrangements: vec![Arrangement {
            kind: ArrangementKind::SingleLeft,
            carriageway: "c".into(),
            second_carriageway: None,
            row,
            overhang_m: 0.5,
            setback_m: 0.0,
            arm_m: 0.0,
            pole_y_m: None,
        }],
        rules: Rules::default(),
    }
}

/// A request over `base` as the early-rejection tests plan it: ranked by W/km, top 2, the
/// Pareto front over spacing, W/km and D_P.
pub fn ranked_request(
    base: SchemeSpec,
    vary: roadlux::optimise::Vary,
    spacing: roadlux::optimise::Spacing,
) -> roadlux::optimise::Request {
    use roadlux::optimise::{Objective, Ranking, Request};
    Request {
        base,
        vary,
        spacing,
        ranking: Ranking {
            rank_by: Objective::WPerKm,
            top_k: 2,
            pareto: vec![Objective::Spacing, Objective::WPerKm, Objective::Dp],
        },
        ..Request::default()
    }
}

/// The outcome of `req` with early rejection on or off (`Plan::with_early_rejection`).
pub fn outcome(req: &roadlux::optimise::Request, early: bool) -> roadlux::optimise::Outcome {
    use roadlux::optimise::{Control, plan, run};
    let p = plan(req).unwrap().with_early_rejection(early);
    run(&p, &Control::none()).unwrap()
}

/// The standard case (`class`) with its arrangement's kind, spacing S (m), mounting height
/// H (m), tilt (°) and flux factor set.
pub fn arranged(
    class: &str,
    kind: ArrangementKind,
    (s, h, tilt, f): (f64, f64, f64, f64),
) -> SchemeSpec {
    let mut spec = standard(class);
    let a = &mut spec.arrangements[0];
    a.kind = kind;
    (a.row.spacing_m, a.row.height_m) = (s, h);
    (a.row.tilt_deg, a.row.flux_factor) = (tilt, f);
    spec
}
