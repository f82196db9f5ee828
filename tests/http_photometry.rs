//! POST /v1/photometry and GET /v1/photometry/{id} over real HTTP.

mod http_support;

use http_support::{Server, problem, repo_file};
use sha2::{Digest, Sha256};

fn lantern() -> Vec<u8> {
    std::fs::read(repo_file("examples/photometry/street-lantern.ldt")).unwrap()
}

fn hex_sha256(b: &[u8]) -> String {
    Sha256::digest(b)
        .iter()
        .map(|x| format!("{x:02x}"))
        .collect()
}

#[tokio::test]
async fn upload_summary_and_idempotent_reupload() {
    let s = Server::start();
    let body = lantern();
    let r = s
        .post("/v1/photometry")
        .body(body.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let id = hex_sha256(&body);
    assert_eq!(
        r.headers()["location"],
        format!("/v1/photometry/{id}").as_str()
    );
    let v: serde_json::Value = r.json().await.unwrap();
    assert_eq!(v["id"], id.as_str());
    assert_eq!(v["format"], "eulumdat");
    assert_eq!(v["symmetry"], "none");
    // The file has 24 C-planes at 15° and 37 γ angles at 5° (examples/make_examples.py); the
    // model may close the circle with C = 360°.
    let c = v["c_planes"].as_array().unwrap();
    assert!(c.len() == 24 || c.len() == 25, "{} C-planes", c.len());
    assert_eq!(c[1], 15.0);
    assert_eq!(v["gamma_angles"].as_array().unwrap().len(), 37);
    assert_eq!(v["lamp_flux_lm"], 6000.0);
    // Largest table entry of the generator: I(C = 15°, γ = 65°) in cd/klm × 6 klm.
    let imax = v["max_intensity_cd"].as_f64().unwrap();
    let c15 = 15f64.to_radians();
    let g = 65.0f64;
    let expect = (140.0 * g.to_radians().cos()
        + 330.0
            * (-((g - 64.0) / 11.0).powi(2)).exp()
            * c15.cos().abs().powf(1.5)
            * (1.0 + 0.45 * c15.sin())
        + 60.0 * (-((g - 50.0) / 15.0).powi(2)).exp() * c15.sin())
        * (1.0 - (g / 90.0).powi(6));
    assert!(
        (imax - (expect * 10.0).round() / 10.0 * 6.0).abs() < 0.5,
        "Imax {imax}"
    );
    assert!(v["flux_lm"].as_f64().unwrap() > 0.0);
    assert!(
        v["warnings"].as_array().unwrap().is_empty(),
        "{}",
        v["warnings"]
    );

    // Same bytes again: same id, 200, still one entry in the store.
    let r = s
        .post("/v1/photometry")
        .body(body.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let again: serde_json::Value = r.json().await.unwrap();
    assert_eq!(again, v);
    assert_eq!(
        s.metric(r#"roadlux_store_entries{store="photometry"}"#)
            .await,
        Some(1.0)
    );

    let got: serde_json::Value = s
        .get(&format!("/v1/photometry/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(got, v);
}

#[tokio::test]
async fn unknown_id_is_404() {
    let s = Server::start();
    let p = problem(s.get("/v1/photometry/0000").send().await.unwrap(), 404).await;
    assert!(p["detail"].as_str().unwrap().contains("0000"));
}

#[tokio::test]
async fn unparsable_ies_is_422_with_line() {
    let s = Server::start();
    // A TILT line, then a header line with too few numbers.
    let bad = "IESNA:LM-63-2002\n[TEST] broken\nTILT=NONE\n1 1000 1 abc\n";
    let p = problem(
        s.post("/v1/photometry").body(bad).send().await.unwrap(),
        422,
    )
    .await;
    assert_eq!(p["type"], "urn:roadlux:problem:invalid-photometry");
    let errors = p["errors"].as_array().unwrap();
    assert!(!errors.is_empty());
    assert!(errors.iter().any(|e| e["line"].as_u64().is_some()), "{p}");
    // Not stored.
    assert_eq!(
        s.metric(r#"roadlux_store_entries{store="photometry"}"#)
            .await,
        Some(0.0)
    );
}

/// `curl --data @file` drops every CR and LF: the file arrives as one line. The 422 says so
/// and names the fix; a broken file that still has its lines, or a short line, gets no hint.
#[tokio::test]
async fn a_file_without_its_newlines_is_422_naming_the_likely_cause() {
    let s = Server::start();
    let ies = std::fs::read(repo_file(
        "tests/fixtures/photometry/bhc_streetlight_test_isym2.ies",
    ))
    .unwrap();
    for file in [lantern(), ies] {
        let flat: Vec<u8> = file
            .into_iter()
            .filter(|b| *b != b'\n' && *b != b'\r')
            .collect();
        let p = problem(
            s.post("/v1/photometry").body(flat).send().await.unwrap(),
            422,
        )
        .await;
        let detail = p["detail"].as_str().unwrap();
        assert!(
            detail.contains("newlines were probably stripped") && detail.contains("--data-binary"),
            "{p}"
        );
    }
    let broken = "IESNA:LM-63-2002\n[TEST] broken\nTILT=NONE\n1 1000 1 abc\n".repeat(8);
    for body in [broken.as_str(), "hello world"] {
        let p = problem(
            s.post("/v1/photometry")
                .body(body.to_string())
                .send()
                .await
                .unwrap(),
            422,
        )
        .await;
        assert!(
            !p["detail"].as_str().unwrap().contains("--data-binary"),
            "{p}"
        );
    }
}

#[tokio::test]
async fn garbage_is_422_not_500() {
    let s = Server::start();
    for body in [&b""[..], b"\x00\x01\x02", b"hello world", b"1\n2\n3\n"] {
        let r = s
            .post("/v1/photometry")
            .body(body.to_vec())
            .send()
            .await
            .unwrap();
        problem(r, 422).await;
    }
}

#[tokio::test]
async fn oversized_body_is_413() {
    let s = Server::start_with(&[("ROADLUX_MAX_BODY_BYTES", "1000")]);
    let p = problem(
        s.post("/v1/photometry")
            .body(lantern())
            .send()
            .await
            .unwrap(),
        413,
    )
    .await;
    assert!(p["detail"].as_str().unwrap().contains("1000"), "{p}");
}

#[tokio::test]
async fn store_is_bounded_by_count_lru() {
    let s = Server::start_with(&[("ROADLUX_PHOTOMETRY_STORE_MAX", "2")]);
    let base = String::from_utf8(lantern()).unwrap();
    // Three different files: the name line differs.
    let files: Vec<String> = (0..3)
        .map(|i| {
            base.replacen(
                "Street lantern 6000 lm",
                &format!("Street lantern variant {i}"),
                1,
            )
        })
        .collect();
    let mut ids = Vec::new();
    for f in &files[..2] {
        let v: serde_json::Value = s
            .post("/v1/photometry")
            .body(f.clone())
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        ids.push(v["id"].as_str().unwrap().to_string());
    }
    // Touch the first so the second is the least recently used.
    assert_eq!(
        s.get(&format!("/v1/photometry/{}", ids[0]))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
    let v: serde_json::Value = s
        .post("/v1/photometry")
        .body(files[2].clone())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    ids.push(v["id"].as_str().unwrap().to_string());
    assert_eq!(
        s.get(&format!("/v1/photometry/{}", ids[0]))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
    assert_eq!(
        s.get(&format!("/v1/photometry/{}", ids[1]))
            .send()
            .await
            .unwrap()
            .status(),
        404
    );
    assert_eq!(
        s.get(&format!("/v1/photometry/{}", ids[2]))
            .send()
            .await
            .unwrap()
            .status(),
        200
    );
}

#[tokio::test]
async fn json_upload_with_tilt_file() {
    let s = Server::start();
    let ies = std::fs::read_to_string(repo_file(
        "tests/fixtures/photometry/synthetic_lm63_2019_tilt_file.ies",
    ))
    .unwrap();
    let tilt =
        std::fs::read_to_string(repo_file("tests/fixtures/photometry/tilt_profile.dat")).unwrap();
    // Without the tilt file a TILT=<file> IES cannot be read completely: a problem, not a crash.
    let r = s
        .post("/v1/photometry")
        .body(ies.clone())
        .send()
        .await
        .unwrap();
    assert!(
        r.status() == 201 || r.status() == 422,
        "status {}",
        r.status()
    );
    // The JSON form carries the tilt file; wrong types in it are 422 with the path.
    let r = s
        .post_json(
            "/v1/photometry",
            &serde_json::json!({"text": ies, "tilt_data": 5}),
        )
        .send()
        .await
        .unwrap();
    let p = problem(r, 422).await;
    assert_eq!(p["errors"][0]["path"], "tilt_data");
    let r = s
        .post_json(
            "/v1/photometry",
            &serde_json::json!({"text": ies, "tilt_data": tilt, "tilt_angle": 0.0}),
        )
        .send()
        .await
        .unwrap();
    let st = r.status().as_u16();
    assert!(st == 201 || st == 422, "status {st}");
}
