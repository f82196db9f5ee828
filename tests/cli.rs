//! The `roadlux` command line: evaluate, export-radiance, photometry, healthcheck, openapi.

mod http_support;

use std::process::Command;

use http_support::{Server, bin, repo_file};
use serde_json::json;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(bin()).args(args).output().unwrap()
}

#[test]
fn evaluate_each_example() {
    for name in [
        "two-lane-m-class",
        "dual-carriageway-twin-central",
        "residential-p-class",
    ] {
        let path = repo_file(&format!("examples/{name}.json"));
        let out = run(&["evaluate", path.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(!v["areas"].as_array().unwrap().is_empty());
    }
}

#[test]
fn evaluate_bad_scheme_prints_the_problem_and_fails() {
    let dir = std::env::temp_dir().join(format!("roadlux-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sc: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo_file("examples/two-lane-m-class.json")).unwrap(),
    )
    .unwrap();
    sc["profile"][1]["width"] = serde_json::json!(0);
    let f = dir.join("bad.json");
    std::fs::write(&f, sc.to_string()).unwrap();
    let out = run(&["evaluate", f.to_str().unwrap()]);
    assert!(!out.status.success());
    let p: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(p["status"], 422);
    assert_eq!(p["errors"][0]["path"], "profile[1].width");
    std::fs::write(&f, "{ not json").unwrap();
    let out = run(&["evaluate", f.to_str().unwrap()]);
    assert!(!out.status.success());
    let p: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(p["status"], 400);
    let out = run(&["evaluate", "/nonexistent/scheme.json"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_radiance_writes_the_scene_and_refuses_bad_schemes_like_evaluate() {
    let dir = std::env::temp_dir().join(format!("roadlux-cli-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene");
    let example = repo_file("examples/dual-carriageway-twin-central.json");
    let out = run(&[
        "export-radiance",
        example.to_str().unwrap(),
        scene.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let files: Vec<&str> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    for f in &files {
        assert!(scene.join(f).is_file(), "{f} listed but not written");
    }
    for want in ["run.sh", "road_rtable.cal", "manifest.txt", "road.rad"] {
        assert!(files.contains(&want), "{want} missing in {files:?}");
    }
    assert!(
        files
            .iter()
            .any(|f| f.starts_with("surfaces/") && f.ends_with(".dat"))
    );
    assert!(
        files
            .iter()
            .any(|f| f.starts_with("photometry/") && f.ends_with(".ies"))
    );
    // one luminance run per observer of each carriageway the engine evaluates
    let ev = run(&["evaluate", example.to_str().unwrap()]);
    assert!(ev.status.success());
    let ev: serde_json::Value = serde_json::from_slice(&ev.stdout).unwrap();
    let manifest = std::fs::read_to_string(scene.join("manifest.txt")).unwrap();
    let mut n_obs = 0;
    for a in ev["areas"].as_array().unwrap() {
        if let Some(obs) = a["luminance"]["observers"].as_array() {
            for k in 0..obs.len() {
                let name = format!("L_{}_obs{k}", a["id"].as_str().unwrap());
                assert!(
                    manifest
                        .lines()
                        .any(|l| l.split_whitespace().nth(1) == Some(&name)),
                    "{name} not in\n{manifest}"
                );
                n_obs += 1;
            }
        }
    }
    assert!(n_obs >= 2, "two carriageways: {n_obs}");

    // bad schemes: the same message and exit code as `roadlux evaluate`
    let mut sc: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo_file("examples/two-lane-m-class.json")).unwrap(),
    )
    .unwrap();
    sc["profile"][1]["surface"] = json!("R7");
    let bad = dir.join("bad.json");
    std::fs::write(&bad, sc.to_string()).unwrap();
    let bad_photometry = dir.join("bad_photometry.json");
    sc["profile"][1]["surface"] = json!("R3");
    sc["rows"][0]["photometry"] = json!({"ies": "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 19\n"});
    std::fs::write(&bad_photometry, sc.to_string()).unwrap();
    let not_json = dir.join("not.json");
    std::fs::write(&not_json, "{ not json").unwrap();
    for (f, status, path) in [
        (&bad, 422, Some("profile[1].surface")),
        (&bad_photometry, 422, Some("rows[0].photometry.ies")),
        (&not_json, 400, None),
    ] {
        let target = dir.join("never");
        let e = run(&[
            "export-radiance",
            f.to_str().unwrap(),
            target.to_str().unwrap(),
        ]);
        let o = run(&["evaluate", f.to_str().unwrap()]);
        assert!(!e.status.success());
        assert_eq!(e.status.code(), o.status.code(), "{}", f.display());
        assert_eq!(
            String::from_utf8_lossy(&e.stderr),
            String::from_utf8_lossy(&o.stderr),
            "same problem as evaluate"
        );
        let p: serde_json::Value = serde_json::from_slice(&e.stderr).unwrap();
        assert_eq!(p["status"], status);
        if let Some(path) = path {
            assert_eq!(p["errors"][0]["path"], path, "{p}");
        }
        assert!(!target.exists(), "nothing is written for a refused scheme");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn photometry_summary_and_rejection() {
    let out = run(&[
        "photometry",
        repo_file("examples/photometry/street-lantern.ldt")
            .to_str()
            .unwrap(),
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["ok"], true);
    assert_eq!(v["summary"]["format"], "eulumdat");
    let out = run(&[
        "photometry",
        repo_file("tests/fixtures/photometry/synthetic_lm63_2019_tilt_include.ies")
            .to_str()
            .unwrap(),
    ]);
    // A malformed file (TESTCASES / SOURCES: missing line) is rejected with a report.
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(v["ok"], false);
    assert!(!v["errors"].as_array().unwrap().is_empty());
}

#[test]
fn openapi_command_prints_the_document() {
    let out = run(&["openapi"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["openapi"], "3.1.0");
    for p in [
        "/v1/evaluate",
        "/v1/export/radiance",
        "/v1/jobs",
        "/v1/jobs/{id}",
        "/v1/photometry",
        "/v1/surfaces",
        "/v1/classes",
        "/healthz",
    ] {
        assert!(v["paths"].get(p).is_some(), "{p} missing");
    }
}

#[test]
fn healthcheck_against_a_running_server() {
    let s = Server::start();
    let addr = s.base.trim_start_matches("http://").to_string();
    let out = Command::new(bin())
        .args(["healthcheck", "--addr", &addr])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(s);
    // Nothing listens there any more.
    let out = Command::new(bin())
        .args(["healthcheck", "--addr", &addr])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[test]
fn bad_limits_are_refused_with_the_flag_name() {
    let out = Command::new(bin())
        .args(["serve", "--addr", "127.0.0.1:0", "--job-queue-len", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--job-queue-len"));
}

/// `roadlux optimise` runs the same request as POST /v1/jobs/optimise: every combination
/// done, the top options sorted by the objective (W/km ascending) and each passing; a bad
/// request prints the same problem as the API and fails.
#[test]
fn optimise_example_and_bad_request() {
    let out = run(&[
        "optimise",
        repo_file("examples/optimise-two-lane.json")
            .to_str()
            .unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["partial"], false);
    assert_eq!(r["done"], r["total"]);
    assert_eq!(
        r["total"], 27,
        "3 heights × 3 row positions × 3 flux factors"
    );
    let top = r["top"].as_array().unwrap();
    assert!(!top.is_empty());
    let w: Vec<f64> = top
        .iter()
        .map(|o| o["objectives"]["w_per_km"].as_f64().unwrap())
        .collect();
    assert!(w.windows(2).all(|p| p[0] <= p[1]), "sorted by W/km: {w:?}");
    assert!(top.iter().all(|o| o["pass"] == true));

    let dir = std::env::temp_dir().join(format!("roadlux-cli-opt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut req: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(repo_file("examples/optimise-two-lane.json")).unwrap(),
    )
    .unwrap();
    req["vary"]["height"] = serde_json::json!({"min": 12.0, "max": 8.0, "step": 1.0});
    let f = dir.join("bad.json");
    std::fs::write(&f, req.to_string()).unwrap();
    let out = run(&["optimise", f.to_str().unwrap()]);
    assert!(!out.status.success());
    let p: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(p["status"], 422);
    assert!(
        p["errors"][0]["path"]
            .as_str()
            .unwrap()
            .starts_with("vary.height"),
        "{p}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `roadlux fit-surface`: the committed rpict picture (tests/fixtures/fit) fitted offline; the
/// report JSON on stdout, the table as CSV (read back to the report's values) and as a
/// Radiance data file; a truncated picture is the API's problem naming `images[0].hdr`.
#[test]
fn fit_surface_fits_the_fixture_picture_and_names_a_truncated_one() {
    let dir = std::env::temp_dir().join(format!("roadlux-cli-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ies = std::fs::read_to_string(repo_file(
        "tests/fixtures/photometry/aec_italo1_5p5_s05_3.140-3m.ies",
    ))
    .unwrap();
    let req = json!({
        "scheme": {
            "profile": [
                {"id": "fw-l", "kind": "footway", "width": 2.0},
                {"id": "c", "kind": "carriageway", "width": 7.0, "lanes": 2, "surface": "R3"},
                {"id": "fw-r", "kind": "footway", "width": 2.0}
            ],
            "rows": [{"photometry": {"ies": ies}, "y": 2.0, "spacing": 30.0, "height": 10.0,
                      "maintenance_factor": 0.8}],
            "rules": {"window_towards": 30.0, "window_beyond": 30.0}
        },
        "carriageway": "c"
    });
    let req_path = dir.join("fit.json");
    std::fs::write(&req_path, req.to_string()).unwrap();
    let pic = repo_file("tests/fixtures/fit/eye2.5-lane1.hdr");
    let (csv, dat) = (dir.join("fitted.csv"), dir.join("fitted.dat"));
    let out = run(&[
        "fit-surface",
        req_path.to_str().unwrap(),
        "--image",
        pic.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--radiance",
        dat.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rep: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(rep["images"][0]["used"].as_u64().unwrap() > 5_000, "{rep}");
    let plane = &rep["planes"][0];
    assert!(plane["constrained_cells"].as_u64().unwrap() > 0);
    let back = roadlux::surface::read_csv(&std::fs::read_to_string(&csv).unwrap()).unwrap();
    let r00 = plane["r"][0][0].as_f64().unwrap();
    assert!((back.reference_plane().r[0] - r00).abs() <= 1e-6 * r00 + 1e-10);
    assert!(
        std::fs::read_to_string(&dat)
            .unwrap()
            .starts_with("2\n0 0 29 ")
    );

    let mut cut = std::fs::read(&pic).unwrap();
    cut.truncate(cut.len() / 2);
    let cut_path = dir.join("cut.hdr");
    std::fs::write(&cut_path, cut).unwrap();
    let out = run(&[
        "fit-surface",
        req_path.to_str().unwrap(),
        "--image",
        cut_path.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let p: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(p["errors"][0]["path"], "images[0].hdr", "{p}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A reader that closes the pipe early (`roadlux openapi | head -c 10`) ends the output
/// quietly with exit 0, not a panic on the broken pipe.
#[test]
fn a_closed_stdout_pipe_is_no_panic() {
    use std::process::Stdio;
    let mut child = Command::new(bin())
        .arg("openapi")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // closed before the first byte is read: the whole document (≈ 200 kB) cannot fit the pipe
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?}: {err}", out.status);
}
