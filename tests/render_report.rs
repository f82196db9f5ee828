//! The PDF report prints the result's numbers: `pdftotext` of the report of each example holds
//! Lav, Uo, every area's class and its pass/fail, and each criterion's value in the report's
//! format (2 decimals below 10, 1 below 100) of the JSON result's value. Needs poppler's
//! `pdftotext` (installed by .ci/run).

use std::process::Command;

use roadlux::api::dto::scheme::SchemeRequest;
use roadlux::api::pictures::{self, Format};
use roadlux::api::service::{self, Catalog};
use roadlux::config::Limits;
use roadlux::jobs::Ctl;

fn report_text(name: &str) -> (String, serde_json::Value, Vec<u8>) {
    let path = format!("{}/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let req: SchemeRequest = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let limits = Limits::default();
    let catalog = Catalog::new(&limits);
    let ctl = Ctl::new();
    let (p, parts) = pictures::evaluated(&req, &catalog, &limits, &ctl).unwrap();
    let json = serde_json::to_value(service::to_result(&p, &parts)).unwrap();
    let pdf = pictures::report(&p, &parts, Format::Pdf, &ctl).unwrap();
    let dir = std::env::temp_dir().join(format!("roadlux-report-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("report.pdf");
    std::fs::write(&file, &pdf).unwrap();
    let out = Command::new("pdftotext")
        .args(["-layout", file.to_str().unwrap(), "-"])
        .output()
        .expect("pdftotext (poppler-utils) is needed for this test; .ci/run installs it");
    assert!(out.status.success());
    let _ = std::fs::remove_dir_all(&dir);
    (String::from_utf8(out.stdout).unwrap(), json, pdf)
}

fn printed(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

#[test]
fn the_pdf_holds_every_areas_class_result_and_digits() {
    for name in [
        "two-lane-m-class",
        "dual-carriageway-twin-central",
        "residential-p-class",
    ] {
        let (text, json, pdf) = report_text(name);
        assert!(pdf.starts_with(b"%PDF"));
        let mut lum = false;
        for area in json["areas"].as_array().unwrap() {
            let c = &area["compliance"];
            if c.is_null() {
                continue;
            }
            let id = area["id"].as_str().unwrap();
            let class = c["class"].as_str().unwrap();
            let verdict = if c["pass"].as_bool().unwrap() {
                "PASS"
            } else {
                "FAIL"
            };
            let heading = format!("{id} (");
            let line = text
                .lines()
                .find(|l| {
                    l.contains(&heading) && l.contains(class) && l.contains(&format!(": {verdict}"))
                })
                .unwrap_or_else(|| {
                    panic!("{name}: no heading for {id} {class} {verdict} in\n{text}")
                });
            assert!(!line.is_empty());
            for k in c["criteria"].as_array().unwrap() {
                let metric = k["metric"].as_str().unwrap();
                let Some(v) = k["value"].as_f64() else {
                    continue;
                };
                let want = printed(v);
                assert!(
                    text.lines()
                        .any(|l| l.trim_start().starts_with(metric) && l.contains(&want)),
                    "{name} {id}: no line `{metric} … {want}`"
                );
                lum |= metric == "Lav" || metric == "Uo";
            }
        }
        if name != "residential-p-class" {
            assert!(lum, "{name}: Lav/Uo printed");
            assert!(text.contains("Lav") && text.contains("Uo"));
        }
        assert!(text.contains(&format!("roadlux {}", env!("CARGO_PKG_VERSION"))));
    }
}
