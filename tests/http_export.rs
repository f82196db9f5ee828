//! POST /v1/export/radiance over real HTTP (issue 7): the archive, its contents against the
//! engine's own answer for the same scheme, the r-table data file read back, and refusals.
//! The archive is unpacked with the system `tar`, an independent ustar reader.

mod http_support;

use std::path::{Path, PathBuf};
use std::process::Command;

use http_support::{Server, error_paths, example, problem};
use serde_json::json;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roadlux-http-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// POSTs the scheme, checks the 200 headers, unpacks the archive into a fresh directory and
/// returns the scene root inside it.
async fn export_and_unpack(s: &Server, scheme: &serde_json::Value, name: &str) -> PathBuf {
    let res = s
        .post_json("/v1/export/radiance", scheme)
        .send()
        .await
        .unwrap();
    assert_eq!(res.status().as_u16(), 200);
    let h = |k: &str| {
        res.headers()
            .get(k)
            .map(|v| v.to_str().unwrap().to_string())
            .unwrap_or_default()
    };
    assert_eq!(h("content-type"), "application/x-tar");
    let cd = h("content-disposition");
    assert!(
        cd.starts_with("attachment") && cd.contains("filename=\"roadlux-radiance.tar\""),
        "{cd}"
    );
    let bytes = res.bytes().await.unwrap();
    assert_eq!(
        bytes.len() % 512,
        0,
        "a tar archive is whole 512-byte blocks"
    );
    let dir = scratch(name);
    let tar = dir.join("scene.tar");
    std::fs::write(&tar, &bytes).unwrap();
    let out = Command::new("tar")
        .arg("-xf")
        .arg(&tar)
        .arg("-C")
        .arg(&dir)
        .output()
        .expect("system tar");
    assert!(
        out.status.success(),
        "tar: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let root = dir.join("roadlux-radiance");
    assert!(root.is_dir(), "archive root roadlux-radiance/");
    root
}

fn list(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    v.sort();
    v
}

fn floats(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[tokio::test]
async fn archive_holds_the_scene_of_the_evaluated_scheme() {
    let s = Server::start();
    let sc = example("two-lane-m-class");
    let root = export_and_unpack(&s, &sc, "two-lane").await;

    // run.sh (executable), the corrected .cal, the r-table data file, manifest, IES files
    let run = root.join("run.sh");
    let text = std::fs::read_to_string(&run).unwrap();
    assert!(text.starts_with("#!/bin/sh"));
    assert!(text.contains("-ab 0"), "direct light only");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&run).unwrap().permissions().mode();
        assert_eq!(mode & 0o111, 0o111, "run.sh is executable: {mode:o}");
    }
    let cal = std::fs::read_to_string(root.join("road_rtable.cal")).unwrap();
    assert!(cal.contains("/DEGREE") && cal.contains("r_q"), "{cal}");
    let dats = list(&root.join("surfaces"), "dat");
    assert_eq!(dats.len(), 1, "one r-table (R3): {dats:?}");
    let road = std::fs::read_to_string(root.join("road.rad")).unwrap();
    assert!(road.contains("plasdata"), "{road}");
    let ies = list(&root.join("photometry"), "ies");
    assert_eq!(ies.len(), 1, "{ies:?}");
    let ies_text = std::fs::read_to_string(&ies[0]).unwrap();
    assert!(ies_text.starts_with("IESNA:LM-63-2002"), "{ies_text}");
    roadlux::photometry::parse(&ies_text, &roadlux::photometry::ParseOptions::default())
        .expect("the exported IES file parses");

    // the manifest lists the luminance run of each observer and the illuminance runs, and every
    // file it names is there
    let manifest = std::fs::read_to_string(root.join("manifest.txt")).unwrap();
    let runs: Vec<Vec<&str>> = manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split_whitespace().collect())
        .collect();
    let named = |n: &str| runs.iter().find(|r| r[1] == n).cloned();

    // Cross-check against POST /v1/evaluate of the same scheme: the luminance points are the
    // engine's grid in its order, seen from the engine's observer.
    let ev: serde_json::Value = s
        .post_json("/v1/evaluate", &sc)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let area = ev["areas"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["id"] == "road")
        .unwrap();
    let observers = area["luminance"]["observers"].as_array().unwrap();
    assert!(!observers.is_empty());
    for (k, obs) in observers.iter().enumerate() {
        let name = format!("L_road_obs{k}");
        let r = named(&name).unwrap_or_else(|| panic!("{name} not in the manifest:\n{manifest}"));
        assert_eq!(r[0], "luminance");
        let g = &obs["grid"];
        let (gx, gy) = (g["x"].as_array().unwrap(), g["y"].as_array().unwrap());
        assert_eq!(r[3].parse::<usize>().unwrap(), gx.len() * gy.len());
        let pts = std::fs::read_to_string(root.join(format!("points/{name}.pts"))).unwrap();
        let lines: Vec<&str> = pts.lines().collect();
        assert_eq!(lines.len(), gx.len() * gy.len(), "{name}");
        let eye: Vec<f64> = obs["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        for (i, xv) in gx.iter().enumerate() {
            for (j, yv) in gy.iter().enumerate() {
                let p = floats(lines[i * gy.len() + j]);
                // origin = the observer's eye; the ray hits z = 0 at the grid point (x_i, y_j)
                for c in 0..3 {
                    assert!((p[c] - eye[c]).abs() < 1e-6, "{name}: eye {p:?} vs {eye:?}");
                }
                let t = -p[2] / p[5];
                let (hx, hy) = (p[0] + t * p[3], p[1] + t * p[4]);
                let (x, y) = (xv.as_f64().unwrap(), yv.as_f64().unwrap());
                assert!(
                    (hx - x).abs() < 1e-6 && (hy - y).abs() < 1e-6,
                    "{name}[{i}][{j}]: ray hits ({hx}, {hy}), engine point ({x}, {y})"
                );
            }
        }
    }
    let e = named("E_road").expect("E_road in the manifest");
    let eg = &area["illuminance"]["grid"];
    assert_eq!(
        e[3].parse::<usize>().unwrap(),
        eg["x"].as_array().unwrap().len() * eg["y"].as_array().unwrap().len()
    );
    for r in &runs {
        assert!(
            root.join(format!("points/{}.pts", r[1])).is_file(),
            "{}",
            r[1]
        );
    }
    let _ = std::fs::remove_dir_all(root.parent().unwrap());
}

