//! Radiance cross-checks. The tests that run rtrace are `#[ignore]`d (they need Radiance);
//! `.ci/radiance.sh` installs it from pyradiance and runs them with `--include-ignored`.
//! Radiance is found through `RADIANCE_BIN` (directory holding rtrace) or `PATH`; `RAYPATH`
//! defaults to `<bin>/../lib`. When a Radiance test is run and Radiance is missing, it fails.

use roadlux::photometry::IntensityTable;
use roadlux::radiance::{
    AlphaMode, IlluminanceRun, LuminanceRun, LuminanceWindow, PlacedLuminaire, SceneLuminaire,
    SceneSpec, SceneStrip, StripMaterial, write_scene,
};
use roadlux::surface::{AlphaPlane, RTable};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

// ---------------------------------------------------------------- Radiance runner

fn radiance_bin() -> PathBuf {
    if let Ok(b) = std::env::var("RADIANCE_BIN") {
        let p = PathBuf::from(b);
        assert!(
            p.join("rtrace").exists(),
            "RADIANCE_BIN={} has no rtrace",
            p.display()
        );
        return p;
    }
    let path = std::env::var("PATH").unwrap_or_default();
    for d in std::env::split_paths(&path) {
        if d.join("rtrace").exists() {
            return d;
        }
    }
    panic!("Radiance not found: set RADIANCE_BIN or put rtrace on PATH (.ci/radiance.sh does)");
}

fn raypath(bin: &Path) -> String {
    if let Ok(r) = std::env::var("RAYPATH") {
        return r;
    }
    let lib = bin.join("../lib");
    assert!(
        lib.join("rayinit.cal").exists(),
        "RAYPATH unset and {} has no rayinit.cal",
        lib.display()
    );
    lib.to_string_lossy().into_owned()
}

/// Remove a scratch directory after a successful run (kept with RADIANCE_KEEP=1, and always
/// when the run failed, for inspection).
fn cleanup(dir: &Path) {
    if std::env::var_os("RADIANCE_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roadlux-radiance-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write the files into a fresh directory, run `run.sh`, return results per run name.
fn run_export(
    name: &str,
    files: &[(String, Vec<u8>)],
) -> std::collections::BTreeMap<String, Vec<[f64; 3]>> {
    let bin = radiance_bin();
    let dir = scratch(name);
    for (p, b) in files {
        let f = dir.join(p);
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
        std::fs::write(&f, b).unwrap();
    }
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new("sh")
        .arg(dir.join("run.sh"))
        .env("PATH", path)
        .env("RAYPATH", raypath(&bin))
        .output()
        .expect("sh run.sh");
    assert!(
        out.status.success(),
        "run.sh failed in {}:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let mut res = std::collections::BTreeMap::new();
    let manifest = std::fs::read_to_string(dir.join("manifest.txt")).unwrap();
    for line in manifest.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        let txt =
            std::fs::read_to_string(dir.join("results").join(format!("{}.txt", f[1]))).unwrap();
        let rows: Vec<[f64; 3]> = txt
            .lines()
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        assert_eq!(
            rows.len(),
            f[3].parse::<usize>().unwrap(),
            "{}: row count",
            f[1]
        );
        res.insert(f[1].to_string(), rows);
    }
    cleanup(&dir);
    res
}

// ---------------------------------------------------------------- fixtures

fn fixture(p: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/radiance")
            .join(p),
    )
    .unwrap()
}

/// A CSV r-table (r × 10⁴, rows tan ε, columns β) as an RTable.
fn csv_table(name: &str) -> RTable {
    let txt = fixture(&format!("{name}.csv"));
    let mut lines = txt.lines();
    let beta: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    let (mut tan, mut r) = (Vec::new(), Vec::new());
    for l in lines.filter(|l| !l.trim().is_empty()) {
        let mut it = l.split(',');
        tan.push(it.next().unwrap().parse::<f64>().unwrap());
        r.extend(it.map(|v| v.parse::<f64>().unwrap() * 1e-4));
    }
    let mut t = RTable::new(name, tan, beta, vec![AlphaPlane { alpha_deg: 1.0, r }]).unwrap();
    t.q0_nominal = Some(0.07);
    t
}

/// r × 10⁴ at a node of the CSV (row tan ε, column β), read directly from the fixture.
fn csv_cell(name: &str, tan: f64, beta: f64) -> f64 {
    let txt = fixture(&format!("{name}.csv"));
    let mut lines = txt.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = head
        .iter()
        .position(|h| h.parse::<f64>().ok() == Some(beta))
        .unwrap();
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        if v[0].parse::<f64>().unwrap() == tan {
            return v[col].parse().unwrap();
        }
    }
    panic!("no cell {tan} {beta}");
}

fn isotropic(cd: f64) -> IntensityTable {
    IntensityTable::new(vec![0.0], vec![0.0, 180.0], vec![cd, cd]).unwrap()
}

fn one_luminaire_scene(
    title: &str,
    table: IntensityTable,
    placed: PlacedLuminaire,
    material: StripMaterial,
    luminance: Vec<LuminanceRun>,
    illuminance: Vec<IlluminanceRun>,
) -> SceneSpec {
    let h = placed.position[2];
    SceneSpec {
        title: title.into(),
        x_range: (-300.0, 300.0),
        strips: vec![SceneStrip {
            id: "road".into(),
            y0: -100.0,
            y1: 100.0,
            material,
        }],
        photometries: vec![("lum".into(), table)],
        luminaires: vec![SceneLuminaire {
            photometry: 0,
            placed,
            height_m: h,
            ti_multiplier: 1.0,
        }],
        luminance,
        illuminance,
        veiling: vec![],
        source_radius_m: 0.01,
        notes: vec![],
        extra_files: vec![],
    }
}

fn at_origin(h: f64) -> PlacedLuminaire {
    PlacedLuminaire {
        position: [0.0, 0.0, h],
        rotation_deg: 0.0,
        street_side_c_deg: 90.0,
        tilt_deg: 0.0,
        roll_deg: 0.0,
        multiplier: 1.0,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        (a - b).abs() / b.abs()
    }
}

// ---------------------------------------------------------------- file-level tests (no Radiance)

#[test]
fn rtable_data_file_has_tan_axis_first_and_values_in_table_order() {
    let t = csv_table("R3");
    let s = roadlux::radiance::rtable::rtable_data_file(&t);
    let body: Vec<&str> = s.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(body[0], "2");
    // first axis: the 29 tan ε values (fix 2 and 3 of the talk), second: the 20 β values
    let a1: Vec<f64> = body[1]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let a2: Vec<f64> = body[2]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(&a1[..3], &[0.0, 0.0, 29.0]);
    assert_eq!(a1[3 + 28], 12.0);
    assert_eq!(a1[3 + 9], 2.5);
    assert_eq!(&a2[..3], &[0.0, 0.0, 20.0]);
    assert_eq!(a2[3 + 19], 180.0);
    // row tan ε = 0.25 is the second value row and equals the CSV row
    let row: Vec<f64> = body[4]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row.len(), 20);
    assert_eq!(row[0], csv_cell("R3", 0.25, 0.0));
    assert_eq!(row[19], csv_cell("R3", 0.25, 180.0));
    assert_eq!(body.len(), 3 + 29);
}

/// Axes exactly, values r to 1e-12 relative (the file holds r × 10⁴ in shortest round-trip form).
fn assert_same_table(label: &str, a: &RTable, b: &RTable) {
    assert_eq!(a.tan_eps(), b.tan_eps(), "{label}: tan ε axis");
    assert_eq!(a.beta(), b.beta(), "{label}: β axis");
    assert_eq!(a.planes().len(), b.planes().len(), "{label}: α planes");
    for (pa, pb) in a.planes().iter().zip(b.planes()) {
        assert_eq!(pa.alpha_deg, pb.alpha_deg, "{label}: α");
        assert_eq!(pa.r.len(), pb.r.len(), "{label}: cells");
        for (k, (x, y)) in pa.r.iter().zip(&pb.r).enumerate() {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                "{label}: α {} cell {k}: {x} vs {y}",
                pa.alpha_deg
            );
        }
    }
}

#[test]
fn exported_data_files_read_back_into_the_same_table() {
    use roadlux::surface::{EpsAxis, RadianceOptions, read_radiance_with};
    let tan_axis = RadianceOptions {
        eps_axis: EpsAxis::TanEps,
        ..RadianceOptions::default()
    };
    let names = roadlux::surface::builtin_names();
    assert!(names.len() >= 4, "{names:?}");
    for name in names {
        let t = roadlux::surface::builtin(name).unwrap();
        let text = roadlux::radiance::rtable::rtable_data_file(&t);
        let back = read_radiance_with(&text, &tan_axis).unwrap();
        assert_same_table(name, &t, &back);
        // the value the engine looks up between nodes is the same too
        for (b, te) in [(7.5, 0.375), (100.0, 3.2), (165.0, 11.75)] {
            assert_eq!(t.r(b, te), back.r(b, te), "{name} r({b}, {te})");
        }
        // read as degrees (the RoadRad layout) the same file is a different table: the axis
        // option is what makes the read-back right
        let wrong = read_radiance_with(&text, &RadianceOptions::default()).unwrap();
        assert_ne!(wrong.tan_eps(), t.tan_eps(), "{name}");
    }
    // a 3-D table with irregular axes and values that are not round in r × 10⁴
    let tan = vec![0.0, 0.3, 1.7, 4.25];
    let beta = vec![0.0, 12.5, 90.0, 180.0];
    let cells = |k: f64| -> Vec<f64> { (0..16).map(|i| k / (3.0 + i as f64)).collect() };
    let planes = vec![
        AlphaPlane {
            alpha_deg: 0.5,
            r: cells(0.07),
        },
        AlphaPlane {
            alpha_deg: 1.0,
            r: cells(0.05),
        },
        AlphaPlane {
            alpha_deg: 2.5,
            r: cells(0.031),
        },
    ];
    let t = RTable::new("three", tan, beta, planes).unwrap();
    let back =
        read_radiance_with(&roadlux::radiance::rtable::rtable_data_file(&t), &tan_axis).unwrap();
    assert_same_table("three planes", &t, &back);
    let (a, b) = (back.r_alpha(40.0, 1.0, 1.7), t.r_alpha(40.0, 1.0, 1.7));
    assert!(a > 0.0 && (a - b).abs() <= 1e-12 * b, "{a} vs {b}");
}

