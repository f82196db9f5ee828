//! The browser playground: one static page (HTML, CSS and standard ES modules, no build step)
//! embedded in the binary and served at `/` and `/playground`, plus the example schemes of
//! `examples/` so the page can load them. The page talks only to the public API; nothing here
//! computes anything.

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// Content-Security-Policy of the playground: its own scripts, styles and API only; no inline
/// script or style, no plug-ins, no framing. `blob:` images are the pictures fetched from the
/// API; `data:` is not needed.
pub const PLAYGROUND_CSP: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
     img-src 'self' blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; \
     frame-ancestors 'none'";

/// A file of the page: name under /playground/, media type, bytes.
struct Asset {
    name: &'static str,
    media_type: &'static str,
    body: &'static str,
}

const JS: &str = "text/javascript; charset=utf-8";

/// The page and its modules.
const ASSETS: &[Asset] = &[
    Asset {
        name: "index.html",
        media_type: "text/html; charset=utf-8",
        body: include_str!("index.html"),
    },
    Asset {
        name: "style.css",
        media_type: "text/css; charset=utf-8",
        body: include_str!("style.css"),
    },
    Asset {
        name: "app.js",
        media_type: JS,
        body: include_str!("app.js"),
    },
    Asset {
        name: "api.js",
        media_type: JS,
        body: include_str!("api.js"),
    },
    Asset {
        name: "editor.js",
        media_type: JS,
        body: include_str!("editor.js"),
    },
    Asset {
        name: "draw.js",
        media_type: JS,
        body: include_str!("draw.js"),
    },
    Asset {
        name: "results.js",
        media_type: JS,
        body: include_str!("results.js"),
    },
];

/// One example of `examples/`: its file stem, title, and whether it is a scheme (POST
/// /v1/evaluate) or an optimisation request (POST /v1/jobs/optimise).
pub struct Example {
    pub name: &'static str,
    pub kind: &'static str,
    pub body: &'static str,
}

/// Every example of `examples/*.json` (a test checks that none is missing).
pub const EXAMPLES: &[Example] = &[
    Example {
        name: "two-lane-m-class",
        kind: "scheme",
        body: include_str!("../../../examples/two-lane-m-class.json"),
    },
    Example {
        name: "dual-carriageway-twin-central",
        kind: "scheme",
        body: include_str!("../../../examples/dual-carriageway-twin-central.json"),
    },
    Example {
        name: "residential-p-class",
        kind: "scheme",
        body: include_str!("../../../examples/residential-p-class.json"),
    },
    Example {
        name: "optimise-two-lane",
        kind: "optimise",
        body: include_str!("../../../examples/optimise-two-lane.json"),
    },
];

/// The page's routes, without state; merged into the API router.
pub fn router<S: Clone + Send + Sync + 'static>() -> Router<S> {
    Router::new()
        .route("/", get(page))
        .route("/playground", get(page))
        .route("/playground/", get(page))
        .route("/playground/examples", get(examples))
        .route("/playground/examples/{file}", get(example))
        .route("/playground/{file}", get(asset))
}

async fn page() -> Response {
    serve(&ASSETS[0])
}

async fn asset(Path(file): Path<String>) -> Response {
    match ASSETS.iter().find(|a| a.name == file) {
        Some(a) => serve(a),
        None => not_found(),
    }
}

/// `[{name, kind, title}]` of the embedded examples.
async fn examples() -> Response {
    let list: Vec<serde_json::Value> = EXAMPLES
        .iter()
        .map(|e| serde_json::json!({"name": e.name, "kind": e.kind, "title": title(e)}))
        .collect();
    let body = serde_json::to_string(&list).unwrap_or_else(|_| "[]".to_string());
    with_headers(body, "application/json")
}

async fn example(Path(file): Path<String>) -> Response {
    let stem = file.strip_suffix(".json").unwrap_or("");
    match EXAMPLES.iter().find(|e| e.name == stem) {
        Some(e) => with_headers(e.body.to_string(), "application/json"),
        None => not_found(),
    }
}

/// The example's `name` (of the scheme, or of an optimisation's base), else its file stem.
fn title(e: &Example) -> String {
    let v: serde_json::Value = serde_json::from_str(e.body).unwrap_or_default();
    v.get("name")
        .or_else(|| v.get("base").and_then(|b| b.get("name")))
        .and_then(|n| n.as_str())
        .unwrap_or(e.name)
        .to_string()
}

fn serve(a: &Asset) -> Response {
    with_headers(a.body.to_string(), a.media_type)
}

/// The page's own security headers (set here so that they do not depend on the outer layers):
/// strict CSP, nosniff, no framing, no referrer, and revalidation so an upgraded binary's page
/// is never mixed with a cached older module.
fn with_headers(body: String, media_type: &'static str) -> Response {
    let mut res = (StatusCode::OK, body).into_response();
    let h = res.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(media_type));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(PLAYGROUND_CSP),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    res
}

fn not_found() -> Response {
    StatusCode::NOT_FOUND.into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_example_file_is_embedded() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter_map(|n| n.strip_suffix(".json").map(str::to_string))
            .collect();
        files.sort();
        let mut embedded: Vec<String> = EXAMPLES.iter().map(|e| e.name.to_string()).collect();
        embedded.sort();
        assert_eq!(files, embedded);
    }

    #[test]
    fn examples_are_json_of_their_kind() {
        for e in EXAMPLES {
            let v: serde_json::Value = serde_json::from_str(e.body).unwrap();
            let scheme = if e.kind == "optimise" { &v["base"] } else { &v };
            assert!(scheme["profile"].is_array(), "{}", e.name);
        }
    }

    #[test]
    fn page_has_no_inline_script_and_no_external_asset() {
        let html = ASSETS[0].body;
        for tag in html.split("<script").skip(1) {
            let head = &tag[..tag.find('>').unwrap()];
            assert!(
                head.contains("src=\"/playground/"),
                "inline or foreign script: {head}"
            );
        }
        for a in ASSETS {
            // the SVG namespace is a name, not a fetch
            let body = a.body.replace("'http://www.w3.org/2000/svg'", "");
            assert!(
                !body.contains("http://"),
                "{} names an external URL",
                a.name
            );
            assert!(
                !body.contains("https://"),
                "{} names an external URL",
                a.name
            );
            assert!(!body.contains("//cdn"), "{} names a CDN", a.name);
            assert!(
                !a.body.contains(" style=\""),
                "{} has an inline style",
                a.name
            );
        }
    }
}
