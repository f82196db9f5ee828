//! The r-table fit (docs/SURFACE-FIT.md): the linear model against the engine's own luminance,
//! the closed loop (readings made by the engine from a known table, fitted back), noise, the
//! one-luminaire case, cells from the prior, and inputs that cannot give a table.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use roadlux::calc::{Calculator, Control, Observer, evaluate};
use roadlux::fit::{FitError, FitRequest, Prior, Reading, fit};
use roadlux::photometry::{ParseOptions, Photometry, parse};
use roadlux::scheme::{Direction, RowSpec, Rules, Scheme, SchemeSpec, State, StripKind, StripSpec};
use roadlux::surface::Surface;
use roadlux::surface::rtable::{AlphaPlane, RTable};

fn luminaire() -> Arc<Photometry> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/photometry/aec_italo1_5p5_s05_3.140-3m.ies"
    );
    let text = std::fs::read_to_string(path).unwrap();
    Arc::new(parse(&text, &ParseOptions::default()).unwrap().photometry)
}

/// A deterministic sequence in [0, 1).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// R3 with a smooth ±15 % deformation (so that no standard table is the answer) or, with a
/// seed, an independent random factor 0.7…1.3 per cell.
fn table(seed: Option<u64>) -> RTable {
    let r3 = roadlux::surface::builtin("R3").unwrap();
    let (t, b) = (r3.tan_eps().to_vec(), r3.beta().to_vec());
    let nb = b.len();
    let mut s = seed.unwrap_or(0);
    let r: Vec<f64> = r3
        .reference_plane()
        .r
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let (it, ib) = (k / nb, k % nb);
            let f = match seed {
                Some(_) => 0.7 + 0.6 * lcg(&mut s),
                None => 1.0 + 0.15 * (t[it] * 1.3).sin() * (b[ib].to_radians()).cos(),
            };
            v * f
        })
        .collect();
    RTable::new("truth", t, b, vec![AlphaPlane { alpha_deg: 1.0, r }]).unwrap()
}

