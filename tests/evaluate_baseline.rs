//! Reordered arithmetic must not move the answers: `roadlux evaluate` on every example and on
//! the extra scenes of `tests/fixtures/evaluate-baseline/scenes` (tilted and rolled IES rows on
//! both sides, staggered rows of a non-equidistant EULUMDAT file with a rotation) gives every
//! number of the committed output within 1e-12 relative (docs/PERFORMANCE.md: where the
//! kernels only reorder the arithmetic). The committed outputs were written by
//! `target/release/roadlux evaluate FILE` of the code before the kernels were restructured
//! (main at 0d5482f), not by the code under test.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Relative agreement of two numbers: |a − b| ≤ 1e-12·max(|a|, |b|) (zero only equals zero).
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

/// Every number of `want` found at the same place in `got` within [`close`]; every other
/// value equal; the same keys and lengths. Returns the first difference's JSON path.
fn compare(path: &str, got: &Value, want: &Value) -> Result<(), String> {
    match (got, want) {
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            if close(g, w) {
                Ok(())
            } else {
                Err(format!(
                    "{path}: {g} vs {w} (rel {:e})",
                    (g - w).abs() / w.abs()
                ))
            }
        }
        (Value::Array(g), Value::Array(w)) => {
            if g.len() != w.len() {
                return Err(format!("{path}: {} items vs {}", g.len(), w.len()));
            }
            for (i, (g, w)) in g.iter().zip(w).enumerate() {
                compare(&format!("{path}[{i}]"), g, w)?;
            }
            Ok(())
        }
        (Value::Object(g), Value::Object(w)) => {
            let (gk, wk): (Vec<_>, Vec<_>) = (g.keys().collect(), w.keys().collect());
            if gk != wk {
                return Err(format!("{path}: keys {gk:?} vs {wk:?}"));
            }
            for (k, w) in w {
                compare(&format!("{path}.{k}"), &g[k], w)?;
            }
            Ok(())
        }
        (Value::String(g), Value::String(w)) if path.contains(".notes[") => {
            compare_text(path, g, w)
        }
        _ if got == want => Ok(()),
        _ => Err(format!("{path}: {got} vs {want}")),
    }
}

/// Two notes (they quote numbers at full precision) word by word: equal words, or two
/// numbers within [`close`] (a word's trailing punctuation compared as text). Every other
/// text (ids, echoed photometry files) must be equal.
fn compare_text(path: &str, got: &str, want: &str) -> Result<(), String> {
    let differ = || Err(format!("{path}: {got:?} vs {want:?}"));
    let (g, w): (Vec<&str>, Vec<&str>) = (got.split(' ').collect(), want.split(' ').collect());
    if g.len() != w.len() {
        return differ();
    }
    for (g, w) in g.into_iter().zip(w) {
        match (number(g), number(w)) {
            _ if g == w => {}
            (Some((a, ra)), Some((b, rb))) if ra == rb && close(a, b) => {}
            _ => return differ(),
        }
    }
    Ok(())
}

fn evaluate(scheme: &Path) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_roadlux"))
        .arg("evaluate")
        .arg(scheme)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}: {}",
        scheme.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn every_example_and_scene_gives_the_committed_numbers() {
    let mut cases: Vec<PathBuf> = [
        "examples/two-lane-m-class.json",
        "examples/residential-p-class.json",
        "examples/dual-carriageway-twin-central.json",
        "tests/fixtures/evaluate-baseline/scenes/tilted-opposite-ies.json",
        "tests/fixtures/evaluate-baseline/scenes/staggered-nonequidistant-ldt.json",
    ]
    .iter()
    .map(|p| repo(p))
    .collect();
    cases.sort();
    for scheme in cases {
        let name = scheme.file_name().unwrap().to_str().unwrap().to_string();
        let want: Value = serde_json::from_str(
            &std::fs::read_to_string(repo(&format!("tests/fixtures/evaluate-baseline/{name}")))
                .unwrap(),
        )
        .unwrap();
        let got = evaluate(&scheme);
        if let Err(e) = compare("$", &got, &want) {
            panic!("{name}: {e}");
        }
    }
}

/// A word as a finite number (not `inf` or `NaN`, which [`close`] would let equal anything
/// infinite) and its trailing punctuation.
fn number(word: &str) -> Option<(f64, &str)> {
    let body = word.trim_end_matches([',', ';', ':', ')', '.']);
    let v = body.parse::<f64>().ok().filter(|v| v.is_finite())?;
    Some((v, &word[body.len()..]))
}

/// Numbers quoted in a note are compared as numbers: 1e-13 apart pass; 1e-11 apart, another
/// word, other punctuation after a number, another word count or `inf` against a number do
/// not; outside notes a text must be equal.
#[test]
fn numbers_in_notes_are_compared_as_numbers() {
    let note = |t: String| serde_json::json!({ "notes": [t] });
    let text = |v: f64, tail: &str| format!("Eav = {v}; <= 7.5 {tail}");
    let want = note(text(7.880762051270407, "fails"));
    let near = note(text(7.880762051270407 * (1.0 + 1e-13), "fails"));
    assert_ne!(near, want, "the near case must differ in its text");
    assert!(compare("$", &near, &want).is_ok());
    for got in [
        note(text(7.880762051270407 * (1.0 + 1e-11), "fails")),
        note(text(7.880762051270407, "passes")),
        note("Eav = 7.880762051270407, <= 7.5 fails".into()),
        note("Eav = 7.880762051270407; <= 7.5".into()),
        note("Eav = inf; <= 7.5 fails".into()),
    ] {
        assert!(compare("$", &got, &want).is_err(), "{got}");
    }
    let (a, b) = (
        serde_json::json!({ "id": "7.880762051270407" }),
        serde_json::json!({ "id": "7.880762051270408" }),
    );
    assert!(compare("$", &a, &b).is_err(), "a text outside notes");
}

/// The comparison can fail: a number moved by 1e-11 relative is caught, 1e-13 is not.
#[test]
fn the_comparison_catches_a_moved_number() {
    let want: Value = serde_json::json!({"a": [1.0, 2.5], "b": {"c": 3.0}});
    let mut got = want.clone();
    got["a"][1] = Value::from(2.5 * (1.0 + 1e-11));
    assert!(compare("$", &got, &want).is_err());
    got["a"][1] = Value::from(2.5 * (1.0 + 1e-13));
    assert!(compare("$", &got, &want).is_ok());
    got["b"]["c"] = Value::from(0.0);
    assert!(compare("$", &got, &want).is_err());
}
