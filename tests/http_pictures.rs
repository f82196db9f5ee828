//! The picture, CSV and report routes over HTTP: media types chosen by Accept, and bad
//! parameters answered 4xx problem+json naming `query.<param>` before any work.

mod http_support;

use http_support::{Server, error_paths, example, problem, repo_file};

async fn post(
    s: &Server,
    path: &str,
    accept: Option<&str>,
    body: &serde_json::Value,
) -> reqwest::Response {
    let mut r = s.post_json(path, body);
    if let Some(a) = accept {
        r = r.header("accept", a);
    }
    r.send().await.unwrap()
}

fn content_type(r: &reqwest::Response) -> String {
    r.headers()["content-type"].to_str().unwrap().to_string()
}

#[tokio::test]
async fn pictures_come_in_the_accepted_media_type() {
    let s = Server::start();
    let scheme = example("two-lane-m-class");
    let r = post(
        &s,
        "/v1/pictures/plan?area=road&quantity=luminance",
        None,
        &scheme,
    )
    .await;
    assert_eq!(r.status(), 200);
    assert_eq!(content_type(&r), "image/svg+xml");
    let svg = r.text().await.unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("road (M4)"));

    let r = post(
        &s,
        "/v1/pictures/plan?area=footway-north&quantity=eh&colormap=classic",
        Some("image/png"),
        &scheme,
    )
    .await;
    assert_eq!(r.status(), 200);
    assert_eq!(content_type(&r), "image/png");
    assert_eq!(&r.bytes().await.unwrap()[..4], b"\x89PNG");

    let r = post(
        &s,
        "/v1/pictures/observer-view?area=road&observer=1&width=160&height=90",
        None,
        &scheme,
    )
    .await;
    assert_eq!(r.status(), 200);
    assert_eq!(content_type(&r), "image/png");

    let r = post(
        &s,
        "/v1/pictures/observer-view?area=road&width=64&height=32",
        Some("image/vnd.radiance"),
        &scheme,
    )
    .await;
    assert_eq!(r.status(), 200);
    assert_eq!(content_type(&r), "image/vnd.radiance");
    let b = r.bytes().await.unwrap();
    assert!(b.starts_with(b"#?RADIANCE\n"));
    let pic = roadlux::render::hdr::read(&b).unwrap();
    assert_eq!((pic.width, pic.height), (64, 32));

    let r = post(&s, "/v1/csv", None, &scheme).await;
    assert_eq!(r.status(), 200);
    assert!(content_type(&r).starts_with("text/csv"));
    assert!(
        r.text()
            .await
            .unwrap()
            .starts_with("# area=road quantity=luminance observer=0")
    );

    let r = post(&s, "/v1/report", None, &scheme).await;
    assert_eq!(r.status(), 200);
    assert!(content_type(&r).starts_with("text/html"));
    let html = r.text().await.unwrap();
    assert!(
        html.contains("<svg") && !html.contains("src=\"http"),
        "self-contained"
    );

    let r = post(&s, "/v1/report", Some("application/pdf"), &scheme).await;
    assert_eq!(r.status(), 200);
    assert_eq!(content_type(&r), "application/pdf");
    assert!(r.bytes().await.unwrap().starts_with(b"%PDF"));

    let r = post(&s, "/v1/report", Some("image/gif"), &scheme).await;
    problem(r, 406).await;
}

#[tokio::test]
async fn photometry_pictures_of_an_upload() {
    let s = Server::start();
    let text = std::fs::read(repo_file("examples/photometry/street-lantern.ldt")).unwrap();
    let r = s.post("/v1/photometry").body(text).send().await.unwrap();
    assert!(r.status().is_success());
    let id = r.json::<serde_json::Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let r = s
        .get(&format!("/v1/photometry/{id}/polar"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(content_type(&r), "image/svg+xml");
    assert!(r.text().await.unwrap().contains("C0–C180"));
    let r = s
        .get(&format!("/v1/photometry/{id}/polar"))
        .header("accept", "image/png")
        .send()
        .await
        .unwrap();
    assert_eq!(content_type(&r), "image/png");
    let r = s
        .get(&format!("/v1/photometry/{id}/isocandela"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let r = s.get("/v1/photometry/nope/polar").send().await.unwrap();
    problem(r, 404).await;
}

#[tokio::test]
async fn bad_parameters_name_themselves() {
    let s = Server::start();
    let scheme = example("two-lane-m-class");
    for (path, field) in [
        ("/v1/pictures/plan?area=road&quantity=lux", "query.quantity"),
        ("/v1/pictures/plan?area=nowhere&quantity=eh", "query.area"),
        ("/v1/pictures/plan?quantity=eh", "query.area"),
        (
            "/v1/pictures/plan?area=footway-south&quantity=luminance",
            "query.area",
        ),
        (
            "/v1/pictures/plan?area=road&quantity=luminance&observer=7",
            "query.observer",
        ),
        (
            "/v1/pictures/plan?area=road&quantity=luminance&observer=-1",
            "query.observer",
        ),
        ("/v1/pictures/plan?area=road&colormap=jet", "query.colormap"),
        (
            "/v1/pictures/observer-view?area=road&width=100000",
            "query.width",
        ),
        (
            "/v1/pictures/observer-view?area=road&width=4096&height=4096",
            "query.width",
        ),
        (
            "/v1/pictures/observer-view?area=road&height=abc",
            "query.height",
        ),
        (
            "/v1/pictures/observer-view?area=road&fov_deg=500",
            "query.fov_deg",
        ),
        (
            "/v1/pictures/observer-view?area=road&fov_deg=NaN",
            "query.fov_deg",
        ),
        (
            "/v1/pictures/observer-view?area=footway-south",
            "query.area",
        ),
        ("/v1/csv?area=road&quantity=lux", "query.quantity"),
    ] {
        let r = post(&s, path, None, &scheme).await;
        let p = problem(r, 422).await;
        assert_eq!(error_paths(&p), [field], "{path}");
    }
    // a bad scheme is the same 422 as for /v1/evaluate, with the JSON path
    let mut bad = scheme.clone();
    bad["rows"][0]["spacing"] = serde_json::json!(-3.0);
    let p = problem(
        post(&s, "/v1/pictures/plan?area=road", None, &bad).await,
        422,
    )
    .await;
    assert_eq!(error_paths(&p), ["rows[0].spacing"]);
}

#[tokio::test]
async fn a_grid_too_large_for_a_picture_is_refused_before_the_evaluation() {
    let s = Server::start_with(&[
        ("ROADLUX_MAX_POINTS", "2000000"),
        ("ROADLUX_MAX_CONTRIBUTIONS", "2000000000"),
    ]);
    let mut scheme = example("two-lane-m-class");
    scheme["rules"] = serde_json::json!({"n": 2000, "points_per_lane": 30});
    let p = problem(
        post(
            &s,
            "/v1/pictures/plan?area=road&quantity=luminance",
            None,
            &scheme,
        )
        .await,
        422,
    )
    .await;
    assert_eq!(error_paths(&p), ["query.area"]);
    assert!(
        p["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("120000 points")
    );
}
