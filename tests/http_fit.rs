//! POST /v1/surfaces/fit over real HTTP: the committed rpict picture fitted as a job, the
//! stored table used as a scheme's surface and downloaded (also through another replica of the
//! shared PostgreSQL queue), and bad pictures / views named.

mod http_support;
mod pg_support;

#[path = "fit_support/mod.rs"]
mod fit_support;

use std::time::Duration;

use base64::Engine as _;
use http_support::{Server, error_paths, problem, wait_job};
use serde_json::{Value, json};

fn b64(b: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(b)
}

fn picture() -> Vec<u8> {
    std::fs::read(fit_support::repo("tests/fixtures/fit/eye2.5-lane1.hdr")).unwrap()
}

/// The scheme of tests/fit_support as JSON, its carriageway on the uploaded table `surface`.
fn scheme(surface: &str) -> Value {
    let ies = std::fs::read_to_string(fit_support::repo(
        "tests/fixtures/photometry/aec_italo1_5p5_s05_3.140-3m.ies",
    ))
    .unwrap();
    json!({
        "profile": [
            {"id": "fw-l", "kind": "footway", "width": 2.0},
            {"id": "c", "kind": "carriageway", "width": 7.0, "lanes": 2, "surface": surface},
            {"id": "fw-r", "kind": "footway", "width": 2.0}
        ],
        "rows": [{"photometry": {"ies": ies}, "y": 2.0, "spacing": 30.0, "height": 10.0,
                  "maintenance_factor": 0.8}],
        "rules": {"window_towards": 30.0, "window_beyond": 30.0}
    })
}

async fn upload_truth(s: &Server) -> String {
    let csv = roadlux::surface::write_csv(&fit_support::brdf1345());
    let v: Value = s
        .post("/v1/surfaces")
        .body(csv)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    v["id"].as_str().unwrap().to_string()
}

/// A fit job submitted on `on`, polled on `poll` until it ends; it must end `done`.
async fn fit_job(on: &Server, poll: &Server, body: &Value) -> Value {
    let res = on.post_json("/v1/surfaces/fit", body).send().await.unwrap();
    assert_eq!(res.status().as_u16(), 202, "{}", res.text().await.unwrap());
    let id = res.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let job = wait_job(poll, &id, Duration::from_secs(300), |st| {
        st == "done" || st == "failed"
    })
    .await;
    assert_eq!(job["status"], "done", "{job}");
    job
}

