//! The playground page in a real headless Chromium: load an example, upload a real IES file,
//! evaluate and compare every figure on the page with POST /v1/evaluate of the same scheme,
//! show an API error at the field it names, run and cancel a widest-spacing search, download.
//! Screenshots at 1280 × 800 and 375 × 812 go to target/tmp/playground-screenshots/.
//! Skipped (with the reason) where chromium or chromedriver is missing, unless
//! ROADLUX_REQUIRE_BROWSER=1.

mod browser_support;
mod http_support;

use std::path::PathBuf;
use std::time::Duration;

use browser_support::{Browser, browser_or_skip};
use http_support::{Server, repo_file};
use serde_json::{Value, json};

/// One browser at a time: each test starts its own, and the machine has two cores.
static ONE_BROWSER: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

const WAIT: Duration = Duration::from_secs(60);
const IES: &str = "tests/fixtures/photometry/outdoor_roadway_os8988_60w_4000k.ies";

fn shots_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("playground-screenshots");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Opens the page with `?example=NAME` and waits until it has loaded it.
async fn open(b: &Browser, s: &Server, example: &str) {
    b.goto(&s.url(&format!("/?example={example}"))).await;
    b.wait_until(
        "document.body.dataset.ready === 'true'",
        "the page to load",
        WAIT,
    )
    .await;
}

/// The scheme the page keeps (localStorage), as the page sends it to /v1/evaluate.
async fn page_scheme(b: &Browser) -> Value {
    let v = b
        .js("return localStorage.getItem('roadlux.playground');", vec![])
        .await;
    let kept: Value = serde_json::from_str(v.as_str().expect("kept scheme")).unwrap();
    let mut scheme = kept["scheme"].clone();
    scheme["include_grids"] = json!(false);
    scheme
}

async fn upload_ies(b: &Browser) {
    let path = repo_file(IES);
    b.type_text("#photometry-file", path.to_str().unwrap())
        .await;
    b.wait_until(
        "document.querySelector('#photometry table.summary') && /uploaded/.test(document.getElementById('status').textContent)",
        "the photometry summary",
        WAIT,
    )
    .await;
}

async fn press_evaluate(b: &Browser, expect: &str) {
    b.click("#evaluate").await;
    b.wait_until(
        &format!("document.getElementById('results').dataset.state === '{expect}'"),
        "the evaluation",
        WAIT,
    )
    .await;
}

/// Every `[data-value]` number the page shows inside `css`, in page order, with its text.
async fn shown(b: &Browser, css: &str) -> Vec<(String, String, String)> {
    let v = b
        .js(
            "return [...document.querySelectorAll(arguments[0])].map(e => [e.dataset.key || '', e.dataset.value, e.textContent]);",
            vec![json!(css)],
        )
        .await;
    v.as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t[0].as_str().unwrap_or("").to_string(),
                t[1].as_str().unwrap_or("").to_string(),
                t[2].as_str().unwrap_or("").to_string(),
            )
        })
        .collect()
}

/// The page's text for an API number is that number rounded for reading.
fn assert_rounded(text: &str, value: f64, what: &str) {
    let t: String = text
        .trim_start_matches(['<', '>', '=', ' '])
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '-' | '.' | '+' | 'e'))
        .collect();
    let t: f64 = t
        .parse()
        .unwrap_or_else(|_| panic!("{what}: text {text:?} is no number"));
    let tol = (value.abs() * 5e-3).max(5e-4);
    assert!(
        (t - value).abs() <= tol,
        "{what}: shows {text:?} for {value}"
    );
}