#[test]
fn multi_plane_table_is_3d_without_padding() {
    let tan = vec![0.0, 1.0];
    let beta = vec![0.0, 180.0];
    let planes = vec![
        AlphaPlane {
            alpha_deg: 1.0,
            r: vec![0.01, 0.02, 0.03, 0.04],
        },
        AlphaPlane {
            alpha_deg: 3.0,
            r: vec![0.05, 0.06, 0.07, 0.08],
        },
    ];
    let t = RTable::new("two", tan, beta, planes).unwrap();
    let s = roadlux::radiance::rtable::rtable_data_file(&t);
    let body: Vec<&str> = s.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(body[0], "3");
    assert_eq!(body[1], "0 0 2 1 3");
    assert_eq!(body[4], "100 200");
    assert_eq!(body[2], "0 0 2 0 1");
    assert_eq!(body[7], "700 800");
    assert_eq!(body.len(), 8);
}

#[test]
fn luminaire_data_file_is_c_major() {
    let t = IntensityTable::new(
        vec![0.0, 90.0, 180.0, 270.0],
        vec![0.0, 45.0, 90.0],
        (0..12).map(|i| i as f64).collect(),
    )
    .unwrap();
    let s = roadlux::radiance::luminaire::intensity_data_file(&t);
    let body: Vec<&str> = s.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(body[0], "2");
    assert_eq!(body[1], "0 0 5");
    assert_eq!(body[2], "0 90 180 270 360");
    assert_eq!(body[3], "0 0 3");
    assert_eq!(body[4], "0 45 90");
    assert_eq!(body[5], "0 1 2");
    assert_eq!(body[8], "9 10 11");
    // closing plane C = 360 repeats C = 0
    assert_eq!(body[9], "0 1 2");
}

// ---------------------------------------------------------------- rtrace against closed forms

fn lum_run(name: &str, eye: [f64; 2], points: Vec<[f64; 2]>) -> LuminanceRun {
    LuminanceRun {
        name: name.into(),
        eye: [eye[0], eye[1], 1.5],
        direction: 1.0,
        points,
        window: None,
        real_alpha: false,
    }
}

/// A point at horizontal distance `tan·H` from the foot of a luminaire at the origin, seen by an
/// observer 60 m back along +x, with the plan angle β between observer → point and
/// point → foot (STANDARDS.md §1.3).
fn point_at(beta_deg: f64, tan: f64, h: f64) -> ([f64; 2], [f64; 2]) {
    let b = beta_deg.to_radians();
    let d = tan * h;
    let p = [-d * b.cos(), -d * b.sin()];
    (p, [p[0] - 60.0, p[1]])
}

