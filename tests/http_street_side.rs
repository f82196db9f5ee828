//! The luminaire frame over HTTP (docs/FRAME.md): a US roadway IES file whose street side is
//! detected at C0, tilted 15°, reports its frame in `rows[]`; roll is validated like tilt; an
//! explicit rotation that turns the street side away from the road gets a warning.

mod http_support;

use http_support::{Server, error_paths, problem, repo_file};
use serde_json::{Value, json};

fn c0_street_scheme(row: Value) -> Value {
    let ies = std::fs::read_to_string(repo_file(
        "tests/fixtures/photometry/outdoor_roadway_os8988_60w_4000k.ies",
    ))
    .unwrap();
    let mut r = json!({"photometry": {"ies": ies}, "y": 1.0, "spacing": 36.0, "height": 7.5,
                       "maintenance_factor": 0.8});
    for (k, v) in row.as_object().unwrap() {
        r[k] = v.clone();
    }
    json!({
        "profile": [{"id": "road", "kind": "carriageway", "width": 6.0, "lanes": 2, "surface": "R3"}],
        "rows": [r]
    })
}

#[tokio::test]
async fn rows_report_the_frame_and_tilt_raises_the_street_side() {
    let s = Server::start();
    let r = s
        .post_json("/v1/evaluate", &c0_street_scheme(json!({"tilt": 15.0})))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let v: Value = r.json().await.unwrap();
    let row = &v["rows"][0];
    assert_eq!(row["street_side_c"], 0.0);
    assert_eq!(row["rotation"], 90.0);
    assert_eq!(row["street_side_azimuth"], 90.0);
    assert_eq!(row["tilt_applied"], 15.0);
    assert_eq!(
        row["tilt_axis_azimuth"], 0.0,
        "the tilt axis runs along the road"
    );
    assert_eq!(row["roll"], 0.0);
    let frame = v["conventions"]["frame"].as_str().unwrap();
    assert!(
        frame.contains("positive tilt raises the street side"),
        "{frame}"
    );
    // the case reported by a user: TI ≈ 43 % when the lantern was tipped along the road
    let ti = v["areas"][0]["luminance"]["ti"].as_f64().unwrap();
    assert!(ti < 20.0, "TI {ti} %");
}

#[tokio::test]
async fn roll_and_tilt_out_of_range_name_their_paths() {
    let s = Server::start();
    for (row, path) in [
        (json!({"roll": 90.0}), "rows[0].roll"),
        (json!({"roll": -120.5}), "rows[0].roll"),
        (json!({"tilt": 95.0}), "rows[0].tilt"),
        (json!({"roll": "steep"}), "rows[0].roll"),
    ] {
        let r = s
            .post_json("/v1/evaluate", &c0_street_scheme(row.clone()))
            .send()
            .await
            .unwrap();
        let status = r.status().as_u16();
        assert!(status == 422 || status == 400, "{row}: {status}");
        let p = problem(r, status).await;
        assert_eq!(error_paths(&p), [path], "{row}: {p}");
    }
}

#[tokio::test]
async fn rotation_that_turns_the_street_side_away_is_warned() {
    let s = Server::start();
    // rotation 0 puts this file's street side (C0) along the road
    for (row, warned) in [
        (json!({"rotation": 0.0}), true),
        (json!({"rotation": 270.0}), true), // street side towards −y, away from the road
        (json!({"rotation": 90.0}), false), // across the road, as `facing: +y` would give
        (json!({}), false),
    ] {
        let r = s
            .post_json("/v1/evaluate", &c0_street_scheme(row.clone()))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{row}");
        let v: Value = r.json().await.unwrap();
        let w: Vec<&str> = v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|w| w.as_str())
            .filter(|w| w.contains("street side"))
            .collect();
        assert_eq!(!w.is_empty(), warned, "{row}: {w:?}");
        if warned {
            assert!(w[0].starts_with("rows[0]"), "{w:?}");
        }
    }
}
