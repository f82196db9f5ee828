//! The cache of parsed inline photometry over real HTTP: a repeated text is a hit that gives
//! the same answer byte for byte as its first (parsed) request, a rejected text is refused the
//! same way every time, and /metrics counts both.

mod http_support;

use http_support::{Server, error_paths, example, problem};

const HIT: &str = "roadlux_inline_photometry_cache_total{outcome=\"hit\"}";
const MISS: &str = "roadlux_inline_photometry_cache_total{outcome=\"miss\"}";

async fn body_of(s: &Server, scheme: &serde_json::Value) -> Vec<u8> {
    let res = s.post_json("/v1/evaluate", scheme).send().await.unwrap();
    assert_eq!(res.status(), 200);
    res.bytes().await.unwrap().to_vec()
}

#[tokio::test]
async fn a_repeated_text_is_a_hit_with_the_same_answer() {
    let s = Server::start();
    let scheme = example("two-lane-m-class");
    let first = body_of(&s, &scheme).await;
    assert_eq!(s.metric(MISS).await, Some(1.0));
    assert_eq!(s.metric(HIT).await, Some(0.0));
    let second = body_of(&s, &scheme).await;
    let third = body_of(&s, &scheme).await;
    assert_eq!(s.metric(MISS).await, Some(1.0));
    assert_eq!(s.metric(HIT).await, Some(2.0));
    assert!(
        first == second && second == third,
        "a hit answers as the parse did"
    );
    assert_eq!(
        s.metric("roadlux_inline_photometry_cache_entries").await,
        Some(1.0)
    );
    let held = s
        .metric("roadlux_inline_photometry_cache_bytes")
        .await
        .unwrap();
    let budget = s
        .metric("roadlux_inline_photometry_cache_budget_bytes")
        .await
        .unwrap();
    assert!(held > 5_000.0 && held <= budget, "{held} of {budget}");

    // The same text with a lamp tilt is another input: parsed, not answered from the cache.
    let mut tilted = scheme.clone();
    tilted["rows"][0]["photometry"]["lamp_tilt"] = serde_json::json!(5.0);
    s.post_json("/v1/evaluate", &tilted).send().await.unwrap();
    assert_eq!(s.metric(MISS).await, Some(2.0));
}

#[tokio::test]
async fn a_rejected_text_is_refused_the_same_way_each_time() {
    let s = Server::start();
    let mut scheme = example("two-lane-m-class");
    scheme["rows"][0]["photometry"]["ldt"] = serde_json::json!("not a photometry file\r\n3\r\n");
    let mut answers = Vec::new();
    for _ in 0..2 {
        let res = s.post_json("/v1/evaluate", &scheme).send().await.unwrap();
        let mut p = problem(res, 422).await;
        p.as_object_mut().unwrap().remove("request_id");
        answers.push(p);
    }
    assert_eq!(answers[0], answers[1]);
    assert!(
        error_paths(&answers[0]).contains(&"rows[0].photometry.ldt".to_string()),
        "{:?}",
        error_paths(&answers[0])
    );
    assert_eq!(s.metric(MISS).await, Some(2.0));
    assert_eq!(
        s.metric("roadlux_inline_photometry_cache_entries").await,
        Some(0.0)
    );
}