/// Footway 2 m | carriageway 7 m on `surface` | footway 2 m, one row at y = 2 m.
fn scheme(surface: RTable, k_range: Option<(i64, i64)>) -> Scheme {
    let mut row = RowSpec::new(luminaire(), 2.0, 30.0, 10.0);
    row.maintenance_factor = 0.8;
    row.k_range = k_range;
    Scheme::new(SchemeSpec {
        profile: vec![
            StripSpec::other("fw-l", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("c", 7.0, 2, "truth", Surface::Table(Arc::new(surface))),
            StripSpec::other("fw-r", StripKind::Footway, 2.0),
        ],
        rows: vec![row],
        arrangements: vec![],
        rules: Rules::default(),
    })
    .unwrap()
}

fn observer(eye: [f64; 3]) -> Observer {
    Observer {
        x: eye[0],
        y: eye[1],
        z: eye[2],
        direction: Direction::PosX,
        lane: None,
    }
}

/// Readings made by the engine: eyes 1.5 m high, 60–100 m back in both lanes, points every
/// 1 m along one spacing and every 0.6 m across the carriageway (the luminance the EN observer
/// would measure, α 0.6–1.4°).
fn readings(s: &Scheme, noise: f64, seed: u64) -> Vec<Reading> {
    let calc = Calculator::new(s);
    let surface = s.strips[1].surface.as_ref().unwrap().1.clone();
    let mut seed = seed;
    let mut out = Vec::new();
    for ex in [-60.0, -80.0, -100.0] {
        for ey in [3.75, 7.25] {
            let eye = [ex, ey, 1.5];
            for i in 0..=30 {
                for j in 0..12 {
                    let (x, y) = (i as f64, 2.2 + 0.6 * j as f64);
                    let l = calc.luminance(&surface, x, y, &observer(eye))[1];
                    let f = 1.0 + noise * (2.0 * lcg(&mut seed) - 1.0) * 3f64.sqrt();
                    out.push(Reading {
                        eye,
                        point: [x, y],
                        luminance: l * f,
                    });
                }
            }
        }
    }
    out
}

fn lav(s: &Scheme) -> f64 {
    evaluate(s, &Control::none()).unwrap().carriageways[0]
        .worst
        .lav
}

fn with_surface(truth: &RTable, fitted: &RTable) -> (f64, f64) {
    (
        lav(&scheme(truth.clone(), None)),
        lav(&scheme(fitted.clone(), None)),
    )
}

/// L = Σ r(β, tan ε)·w over the luminance terms equals the engine's luminance to 1e-12, for
/// random tables: the model the fit inverts is the engine's.
#[test]
fn linear_model_is_the_engines_luminance() {
    for seed in [1u64, 2, 3] {
        let t = table(Some(seed));
        let s = scheme(t.clone(), None);
        let calc = Calculator::new(&s);
        let surface = Surface::Table(Arc::new(t.clone()));
        let mut terms = Vec::new();
        let mut rng = seed;
        for _ in 0..200 {
            let eye = [
                -60.0 - 40.0 * lcg(&mut rng),
                2.0 + 7.0 * lcg(&mut rng),
                1.5 + lcg(&mut rng),
            ];
            let (x, y) = (30.0 * lcg(&mut rng), 2.0 + 7.0 * lcg(&mut rng));
            terms.clear();
            calc.luminance_terms(x, y, &observer(eye), State::Maintained, &mut terms);
            let model: f64 = terms.iter().map(|&(b, te, w)| t.r(b, te) * w).sum();
            let engine = calc.luminance(&surface, x, y, &observer(eye))[1];
            assert!(
                (model - engine).abs() <= 1e-12 * engine.abs(),
                "seed {seed} ({x}, {y}) eye {eye:?}: {model} vs {engine}"
            );
        }
    }
}

/// Closed loop: readings from a known (deformed R3) table, fitted back. The constrained cells
/// come back within 3 % of the truth and Lav of the fitted table within 1 % of the true Lav.
#[test]
fn closed_loop_recovers_the_constrained_cells_and_lav() {
    let truth = table(None);
    let s = scheme(truth.clone(), None);
    let req = FitRequest::new(1, readings(&s, 0.0, 0));
    let rep = fit(&s, &req, &AtomicBool::new(false)).unwrap();
    assert_eq!(rep.planes.len(), 1);
    let p = &rep.planes[0];
    let (mut worst, mut n) = (0.0f64, 0);
    for (c, (&r, &on)) in p.r.iter().zip(&p.constrained).enumerate() {
        let t = truth.reference_plane().r[c];
        if on && t > 0.0 {
            worst = worst.max((r - t).abs() / t);
            n += 1;
        }
    }
    let (l_true, l_fit) = with_surface(&truth, &rep.table);
    println!(
        "closed loop: {n} constrained cells, worst {:.3} %, RMS residual {:.2e}, Lav {l_fit:.5} vs {l_true:.5}, prior {} × {:.3}",
        100.0 * worst,
        p.rms_relative,
        p.prior_name,
        p.prior_scale
    );
    // measured: 8 cells (2 232 sparse readings: the regularisation still moves most cells by
    // more than 1 %, so they are not called constrained), worst 1.0 %, Lav within 0.003 %
    assert!(n >= 5, "only {n} cells constrained");
    assert!(
        worst < 0.03,
        "a constrained cell is off by {:.2} %",
        100.0 * worst
    );
    assert!(
        ((l_fit - l_true) / l_true).abs() < 0.01,
        "Lav {l_fit} vs {l_true}"
    );
    assert!(p.rms_relative < 0.01);
}

/// With 5 % multiplicative noise on every reading the fit degrades boundedly: Lav within 2 %
/// and the median constrained cell within 8 % (measured: 5.4 % and Lav 0.7 % low).
#[test]
fn noisy_readings_degrade_boundedly() {
    let truth = table(None);
    let s = scheme(truth.clone(), None);
    let req = FitRequest::new(1, readings(&s, 0.05, 7));
    let rep = fit(&s, &req, &AtomicBool::new(false)).unwrap();
    let p = &rep.planes[0];
    let mut errs: Vec<f64> =
        p.r.iter()
            .zip(&p.constrained)
            .enumerate()
            .filter(|(c, (_, on))| **on && truth.reference_plane().r[*c] > 0.0)
            .map(|(c, (r, _))| {
                ((r - truth.reference_plane().r[c]) / truth.reference_plane().r[c]).abs()
            })
            .collect();
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    let (l_true, l_fit) = with_surface(&truth, &rep.table);
    println!(
        "5 % noise: median cell error {:.2} %, RMS residual {:.3}, Lav {l_fit:.5} vs {l_true:.5}",
        100.0 * median,
        p.rms_relative
    );
    assert!(median < 0.08, "median cell error {median}");
    assert!(
        ((l_fit - l_true) / l_true).abs() < 0.02,
        "Lav {l_fit} vs {l_true}"
    );
    assert!(
        (p.rms_relative - 0.05).abs() < 0.02,
        "residual {} vs the 5 % noise",
        p.rms_relative
    );
}

/// One luminaire alone: each reading is one term, r at one (β, tan ε) spread over four cells;
/// the fit reproduces every reading and the constrained cells.
#[test]
fn one_luminaire_alone_gives_r_directly() {
    let truth = table(None);
    let s = scheme(truth.clone(), Some((0, 0)));
    let mut req = FitRequest::new(1, readings(&s, 0.0, 0));
    req.smoothness = 0.0;
    req.prior_weight = 1e-9;
    let rep = fit(&s, &req, &AtomicBool::new(false)).unwrap();
    let p = &rep.planes[0];
    assert!(p.rms_relative < 1e-6, "residual {}", p.rms_relative);
    let worst =
        p.r.iter()
            .zip(&p.constrained)
            .enumerate()
            .filter(|(c, (_, on))| **on && truth.reference_plane().r[*c] > 0.0)
            .map(|(c, (r, _))| {
                ((r - truth.reference_plane().r[c]) / truth.reference_plane().r[c]).abs()
            })
            .fold(0.0, f64::max);
    assert!(worst < 0.02, "worst constrained cell {worst}");
}

/// Cells no reading reaches are flagged and take the prior's shape: fitted with the C2 table
/// as prior instead of the nearest standard, they move towards C2's shape while the
/// constrained cells stay where the data put them (within 5 %: the prior's weak pull).
#[test]
fn unreached_cells_come_from_the_prior_and_are_flagged() {
    let truth = table(None);
    let s = scheme(truth.clone(), None);
    let rs = readings(&s, 0.0, 0);
    let a = fit(&s, &FitRequest::new(1, rs.clone()), &AtomicBool::new(false)).unwrap();
    let mut req = FitRequest::new(1, rs);
    req.prior = Prior::Table(Box::new(
        (*roadlux::surface::builtin("C2").unwrap()).clone(),
    ));
    let b = fit(&s, &req, &AtomicBool::new(false)).unwrap();
    let (pa, pb) = (&a.planes[0], &b.planes[0]);
    assert_eq!(pb.prior_name, "C2");
    let unseen: Vec<usize> = (0..pa.r.len())
        .filter(|&c| pa.data_weight[c] == 0.0)
        .collect();
    assert!(unseen.len() > 20, "{} unseen cells", unseen.len());
    let c2 = roadlux::surface::builtin("C2").unwrap();
    for &c in &unseen {
        assert!(!pa.constrained[c] && !pb.constrained[c]);
        // b's unseen cells are C2's values at b's scale, up to the smoothing (10 %)
        let want = pb.prior_scale * c2.reference_plane().r[c];
        if want > 1e-4 {
            assert!(
                (pb.r[c] - want).abs() <= 0.1 * want,
                "cell {c}: {} vs {want}",
                pb.r[c]
            );
        }
    }
    for c in 0..pa.r.len() {
        if pa.constrained[c] && pa.r[c] > 1e-3 {
            let moved = (pa.r[c] - pb.r[c]).abs() / pa.r[c];
            assert!(moved <= 0.05, "constrained cell {c} moved by {moved}");
        }
    }
}

/// Readings that see no lit road, too few readings, and bad numbers: an error that says so,
/// never a made-up table.
#[test]
fn uninformative_inputs_give_no_table() {
    let truth = table(None);
    let s = scheme(truth.clone(), Some((0, 0)));
    let far: Vec<Reading> = (0..100)
        .map(|i| Reading {
            eye: [440.0, 4.0, 1.5],
            point: [500.0 + i as f64, 5.0],
            luminance: 0.3,
        })
        .collect();
    match fit(&s, &FitRequest::new(1, far), &AtomicBool::new(false)) {
        Err(FitError::TooFewReadings { have: 0, need, .. }) => assert!(need >= 20),
        other => panic!("{other:?}"),
    }
    let few = readings(&s, 0.0, 0).into_iter().take(5).collect();
    assert!(matches!(
        fit(&s, &FitRequest::new(1, few), &AtomicBool::new(false)),
        Err(FitError::TooFewReadings { have: 5, .. })
    ));
    let mut bad = readings(&s, 0.0, 0);
    bad[3].luminance = f64::NAN;
    assert!(matches!(
        fit(&s, &FitRequest::new(1, bad), &AtomicBool::new(false)),
        Err(FitError::Input { path, .. }) if path == "readings[3].luminance"
    ));
    let mut off = readings(&s, 0.0, 0);
    off[0].point[1] = 1.0; // on the footway
    assert!(matches!(
        fit(&s, &FitRequest::new(1, off), &AtomicBool::new(false)),
        Err(FitError::Input { path, .. }) if path == "readings[0].point"
    ));
    assert!(matches!(
        fit(&s, &FitRequest::new(0, vec![]), &AtomicBool::new(false)),
        Err(FitError::Input { path, .. }) if path == "carriageway"
    ));
    assert!(matches!(
        fit(
            &s,
            &FitRequest::new(1, readings(&s, 0.0, 0)),
            &AtomicBool::new(true)
        ),
        Err(FitError::Cancelled)
    ));
}

// ---------------------------------------------------------------- pictures → readings

#[path = "fit_support/mod.rs"]
mod fit_support;

fn fixture_picture() -> Vec<u8> {
    std::fs::read(fit_support::repo("tests/fixtures/fit/eye2.5-lane1.hdr")).unwrap()
}

/// The committed rpict picture (tests/fixtures/fit/README.md) read back with its own VIEW=:
/// every carriageway pixel is a reading whose luminance is the engine's at the pixel's real α
/// (r linear between the table's α planes) within 1 % (RGBE rounding, the light spheres'
/// size, plasdata interpolation), and the pixels off the carriageway give none.
#[test]
fn the_rpict_fixture_gives_the_engines_luminance_per_road_pixel() {
    use roadlux::fit::image::{parse_view, read_hdr, readings_from_image};
    let pic = read_hdr(&fixture_picture()).unwrap();
    assert_eq!(
        (pic.width, pic.height),
        (fit_support::WIDTH, fit_support::HEIGHT)
    );
    let view = parse_view(pic.view.as_deref().unwrap()).unwrap();
    let s = fit_support::scheme(fit_support::brdf1345());
    let (rs, _, counts) = readings_from_image(&s, 1, &pic, &view, None).unwrap();
    assert_eq!(counts.used, rs.len());
    assert!(rs.len() > 5_000, "{counts:?}");
    assert!(counts.on_road_plane > counts.on_carriageway, "{counts:?}");
    let calc = Calculator::new(&s);
    let surface = s.strips[1].surface.as_ref().unwrap().1.clone();
    let mut worst: f64 = 0.0;
    for r in &rs {
        assert!(r.alpha_deg() >= 3.0, "α {}", r.alpha_deg());
        let l = calc.luminance_at_alpha(
            &surface,
            r.point[0],
            r.point[1],
            &observer(r.eye),
            r.alpha_deg(),
        )[1];
        worst = worst.max((r.luminance - l).abs() / l);
    }
    println!(
        "fixture: {} road pixels, worst |rpict − engine| {:.3} %",
        rs.len(),
        100.0 * worst
    );
    assert!(worst < 0.01, "worst pixel {worst}");
}

/// Broken pictures are refused naming the part: a truncated file names its scanline, a
/// picture whose view sees no road says how many road pixels are needed.
#[test]
fn broken_pictures_and_blind_views_are_named() {
    use roadlux::fit::image::{MIN_ROAD_PIXELS, parse_view, read_hdr, readings_from_image};
    let mut data = fixture_picture();
    data.truncate(data.len() * 2 / 3);
    let e = read_hdr(&data).unwrap_err();
    assert!(e.part.starts_with("scanline "), "{e}");
    assert!(e.message.contains("truncated"), "{e}");
    let pic = read_hdr(&fixture_picture()).unwrap();
    let s = fit_support::scheme(fit_support::brdf1345());
    let sky = parse_view("-vtv -vp -30 3.75 2.5 -vd 1 0 0.3 -vu 0 0 1 -vh 30 -vv 10").unwrap();
    let e = readings_from_image(&s, 1, &pic, &sky, None).unwrap_err();
    assert!(
        e.message.contains("does not see the road")
            && e.message.contains(&format!("at least {MIN_ROAD_PIXELS}")),
        "{e}"
    );
}

// ---------------------------------------------------------------- informative observers

/// Informative observers by eye height and distance on the two-plane brdf1345 surface: each
/// sees the road at its own α. With both planes equal (an α-independent table) the truck
/// driver and the survey camera, at the EN distance, see exactly the EN observer's Lav (β and
/// the luminaires do not depend on eye height); with the real planes they differ (measured:
/// truck driver +1.1 %, cyclist −5.8 % against the EN Lav at α = 1°).
#[test]
fn informative_observers_see_the_road_at_their_own_alpha() {
    use roadlux::calc::informative::informative_observers;
    let real = fit_support::brdf1345();
    let s = fit_support::scheme(real.clone());
    let ev = evaluate(&s, &Control::none()).unwrap();
    let en = ev.carriageways[0].worst.lav;
    let inf = informative_observers(&s, &ev);
    assert_eq!(inf.len(), 1);
    let by = |n: &str| {
        inf[0]
            .1
            .iter()
            .find(|o| o.profile.name == n)
            .unwrap()
            .clone()
    };
    let (truck, cyclist) = (by("truck driver"), by("cyclist"));
    println!(
        "EN Lav {en:.4}; truck {:.4} (α {:.2}–{:.2}°, {:+.2} %); cyclist {:.4} (α {:.2}–{:.2}°, {:+.2} %)",
        truck.lav,
        truck.alpha_min_deg,
        truck.alpha_max_deg,
        100.0 * (truck.lav / en - 1.0),
        cyclist.lav,
        cyclist.alpha_min_deg,
        cyclist.alpha_max_deg,
        100.0 * (cyclist.lav / en - 1.0)
    );
    assert!(truck.alpha_min_deg > 1.0 && cyclist.alpha_max_deg > 3.0);
    assert!(
        (truck.lav / en - 1.0).abs() > 1e-4,
        "the planes differ: so must Lav"
    );
    // the EN figures are untouched: the same as a second evaluation
    assert_eq!(
        evaluate(&s, &Control::none()).unwrap().carriageways[0].worst,
        ev.carriageways[0].worst
    );

    let p1 = real.planes()[0].clone();
    let flat = RTable::new(
        "flat",
        real.tan_eps().to_vec(),
        real.beta().to_vec(),
        vec![
            p1.clone(),
            AlphaPlane {
                alpha_deg: 3.0,
                r: p1.r.clone(),
            },
        ],
    )
    .unwrap();
    let s = fit_support::scheme(flat);
    let ev = evaluate(&s, &Control::none()).unwrap();
    let en = ev.carriageways[0].worst;
    let inf = informative_observers(&s, &ev);
    for o in &inf[0].1 {
        if o.profile.distance_m == 60.0 {
            assert!(
                (o.lav - en.lav).abs() <= 1e-12 * en.lav,
                "{}: {} vs {}",
                o.profile.name,
                o.lav,
                en.lav
            );
            assert!((o.uo - en.uo).abs() <= 1e-12, "{}", o.profile.name);
        }
    }
}
