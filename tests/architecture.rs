//! The architecture invariant of ARCHITECTURE.md, checked: the engine knows nothing about
//! HTTP, JSON or OpenAPI. No file under the engine's directories may name axum, tokio, serde,
//! serde_json, utoipa or tower (only `src/api` and the shell around it may).

use std::path::Path;

const ENGINE: [&str; 9] = [
    "photometry",
    "surface",
    "scheme",
    "calc",
    "compliance",
    "optimise",
    "radiance",
    "fit",
    "render",
];
/// Engine modules that are one file at the top of `src`.
const ENGINE_FILES: [&str; 1] = ["axis.rs"];
const FORBIDDEN: [&str; 6] = ["axum", "tokio", "serde", "serde_json", "utoipa", "tower"];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Identifier-like tokens of a line (letters, digits, `_`).
fn tokens(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|t| !t.is_empty())
}

#[test]
fn engine_has_no_http_json_or_openapi_dependency() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut offences = Vec::new();
    let mut files = Vec::new();
    for d in ENGINE {
        let dir = src.join(d);
        assert!(
            dir.is_dir(),
            "engine module {d} moved: update this test and ARCHITECTURE.md"
        );
        rust_files(&dir, &mut files);
    }
    for f in ENGINE_FILES {
        let p = src.join(f);
        assert!(
            p.is_file(),
            "engine module {f} moved: update this test and ARCHITECTURE.md"
        );
        files.push(p);
    }
    assert!(files.len() > 20, "found only {} engine files", files.len());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if let Some(t) = tokens(code).find(|t| FORBIDDEN.contains(t)) {
                offences.push(format!("{}:{}: {t}: {}", f.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        offences.is_empty(),
        "engine code names HTTP/JSON crates:\n{}",
        offences.join("\n")
    );
}

#[test]
fn the_check_itself_catches_an_offending_line() {
    let line = "use serde::Deserialize; // not allowed in the engine";
    let code = line.split("//").next().unwrap();
    assert_eq!(tokens(code).find(|t| FORBIDDEN.contains(t)), Some("serde"));
}