/// `v` with every number as a float (JavaScript writes 2.0 as 2).
fn as_floats(v: &Value) -> Value {
    match v {
        Value::Number(n) => json!(n.as_f64().unwrap()),
        Value::Array(a) => Value::Array(a.iter().map(as_floats).collect()),
        Value::Object(o) => {
            Value::Object(o.iter().map(|(k, x)| (k.clone(), as_floats(x))).collect())
        }
        x => x.clone(),
    }
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The same decimal number read by two parsers: the browser's (correctly rounded) and
/// serde_json's default one, which may land one unit in the last place off.
fn same_number(a: f64, b: f64) -> bool {
    a == b || (a.signum() == b.signum() && a.to_bits().abs_diff(b.to_bits()) <= 1)
}

/// Reads the value the page shows at `sel` (data-value) and checks it against the API's.
async fn check_number(b: &Browser, sel: &str, api: &Value, what: &str) {
    let got = shown(b, sel).await;
    assert_eq!(got.len(), 1, "{what}: {sel} matched {} elements", got.len());
    let (_, v, text) = &got[0];
    if api.is_null() {
        assert_eq!(v, "", "{what}: the API gives no value, the page shows {v}");
        return;
    }
    let page: f64 = v
        .parse()
        .unwrap_or_else(|_| panic!("{what}: data-value {v:?}"));
    assert!(
        same_number(page, num(api)),
        "{what}: page {page} vs API {api}"
    );
    assert_rounded(text, num(api), what);
}

#[tokio::test]
async fn evaluate_on_the_page_equals_the_api() {
    let Some((chromium, driver)) = browser_or_skip("evaluate_on_the_page_equals_the_api") else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let s = Server::start();
    let b = Browser::start(&chromium, &driver, 1280, 800).await;
    open(&b, &s, "two-lane-m-class").await;
    assert_eq!(
        b.js("return window.innerWidth;", vec![]).await,
        json!(1280),
        "viewport width"
    );
    let scheme = page_scheme_with_the_upload(&b, &s).await;

    press_evaluate(&b, "done").await;
    let api: Value = s
        .post_json("/v1/evaluate", &scheme)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let compared =
        page_areas_equal_the_api(&b, &api).await + page_energy_equals_the_api(&b, &api).await;
    assert!(compared > 30, "compared {compared} figures");

    keyboard_reaches_evaluate(&b).await;

    // the pictures: shown, or a note when this server has no pictures endpoint
    b.wait_until(
        "document.querySelector('#pictures figure img, #pictures .picture-missing')",
        "the plan picture or its note",
        WAIT,
    )
    .await;

    let dir = shots_dir();
    b.screenshot(&dir.join("1280x800-evaluated.png")).await;
    drawing_places_the_rows_used(&b, &s, &dir).await;
    b.quit().await;
    phone_page_does_not_scroll_sideways(&chromium, &driver, &s, &dir).await;
    eprintln!("screenshots in {}", dir.display());
}

/// Uploads the IES file through the page; the page's scheme then names the id that
/// POST /v1/photometry gives for the same bytes, and shows its flux.
async fn page_scheme_with_the_upload(b: &Browser, s: &Server) -> Value {
    upload_ies(b).await;
    let bytes = std::fs::read(repo_file(IES)).unwrap();
    let up: Value = s
        .post("/v1/photometry")
        .header("content-type", "application/octet-stream")
        .body(bytes)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let scheme = page_scheme(b).await;
    assert_eq!(scheme["rows"][0]["photometry"], json!({"id": up["id"]}));
    check_number(
        b,
        "#photometry table.summary tr:nth-child(4) td[data-value]",
        &up["flux_lm"],
        "flux",
    )
    .await;
    scheme
}

/// Each area's luminance and illuminance figures, criteria and verdicts on the page equal
/// the API's answer; returns the number of figures compared.
async fn page_areas_equal_the_api(b: &Browser, api: &Value) -> usize {
    let areas = api["areas"].as_array().unwrap();
    assert_eq!(areas.len(), 3);
    let mut compared = 0;
    for a in areas {
        let id = a["id"].as_str().unwrap();
        let sec = format!("section.area[data-area='{id}']");
        if let Some(l) = a["luminance"].as_object() {
            for k in ["lav", "uo", "ul", "ti", "eir"] {
                check_number(b, &format!("{sec} [data-figure='{k}']"), &l[k], id).await;
                compared += 1;
            }
        }
        let e = &a["illuminance"];
        for (k, key) in [("eav", "eav"), ("emin", "emin"), ("uo_e", "uo")] {
            check_number(b, &format!("{sec} [data-figure='{k}']"), &e[key], id).await;
            compared += 1;
        }
        for (i, c) in a["compliance"]["criteria"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let m = c["metric"].as_str().unwrap();
            let row = format!("{sec} tr[data-criterion='{i}'][data-metric='{m}']");
            check_number(b, &format!("{row} [data-field='value']"), &c["value"], m).await;
            check_number(
                b,
                &format!("{row} [data-field='required']"),
                &c["required"],
                m,
            )
            .await;
            let verdict = b.text(&format!("{row} .badge")).await;
            let want = if c["pass"] == true { "pass" } else { "fail" };
            assert_eq!(verdict, want, "{id} {m}");
            compared += 3;
        }
        let badge = b.text(&format!("{sec} h3 .badge")).await;
        let want = if a["compliance"]["pass"] == true {
            "pass"
        } else {
            "fail"
        };
        assert_eq!(badge, want, "{id}");
    }
    compared
}

/// The energy table (EN 13201-5 figures) equals the API's; returns the number compared.
async fn page_energy_equals_the_api(b: &Browser, api: &Value) -> usize {
    let mut compared = 0;
    for (key, field) in [
        ("dp", "dp_w_per_lx_m2"),
        ("de", "de_wh_per_m2"),
        ("w_per_km", "w_per_km"),
        ("poles_per_km", "poles_per_km"),
    ] {
        check_number(
            b,
            &format!("tr[data-energy='{key}'] td[data-value]"),
            &api["energy"][field],
            key,
        )
        .await;
        compared += 1;
    }
    compared
}

/// Every input and select has a label; the keyboard alone reaches Evaluate and presses it.
async fn keyboard_reaches_evaluate(b: &Browser) {
    let unlabelled = b
        .js(
            "return [...document.querySelectorAll('input, select')].filter(e => e.labels.length === 0).map(e => e.id);",
            vec![],
        )
        .await;
    assert_eq!(unlabelled, json!([]), "inputs without a label");
    b.js("document.getElementById('example').focus();", vec![])
        .await;
    let mut tabs = 0;
    while b.js("return document.activeElement.id;", vec![]).await != json!("evaluate") {
        b.press("\u{E004}").await;
        tabs += 1;
        assert!(tabs < 200, "Tab never reached Evaluate");
    }
    b.js(
        "document.getElementById('results').dataset.state = 'keyboard';",
        vec![],
    )
    .await;
    b.press("\u{E007}").await;
    b.wait_until(
        "document.getElementById('results').dataset.state === 'done'",
        "Enter on Evaluate to evaluate",
        WAIT,
    )
    .await;
}

/// An arrangement example: the drawing places its luminaires as the evaluation used them.
async fn drawing_places_the_rows_used(b: &Browser, s: &Server, dir: &std::path::Path) {
    open(b, s, "dual-carriageway-twin-central").await;
    press_evaluate(b, "done").await;
    let api: Value = s
        .post_json("/v1/evaluate", &page_scheme(b).await)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let poles = b
        .js(
            "return document.querySelectorAll('#drawing svg .lantern').length;",
            vec![],
        )
        .await;
    assert_eq!(poles, json!(api["rows"].as_array().unwrap().len()));
    b.screenshot(&dir.join("1280x800-dual-carriageway.png"))
        .await;
}

/// The phone-sized viewport: same page, one column, no horizontal scrolling.
async fn phone_page_does_not_scroll_sideways(
    chromium: &std::path::Path,
    driver: &std::path::Path,
    s: &Server,
    dir: &std::path::Path,
) {
    let p = Browser::start(chromium, driver, 500, 812).await;
    p.emulate_viewport(375, 812, true).await;
    open(&p, s, "two-lane-m-class").await;
    assert_eq!(p.js("return window.innerWidth;", vec![]).await, json!(375));
    press_evaluate(&p, "done").await;
    let overflow = p
        .js(
            "return document.documentElement.scrollWidth - document.documentElement.clientWidth;",
            vec![],
        )
        .await;
    p.screenshot(&dir.join("375x812-evaluated.png")).await;
    assert_eq!(overflow, json!(0), "the page scrolls sideways at 375 px");
    p.quit().await;
}

#[tokio::test]
async fn api_error_is_shown_at_the_field_it_names() {
    let Some((chromium, driver)) = browser_or_skip("api_error_is_shown_at_the_field_it_names")
    else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let s = Server::start();
    let b = Browser::start(&chromium, &driver, 1280, 800).await;
    open(&b, &s, "two-lane-m-class").await;
    let width = "input[data-path='profile[1].width']";
    b.clear(width).await;
    b.type_text(width, "-3").await;
    press_evaluate(&b, "error").await;

    let scheme = page_scheme(&b).await;
    assert_eq!(scheme["profile"][1]["width"].as_f64(), Some(-3.0));
    let problem: Value = s
        .post_json("/v1/evaluate", &scheme)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let expected: Vec<&Value> = problem["errors"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["path"] == "profile[1].width")
        .collect();
    assert!(!expected.is_empty(), "{problem}");
    let msg = b
        .text(".field[data-path='profile[1].width'] .field-error")
        .await;
    for e in expected {
        assert!(
            msg.contains(e["message"].as_str().unwrap()),
            "field shows {msg:?}, API says {e}"
        );
    }
    let invalid = b
        .js(
            "const i = document.querySelector(arguments[0]); return [i.getAttribute('aria-invalid'), document.activeElement === i, document.getElementById(i.getAttribute('aria-describedby')).textContent];",
            vec![json!(width)],
        )
        .await;
    assert_eq!(invalid[0], "true");
    assert_eq!(invalid[1], true, "the bad field has the focus");
    assert_eq!(invalid[2], json!(msg));
    // no other field shows an error
    let others = b
        .js(
            "return [...document.querySelectorAll('.field-error:not([hidden])')].length;",
            vec![],
        )
        .await;
    assert_eq!(others, json!(1));
    b.screenshot(&shots_dir().join("1280x800-field-error.png"))
        .await;

    // fixing the field clears the error on the next evaluation
    b.clear(width).await;
    b.type_text(width, "7").await;
    press_evaluate(&b, "done").await;
    let left = b
        .js(
            "return document.querySelectorAll('.field-error:not([hidden])').length;",
            vec![],
        )
        .await;
    assert_eq!(left, json!(0));

    // a file that is no photometry: the reader's problems appear at the drop zone, the
    // scheme keeps its photometry
    let before = page_scheme(&b).await;
    let bad = repo_file("tests/fixtures/photometry/SOURCES.md");
    b.type_text("#photometry-file", bad.to_str().unwrap()).await;
    b.wait_until(
        "!document.getElementById('photometry-errors').hidden",
        "the photometry errors",
        WAIT,
    )
    .await;
    let shown_err = b.text("#photometry-errors").await;
    let api_err: Value = s
        .post("/v1/photometry")
        .header("content-type", "application/octet-stream")
        .body(std::fs::read(&bad).unwrap())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let first = api_err["errors"][0]["message"].as_str().unwrap();
    assert!(shown_err.contains(first), "{shown_err:?} lacks {first:?}");
    assert_eq!(page_scheme(&b).await, before);

    // an uploaded r-table becomes a surface choice, under the id POST /v1/surfaces gives it
    let rtb = repo_file("tests/fixtures/surface/r3.rtb");
    b.type_text("#surface-file", rtb.to_str().unwrap()).await;
    b.wait_until(
        "/Uploaded r-table/.test(document.getElementById('surface-upload-note').textContent)",
        "the r-table upload",
        WAIT,
    )
    .await;
    let up: Value = s
        .post("/v1/surfaces")
        .header("content-type", "text/plain")
        .body(std::fs::read(&rtb).unwrap())
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let id = up["id"].as_str().expect("an uploaded table has an id");
    let offered = b
        .js(
            "return [...document.querySelector(\"select[data-path='profile[1].surface']\").options].map(o => o.value);",
            vec![],
        )
        .await;
    assert!(
        offered.as_array().unwrap().contains(&json!(id)),
        "{offered}"
    );

    // a reload without ?example= keeps the edited scheme (localStorage)
    b.clear(width).await;
    b.type_text(width, "7.5").await;
    b.goto(&s.url("/")).await;
    b.wait_until(
        "document.body.dataset.ready === 'true'",
        "the page to reload",
        WAIT,
    )
    .await;
    let kept = b
        .js(
            "return document.querySelector(arguments[0]).value;",
            vec![json!(width)],
        )
        .await;
    assert_eq!(kept, json!("7.5"));
    b.quit().await;
}

#[tokio::test]
async fn widest_spacing_runs_and_cancels() {
    let Some((chromium, driver)) = browser_or_skip("widest_spacing_runs_and_cancels") else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let s = Server::start();
    let b = Browser::start(&chromium, &driver, 1280, 800).await;
    open(&b, &s, "optimise-two-lane").await;
    search_refusal_is_shown_at_its_field(&b, &s).await;
    small_search_runs_to_the_end(&b, &s).await;
    full_search_is_cancelled(&b, &s).await;
    b.quit().await;
}

/// A bad search setting (a negative spacing step): the API's error appears at that field,
/// or in the summary with its path when the page has no such field; the step is then put
/// back.
async fn search_refusal_is_shown_at_its_field(b: &Browser, s: &Server) {
    let step = "input[data-path='spacing.max.step']";
    b.clear(step).await;
    b.type_text(step, "-2").await;
    b.click("#optimise").await;
    b.wait_until(
        "!document.getElementById('general-errors').hidden",
        "the refusal of the search",
        WAIT,
    )
    .await;
    let kept = b
        .js("return localStorage.getItem('roadlux.playground');", vec![])
        .await;
    let kept: Value = serde_json::from_str(kept.as_str().unwrap()).unwrap();
    let mut request = kept["opt"].clone();
    request["base"] = page_scheme(b).await;
    let problem: Value = s
        .post_json("/v1/jobs/optimise", &request)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let errors = problem["errors"].as_array().unwrap();
    assert!(!errors.is_empty(), "{problem}");
    for e in errors {
        let (path, msg) = (e["path"].as_str().unwrap(), e["message"].as_str().unwrap());
        // at the field of that path when the page has one, else in the summary with its path
        let at = b
            .js(
                "const f = document.querySelector(`.field[data-path=\"${arguments[0]}\"] .field-error`); return f ? f.textContent : null;",
                vec![json!(path)],
            )
            .await;
        match at.as_str() {
            Some(text) => assert!(text.contains(msg), "{path}: {text:?} lacks {msg:?}"),
            None => {
                let general = b.text("#general-errors").await;
                assert!(
                    general.contains(&format!("{path}: {msg}")),
                    "{general:?} lacks {path}: {msg}"
                );
            }
        }
    }
    b.clear(step).await;
    b.type_text(step, "2").await;
}

/// A small search to the end (one height, one flux factor: 3 combinations of row y): the
/// options, the scatter plot and the progress bar show the job's result.
async fn small_search_runs_to_the_end(b: &Browser, s: &Server) {
    for (path, v) in [("vary.height", "10"), ("vary.flux_factor", "2")] {
        let sel = format!("input[data-path='{path}']");
        b.clear(&sel).await;
        b.type_text(&sel, v).await;
    }
    b.click("#optimise").await;
    b.wait_until(
        "['done','cancelled','failed'].includes(document.getElementById('optimise-run').dataset.state)",
        "the search to end",
        Duration::from_secs(240),
    )
    .await;
    let st = b
        .js(
            "const r = document.getElementById('optimise-run'); return [r.dataset.state, r.dataset.job];",
            vec![],
        )
        .await;
    assert_eq!(st[0], "done");
    let job: Value = s
        .get(&format!("/v1/jobs/{}", st[1].as_str().unwrap()))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let r = &job["result"];
    assert_eq!(r["total"], 3, "{r}");
    let top = r["top"].as_array().unwrap();
    assert!(!top.is_empty(), "the example has passing options: {r}");
    let spacings = shown(b, "#options-table [data-field='spacing']").await;
    assert_eq!(spacings.len(), top.len());
    for (o, (_, v, text)) in top.iter().zip(&spacings) {
        assert!(same_number(v.parse::<f64>().unwrap(), num(&o["spacing"])));
        assert_rounded(text, num(&o["spacing"]), "option spacing");
    }
    let circles = b
        .js(
            "return [document.querySelectorAll('svg.scatter circle').length, document.querySelectorAll('svg.scatter circle.front').length];",
            vec![],
        )
        .await;
    assert_eq!(
        circles[0].as_u64().unwrap() as usize,
        top.len() + r["pareto"].as_array().unwrap().len()
    );
    assert_eq!(
        circles[1].as_u64().unwrap() as usize,
        r["pareto"].as_array().unwrap().len()
    );
    let progress = b
        .js(
            "return document.getElementById('optimise-progress').value;",
            vec![],
        )
        .await;
    assert_eq!(progress, json!(1));
    b.screenshot(&shots_dir().join("1280x800-optimised.png"))
        .await;
}

/// The full example (27 combinations) with a fine sweep, cancelled while it runs: the page
/// and the job both say cancelled.
async fn full_search_is_cancelled(b: &Browser, s: &Server) {
    open(b, s, "optimise-two-lane").await;
    // a 0.05 m sweep instead of 2 m, refined to 0.01 m (the refinement must stay below the
    // step): forty times the layouts, so that the search still runs when the cancel arrives
    // in a release build too (the cancel stops it, so a debug build does not wait for them)
    let refine = "input[data-path='spacing.max.refine']";
    b.clear(refine).await;
    b.type_text(refine, "0.01").await;
    let step = "input[data-path='spacing.max.step']";
    b.clear(step).await;
    b.type_text(step, "0.05").await;
    b.click("#optimise").await;
    b.wait_until(
        "document.getElementById('optimise-run').dataset.state === 'running' && document.getElementById('optimise-run').dataset.job",
        "the search to start",
        WAIT,
    )
    .await;
    b.click("#optimise-cancel").await;
    b.wait_until(
        "['done','cancelled','failed'].includes(document.getElementById('optimise-run').dataset.state)",
        "the search to stop",
        WAIT,
    )
    .await;
    let st = b
        .js(
            "const r = document.getElementById('optimise-run'); return [r.dataset.state, r.dataset.job];",
            vec![],
        )
        .await;
    assert_eq!(st[0], "cancelled", "the page shows the cancelled job");
    let job: Value = s
        .get(&format!("/v1/jobs/{}", st[1].as_str().unwrap()))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(job["status"], "cancelled", "{job}");
    let summary = b.text("#optimise-summary").await;
    assert!(summary.starts_with("cancelled"), "{summary}");
}

#[tokio::test]
async fn downloads_scheme_report_and_scene() {
    let Some((chromium, driver)) = browser_or_skip("downloads_scheme_report_and_scene") else {
        return;
    };
    let _one = ONE_BROWSER.lock().await;
    let s = Server::start();
    let b = Browser::start(&chromium, &driver, 1280, 800).await;
    open(&b, &s, "residential-p-class").await;

    b.click("#dl-scheme").await;
    let file = b
        .downloaded("roadlux-scheme.json", Duration::from_secs(20))
        .await;
    let saved: Value = serde_json::from_slice(&file).unwrap();
    let mut kept = page_scheme(&b).await;
    kept.as_object_mut().unwrap().remove("include_grids");
    assert_eq!(saved, kept);
    assert_eq!(
        as_floats(&saved),
        as_floats(&http_support::example("residential-p-class")),
        "unchanged example"
    );

    // the report: downloaded when the server has POST /v1/report, else the button says so
    let has_report = s
        .post_json("/v1/report", &kept)
        .header("accept", "text/html")
        .send()
        .await
        .unwrap()
        .status()
        .as_u16()
        != 404;
    b.click("#dl-html").await;
    if has_report {
        let html = b
            .downloaded("roadlux-report.html", Duration::from_secs(60))
            .await;
        assert!(String::from_utf8_lossy(&html).contains("<html"));
    } else {
        b.wait_until(
            "/not available/.test(document.getElementById('download-note').textContent)",
            "the note that there is no report",
            WAIT,
        )
        .await;
        let disabled = b
            .js(
                "return document.getElementById('dl-html').disabled;",
                vec![],
            )
            .await;
        assert_eq!(disabled, json!(true));
    }

    b.click("#dl-radiance").await;
    let tar = b
        .downloaded("roadlux-radiance.tar", Duration::from_secs(60))
        .await;
    let direct = s
        .post_json("/v1/export/radiance", &kept)
        .send()
        .await
        .unwrap()
        .bytes()
        .await
        .unwrap();
    assert_eq!(tar, direct.to_vec(), "the page saves the API's archive");
    b.quit().await;
}
