//! The playground's files over HTTP (no browser): served at / and /playground with their media
//! types and a strict CSP, the embedded examples equal to examples/*.json, 404 otherwise.

mod http_support;

use http_support::{Server, repo_file};

const STRICT_CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
     img-src 'self' blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; \
     frame-ancestors 'none'";

fn header(r: &reqwest::Response, name: &str) -> String {
    r.headers()
        .get(name)
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default()
}

#[tokio::test]
async fn page_is_served_at_root_and_playground_with_a_strict_csp() {
    let s = Server::start();
    for path in ["/", "/playground", "/playground/"] {
        let r = s.get(path).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
        assert_eq!(header(&r, "content-type"), "text/html; charset=utf-8");
        assert_eq!(header(&r, "content-security-policy"), STRICT_CSP, "{path}");
        assert_eq!(header(&r, "x-content-type-options"), "nosniff");
        assert_eq!(header(&r, "x-frame-options"), "DENY");
        let html = r.text().await.unwrap();
        assert!(html.contains(r#"<script type="module" src="/playground/app.js">"#));
        assert!(!html.contains("unsafe-inline"));
    }
    // /docs keeps its own policy (Swagger UI needs inline styles)
    let docs = s.get("/docs/").send().await.unwrap();
    assert!(header(&docs, "content-security-policy").contains("'unsafe-inline'"));
}

#[tokio::test]
async fn modules_and_styles_have_their_media_types() {
    let s = Server::start();
    for (file, ty) in [
        ("app.js", "text/javascript; charset=utf-8"),
        ("api.js", "text/javascript; charset=utf-8"),
        ("editor.js", "text/javascript; charset=utf-8"),
        ("draw.js", "text/javascript; charset=utf-8"),
        ("results.js", "text/javascript; charset=utf-8"),
        ("style.css", "text/css; charset=utf-8"),
    ] {
        let r = s.get(&format!("/playground/{file}")).send().await.unwrap();
        assert_eq!(r.status(), 200, "{file}");
        assert_eq!(header(&r, "content-type"), ty, "{file}");
        assert_eq!(header(&r, "x-content-type-options"), "nosniff");
        let body = r.text().await.unwrap();
        let on_disk =
            std::fs::read_to_string(repo_file(&format!("src/api/playground/{file}"))).unwrap();
        assert_eq!(body, on_disk, "{file} is served as committed");
    }
    for bad in [
        "/playground/nope.js",
        "/playground/../Cargo.toml",
        "/playground/mod.rs",
    ] {
        let r = s.get(bad).send().await.unwrap();
        assert_eq!(r.status(), 404, "{bad}");
    }
}

#[tokio::test]
async fn examples_are_listed_and_served_as_in_examples_dir() {
    let s = Server::start();
    let list: serde_json::Value = s
        .get("/playground/examples")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), 4);
    for e in list {
        let name = e["name"].as_str().unwrap();
        let r = s
            .get(&format!("/playground/examples/{name}.json"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(header(&r, "content-type"), "application/json");
        let served = r.text().await.unwrap();
        let file = std::fs::read_to_string(repo_file(&format!("examples/{name}.json"))).unwrap();
        assert_eq!(served, file, "{name}");
        let v: serde_json::Value = serde_json::from_str(&file).unwrap();
        let kind = if v.get("base").is_some() {
            "optimise"
        } else {
            "scheme"
        };
        assert_eq!(e["kind"], kind, "{name}");
        let title = v.get("name").or_else(|| v["base"].get("name")).unwrap();
        assert_eq!(&e["title"], title);
    }
    let r = s
        .get("/playground/examples/nope.json")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
}