#[tokio::test]
async fn unpacked_data_file_reads_back_into_the_same_r_table() {
    use roadlux::surface::{EpsAxis, RadianceOptions, read_radiance_with};
    let s = Server::start();
    let mut sc = example("two-lane-m-class");
    for name in ["C2", "W4"] {
        sc["profile"][1]["surface"] = json!(name);
        let root = export_and_unpack(&s, &sc, name).await;
        let dats = list(&root.join("surfaces"), "dat");
        assert_eq!(dats.len(), 1, "{dats:?}");
        assert!(
            dats[0]
                .file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .contains(name),
            "{dats:?}"
        );
        let text = std::fs::read_to_string(&dats[0]).unwrap();
        let back = read_radiance_with(
            &text,
            &RadianceOptions {
                eps_axis: EpsAxis::TanEps,
                ..RadianceOptions::default()
            },
        )
        .unwrap();
        let t = roadlux::surface::builtin(name).unwrap();
        assert_eq!(back.tan_eps(), t.tan_eps(), "{name}: tan ε axis");
        assert_eq!(back.beta(), t.beta(), "{name}: β axis");
        assert_eq!(back.planes().len(), t.planes().len());
        for (pa, pb) in back.planes().iter().zip(t.planes()) {
            assert_eq!(pa.alpha_deg, pb.alpha_deg);
            for (k, (x, y)) in pa.r.iter().zip(&pb.r).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs(),
                    "{name} cell {k}: {x} vs {y}"
                );
            }
        }
        let _ = std::fs::remove_dir_all(root.parent().unwrap());
    }
}

#[tokio::test]
async fn bad_schemes_are_refused_like_evaluation() {
    let s = Server::start();
    let cases: Vec<(serde_json::Value, &str)> = {
        let mut v = Vec::new();
        let mut sc = example("two-lane-m-class");
        sc["profile"][1]["surface"] = json!("R7");
        v.push((sc, "profile[1].surface"));
        let mut sc = example("two-lane-m-class");
        sc["rows"][0]["photometry"] = json!({"ies": "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 19\n"});
        v.push((sc, "rows[0].photometry.ies"));
        let mut sc = example("two-lane-m-class");
        sc["rows"][0]["photometry"] = json!({"id": "feedbeef"});
        v.push((sc, "rows[0].photometry.id"));
        let mut sc = example("two-lane-m-class");
        sc["profile"][1]["width"] = json!(0);
        v.push((sc, "profile[1].width"));
        v
    };
    for (sc, path) in cases {
        let p = problem(
            s.post_json("/v1/export/radiance", &sc)
                .send()
                .await
                .unwrap(),
            422,
        )
        .await;
        let paths = error_paths(&p);
        assert!(
            !paths.is_empty() && paths.iter().all(|x| x == path),
            "{path}: {p}"
        );
        // the very same problem as POST /v1/evaluate gives
        let q = problem(s.post_json("/v1/evaluate", &sc).send().await.unwrap(), 422).await;
        assert_eq!(p["errors"], q["errors"], "{path}");
        assert_eq!(p["title"], q["title"]);
    }
    let res = s
        .post("/v1/export/radiance")
        .header("content-type", "application/json")
        .body("{ not json")
        .send()
        .await
        .unwrap();
    problem(res, 400).await;
}