fn bilinear_cells(name: &str, t0: f64, t1: f64, ft: f64, b0: f64, b1: f64, fb: f64) -> f64 {
    let c = |t, b| csv_cell(name, t, b);
    let a = c(t0, b0) + (c(t0, b1) - c(t0, b0)) * fb;
    let e = c(t1, b0) + (c(t1, b1) - c(t1, b0)) * fb;
    (a + (e - a) * ft) * 1e-4
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
#[allow(clippy::approx_constant)] // 0.3180 is TESTCASES A2's C2 value, not 1/π
fn rtrace_road_luminance_matches_table_r_on_and_between_nodes() {
    for (name, expected) in [
        // TESTCASES.md A2: I = 1000 cd, H = 10 m, L = I·r/H²
        ("R3", [0.2940, 0.3620, 0.1000, 0.1000, 0.3260]),
        ("C2", [0.3290, 0.3720, 0.1280, 0.1300, 0.3180]),
    ] {
        let mut runs = vec![
            lum_run(
                "a2_axis",
                [-60.0, 0.0],
                vec![[0.0, 0.0], [-10.0, 0.0], [10.0, 0.0], [-20.0, 0.0]],
            ),
            lum_run("a2_lateral", [-60.0, 10.0], vec![[0.0, 10.0]]),
        ];
        // off-node points: r from the four surrounding cells (bilinear in β and tan ε, §3.2)
        let off = [
            (
                7.5,
                0.375,
                bilinear_cells(name, 0.25, 0.5, 0.5, 5.0, 10.0, 0.5),
            ),
            (
                100.0,
                3.2,
                bilinear_cells(name, 3.0, 3.5, 0.4, 90.0, 105.0, 2.0 / 3.0),
            ),
            (
                0.0,
                11.75,
                bilinear_cells(name, 11.5, 12.0, 0.5, 0.0, 2.0, 0.0),
            ),
            (0.0, 12.5, 0.0), // beyond the table: r = 0 (§3.3; fix 4 of the talk)
        ];
        let mut off_expected = Vec::new();
        for (k, (b, t, r)) in off.iter().enumerate() {
            let (p, eye) = point_at(*b, *t, 10.0);
            runs.push(lum_run(&format!("off{k}"), eye, vec![p]));
            off_expected.push(10.0 * r);
        }
        // β = 210° folds to 150° (r(β) = r(360° − β))
        let (p, eye) = point_at(210.0, 1.0, 10.0);
        runs.push(lum_run("fold", eye, vec![p]));
        let fold_expected = 10.0 * csv_cell(name, 1.0, 150.0) * 1e-4;

        let table = Arc::new(csv_table(name));
        // the .cal against the engine's own look-up (Surface::r) at chosen (β, tan ε) off the
        // nodes, including both ends of the β axis and the last tan ε interval
        let chosen = [
            (33.3, 1.37),
            (147.0, 6.6),
            (175.0, 0.1),
            (62.0, 10.2),
            (1.0, 0.6),
            (180.0, 2.25),
        ];
        for (k, (b, t)) in chosen.iter().enumerate() {
            let (p, eye) = point_at(*b, *t, 10.0);
            runs.push(lum_run(&format!("chosen{k}"), eye, vec![p]));
        }
        let scene = one_luminaire_scene(
            name,
            isotropic(1000.0),
            at_origin(10.0),
            StripMaterial::Table {
                table: table.clone(),
                alpha: AlphaMode::Reference,
                undefined: roadlux::surface::UndefinedCells::Zero,
            },
            runs,
            vec![],
        );
        let res = run_export(&format!("rtable-{name}"), &write_scene(&scene));
        let mut got: Vec<f64> = res["a2_axis"].iter().map(|r| r[2]).collect();
        got.insert(3, res["a2_lateral"][0][2]);
        for (g, e) in got.iter().zip(expected) {
            println!("{name} A2: radiance {g:.6} expected {e:.6}");
            assert!(rel(*g, e) < 1e-4, "{name}: {g} vs {e}");
        }
        for (k, e) in off_expected.iter().enumerate() {
            let g = res[&format!("off{k}")][0][2];
            println!("{name} off-node {k}: radiance {g:.6} expected {e:.6}");
            assert!(
                if *e == 0.0 {
                    g == 0.0
                } else {
                    rel(g, *e) < 1e-4
                },
                "{name} off{k}: {g} vs {e}"
            );
        }
        let g = res["fold"][0][2];
        assert!(
            rel(g, fold_expected) < 1e-4,
            "{name} fold: {g} vs {fold_expected}"
        );
        let mut defined = 0;
        for (k, (b, t)) in chosen.iter().enumerate() {
            let g = res[&format!("chosen{k}")][0][2];
            // L = I·r/H² = 1000·r/100
            let e = 10.0 * table.r(*b, *t);
            println!(
                "{name} (β {b}°, tan ε {t}): radiance r {:.7} engine r {:.7} diff {:+.5}%",
                g / 10.0,
                e / 10.0,
                100.0 * rel(g, e)
            );
            if e == 0.0 {
                // a "not defined" cell of the table (§3.3): 0 in both
                assert_eq!(g, 0.0, "{name} chosen{k}: not defined, Radiance gives {g}");
            } else {
                assert!(rel(g, e) < 1e-4, "{name} chosen{k}: {g} vs {e}");
                defined += 1;
            }
        }
        assert!(
            defined >= 4,
            "{name}: only {defined} chosen points with r > 0"
        );
    }
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn rtrace_illuminance_and_lambertian_identity() {
    // TESTCASES.md A1 (E = I cos³ε / H²) and A3 (Lambertian: L = Q·E, Q = ρ/π)
    let pts = vec![[0.0, 0.0], [-10.0, 0.0], [0.0, 10.0], [-20.0, 0.0]];
    let e_expected = [10.0, 3.5355339, 3.5355339, 0.8944272];
    let scene = one_luminaire_scene(
        "A1",
        isotropic(1000.0),
        at_origin(10.0),
        StripMaterial::Lambertian { reflectance: 0.2 },
        vec![lum_run(
            "lamb",
            [-60.0, 0.0],
            vec![[-10.0, 0.0], [-20.0, 0.0]],
        )],
        vec![IlluminanceRun {
            name: "e".into(),
            points: pts,
            reach_h: None,
            height_m: 0.0,
            normal: [0.0, 0.0, 1.0],
        }],
    );
    let res = run_export("a1", &write_scene(&scene));
    for (g, e) in res["e"].iter().zip(e_expected) {
        println!("E: radiance {:.6} expected {e:.6}", g[2]);
        assert!(rel(g[2], e) < 1e-4, "{} vs {e}", g[2]);
    }
    let q = 0.2 / std::f64::consts::PI;
    for (g, e) in res["lamb"].iter().zip([3.5355339 * q, 0.8944272 * q]) {
        assert!(rel(g[2], e) < 1e-4, "{} vs {e}", g[2]);
    }
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn rtrace_rotated_tilted_asymmetric_luminaire() {
    // An asymmetric analytic table; expected E from the frame recipe of STANDARDS.md §1.2
    // written out here, the table's bilinear look-up and E = I·H/d³ (§2).
    let table = IntensityTable::from_fn(5.0, 2.5, |c, g| {
        1000.0 * (1.0 + 0.6 * c.to_radians().cos() * g.to_radians().sin()) + 4.0 * g + 0.5 * c
    });
    let (psi, delta, h) = (30.0_f64, 10.0_f64, 10.0);
    let placed = PlacedLuminaire {
        position: [2.0, 1.0, h],
        rotation_deg: psi,
        street_side_c_deg: 90.0,
        tilt_deg: delta,
        roll_deg: 0.0,
        multiplier: 0.8,
    };
    let pts = vec![
        [5.0, 3.0],
        [-7.0, 12.0],
        [20.0, -4.0],
        [2.0, 1.0],
        [-3.0, -9.0],
        [2.5, 30.0],
    ];
    let (sp, cp) = psi.to_radians().sin_cos();
    let (sd, cd) = delta.to_radians().sin_cos();
    let e0 = [cp, sp, 0.0];
    let e90 = [-sp * cd, cp * cd, sd];
    let n = [-sp * sd, cp * sd, -cd];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let expected: Vec<f64> = pts
        .iter()
        .map(|p| {
            let v = [p[0] - 2.0, p[1] - 1.0, -h];
            let d = dot(v, v).sqrt();
            let gamma = (dot(v, n) / d).clamp(-1.0, 1.0).acos().to_degrees();
            let c = dot(v, e90).atan2(dot(v, e0)).to_degrees().rem_euclid(360.0);
            0.8 * table.intensity(c, gamma) * h / (d * d * d)
        })
        .collect();
    let scene = one_luminaire_scene(
        "rot",
        table,
        placed,
        StripMaterial::Lambertian { reflectance: 0.2 },
        vec![],
        vec![IlluminanceRun {
            name: "e".into(),
            points: pts,
            reach_h: None,
            height_m: 0.0,
            normal: [0.0, 0.0, 1.0],
        }],
    );
    let res = run_export("rot", &write_scene(&scene));
    for (g, e) in res["e"].iter().zip(&expected) {
        println!("rotated: radiance {:.6} expected {e:.6}", g[2]);
        assert!(rel(g[2], *e) < 1e-4, "{} vs {e}", g[2]);
    }
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn rtrace_windows_select_luminaires_like_the_engine() {
    // Luminaire A at x = 0, B at x = 121 (beyond 12H = 120 m of the point at x = 0 for an observer
    // looking +x, and beyond the 5H = 50 m illuminance reach): with the windows only A counts.
    let h = 10.0;
    let lum = |x: f64| SceneLuminaire {
        photometry: 0,
        placed: PlacedLuminaire {
            position: [x, 0.0, h],
            rotation_deg: 0.0,
            street_side_c_deg: 90.0,
            tilt_deg: 0.0,
            roll_deg: 0.0,
            multiplier: 1.0,
        },
        height_m: h,
        ti_multiplier: 1.0,
    };
    let win = LuminanceWindow {
        towards_h: 5.0,
        beyond_h: 12.0,
        lateral_h: None,
    };
    let mut scene = one_luminaire_scene(
        "win",
        isotropic(1000.0),
        at_origin(h),
        StripMaterial::Lambertian { reflectance: 0.2 },
        vec![
            LuminanceRun {
                window: Some(win),
                ..lum_run("lw", [-60.0, 0.0], vec![[0.0, 0.0], [2.0, 0.0]])
            },
            lum_run("la", [-60.0, 0.0], vec![[0.0, 0.0], [2.0, 0.0]]),
        ],
        vec![
            IlluminanceRun {
                name: "ew".into(),
                points: vec![[0.0, 0.0], [-71.0, 0.0]],
                reach_h: Some(5.0),
                height_m: 0.0,
                normal: [0.0, 0.0, 1.0],
            },
            IlluminanceRun {
                name: "ea".into(),
                points: vec![[0.0, 0.0]],
                reach_h: None,
                height_m: 0.0,
                normal: [0.0, 0.0, 1.0],
            },
        ],
    );
    scene.luminaires = vec![lum(0.0), lum(121.0), lum(-50.0)];
    let res = run_export("win", &write_scene(&scene));
    let q = 0.2 / std::f64::consts::PI;
    let e = |dx: f64| 1000.0 * h / (dx * dx + h * h).powf(1.5);
    // window: point 0 sees A (0) and the luminaire 50 m = 5H towards the observer, not B (121 m);
    // point 2: B at 119 m ≤ 12H is in, the one at −52 m (> 5H towards the observer) is out.
    let lw = [q * (e(0.0) + e(50.0)), q * (e(2.0) + e(119.0))];
    let la = [
        q * (e(0.0) + e(50.0) + e(121.0)),
        q * (e(2.0) + e(52.0) + e(119.0)),
    ];
    for (k, ex) in lw.iter().enumerate() {
        assert!(
            rel(res["lw"][k][2], *ex) < 1e-4,
            "lw{k}: {} vs {ex}",
            res["lw"][k][2]
        );
        assert!(
            rel(res["la"][k][2], la[k]) < 1e-4,
            "la{k}: {} vs {}",
            res["la"][k][2],
            la[k]
        );
    }
    // illuminance reach 5H radial: point 0 sees A and the one at −50 (= 5H, included); point −71
    // sees nothing within 50 m except the one at −50 (21 m).
    let ew = [e(0.0) + e(50.0), e(21.0)];
    for (k, ex) in ew.iter().enumerate() {
        assert!(
            rel(res["ew"][k][2], *ex) < 1e-4,
            "ew{k}: {} vs {ex}",
            res["ew"][k][2]
        );
    }
    assert!(rel(res["ea"][0][2], e(0.0) + e(50.0) + e(121.0)) < 1e-4);
}

// ---------------------------------------------------------------- engine vs Radiance on schemes

use roadlux::calc::{Control, Evaluation, Grid, LuminanceMetrics, evaluate};
use roadlux::photometry::{ParseOptions, Photometry};
use roadlux::radiance::{ExportOptions, export, luminance_run_name};
use roadlux::scheme::{
    Arrangement, ArrangementKind, RowSpec, Scheme, SchemeSpec, StripKind, StripSpec,
    TwoWayObservers,
};
use roadlux::surface::Surface;

fn photometry(file: &str) -> Arc<Photometry> {
    // the Radiance fixtures, then the photometry fixtures
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/radiance")
            .join(file),
    )
    .or_else(|_| {
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/fixtures/photometry")
                .join(file),
        )
    })
    .unwrap();
    let parsed = roadlux::photometry::parse(&text, &ParseOptions::default())
        .unwrap_or_else(|e| panic!("{file}: {:?}", e.report.errors));
    Arc::new(parsed.photometry)
}

fn table_surface(name: &str) -> Surface {
    let mut t = csv_table(name);
    t.q0_nominal = None;
    Surface::Table(Arc::new(t))
}

fn arrangement(kind: ArrangementKind, row: RowSpec, overhang: f64) -> Arrangement {
    Arrangement {
        kind,
        carriageway: "road".into(),
        second_carriageway: None,
        row,
        overhang_m: overhang,
        setback_m: 0.0,
        arm_m: 0.0,
        pole_y_m: None,
    }
}

/// Scheme 1 (issue 7): TRILUX 9701SG (IES with horizontal angles 90–270), single-sided, 1.5 m
/// overhang, H 10 m, S 35 m, MF 0.8, R3 carriageway 7 m between two 2 m footways.
fn scheme_trilux_single_sided(surface: Surface) -> Scheme {
    let mut row = RowSpec::new(
        photometry("trilux_9701sg_hit60_noversion_h90-270.ies"),
        0.0,
        35.0,
        10.0,
    );
    row.maintenance_factor = 0.8;
    let mut rules = roadlux::scheme::Rules::default();
    rules.ti.enabled = false;
    let spec = SchemeSpec {
        profile: vec![
            StripSpec::other("footway_low", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("road", 7.0, 2, "surface", surface),
            StripSpec::other("footway_high", StripKind::Footway, 2.0),
        ],
        rows: vec![],
        arrangements: vec![arrangement(ArrangementKind::SingleLeft, row, 1.5)],
        rules,
    };
    Scheme::new(spec).unwrap_or_else(|e| panic!("{e:?}"))
}

/// Scheme 2 (issue 7): LEDiL STRADA-2X2MXS (EULUMDAT Isym 0, asymmetric street optic),
/// staggered, 10° tilt, H 8 m, S 30 m, flux factor 12 (12 modules), MF 0.85; 2 × 3.5 m two-way
/// carriageway with each lane's observer on its own traffic side (observers looking +x and −x).
fn scheme_ledil_staggered_tilted() -> Scheme {
    let mut row = RowSpec::new(
        photometry("ledil_strada_2x2mxs_isym0_sim.ldt"),
        0.0,
        30.0,
        8.0,
    );
    row.tilt_deg = 10.0;
    row.flux_factor = 12.0;
    row.maintenance_factor = 0.85;
    let mut rules = roadlux::scheme::Rules::default();
    rules.ti.enabled = false;
    rules.two_way_observers = TwoWayObservers::FromTrafficSide;
    let spec = SchemeSpec {
        profile: vec![
            StripSpec::other("verge_low", StripKind::Verge, 3.0),
            StripSpec::carriageway_with("road", 7.0, 2, "C2", table_surface("C2")),
            StripSpec::other("verge_high", StripKind::Verge, 3.0),
        ],
        rows: vec![],
        arrangements: vec![arrangement(ArrangementKind::Staggered, row, 0.5)],
        rules,
    };
    Scheme::new(spec).unwrap_or_else(|e| panic!("{e:?}"))
}

fn grid_like(g: &Grid, v: &[[f64; 3]]) -> Grid {
    let ny = g.y.len();
    Grid {
        x: g.x.clone(),
        y: g.y.clone(),
        values: (0..g.x.len() * ny).map(|p| v[p][2]).collect(),
    }
}

/// Per-point and summary comparison; returns the largest per-point relative difference.
fn compare_grid(label: &str, engine: &Grid, rad: &[[f64; 3]]) -> f64 {
    let ny = engine.y.len();
    assert_eq!(rad.len(), engine.x.len() * ny, "{label}: point count");
    let mut worst: f64 = 0.0;
    for (i, row) in engine.rows().enumerate() {
        for (j, e) in row.iter().enumerate() {
            let r = &rad[i * ny + j];
            // the points come back in the engine's order, at the engine's coordinates
            assert!(
                (r[0] - engine.x[i]).abs() < 1e-3 && (r[1] - engine.y[j]).abs() < 1e-3,
                "{label}: point order ({}, {}) vs ({}, {})",
                r[0],
                r[1],
                engine.x[i],
                engine.y[j]
            );
            let d = if *e == 0.0 && r[2] == 0.0 {
                0.0
            } else {
                rel(r[2], *e)
            };
            println!(
                "{label} x={:8.3} y={:6.3} engine={e:12.6} radiance={:12.6} diff={:+.4}%",
                engine.x[i],
                engine.y[j],
                r[2],
                100.0 * d
            );
            worst = worst.max(d);
        }
    }
    println!("{label}: worst per-point difference {:.5} %", 100.0 * worst);
    worst
}

fn check_scheme(
    label: &str,
    scheme: &Scheme,
) -> (
    Evaluation,
    std::collections::BTreeMap<String, Vec<[f64; 3]>>,
) {
    let eval = evaluate(scheme, &Control::none()).unwrap();
    let files = export(scheme, &ExportOptions::default()).unwrap();
    let res = run_export(label, &files);
    let mut worst_point: f64 = 0.0;
    let mut worst_metric: f64 = 0.0;
    for cw in &eval.carriageways {
        for (o, obs) in cw.observers.iter().enumerate() {
            let name = luminance_run_name(&cw.id, o);
            let rad = &res[&name];
            worst_point = worst_point.max(compare_grid(&format!("{label} {name}"), &obs.grid, rad));
            let ul_col = obs.observer.lane.map(|j| j * 3 + 1);
            let m = LuminanceMetrics::of(&grid_like(&obs.grid, rad), ul_col);
            let e = &obs.metrics;
            for (what, a, b) in [
                ("Lav", m.lav, e.lav),
                ("Uo", m.uo, e.uo),
                ("Ul", m.ul.unwrap_or(0.0), e.ul.unwrap_or(0.0)),
            ] {
                let d = rel(a, b);
                println!(
                    "{label} {name} {what}: engine {b:.5} radiance {a:.5} diff {:+.4}%",
                    100.0 * d
                );
                worst_metric = worst_metric.max(d);
            }
        }
        for (tag, engine_mean) in [
            ("lo_out", cw.eir.low_y.e_outside),
            ("lo_in", cw.eir.low_y.e_inside),
            ("hi_in", cw.eir.high_y.e_inside),
            ("hi_out", cw.eir.high_y.e_outside),
        ] {
            let rad = &res[&format!("E_{}_eir_{tag}", cw.id)];
            let m = rad.iter().map(|r| r[2]).sum::<f64>() / rad.len() as f64;
            let d = rel(m, engine_mean);
            println!(
                "{label} EIR strip {tag}: engine {engine_mean:.5} radiance {m:.5} diff {:+.4}%",
                100.0 * d
            );
            worst_metric = worst_metric.max(d);
        }
    }
    for st in &eval.strips {
        let rad = &res[&format!("E_{}", st.id)];
        worst_point = worst_point.max(compare_grid(
            &format!("{label} E_{}", st.id),
            &st.grids.eh,
            rad,
        ));
        let eav = rad.iter().map(|r| r[2]).sum::<f64>() / rad.len() as f64;
        let d = rel(eav, st.metrics.eav);
        println!(
            "{label} E_{} Eav: engine {:.5} radiance {eav:.5} diff {:+.4}%",
            st.id,
            st.metrics.eav,
            100.0 * d
        );
        worst_metric = worst_metric.max(d);
        for (tag, g) in [
            ("pos_x", &st.grids.ev_facing_pos_x),
            ("neg_x", &st.grids.ev_facing_neg_x),
        ] {
            let rad = &res[&format!("Ev_{}_{tag}", st.id)];
            worst_point =
                worst_point.max(compare_grid(&format!("{label} Ev_{}_{tag}", st.id), g, rad));
        }
    }
    println!(
        "{label}: WORST per point {:.5} %, WORST metric {:.5} %",
        100.0 * worst_point,
        100.0 * worst_metric
    );
    assert!(
        worst_point <= 0.005,
        "{label}: a point differs by {:.4} % (> 0.5 %)",
        100.0 * worst_point
    );
    assert!(
        worst_metric <= 0.002,
        "{label}: a metric differs by {:.4} % (> 0.2 %)",
        100.0 * worst_metric
    );
    (eval, res)
}

/// Scheme 3 (docs/FRAME.md): a US roadway IES file whose street side is detected at C0
/// (os8988, 60 W LED), staggered so that one row faces +y (ψ = 90°) and the other −y
/// (ψ = 270°), tilted 15° and rolled 3°: the tilt must raise each row's street side, in the
/// engine and in `luminaire.cal` alike.
fn scheme_c0_street_staggered_tilted_rolled() -> Scheme {
    let mut row = RowSpec::new(
        photometry("outdoor_roadway_os8988_60w_4000k.ies"),
        0.0,
        32.0,
        8.0,
    );
    row.tilt_deg = 15.0;
    row.roll_deg = 3.0;
    row.maintenance_factor = 0.8;
    let mut rules = roadlux::scheme::Rules::default();
    rules.ti.enabled = false;
    let spec = SchemeSpec {
        profile: vec![
            StripSpec::other("footway_low", StripKind::Footway, 2.0),
            StripSpec::carriageway_with("road", 7.0, 2, "R3", table_surface("R3")),
            StripSpec::other("footway_high", StripKind::Footway, 2.0),
        ],
        rows: vec![],
        arrangements: vec![arrangement(ArrangementKind::Staggered, row, 1.0)],
        rules,
    };
    Scheme::new(spec).unwrap_or_else(|e| panic!("{e:?}"))
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn engine_matches_radiance_c0_street_tilted_rolled() {
    let scheme = scheme_c0_street_staggered_tilted_rolled();
    assert_eq!(
        scheme
            .rows
            .iter()
            .map(|r| (r.street_side_c_deg, r.rotation_deg))
            .collect::<Vec<_>>(),
        vec![(0.0, 90.0), (0.0, 270.0)]
    );
    let (eval, _) = check_scheme("c0street", &scheme);
    assert!(eval.carriageways[0].observers[0].metrics.lav > 0.1);
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn engine_matches_radiance_trilux_single_sided_overhang() {
    let scheme = scheme_trilux_single_sided(table_surface("R3"));
    let (eval, _) = check_scheme("trilux", &scheme);
    assert!(eval.carriageways[0].observers[0].metrics.lav > 0.1);
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn engine_matches_radiance_ledil_staggered_tilted() {
    let scheme = scheme_ledil_staggered_tilted();
    // both viewing directions are exercised
    let dirs: Vec<_> = roadlux::calc::observers_of(&scheme, &scheme.strips[1])
        .iter()
        .map(|o| o.direction)
        .collect();
    assert_eq!(dirs.len(), 2);
    assert_ne!(dirs[0], dirs[1]);
    let (eval, _) = check_scheme("ledil", &scheme);
    assert!(eval.carriageways[0].observers[0].metrics.lav > 0.1);
}

// ---------------------------------------------------------------- ies2rad: an independent reader

/// Run `ies2rad` on `ies_text`, place the luminaire at (0, 0, h) unrotated and return rtrace -I
/// illuminances (lx) at `points` on the road.
fn ies2rad_illuminance(label: &str, ies_text: &str, h: f64, points: &[[f64; 2]]) -> Vec<f64> {
    let bin = radiance_bin();
    let dir = scratch(label);
    std::fs::write(dir.join("lum.ies"), ies_text).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let run = |cmd: &str, stdin: Option<String>| -> String {
        use std::io::Write;
        let mut c = Command::new("sh")
            .arg("-c")
            .arg(cmd)
            .current_dir(&dir)
            .env("PATH", &path)
            .env("RAYPATH", format!(".:{}", raypath(&bin)))
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut si = c.stdin.take().unwrap();
        if let Some(s) = stdin {
            si.write_all(s.as_bytes()).unwrap();
        }
        drop(si);
        let out = c.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    // -dm: metres; -t default: white lamp (no colour/efficacy scaling beyond 1/179)
    run("ies2rad -dm -t default lum.ies", None);
    std::fs::write(
        dir.join("scene.rad"),
        format!("!xform -t 0 0 {h} lum.rad\n"),
    )
    .unwrap();
    run("oconv scene.rad > scene.oct", None);
    let input: String = points
        .iter()
        .map(|p| format!("{} {} 0 0 0 1\n", p[0], p[1]))
        .collect();
    let out = run(
        "rtrace -h -I -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -ov scene.oct | rcalc -e '$1=179*(.265*$1+.670*$2+.065*$3)'",
        Some(input),
    );
    let v = out.lines().map(|l| l.trim().parse().unwrap()).collect();
    cleanup(&dir);
    v
}

#[test]
#[ignore = "needs Radiance (rtrace, ies2rad); run by .ci/radiance.sh"]
fn ies2rad_agrees_with_the_photometry_reader_and_writer_for_a_90_270_file() {
    // ies2rad reads the TRILUX file (horizontal angles 90–270, candela multiplier 6.85) on its
    // own; its light distribution must be the engine's unfolded table with C = H (IES
    // horizontal angle, counter-clockwise from +x). The same for our full 0–360 LM-63-2002
    // writer's output of that table.
    let text = fixture("trilux_9701sg_hit60_noversion_h90-270.ies");
    let p = photometry("trilux_9701sg_hit60_noversion_h90-270.ies");
    let h = 10.0;
    let mut points = Vec::new();
    for r in [2.0, 10.0, 24.0] {
        for k in 0..72 {
            let a = (k as f64 * 5.0 + 2.5).to_radians();
            points.push([r * a.cos(), r * a.sin()]);
        }
    }
    // E = I(C, γ)·H/d³ with C the azimuth of the point turned by `turn` degrees
    let expected = |turn: f64| -> Vec<f64> {
        points
            .iter()
            .map(|q| {
                let d2 = q[0] * q[0] + q[1] * q[1] + h * h;
                let gamma = (q[0] * q[0] + q[1] * q[1]).sqrt().atan2(h).to_degrees();
                let c = (q[1].atan2(q[0]).to_degrees() + turn).rem_euclid(360.0);
                p.intensity(c, gamma) * h / (d2 * d2.sqrt())
            })
            .collect()
    };
    let mut worsts = Vec::new();
    // The pitfall, measured: for a file whose horizontal angles run 90–270 ies2rad writes
    // `src_phi2+90 … -rz -90`, which puts horizontal angle H at azimuth H − 180° — the
    // luminaire comes out turned by 180° (street side to the house side). The same data written
    // 0–360 by our writer come out at azimuth H, as the engine has them.
    for (label, ies, turn) in [
        ("original", text, 180.0),
        ("write_ies", roadlux::photometry::write_ies(&p), 0.0),
    ] {
        let expected = expected(turn);
        let got = ies2rad_illuminance(&format!("ies2rad-{label}"), &ies, h, &points);
        let mut worst: f64 = 0.0;
        for (g, e) in got.iter().zip(&expected) {
            if std::env::var("RADIANCE_DEBUG").is_ok() {
                println!("{label}: ies2rad {g:.6} engine {e:.6}");
            }
            worst = worst.max(if *e == 0.0 { g.abs() } else { rel(*g, *e) });
        }
        println!(
            "ies2rad {label}: worst difference to the engine's table {:.4} %",
            100.0 * worst
        );
        worsts.push((label, worst));
    }
    for (label, worst) in worsts {
        assert!(worst < 1e-3, "ies2rad {label}: {:.4} %", 100.0 * worst);
    }
}

// ---------------------------------------------------------------- the talk's Ul comparison

/// The 2004 talk's qualitative result (TESTCASES.md part 1 E): on one layout, Ul is higher for
/// R3 and C1 than for a Lambertian 20 % grey road, and lowest for the wet W4. The talk's own
/// geometry is not public; the layout here is scheme 1 (TRILUX, single-sided, H 10 m, S 35 m).
/// Engine and Radiance must agree on every Ul (≤ 0.2 %); the ordering found is printed and
/// documented in docs/README-radiance.md.
#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn talk_ul_comparison_lambertian_r3_c1_w4() {
    let mut rows = Vec::new();
    for name in ["Lambertian 20 %", "R3", "C1", "W4"] {
        let surface = if name.starts_with("Lambertian") {
            Surface::Lambertian {
                q: 0.2 / std::f64::consts::PI,
            }
        } else {
            table_surface(name)
        };
        let scheme = scheme_trilux_single_sided(surface);
        let eval = evaluate(&scheme, &Control::none()).unwrap();
        let files = export(&scheme, &ExportOptions::default()).unwrap();
        let res = run_export(&format!("talk-{}", safe(name)), &files);
        let cw = &eval.carriageways[0];
        let mut ul_engine = f64::INFINITY;
        let mut ul_radiance = f64::INFINITY;
        let mut lav = f64::INFINITY;
        for (o, obs) in cw.observers.iter().enumerate() {
            let rad = &res[&luminance_run_name(&cw.id, o)];
            let ul_col = obs.observer.lane.map(|j| j * 3 + 1);
            let m = LuminanceMetrics::of(&grid_like(&obs.grid, rad), ul_col);
            ul_engine = ul_engine.min(obs.metrics.ul.unwrap());
            ul_radiance = ul_radiance.min(m.ul.unwrap());
            lav = lav.min(obs.metrics.lav);
        }
        println!(
            "talk: {name:16} Lav {lav:.3} cd/m²  Ul engine {ul_engine:.4}  Ul radiance {ul_radiance:.4}"
        );
        assert!(
            rel(ul_radiance, ul_engine) <= 0.002,
            "{name}: Ul {ul_radiance} vs {ul_engine}"
        );
        rows.push((name, ul_engine));
    }
    let ul = |n: &str| rows.iter().find(|r| r.0 == n).unwrap().1;
    let (r3, c1, w4, lamb) = (ul("R3"), ul("C1"), ul("W4"), ul("Lambertian 20 %"));
    println!("talk ordering: R3 {r3:.4} and C1 {c1:.4} > Lambertian {lamb:.4} > W4 {w4:.4}");
    assert!(
        r3 > lamb && c1 > lamb,
        "the talk found Ul(R3), Ul(C1) > Ul(Lambertian)"
    );
    assert!(
        w4 < lamb && w4 < r3 && w4 < c1,
        "the talk found Ul lowest for W4"
    );
}

fn safe(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

// ---------------------------------------------------------------- α planes

/// A table with two α planes (1° and 3°, one measured surface: tables/alpha of the research
/// folder). Radiance's 3-D data interpolation (linear in α, clamped to the planes) at the real
/// observation angle must equal the engine's informative real-α grid, and the reference-plane
/// run its normative grid.
#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn real_alpha_runs_match_the_engines_3d_lookup() {
    let plane = |f: &str, alpha: f64| {
        let t = csv_table(f);
        AlphaPlane {
            alpha_deg: alpha,
            r: t.reference_plane().r.clone(),
        }
    };
    let base = csv_table("brdf1345_alpha1");
    let mut t = RTable::new(
        "brdf1345",
        base.tan_eps().to_vec(),
        base.beta().to_vec(),
        vec![plane("brdf1345_alpha1", 1.0), plane("brdf1345_alpha3", 3.0)],
    )
    .unwrap();
    t.q0_nominal = None;
    let mut scheme = scheme_trilux_single_sided(Surface::Table(Arc::new(t)));
    // observers 30 m before the field: α from ≈ 2.9° down to ≈ 1.3°, between the planes
    scheme.rules.observer_distance_m = 30.0;
    let eval = evaluate(&scheme, &Control::none()).unwrap();
    let res = run_export(
        "alpha",
        &export(&scheme, &ExportOptions::default()).unwrap(),
    );
    let cw = &eval.carriageways[0];
    let mut moved: f64 = 0.0;
    for (o, obs) in cw.observers.iter().enumerate() {
        let name = luminance_run_name(&cw.id, o);
        let real = obs.grid_real_alpha.as_ref().expect("engine real-α grid");
        let w1 = compare_grid(&format!("alpha {name}"), &obs.grid, &res[&name]);
        let w2 = compare_grid(
            &format!("alpha {name}_alpha"),
            real,
            &res[&format!("{name}_alpha")],
        );
        assert!(w1 <= 0.005 && w2 <= 0.005, "{name}: {w1} / {w2}");
        moved = moved.max(rel(real.mean(), obs.grid.mean()));
    }
    // the two α treatments really differ here, so the comparison above means something
    println!(
        "alpha: real-α Lav differs from α = 1° Lav by up to {:.2} %",
        100.0 * moved
    );
    assert!(moved > 0.01);
}

// ---------------------------------------------------------------- export contents (no Radiance)

fn file<'a>(files: &'a [(String, Vec<u8>)], name: &str) -> &'a str {
    let f = files
        .iter()
        .find(|(p, _)| p == name)
        .unwrap_or_else(|| panic!("no {name} in the export"));
    std::str::from_utf8(&f.1).unwrap()
}

#[test]
fn export_places_points_observers_and_luminaires_as_the_engine() {
    let scheme = scheme_trilux_single_sided(table_surface("R3"));
    let files = export(&scheme, &ExportOptions::default()).unwrap();
    for f in [
        "road.rad",
        "run.sh",
        "manifest.txt",
        "README.txt",
        "road_rtable.cal",
        "luminaire.cal",
        "luminaires/all.rad",
        "points/L_road_obs0.pts",
        "points/L_road_obs1.pts",
        "views/L_road_obs0.vf",
        "points/E_road.pts",
        "points/E_road_eir_lo_out.pts",
    ] {
        file(&files, f);
    }
    assert!(
        files
            .iter()
            .any(|(p, _)| p.starts_with("surfaces/") && p.ends_with(".dat"))
    );
    assert!(
        files
            .iter()
            .any(|(p, _)| p.starts_with("photometry/") && p.ends_with(".ies"))
    );

    // luminance rays: from the observer's eye to the engine's grid points, in the engine's order
    let strip = &scheme.strips[1];
    let obs = roadlux::calc::observers_of(&scheme, strip);
    let ys = roadlux::calc::luminance_points_across(strip, &scheme.rules);
    let pts = file(&files, "points/L_road_obs1.pts");
    let lines: Vec<Vec<f64>> = pts
        .lines()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), scheme.field.n * ys.len());
    for (k, l) in lines.iter().enumerate() {
        let (x, y) = (scheme.field.x(k / ys.len()), ys[k % ys.len()]);
        assert!((l[0] - obs[1].x).abs() < 1e-9 && (l[1] - obs[1].y).abs() < 1e-9);
        assert!((l[2] - 1.5).abs() < 1e-12);
        // origin + direction lands on the road point (x, y, 0)
        assert!((l[0] + l[3] - x).abs() < 1e-9 && (l[1] + l[4] - y).abs() < 1e-9);
        assert!((l[2] + l[5]).abs() < 1e-12);
    }

    // luminaires: one row 1.5 m over the kerb, H = 10, spacing 35, rotation as the engine row
    let row = &scheme.rows[0];
    let all = file(&files, "luminaires/all.rad");
    let spheres: Vec<Vec<f64>> = all
        .split(" sphere ")
        .skip(1)
        .map(|b| {
            let l = b.lines().nth(3).unwrap();
            l.split_whitespace()
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    assert!(spheres.len() >= 2 * 12 * 10 / 35);
    // the kerb of the carriageway (after the 2 m footway) + 1.5 m overhang
    for s in &spheres {
        assert!(
            (s[1] - 3.5).abs() < 1e-12 && (s[2] - 10.0).abs() < 1e-12,
            "{s:?}"
        );
        assert!((s[0] / 35.0 - (s[0] / 35.0).round()).abs() < 1e-9, "{s:?}");
    }
    let reals = format!(" {} {} ", row.rotation_deg, row.tilt_delta_deg);
    assert!(
        all.contains(&reals),
        "rotation/tilt {reals} not in the brightdata reals"
    );
    // MF 0.8 in the brightdata multiplier: 0.8 / (179 π R²), R = 0.01 m
    let a1 = 0.8 / (179.0 * std::f64::consts::PI * 1e-4);
    let first: f64 = all
        .lines()
        .find(|l| l.starts_with("19 "))
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!(rel(first, a1) < 1e-12);
}

#[test]
fn exported_cal_states_every_fix_to_the_talk() {
    let cal = roadlux::radiance::rtable::rtable_cal();
    for needle in [
        "RADIANS",
        "Axis order",
        "Interpolation variable",
        "Cut-off",
        "beta: the plan angle",
        "alpha: the talk carried three alpha planes",
    ] {
        assert!(
            cal.contains(needle),
            "road_rtable.cal does not document: {needle}"
        );
    }
}

#[test]
fn bad_inputs_are_refused_before_export() {
    // a surface the resolver does not know: refused by the scheme, with the field's path
    let mut bad = SchemeSpec {
        profile: vec![StripSpec::carriageway("road", 7.0, 2, "R9")],
        rows: vec![RowSpec::new(
            photometry("ledil_strada_2x2mxs_isym0_sim.ldt"),
            0.0,
            30.0,
            8.0,
        )],
        arrangements: vec![],
        rules: roadlux::scheme::Rules::default(),
    };
    let e = Scheme::new(bad.clone()).unwrap_err();
    assert!(e.iter().any(|e| e.path == "profile[0].surface"), "{e:?}");
    // a photometry that does not parse is refused by the reader, naming a line
    let broken = roadlux::photometry::parse(
        "IESNA:LM-63-2002\nTILT=NONE\n1 1000 1\n",
        &ParseOptions::default(),
    );
    assert!(broken.is_err());
    // export options
    bad.profile = vec![StripSpec::carriageway_with(
        "road",
        7.0,
        2,
        "C2",
        table_surface("C2"),
    )];
    let scheme = Scheme::new(bad).unwrap();
    let e = export(
        &scheme,
        &ExportOptions {
            source_radius_m: 0.0,
            ..ExportOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.path, "source_radius");
    let e = export(
        &scheme,
        &ExportOptions {
            default_reflectance: 1.5,
            ..ExportOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.path, "default_reflectance");
}

/// Scheme 3: a dual carriageway (one-way +x and one-way −x, 2 lanes each, R3 and C2) with twin
/// central AEC ITALO luminaires (IES, absolute photometry, 0–360) on a 3 m median, arm 1.5 m,
/// H 12 m, S 40 m (N = 14), tilt 5°, plus the optional lateral window ±5H and user-placed
/// observers on the second carriageway. Each carriageway's observers look in its own direction.
fn scheme_twin_central() -> Scheme {
    let mut row = RowSpec::new(
        photometry("aec_italo1_5p5_s05_3.140-3m.ies"),
        0.0,
        40.0,
        12.0,
    );
    row.tilt_deg = 5.0;
    row.maintenance_factor = 0.9;
    let mut rules = roadlux::scheme::Rules::default();
    rules.ti.enabled = false;
    rules.window_lateral_h = Some(5.0);
    rules.observers = vec![(
        "west".into(),
        vec![roadlux::scheme::ObserverSpec {
            x: 120.0,
            y: 12.25,
            z: 1.5,
            direction: roadlux::scheme::Direction::NegX,
        }],
    )];
    let mut east = StripSpec::carriageway_with("east", 7.0, 2, "R3", table_surface("R3"));
    east.traffic = roadlux::scheme::Traffic::OneWay(roadlux::scheme::Direction::PosX);
    let mut west = StripSpec::carriageway_with("west", 7.0, 2, "C2", table_surface("C2"));
    west.traffic = roadlux::scheme::Traffic::OneWay(roadlux::scheme::Direction::NegX);
    let spec = SchemeSpec {
        profile: vec![
            StripSpec::other("verge_e", StripKind::Verge, 2.0),
            east,
            StripSpec::other("median", StripKind::Median, 3.0),
            west,
            StripSpec::other("verge_w", StripKind::Verge, 2.0),
        ],
        rows: vec![],
        arrangements: vec![Arrangement {
            kind: ArrangementKind::TwinCentral,
            carriageway: "east".into(),
            second_carriageway: Some("west".into()),
            row,
            overhang_m: 0.0,
            setback_m: 0.0,
            arm_m: 1.5,
            pole_y_m: None,
        }],
        rules,
    };
    Scheme::new(spec).unwrap_or_else(|e| panic!("{e:?}"))
}

#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn engine_matches_radiance_twin_central_dual_carriageway() {
    let scheme = scheme_twin_central();
    let (eval, _) = check_scheme("twin", &scheme);
    assert_eq!(eval.carriageways.len(), 2);
    assert_eq!(eval.carriageways[1].observers.len(), 1);
    for cw in &eval.carriageways {
        assert!(cw.observers[0].metrics.lav > 0.1, "{}", cw.id);
    }
}

#[test]
fn tar_archive_unpacks_with_system_tar_into_the_same_files() {
    let scheme = scheme_ledil_staggered_tilted();
    let files = export(&scheme, &ExportOptions::default()).unwrap();
    let t = roadlux::radiance::tar("roadlux-radiance", &files).unwrap();
    let dir = scratch("tar");
    std::fs::write(dir.join("x.tar"), &t).unwrap();
    let out = Command::new("tar")
        .arg("-xf")
        .arg("x.tar")
        .current_dir(&dir)
        .output()
        .expect("tar");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (p, b) in &files {
        let got = std::fs::read(dir.join("roadlux-radiance").join(p)).unwrap();
        assert_eq!(&got, b, "{p}");
    }
    // and the directory writer gives the same tree
    let d2 = scratch("dir");
    roadlux::radiance::write_files(&d2, &files).unwrap();
    for (p, b) in &files {
        assert_eq!(&std::fs::read(d2.join(p)).unwrap(), b, "{p}");
    }
    cleanup(&dir);
    cleanup(&d2);
}

/// What the engine's 5H/12H and 5H windows leave out (STANDARDS.md §4.4): the physical scene
/// (every luminaire lights every point) can only be brighter, point by point; the sizes found
/// are documented in docs/README-radiance.md.
#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn physical_scene_is_never_darker_than_the_windowed_one() {
    let scheme = scheme_trilux_single_sided(table_surface("R3"));
    let win = run_export(
        "win-on",
        &export(&scheme, &ExportOptions::default()).unwrap(),
    );
    let all = run_export(
        "win-off",
        &export(
            &scheme,
            &ExportOptions {
                engine_windows: false,
                ..ExportOptions::default()
            },
        )
        .unwrap(),
    );
    for run in ["L_road_obs0", "L_road_obs1", "E_road"] {
        let (mut sw, mut sa) = (0.0, 0.0);
        for (w, a) in win[run].iter().zip(&all[run]) {
            assert!(a[2] >= w[2] * (1.0 - 1e-6), "{run}: {} < {}", a[2], w[2]);
            sw += w[2];
            sa += a[2];
        }
        println!(
            "windows: {run} mean with all luminaires is {:+.3} % above the windowed mean",
            100.0 * (sa / sw - 1.0)
        );
    }
}

/// The `clamp` rule for "not defined" cells (STANDARDS.md §3.3): the export fills the nodes as
/// the engine does, so Radiance's interpolation reproduces the clamped grid. A wide road with
/// low luminaires reaches R3's undefined cells (tan ε ≥ 5.5, β ≥ 45°).
#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn clamped_undefined_cells_match_the_engine() {
    let mut row = RowSpec::new(
        photometry("aec_italo1_5p5_s05_3.140-3m.ies"),
        0.0,
        30.0,
        5.0,
    );
    row.maintenance_factor = 0.8;
    let mut rules = roadlux::scheme::Rules::default();
    rules.ti.enabled = false;
    rules.undefined_cells = roadlux::surface::UndefinedCells::ClampToLastDefined;
    let spec = |rules: roadlux::scheme::Rules| SchemeSpec {
        profile: vec![StripSpec::carriageway_with(
            "road",
            21.0,
            6,
            "R3",
            table_surface("R3"),
        )],
        rows: vec![],
        arrangements: vec![arrangement(ArrangementKind::SingleLeft, row.clone(), 0.0)],
        rules,
    };
    let scheme = Scheme::new(spec(rules.clone())).unwrap();
    let (eval, _) = check_scheme("clamp", &scheme);
    rules.undefined_cells = roadlux::surface::UndefinedCells::Zero;
    let zero = evaluate(&Scheme::new(spec(rules)).unwrap(), &Control::none()).unwrap();
    let (a, b) = (
        &eval.carriageways[0].observers,
        &zero.carriageways[0].observers,
    );
    let moved = a
        .iter()
        .zip(b)
        .map(|(x, y)| rel(x.metrics.lav, y.metrics.lav))
        .fold(0.0, f64::max);
    println!(
        "clamp: Lav differs from the zero rule by up to {:.4} %",
        100.0 * moved
    );
    assert!(
        moved > 1e-6,
        "the clamp rule changed nothing here: the test would not show a difference"
    );
}

// ---------------------------------------------------------------- TI: veiling luminance

/// The moving TI observer (STANDARDS.md §4.6, §5): per eye position, rtrace -I with the line of
/// sight as normal over luminaires weighted by k_age/θ² gives L_v; it must equal the engine's
/// L_v per position (≤ 0.5 %), and fTI = 65·L_v/L̄^0.8 with the engine's L̄ its fTI (≤ 0.2 %).
#[test]
#[ignore = "needs Radiance (rtrace); run by .ci/radiance.sh"]
fn veiling_luminance_and_ti_match_the_engine() {
    let mut schemes = vec![
        ("trilux", scheme_trilux_single_sided(table_surface("R3"))),
        ("ledil", scheme_ledil_staggered_tilted()),
    ];
    for (_, s) in &mut schemes {
        s.rules.ti.enabled = true;
    }
    // the second one with the true-elevation screening and a 70-year-old observer
    schemes[1].1.rules.ti.screening = roadlux::scheme::Screening::TrueElevation;
    schemes[1].1.rules.ti.age_years = 70.0;
    for (label, scheme) in &schemes {
        let eval = evaluate(scheme, &Control::none()).unwrap();
        let res = run_export(
            &format!("ti-{label}"),
            &export(scheme, &ExportOptions::default()).unwrap(),
        );
        for cw in &eval.carriageways {
            for (o, obs) in cw.observers.iter().enumerate() {
                let ti = obs.ti.as_ref().expect("engine TI");
                let rad = &res[&format!("TI_{}_obs{o}", cw.id)];
                assert_eq!(rad.len(), ti.positions.len());
                let mut worst: f64 = 0.0;
                let mut best: f64 = 0.0;
                for (p, r) in ti.positions.iter().zip(rad) {
                    assert!(
                        (p.x - r[0]).abs() < 1e-3 && (p.y - r[1]).abs() < 1e-3,
                        "{label}: eye position ({}, {}) vs ({}, {})",
                        p.x,
                        p.y,
                        r[0],
                        r[1]
                    );
                    let d = rel(r[2], p.lv);
                    println!(
                        "{label} TI obs{o} eye x={:8.3}: Lv engine {:.6} radiance {:.6} diff {:+.4}%",
                        p.x,
                        p.lv,
                        r[2],
                        100.0 * d
                    );
                    worst = worst.max(d);
                    best = best.max(roadlux::calc::f_ti(r[2], ti.lav).unwrap());
                }
                let e = ti.ti.unwrap();
                println!(
                    "{label} TI obs{o}: fTI engine {e:.4} % radiance {best:.4} %; worst Lv {:.5} %",
                    100.0 * worst
                );
                assert!(
                    worst <= 0.005,
                    "{label} obs{o}: L_v differs by {:.4} %",
                    100.0 * worst
                );
                assert!(rel(best, e) <= 0.002, "{label} obs{o}: fTI {best} vs {e}");
                assert!(e > 0.5, "{label}: TI should be non-trivial, got {e}");
            }
        }
    }
}

// ---------------------------------------------------------------- observer view vs rpict

/// The observer view against `rpict -ab 0` of the exported scene with the same view: per
/// pixel on the carriageway inside the calculation field. The engine's luminance windows are
/// widened to 30 H both ways and the scene exported without windows, so both sum the same
/// luminaires (a physical scene); the road material is the engine's r-table (`plasdata`).
/// Measured on the two-lane example at 320 × 180, 12°: 1 695 field pixels, relative difference
/// median 0.13 %, 99th percentile 0.34 %, max 0.39 % (the 0.01 m light spheres against the
/// engine's point sources, and `plasdata` interpolation). Limits: median 0.3 %, p99 0.6 %,
/// max 1 %.
#[test]
#[ignore = "needs Radiance (rpict); run by .ci/radiance.sh"]
fn rpict_observer_view_matches_the_engine_per_pixel() {
    use roadlux::api::dto::scheme::SchemeRequest;
    use roadlux::api::service::{self, Catalog};
    use roadlux::calc::Control;
    use roadlux::config::Limits;
    use roadlux::render::{hdr, view};

    let path = format!(
        "{}/examples/two-lane-m-class.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    json["rules"] = serde_json::json!({"window_towards": 30.0, "window_beyond": 30.0});
    let req: SchemeRequest = serde_json::from_value(json).unwrap();
    let limits = Limits::default();
    let p = service::prepare(&req, &Catalog::new(&limits), &limits).unwrap();
    let parts = service::compute(&p, &Control::none()).unwrap_or_else(|_| panic!());
    let spec = view::ViewSpec {
        area: "road".into(),
        observer: Some(0),
        width: 320,
        height: 180,
        fov_deg: 12.0,
    };
    let v = view::observer_view(&p.scheme, &parts.ev, &spec, &Control::none())
        .unwrap()
        .unwrap();
    let (_, _, cam) = view::camera(&p.scheme, &parts.ev, &spec).unwrap();

    let opts = roadlux::radiance::ExportOptions {
        engine_windows: false,
        ..roadlux::radiance::ExportOptions::default()
    };
    let files = roadlux::radiance::export(&p.scheme, &opts).unwrap();
    let bin = radiance_bin();
    let dir = scratch("observer-view");
    for (f, b) in &files {
        let q = dir.join(f);
        std::fs::create_dir_all(q.parent().unwrap()).unwrap();
        std::fs::write(&q, b).unwrap();
    }
    let sh = format!(
        "oconv road.rad luminaires/all.rad > all.oct && rpict -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 \
         -dc 1 -dr 0 -lr 1 -pj 0 -ps 1 -pt 0 -pa 0 -x {} -y {} {} all.oct > view.hdr",
        spec.width,
        spec.height,
        cam.radiance_view(&spec)
    );
    let out = Command::new("sh")
        .args(["-c", &sh])
        .current_dir(&dir)
        .env(
            "PATH",
            format!(
                "{}:{}",
                bin.display(),
                std::env::var("PATH").unwrap_or_default()
            ),
        )
        .env("RAYPATH", format!(".:{}", raypath(&bin)))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rpict failed in {}: {}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let pic = hdr::read(&std::fs::read(dir.join("view.hdr")).unwrap()).unwrap();
    assert_eq!((pic.width, pic.height), (spec.width, spec.height));
    let f = &p.scheme.field;
    let mut rel = Vec::new();
    for j in 0..spec.height {
        for i in 0..spec.width {
            let k = j * spec.width + i;
            if !v.on_road[k] {
                continue;
            }
            let Some((x, y)) = cam.road_point(cam.ray(i, j, spec.width, spec.height)) else {
                continue;
            };
            // inside the field and not on a lane's edge pixel
            if x < f.x0 || x > f.x1() || !(2.2..=8.8).contains(&y) {
                continue;
            }
            let e = v.luminance[k];
            let r = pic.luminance(i, j);
            rel.push((r - e).abs() / e.max(1e-9));
        }
    }
    assert!(rel.len() > 300, "{} field pixels", rel.len());
    rel.sort_by(f64::total_cmp);
    let med = rel[rel.len() / 2];
    let p99 = rel[rel.len() * 99 / 100];
    let max = rel[rel.len() - 1];
    println!(
        "observer view vs rpict: {} field pixels, median {:.4} %, p99 {:.4} %, max {:.4} %",
        rel.len(),
        med * 100.0,
        p99 * 100.0,
        max * 100.0
    );
    assert!(med < 0.003, "median {med}");
    assert!(p99 < 0.006, "p99 {p99}");
    assert!(max < 0.01, "max {max}");
    cleanup(&dir);
}

// ---------------------------------------------------------------- r-table fit from rpict pictures

#[path = "fit_support/mod.rs"]
mod fit_support;

/// Renders `views` of the exported scene with the real-α road (`road_alpha.rad`: r at the
/// ray's own α, linear between the table's planes, clamped outside) by `rpict -ab 0`, each
/// picture point-sampled at the pixel centre. Returns the picture files' bytes.
fn rpict_views(
    name: &str,
    scheme: &roadlux::scheme::Scheme,
    views: &[(String, String)],
) -> Vec<Vec<u8>> {
    let opts = roadlux::radiance::ExportOptions {
        engine_windows: false,
        ..roadlux::radiance::ExportOptions::default()
    };
    let files = roadlux::radiance::export(scheme, &opts).unwrap();
    assert!(
        files.iter().any(|f| f.0 == "road_alpha.rad"),
        "no real-α road exported"
    );
    let bin = radiance_bin();
    let dir = scratch(name);
    for (f, b) in &files {
        let q = dir.join(f);
        std::fs::create_dir_all(q.parent().unwrap()).unwrap();
        std::fs::write(&q, b).unwrap();
    }
    let mut sh = String::from("set -e; oconv road_alpha.rad luminaires/all.rad > alpha.oct\n");
    for (v, opts) in views {
        sh.push_str(&format!(
            "rpict {} -x {} -y {} {opts} alpha.oct > {v}.hdr\n",
            FIT_RPICT_OPTIONS,
            fit_support::WIDTH,
            fit_support::HEIGHT
        ));
    }
    let out = Command::new("sh")
        .args(["-c", &sh])
        .current_dir(&dir)
        .env(
            "PATH",
            format!(
                "{}:{}",
                bin.display(),
                std::env::var("PATH").unwrap_or_default()
            ),
        )
        .env("RAYPATH", format!(".:{}", raypath(&bin)))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rpict failed in {}: {}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let pics = views
        .iter()
        .map(|(v, _)| std::fs::read(dir.join(format!("{v}.hdr"))).unwrap())
        .collect();
    cleanup(&dir);
    pics
}

/// Direct light only, one sample at each pixel centre, no jitter, no adaptive sampling, the
/// picture size as asked.
const FIT_RPICT_OPTIONS: &str =
    "-ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -lr 1 -pj 0 -ps 1 -pt 0 -pa 0";

struct FitOutcome {
    /// Per plane: constrained cells, worst and median relative error over them.
    cells: Vec<(usize, f64, f64)>,
    /// Per plane: (Lav fitted − Lav true) / Lav true, the plane evaluated alone.
    lav: Vec<f64>,
    readings: Vec<usize>,
}

/// Pictures → readings (views as given, optionally altered) → fit with planes 1° and 3° →
/// constrained cells and Lav per plane against the truth.
fn fit_pictures(
    scheme: &roadlux::scheme::Scheme,
    truth: &RTable,
    pics: &[roadlux::fit::image::LuminanceImage],
    views: &[roadlux::fit::image::CameraView],
) -> FitOutcome {
    use roadlux::fit::{FitRequest, fit, image::readings_from_image};
    let mut readings = Vec::new();
    for (p, v) in pics.iter().zip(views) {
        readings.extend(readings_from_image(scheme, 1, p, v, None).unwrap().0);
    }
    let mut req = FitRequest::new(1, readings);
    req.alpha_planes_deg = vec![1.0, 3.0];
    let rep = fit(scheme, &req, &std::sync::atomic::AtomicBool::new(false)).unwrap();
    let mut out = FitOutcome {
        cells: Vec::new(),
        lav: Vec::new(),
        readings: rep.planes.iter().map(|p| p.readings_used).collect(),
    };
    let lav = |t: RTable| {
        roadlux::calc::evaluate(&fit_support::scheme(t), &roadlux::calc::Control::none())
            .unwrap()
            .carriageways[0]
            .worst
            .lav
    };
    for (k, p) in rep.planes.iter().enumerate() {
        let tr = &truth.planes()[k].r;
        let mut errs: Vec<f64> =
            p.r.iter()
                .zip(tr)
                .zip(&p.constrained)
                .filter(|((_, t), on)| **on && **t > 0.0)
                .map(|((r, t), _)| (r - t).abs() / t)
                .collect();
        errs.sort_by(f64::total_cmp);
        let worst = errs.last().copied().unwrap_or(f64::NAN);
        let median = errs.get(errs.len() / 2).copied().unwrap_or(f64::NAN);
        out.cells.push((errs.len(), worst, median));
        let (lt, lf) = (
            lav(fit_support::plane_table(truth, k)),
            lav(fit_support::plane_table(&rep.table, k)),
        );
        out.lav.push((lf - lt) / lt);
    }
    out
}

/// Closed loop with Radiance (docs/SURFACE-FIT.md § Closed loop): the scheme with the
/// measured two-plane table (α = 1°, 3°) is exported, pictured by `rpict -ab 0` from eyes at
/// 1.5 m (road 88–130 m ahead, α ≤ 1°) and 2.5 m (15–45 m ahead, α ≥ 3.2°), one per lane,
/// 200 × 120 pixels each; the pictures are read back (the views from their VIEW= lines) and
/// fitted. The constrained cells must come back within 3 % and Lav of each fitted plane
/// within 1 % of the true plane's. Measured: 26 and 46 constrained cells (α = 1°, 3°), worst
/// 1.7 % and 2.0 %, median 0.5 % and 0.4 %; Lav 0.003 % off on both planes. Then with 5 %
/// multiplicative noise on every pixel and, at once, the view the fit assumes off (the eye
/// 0.1 m sideways, the direction pitched 0.2° down): measured Lav +0.9 % and +0.2 % (bound
/// 3 %), while the cells the fit calls constrained are off by a median 40 % and 25 % — a
/// wrong view is a systematic error the constrained flag cannot see (docs/SURFACE-FIT.md).
/// `ROADLUX_WRITE_FIT_FIXTURE=1` also writes the first 2.5 m picture to
/// tests/fixtures/fit/ (the fixture of tests/surface_fit.rs).
#[test]
#[ignore = "needs Radiance (rpict); run by .ci/radiance.sh"]
fn rpict_pictures_fit_back_to_the_measured_multi_alpha_table() {
    use roadlux::fit::image::{CameraView, parse_view, read_hdr};
    let truth = fit_support::brdf1345();
    let scheme = fit_support::scheme(truth.clone());
    let views = fit_support::views();
    let bytes = rpict_views("fit", &scheme, &views);
    if std::env::var_os("ROADLUX_WRITE_FIT_FIXTURE").is_some() {
        let k = views.iter().position(|v| v.0 == "eye2.5-lane1").unwrap();
        let p = fit_support::repo("tests/fixtures/fit/eye2.5-lane1.hdr");
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, &bytes[k]).unwrap();
    }
    let pics: Vec<_> = bytes.iter().map(|b| read_hdr(b).unwrap()).collect();
    let cams: Vec<CameraView> = pics
        .iter()
        .map(|p| parse_view(p.view.as_deref().expect("rpict writes VIEW=")).unwrap())
        .collect();

    let exact = fit_pictures(&scheme, &truth, &pics, &cams);
    println!(
        "fit from rpict: readings per plane {:?}; constrained cells (n, worst, median) {:?}; Lav per plane {:?}",
        exact.readings, exact.cells, exact.lav
    );
    for (k, (n, worst, _)) in exact.cells.iter().enumerate() {
        assert!(*n >= 20, "plane {k}: only {n} constrained cells");
        assert!(
            *worst < 0.03,
            "plane {k}: a constrained cell is {:.2} % off",
            100.0 * worst
        );
        assert!(
            exact.lav[k].abs() < 0.01,
            "plane {k}: Lav {:.3} % off",
            100.0 * exact.lav[k]
        );
    }

    // 5 % multiplicative noise (uniform, standard deviation 5 %) on every pixel, and the view
    // the fit assumes off: the eye 0.1 m to the side, the direction pitched 0.2° down
    let mut seed = 7u64;
    let noisy: Vec<_> = pics
        .iter()
        .map(|p| {
            let mut q = p.clone();
            for l in &mut q.luminance {
                *l *= 1.0 + 0.05 * 3f64.sqrt() * (2.0 * fit_support::lcg(&mut seed) - 1.0);
            }
            q
        })
        .collect();
    let off: Vec<CameraView> = cams
        .iter()
        .map(|c| {
            let mut v = *c;
            v.vp[1] += 0.1;
            let hl = c.vd[0].hypot(c.vd[1]);
            let pitch = (-c.vd[2]).atan2(hl) + 0.2f64.to_radians();
            v.vd = [
                c.vd[0] / hl * pitch.cos(),
                c.vd[1] / hl * pitch.cos(),
                -pitch.sin(),
            ];
            v
        })
        .collect();
    let o = fit_pictures(&scheme, &truth, &noisy, &off);
    println!(
        "fit with 5 % pixel noise and the view 0.1 m, 0.2° off: readings per plane {:?}; constrained cells (n, worst, median) {:?}; Lav per plane {:?}",
        o.readings, o.cells, o.lav
    );
    for k in 0..2 {
        assert!(
            o.lav[k].abs() < 0.03,
            "perturbed: plane {k} Lav {:.2} % off",
            100.0 * o.lav[k]
        );
    }
}
