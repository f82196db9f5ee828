//! The `roadlux` command line: evaluate, photometry, healthcheck, openapi.

mod http_support;

use std::process::Command;

use http_support::{Server, bin, repo_file};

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
