//! The luminaire frame follows the street side (docs/FRAME.md, STANDARDS.md §1.2): metamorphic
//! tests over real photometry files. Re-indexing a file (C → C + Δ, a permutation of its
//! planes) moves its street side with it and must not change any result; mirroring a scheme
//! mirrors its grids; the far row of an arrangement tilts towards its own carriageway.

#[path = "evaluator/support.rs"]
mod support;
use support::table;

use std::sync::Arc;

use roadlux::calc::{Control, Evaluation, Grid, evaluate};
use roadlux::photometry::{IntensityTable, Photometry, Symmetry};
use roadlux::scheme::{
    Arrangement, ArrangementKind, Orientation, RowSpec, Rules, Scheme, SchemeSpec, Side, State,
    StripKind, StripSpec,
};

fn fixture(name: &str) -> Arc<Photometry> {
    let path = format!(
        "{}/tests/fixtures/photometry/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(path).unwrap();
    Arc::new(
        roadlux::photometry::parse(&text, &Default::default())
            .unwrap()
            .photometry,
    )
}

/// The same luminaire with its planes re-labelled C → (C + Δ) mod 360°: a permutation of the
/// table when Δ is one of its C angles (so that a plane lands on 0°).
fn reindex(p: &Photometry, delta: f64) -> Arc<Photometry> {
    let t = &p.table;
    let (c, g) = (t.c_angles(), t.gamma_angles());
    let ng = g.len();
    assert!(
        c.iter()
            .any(|&x| ((x + delta) % 360.0).abs() < 1e-9 || (x + delta - 360.0).abs() < 1e-9),
        "Δ = {delta} is not a plane of the table"
    );
    let mut planes: Vec<(f64, &[f64])> = (0..c.len() - 1)
        .map(|i| {
            let cn = (c[i] + delta).rem_euclid(360.0);
            (cn, &t.values()[i * ng..(i + 1) * ng])
        })
        .collect();
    planes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let cs: Vec<f64> = planes.iter().map(|p| p.0).collect();
    let cd: Vec<f64> = planes.iter().flat_map(|p| p.1.iter().copied()).collect();
    let mut q = p.clone();
    q.table = IntensityTable::new(cs, g.to_vec(), cd).unwrap();
    q.symmetry = Symmetry::None;
    Arc::new(q)
}

/// A 7 m two-lane road on R3 between 2 m footways, with the given rows.
fn street(rows: Vec<RowSpec>, arrangements: Vec<Arrangement>) -> Scheme {
    Scheme::new(SchemeSpec {
        profile: vec![
            StripSpec::other("fw-left", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("c", 7.0, 2, "R3", table("R3")),
            StripSpec::other("fw-right", StripKind::Footway, 2.0),
        ],
        rows,
        arrangements,
        rules: Rules::default(),
    })
    .unwrap()
}

fn row(p: Arc<Photometry>, y: f64, tilt: f64, orientation: Orientation, c: Option<f64>) -> RowSpec {
    let mut r = RowSpec::new(p, y, 30.0, 10.0);
    r.tilt_deg = tilt;
    r.orientation = orientation;
    r.street_side_c_deg = c;
    r.maintenance_factor = 0.8;
    r
}

fn eval(s: &Scheme) -> Evaluation {
    evaluate(s, &Control::none()).unwrap()
}

/// |a − b| ≤ tol·max(|a|, |b|, floor): relative, with an absolute floor for values near 0.
fn close(a: f64, b: f64, tol: f64, floor: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(floor)
}

fn grid_close(a: &Grid, b: &Grid, tol: f64, what: &str) {
    let floor = a.values.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1e-6;
    assert_eq!(a.values.len(), b.values.len(), "{what}");
    for (k, (x, y)) in a.values.iter().zip(&b.values).enumerate() {
        assert!(close(*x, *y, tol, floor), "{what}[{k}]: {x} vs {y}");
    }
}

/// Every luminance and illuminance grid, metric and TI of two evaluations agree to `tol`.
fn same(a: &Evaluation, b: &Evaluation, tol: f64, what: &str) {
    for (ca, cb) in a.carriageways.iter().zip(&b.carriageways) {
        for (o, (oa, ob)) in ca.observers.iter().zip(&cb.observers).enumerate() {
            grid_close(&oa.grid, &ob.grid, tol, &format!("{what} L obs {o}"));
            let (ta, tb) = (
                oa.ti.as_ref().and_then(|t| t.ti).unwrap(),
                ob.ti.as_ref().and_then(|t| t.ti).unwrap(),
            );
            assert!(close(ta, tb, tol, 1e-9), "{what} TI obs {o}: {ta} vs {tb}");
        }
        let (wa, wb) = (ca.worst, cb.worst);
        for (x, y) in [
            (wa.lav, wb.lav),
            (wa.uo, wb.uo),
            (wa.ul.unwrap(), wb.ul.unwrap()),
        ] {
            assert!(close(x, y, tol, 1e-12), "{what}: {wa:?} vs {wb:?}");
        }
    }
    for (sa, sb) in a.strips.iter().zip(&b.strips) {
        let (ga, gb) = (&sa.grids, &sb.grids);
        for (x, y, q) in [
            (&ga.eh, &gb.eh, "Eh"),
            (&ga.ehs, &gb.ehs, "Ehs"),
            (&ga.esc_facing_pos_x, &gb.esc_facing_pos_x, "Esc+x"),
            (&ga.ev_facing_neg_x, &gb.ev_facing_neg_x, "Ev-x"),
        ] {
            grid_close(x, y, tol, &format!("{what} {q} {}", sa.id));
        }
    }
}

/// The street sides the fixtures are detected with: US roadway IES at C0, an IES converted from
/// EULUMDAT at C90, an IES whose H runs the other way at C270, and EULUMDAT files at C90.
#[test]
fn fixtures_cover_every_street_side() {
    for (name, c) in [
        ("outdoor_roadway_os8988_60w_4000k.ies", 0.0),
        ("hella_ecolight_led_iesna91.ies", 90.0),
        ("bhc_streetlight_test_isym3.ies", 270.0),
        ("bhc_streetlight_test_isym3.ldt", 90.0),
        ("son_tpp250_road_isym3_nonequidistant.ldt", 90.0),
    ] {
        assert_eq!(fixture(name).default_street_side_c(), (c, false), "{name}");
    }
    // re-indexing moves the detected street side with the planes (C180 from a C0 file)
    let p = fixture("outdoor_roadway_os8988_60w_4000k.ies");
    for d in [90.0, 180.0, 270.0] {
        assert_eq!(reindex(&p, d).default_street_side_c(), (d, false));
    }
}

/// Re-indexing any file by +Δ with its street side moving along gives the same result, for
/// tilts 0, 5, 15 and −5°, rows facing +y and −y, and explicit rotations (ψ − Δ): the frame
/// is tied to the street side, not to the file's C0.
#[test]
fn re_indexed_files_give_the_same_results() {
    for name in [
        "outdoor_roadway_os8988_60w_4000k.ies",
        "bhc_streetlight_test_isym3.ies",
        "bhc_streetlight_test_isym3.ldt",
    ] {
        let p = fixture(name);
        let (c0, _) = p.default_street_side_c();
        let detected = p.format == roadlux::photometry::SourceFormat::Ies;
        for delta in [90.0, 180.0, 270.0] {
            let q = reindex(&p, delta);
            let c1 = (c0 + delta) % 360.0;
            for tilt in [0.0, 5.0, 15.0, -5.0] {
                for (y, side) in [(2.5, Side::PosY), (10.5, Side::NegY)] {
                    let what = format!("{name} Δ {delta} tilt {tilt} {side:?}");
                    let f = |p: &Arc<Photometry>, c| {
                        eval(&street(
                            vec![row(p.clone(), y, tilt, Orientation::Facing { side }, c)],
                            vec![],
                        ))
                    };
                    // detected street side (IES; EULUMDAT defines C90), then given
                    if detected {
                        same(&f(&p, None), &f(&q, None), 1e-12, &what);
                    }
                    same(&f(&p, Some(c0)), &f(&q, Some(c1)), 1e-12, &what);
                }
                let psi = 90.0 - c0 + 17.0;
                let f = |p: &Arc<Photometry>, psi: f64, c| {
                    eval(&street(
                        vec![row(p.clone(), 2.5, tilt, Orientation::Rotation(psi), c)],
                        vec![],
                    ))
                };
                let what = format!("{name} Δ {delta} tilt {tilt} rotation");
                same(
                    &f(&p, psi, Some(c0)),
                    &f(&q, psi - delta, Some(c1)),
                    1e-12,
                    &what,
                );
                if detected {
                    same(&f(&p, psi, None), &f(&q, psi - delta, None), 1e-12, &what);
                }
            }
        }
    }
}

/// The case a user reported: a US roadway IES file (street side detected at C0), tilt 15°,
/// must equal its copy re-indexed by hand to a C90 street side entered with rotation 0. The
/// frame that tilted every file about its C0–C180 axis tipped this lantern along the road and
/// failed here (TI ≈ 43 %).
#[test]
fn c0_street_file_tilted_15_equals_its_c90_copy_at_rotation_0() {
    let p = fixture("outdoor_roadway_os8988_60w_4000k.ies");
    let q = reindex(&p, 90.0);
    let a = eval(&street(
        vec![row(
            p,
            2.5,
            15.0,
            Orientation::Facing { side: Side::PosY },
            None,
        )],
        vec![],
    ));
    let b = eval(&street(
        vec![row(q, 2.5, 15.0, Orientation::Rotation(0.0), Some(90.0))],
        vec![],
    ));
    assert_eq!(a.rows[0].rotation_deg, 90.0);
    assert_eq!(a.rows[0].street_side_c_deg, 0.0);
    assert_eq!(
        a.rows[0].tilt_axis_azimuth_deg, 0.0,
        "the tilt axis runs along the road"
    );
    same(&a, &b, 1e-12, "C0 file vs C90 copy");
    let ti = a.carriageways[0].worst.ti.unwrap();
    assert!(ti < 20.0, "TI {ti} %: the lantern tips along the road");
}

/// An IES file written by roadlux's writer from an EULUMDAT file is detected with its street
/// side at C90 and gives the EULUMDAT file's results (to the writer's 4 decimals of cd).
#[test]
fn ies_written_from_ldt_gives_the_ldt_results() {
    for name in [
        "bhc_streetlight_test_isym3.ldt",
        "son_tpp250_road_isym3_nonequidistant.ldt",
    ] {
        let ldt = fixture(name);
        let text = roadlux::photometry::write_ies(&ldt);
        let ies = Arc::new(
            roadlux::photometry::parse(&text, &Default::default())
                .unwrap()
                .photometry,
        );
        assert_eq!(ies.default_street_side_c(), (90.0, false), "{name}");
        for tilt in [0.0, 15.0] {
            let f = |p: &Arc<Photometry>| {
                eval(&street(
                    vec![row(
                        p.clone(),
                        2.5,
                        tilt,
                        Orientation::Facing { side: Side::PosY },
                        None,
                    )],
                    vec![],
                ))
            };
            same(&f(&ldt), &f(&ies), 1e-5, &format!("{name} tilt {tilt}"));
        }
    }
}

/// A file symmetric about its street-side plane, lit from the left kerb facing +y and from the
/// right kerb facing −y (the scheme mirrored in y), gives mirrored grids: the rotation by 180°
/// is the mirror for such a file (STANDARDS.md §1.2 step 1). Tilted, each row raises its own
/// street side.
#[test]
fn left_and_right_single_sided_rows_give_mirrored_grids() {
    let w = 11.0; // footway 2 + carriageway 7 + footway 2
    // isym 3: symmetric about C90–C270, the LDT's street-side plane; the IES twin has its
    // street side at C270 and the same symmetry (a measured file such as os8988 is not
    // symmetric to better than 1 %, so it cannot serve here)
    for name in [
        "bhc_streetlight_test_isym3.ies",
        "bhc_streetlight_test_isym3.ldt",
    ] {
        let p = fixture(name);
        for tilt in [0.0, 15.0] {
            let y = 3.0;
            let a = eval(&street(
                vec![row(
                    p.clone(),
                    y,
                    tilt,
                    Orientation::Facing { side: Side::PosY },
                    None,
                )],
                vec![],
            ));
            let b = eval(&street(
                vec![row(
                    p.clone(),
                    w - y,
                    tilt,
                    Orientation::Facing { side: Side::NegY },
                    None,
                )],
                vec![],
            ));
            let what = format!("{name} tilt {tilt}");
            // illuminance: strip i of a mirrors strip 2 − i of b, columns reversed
            for (i, sa) in a.strips.iter().enumerate() {
                let sb = &b.strips[a.strips.len() - 1 - i];
                mirrored(&sa.grids.eh, &sb.grids.eh, &what);
            }
            // luminance: observer in lane 0 of a sees what the observer in lane 1 of b sees
            let (ca, cb) = (&a.carriageways[0], &b.carriageways[0]);
            for o in 0..2 {
                mirrored(&ca.observers[o].grid, &cb.observers[1 - o].grid, &what);
            }
        }
    }
}

fn mirrored(a: &Grid, b: &Grid, what: &str) {
    let (nx, ny) = (a.x.len(), a.y.len());
    assert_eq!((nx, ny), (b.x.len(), b.y.len()));
    let floor = a.values.iter().fold(0.0f64, |m, v| m.max(v.abs())) * 1e-9;
    for i in 0..nx {
        for j in 0..ny {
            let (u, v) = (a.at(i, j), b.at(i, ny - 1 - j));
            assert!(close(u, v, 1e-9, floor), "{what} ({i}, {j}): {u} vs {v}");
        }
    }
}

/// y of the E_h centroid over every strip of one evaluation, m.
fn eh_centroid_y(ev: &Evaluation) -> f64 {
    let (mut s, mut sy) = (0.0, 0.0);
    for st in &ev.strips {
        let g = &st.grids.eh;
        for i in 0..g.x.len() {
            for (j, y) in g.y.iter().enumerate() {
                s += g.at(i, j);
                sy += g.at(i, j) * y;
            }
        }
    }
    sy / s
}

/// Opposite and twin-central arrangements: each expanded row alone, tilted from 0° to 15°, moves
/// its E_h centroid away from its own kerb, across its own carriageway (by more than 0.5 m on
/// these roads; a tilt about the wrong axis moves it along the road and hardly across).
#[test]
fn each_row_of_an_arrangement_tilts_towards_its_own_carriageway() {
    let p = fixture("outdoor_roadway_os8988_60w_4000k.ies");
    let mut template = RowSpec::new(p, 0.0, 30.0, 10.0);
    template.maintenance_factor = 0.8;
    let arrangement = |kind, tilt: f64| Arrangement {
        kind,
        carriageway: "c1".into(),
        second_carriageway: Some("c2".into()),
        row: RowSpec {
            tilt_deg: tilt,
            ..template.clone()
        },
        overhang_m: 1.0,
        setback_m: 0.0,
        arm_m: 1.5,
        pole_y_m: None,
    };
    let profile = || {
        vec![
            StripSpec::other("fw-left", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("c1", 7.0, 2, "R3", table("R3")),
            StripSpec::other("median", StripKind::Median, 3.0),
            StripSpec::carriageway_with("c2", 7.0, 2, "R3", table("R3")),
            StripSpec::other("fw-right", StripKind::Footway, 2.0),
        ]
    };
    for kind in [ArrangementKind::Opposite, ArrangementKind::TwinCentral] {
        let rows_of = |tilt| {
            Scheme::new(SchemeSpec {
                profile: profile(),
                rows: vec![],
                arrangements: vec![arrangement(kind, tilt)],
                rules: Rules::default(),
            })
            .unwrap()
            .rows
        };
        let (flat, tilted) = (rows_of(0.0), rows_of(15.0));
        assert_eq!(flat.len(), 2);
        for (r0, r15) in flat.iter().zip(&tilted) {
            let alone = |r: &roadlux::scheme::Row| {
                eval(
                    &Scheme::new(SchemeSpec {
                        profile: profile(),
                        rows: vec![r.spec.clone()],
                        arrangements: vec![],
                        rules: Rules::default(),
                    })
                    .unwrap(),
                )
            };
            let (y0, y15) = (eh_centroid_y(&alone(r0)), eh_centroid_y(&alone(r15)));
            // the street side points at +y (azimuth 90°) or −y (270°)
            let towards = if (r0.rotation_deg + r0.street_side_c_deg).rem_euclid(360.0) == 90.0 {
                1.0
            } else {
                -1.0
            };
            assert!(
                (y15 - y0) * towards > 0.5,
                "{kind:?} row at y {}: centroid {y0} → {y15}",
                r0.spec.y_m
            );
        }
    }
}

/// A roll of +10° about the street-side axis swings the beam towards C = c_street + 90° (−x
/// for a row facing +y): the E_h centroid of one luminaire moves along −x by about
/// 0.2 m and more over the carriageway (its peak moves by H·tan 10° = 1.8 m), −10° moves it
/// along +x, and the row reports its roll.
#[test]
fn roll_swings_the_beam_along_the_road() {
    let p = fixture("outdoor_roadway_os8988_60w_4000k.ies");
    let scheme = |roll: f64| {
        let mut r = row(
            p.clone(),
            2.5,
            0.0,
            Orientation::Facing { side: Side::PosY },
            None,
        );
        r.k_range = Some((0, 0));
        r.roll_deg = roll;
        street(vec![r], vec![])
    };
    let centroid_x = |s: &Scheme| {
        let (mut e, mut ex) = (0.0, 0.0);
        for i in -120..=120 {
            let x = i as f64 * 0.25;
            for y in [4.0, 6.0, 8.0] {
                let v = roadlux::calc::illuminance_at(s, x, y, State::Maintained);
                e += v;
                ex += v * x;
            }
        }
        ex / e
    };
    let (x0, xp, xn) = (
        centroid_x(&scheme(0.0)),
        centroid_x(&scheme(10.0)),
        centroid_x(&scheme(-10.0)),
    );
    assert!(
        x0.abs() < 0.3,
        "nearly symmetric file, no roll: centroid {x0}"
    );
    assert!(
        xp < x0 - 0.2 && xn > x0 + 0.2,
        "roll −10°: {xn}, 0: {x0}, +10°: {xp}"
    );
    assert_eq!(eval(&scheme(10.0)).rows[0].roll_deg, 10.0);
}
