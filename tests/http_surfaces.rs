//! GET/POST /v1/surfaces and GET /v1/classes over real HTTP.

mod http_support;

use http_support::{Server, problem, repo_file};

/// S1 of the delivered tables (TESTCASES.md A8).
const S1: [(&str, f64); 8] = [
    ("R1", 0.2473),
    ("R2", 0.5821),
    ("R3", 1.1088),
    ("R4", 1.5492),
    ("C1", 0.2442),
    ("C2", 0.9666),
    ("W3", 8.651),
    ("W4", 10.838),
];

#[tokio::test]
async fn builtin_list_has_descriptors_and_classes() {
    let s = Server::start();
    let v: serde_json::Value = s
        .get("/v1/surfaces")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let list = v["surfaces"].as_array().unwrap();
    assert_eq!(list.len(), 8);
    for (name, s1) in S1 {
        let t = list
            .iter()
            .find(|t| t["name"] == name)
            .unwrap_or_else(|| panic!("{name} missing"));
        let got = t["s1"].as_f64().unwrap();
        assert!((got - s1).abs() < 5e-4, "{name}: S1 {got} vs {s1}");
        // Each standard table falls in its own class (TESTCASES A8).
        assert_eq!(t["class"], name, "{name}");
        assert_eq!(t["source"], "builtin");
        assert!(t["q0"].as_f64().unwrap() > 0.0);
    }
    // Q0 of R3 ≈ 0.070 (TESTCASES A8, ±6 %).
    let r3 = list.iter().find(|t| t["name"] == "R3").unwrap();
    assert!((r3["q0"].as_f64().unwrap() - 0.070).abs() < 0.070 * 0.06);
}

#[tokio::test]
async fn one_table_with_values_as_published() {
    let s = Server::start();
    let v: serde_json::Value = s
        .get("/v1/surfaces/r3")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["name"], "R3");
    // Compare with the CSV the table comes from: r × 10⁴ as published.
    let csv = std::fs::read_to_string(repo_file("tables/R3.csv")).unwrap();
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|x| x.trim().parse().unwrap())
        .collect();
    assert_eq!(v["beta"].as_array().unwrap().len(), header.len());
    for (i, line) in lines.enumerate() {
        let cells: Vec<f64> = line.split(',').map(|x| x.trim().parse().unwrap()).collect();
        assert_eq!(v["tan_eps"][i].as_f64().unwrap(), cells[0]);
        for (j, c) in cells[1..].iter().enumerate() {
            assert_eq!(
                v["r_x1e4"][i][j].as_f64().unwrap(),
                *c,
                "R3 at row {i} col {j}"
            );
        }
    }
    problem(s.get("/v1/surfaces/R9").send().await.unwrap(), 404).await;
}

#[tokio::test]
async fn upload_csv_is_content_addressed_and_usable() {
    let s = Server::start();
    let csv = std::fs::read_to_string(repo_file("tables/C2.csv")).unwrap();
    let r = s
        .post("/v1/surfaces")
        .body(csv.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let v: serde_json::Value = r.json().await.unwrap();
    let id = v["id"].as_str().unwrap().to_string();
    assert_eq!(id.len(), 64);
    assert_eq!(v["source"], "upload");
    // Same S1 as the built-in C2 (TESTCASES A8).
    assert!((v["s1"].as_f64().unwrap() - 0.9666).abs() < 5e-4);
    let r = s.post("/v1/surfaces").body(csv).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let got: serde_json::Value = s
        .get(&format!("/v1/surfaces/{id}"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(got["id"], id.as_str());

    // A scheme can use it by id.
    let mut scheme = http_support::example("two-lane-m-class");
    scheme["profile"][1]["surface"] = serde_json::json!({"id": id});
    let r = s.post_json("/v1/evaluate", &scheme).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let res: serde_json::Value = r.json().await.unwrap();
    assert!(res["areas"][1]["luminance"]["lav"].as_f64().unwrap() > 0.0);
}

#[tokio::test]
async fn bad_table_is_422_with_line() {
    let s = Server::start();
    let bad = "tan_gamma\\beta,0,2,5\n0,294,294\n";
    let p = problem(s.post("/v1/surfaces").body(bad).send().await.unwrap(), 422).await;
    assert_eq!(p["type"], "urn:roadlux:problem:invalid-surface");
    assert!(p["errors"][0]["line"].as_u64().is_some(), "{p}");
    problem(
        s.post("/v1/surfaces")
            .body("not a table")
            .send()
            .await
            .unwrap(),
        422,
    )
    .await;
}

#[tokio::test]
async fn classes_list_and_detail() {
    let s = Server::start();
    let v: serde_json::Value = s
        .get("/v1/classes")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let en = v["standards"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["id"] == "en13201-2_2015")
        .expect("EN 13201-2:2015");
    for c in ["M1", "M6", "C0", "P1", "P6"] {
        assert!(
            en["classes"].as_array().unwrap().iter().any(|x| x == c),
            "{c}"
        );
    }
    let d: serde_json::Value = s
        .get("/v1/classes/en13201-2_2015")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let m1 = d["classes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "M1")
        .unwrap();
    // EN 13201-2:2015 Table 1, M1: L̄ ≥ 2.0 cd/m², Uo ≥ 0.40, Ul ≥ 0.70, fTI ≤ 10 % (STANDARDS §6.1).
    let crit = |m: &str| {
        m1["criteria"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["metric"] == m)
            .cloned()
            .unwrap()
    };
    assert_eq!(crit("Lav")["value"], 2.0);
    assert_eq!(crit("Lav")["op"], ">=");
    assert_eq!(crit("Uo")["value"], 0.4);
    assert_eq!(crit("Ul")["value"], 0.7);
    assert_eq!(crit("TI")["value"], 10.0);
    assert_eq!(crit("TI")["op"], "<=");
    problem(s.get("/v1/classes/iso-nothing").send().await.unwrap(), 404).await;
}

/// A few-line r-table whose axes are so uneven (smallest gap 1/50 000 of the span) that its
/// look-up indices hold ≈ 100 000 entries per axis; `v` makes each one distinct.
fn uneven_table(v: u32) -> String {
    format!("tan_gamma\\beta,0,0.0036,180\n0,{v},300,300\n0.0002,300,300,300\n10,300,300,300\n")
}

#[tokio::test]
async fn the_surface_store_counts_the_parsed_table_not_the_source_text() {
    let budget = 1024 * 1024;
    let s = Server::start_with(&[("ROADLUX_SURFACE_STORE_BYTES", &budget.to_string())]);
    let held = r#"roadlux_store_bytes{store="surface"}"#;
    let text = uneven_table(301);
    let r = s
        .post("/v1/surfaces")
        .header("content-type", "text/plain")
        .body(text.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    let one = s.metric(held).await.unwrap();
    // two axes of ≈ 100 000 two-byte bucket entries, from a file of about a hundred bytes
    assert!(
        one > 300_000.0,
        "counted {one} bytes for {} source bytes",
        text.len()
    );
    for v in 302..310 {
        let r = s
            .post("/v1/surfaces")
            .header("content-type", "text/plain")
            .body(uneven_table(v))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201);
    }
    let after = s.metric(held).await.unwrap();
    assert!(
        after <= budget as f64,
        "{after} bytes held over a budget of {budget}"
    );
    assert_eq!(
        s.metric(r#"roadlux_store_budget_bytes{store="surface"}"#)
            .await,
        Some(budget as f64)
    );
    assert_eq!(
        s.metric(r#"roadlux_limit{name="surface_store_bytes"}"#)
            .await,
        Some(budget as f64)
    );
}