/// The fixture picture (2.5 m eye, α ≥ 3°) fitted as a job: a report with its pixels and one
/// plane, a stored table whose id evaluates as a scheme's surface and downloads as CSV and as
/// a Radiance data file.
#[tokio::test]
async fn a_picture_fits_to_a_stored_surface_with_its_report() {
    let s = Server::start();
    let truth = upload_truth(&s).await;
    let body = json!({
        "scheme": scheme(&truth),
        "carriageway": "c",
        "images": [{"hdr": b64(&picture())}]
    });
    let job = fit_job(&s, &s, &body).await;
    let rep = &job["result"];
    let im = &rep["images"][0];
    assert_eq!(
        (im["width"].as_u64(), im["height"].as_u64()),
        (Some(200), Some(120))
    );
    assert!(im["used"].as_u64().unwrap() > 5_000, "{im}");
    let plane = &rep["planes"][0];
    assert!(plane["alpha_deg"].as_f64().unwrap() > 3.0);
    assert!(plane["constrained_cells"].as_u64().unwrap() > 0);
    assert_eq!(
        plane["constrained_cells"].as_u64().unwrap() as usize
            + plane["unconstrained"].as_array().unwrap().len(),
        29 * 20
    );
    assert!(plane["rms_relative"].as_f64().unwrap() < 0.01, "{plane}");
    assert!(plane["q0"].as_f64().unwrap() > 0.0);
    let worst = &plane["worst"][0];
    assert_eq!(worst["image"], 0);
    assert!(worst["pixel"][0].as_u64().unwrap() < 200);
    let sid = rep["surface"].as_str().unwrap();

    // the fitted table is a surface like an upload
    let ev = s
        .post_json("/v1/evaluate", &scheme(sid))
        .send()
        .await
        .unwrap();
    assert_eq!(ev.status().as_u16(), 200, "{}", ev.text().await.unwrap());
    let csv = s
        .get(&format!("/v1/surfaces/{sid}/csv"))
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status().as_u16(), 200);
    let back = roadlux::surface::read_csv(&csv.text().await.unwrap()).unwrap();
    let fitted: Vec<f64> = plane["r"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
        .collect();
    for (a, b) in back.reference_plane().r.iter().zip(&fitted) {
        assert!((a - b).abs() <= 1e-10 + 1e-6 * b.abs(), "{a} vs {b}");
    }
    let dat = s
        .get(&format!("/v1/surfaces/{sid}/radiance"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        dat.starts_with("2\n0 0 29 "),
        "{}",
        &dat[..40.min(dat.len())]
    );
    // the uploaded two-plane table downloads as a 3-D data file
    let dat3 = s
        .get(&format!("/v1/surfaces/{truth}/radiance"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        dat3.starts_with("3\n0 0 2 1 3\n"),
        "{}",
        &dat3[..40.min(dat3.len())]
    );
}

async fn refused(s: &Server, body: &Value) -> Value {
    let res = s.post_json("/v1/surfaces/fit", body).send().await.unwrap();
    problem(res, 422).await
}

/// Not a picture, a truncated one, a view that sees no road: 422 naming `images[i]…` before
/// any job is made.
#[tokio::test]
async fn bad_pictures_and_views_are_named() {
    let s = Server::start();
    let sch = scheme("R3");
    let p = refused(
        &s,
        &json!({"scheme": sch, "images": [{"hdr": b64(b"P6\n2 2\n255\n......")}]}),
    )
    .await;
    assert_eq!(error_paths(&p), ["images[0].hdr"], "{p}");
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("header"),
        "{p}"
    );

    let mut cut = picture();
    cut.truncate(cut.len() / 2);
    let p = refused(&s, &json!({"scheme": sch, "images": [{"hdr": b64(&cut)}]})).await;
    assert_eq!(error_paths(&p), ["images[0].hdr"], "{p}");
    let m = p["errors"][0]["message"].as_str().unwrap();
    assert!(m.contains("scanline") && m.contains("truncated"), "{m}");

    let sky = "-vtv -vp -30 3.75 2.5 -vd 1 0 0.3 -vu 0 0 1 -vh 30 -vv 10";
    let p = refused(
        &s,
        &json!({"scheme": sch, "images": [{"hdr": b64(&picture())}, {"hdr": b64(&picture()), "view": sky}]}),
    )
    .await;
    assert_eq!(error_paths(&p), ["images[1].view"], "{p}");
    let m = p["errors"][0]["message"].as_str().unwrap();
    assert!(
        m.contains("does not see the road") && m.contains("at least 20"),
        "{m}"
    );

    let p = refused(
        &s,
        &json!({"scheme": sch, "images": [{"hdr": b64(&picture()), "view": "-vth -vp 0 0 1"}]}),
    )
    .await;
    assert_eq!(error_paths(&p), ["images[0].view"], "{p}");
    let p = refused(
        &s,
        &json!({"scheme": sch, "carriageway": "fw-l", "images": [{"hdr": b64(&picture())}]}),
    )
    .await;
    assert_eq!(error_paths(&p), ["carriageway"], "{p}");
    let spots = json!([
        {"eye": [-60.0, 4.0, 1.5], "point": [10.0, 5.0], "luminance": 1.0},
        {"eye": [-60.0, 4.0, 1.5], "point": [11.0, 5.0], "luminance": -1.0}
    ]);
    let p = refused(
        &s,
        &json!({"scheme": sch, "readings": spots, "images": [{"hdr": b64(&picture())}]}),
    )
    .await;
    assert_eq!(error_paths(&p), ["readings[1].luminance"], "{p}");
    let p = refused(&s, &json!({"scheme": sch})).await;
    assert_eq!(error_paths(&p), ["images"], "{p}");
}

/// Thirty spot readings of one luminance, 3 km down the road: they decide no cell, and the
/// job fails with a problem that says so and that every cell of the plane is unconstrained;
/// no table is made.
#[tokio::test]
async fn uninformative_readings_give_no_table() {
    let s = Server::start();
    let readings: Vec<Value> = (0..30)
        .map(|i| json!({"eye": [2940.0, 4.0, 1.5], "point": [3000.0 + i as f64, 5.0], "luminance": 0.3}))
        .collect();
    let sch = scheme("R3");
    let res = s
        .post_json(
            "/v1/surfaces/fit",
            &json!({"scheme": sch, "readings": readings}),
        )
        .send()
        .await
        .unwrap();
    let code = res.status().as_u16();
    let v: Value = res.json().await.unwrap();
    assert_eq!(code, 202, "{v}");
    let job = wait_job(
        &s,
        v["id"].as_str().unwrap(),
        Duration::from_secs(120),
        |st| st == "done" || st == "failed",
    )
    .await;
    assert_eq!(job["status"], "failed", "{job}");
    let e = &job["error"];
    assert!(
        e["type"].as_str().unwrap().ends_with("uninformative-fit"),
        "{e}"
    );
    let m = e["errors"][0]["message"].as_str().unwrap();
    assert!(
        m.contains("no table is made") && m.contains("unconstrained"),
        "{m}"
    );
}

/// An evaluation on the two-plane table reports the informative observers next to the EN
/// figures (three of them, each at its own α); on a one-plane table there are none.
#[tokio::test]
async fn informative_observers_are_reported_for_multi_alpha_tables() {
    let s = Server::start();
    let truth = upload_truth(&s).await;
    let v: Value = s
        .post_json("/v1/evaluate", &scheme(&truth))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let lum = &v["areas"][1]["luminance"];
    let inf = lum["informative_observers"].as_array().unwrap();
    let names: Vec<&str> = inf.iter().map(|o| o["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["truck driver", "cyclist", "survey camera"]);
    let truck = &inf[0];
    assert_eq!(truck["eye_height"], 2.5);
    assert!(truck["alpha_min"].as_f64().unwrap() > 1.0);
    let (en, tl) = (lum["lav"].as_f64().unwrap(), truck["lav"].as_f64().unwrap());
    assert!(
        (tl / en - 1.0).abs() > 1e-4 && (tl / en - 1.0).abs() < 0.1,
        "{en} vs {tl}"
    );
    let one: Value = s
        .post_json("/v1/evaluate", &scheme("R3"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(
        one["areas"][1]["luminance"]
            .get("informative_observers")
            .is_none()
    );
}

/// With the shared queue a fit is one work unit: submitted on replica A, run by a worker,
/// its job read and its fitted table evaluated and downloaded through replica B.
#[tokio::test]
async fn a_fit_through_the_shared_queue_is_seen_by_every_replica() {
    // (the synchronous client of the set-up must not run on the test's runtime thread)
    let Some(pg) = tokio::task::spawn_blocking(|| pg_support::database("fit"))
        .await
        .unwrap()
    else {
        return;
    };
    let env = [("ROADLUX_DATABASE_URL", pg.url.as_str())];
    let a = Server::start_with(&env);
    let b = Server::start_with(&env);
    let truth = upload_truth(&a).await;
    let body = json!({
        "scheme": scheme(&truth),
        "carriageway": "c",
        "images": [{"hdr": b64(&picture())}]
    });
    let job = fit_job(&a, &b, &body).await;
    let sid = job["result"]["surface"].as_str().unwrap();
    let ev = b
        .post_json("/v1/evaluate", &scheme(sid))
        .send()
        .await
        .unwrap();
    assert_eq!(ev.status().as_u16(), 200, "{}", ev.text().await.unwrap());
    let csv = b
        .get(&format!("/v1/surfaces/{sid}/csv"))
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status().as_u16(), 200);
}
