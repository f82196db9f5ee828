//! The offline commands `roadlux evaluate`, `roadlux optimise`, `roadlux export-radiance`,
//! `roadlux fit-surface` and `roadlux photometry`: the same conversions and
//! engine calls as the HTTP routes, without a server. Output is JSON on stdout; bad input gives
//! the same problem document as the API on stderr and a non-zero exit.

use std::io::Read;

use crate::api::dto::photometry::{IssueDto, PhotometryReport, summary};
use crate::api::dto::scheme::SchemeRequest;
use crate::api::error::ApiError;
use crate::api::extract::{decode_text, parse_json};
use crate::api::service::{self, Catalog, EvalFailure};
use crate::api::store::content_id;
use crate::config::Limits;
use crate::jobs::Ctl;
use crate::photometry::{self, ParseOptions};

fn read_input(path: &str) -> Result<Vec<u8>, String> {
    if path == "-" {
        let mut buf = Vec::new();
        std::io::stdin()
            .read_to_end(&mut buf)
            .map_err(|e| format!("cannot read standard input: {e}"))?;
        Ok(buf)
    } else {
        std::fs::read(path).map_err(|e| format!("cannot read {path}: {e}"))
    }
}

fn problem_text(e: ApiError) -> String {
    serde_json::to_string_pretty(&*e.problem).unwrap_or_else(|_| e.problem.detail.clone())
}

/// `roadlux evaluate FILE`: the result JSON (pretty), or the problem for bad input.
/// Photometry must be inline (`{"ies": …}` / `{"ldt": …}`): there is no store offline.
pub fn evaluate(path: &str, limits: &Limits) -> Result<String, String> {
    limits.check()?;
    let bytes = read_input(path)?;
    let req: SchemeRequest = parse_json(&bytes).map_err(problem_text)?;
    let catalog = Catalog::new(limits);
    match service::evaluate(&req, &catalog, limits, &Ctl::new()) {
        Ok(r) => serde_json::to_string_pretty(&r).map_err(|e| e.to_string()),
        Err(EvalFailure::Invalid(errors)) => Err(problem_text(ApiError::invalid(
            "The scheme is not valid",
            errors,
        ))),
        Err(EvalFailure::Cancelled) => Err("evaluation cancelled".into()),
    }
}

/// `roadlux export-radiance FILE DIR`: writes the Radiance scene of the scheme into `DIR`
/// (created if needed; existing files of the same names are replaced) and returns a JSON
/// summary (directory, files). A bad scheme gives the same problem document as
/// `roadlux evaluate` (and POST /v1/export/radiance).
pub fn export_radiance(path: &str, dir: &str, limits: &Limits) -> Result<String, String> {
    limits.check()?;
    let bytes = read_input(path)?;
    let req: SchemeRequest = parse_json(&bytes).map_err(problem_text)?;
    let catalog = Catalog::new(limits);
    let files = service::export_radiance(&req, &catalog, limits)
        .map_err(|errors| problem_text(ApiError::invalid("The scheme is not valid", errors)))?;
    crate::radiance::write_files(std::path::Path::new(dir), &files)
        .map_err(|e| format!("cannot write the scene into {dir}: {e}"))?;
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    serde_json::to_string_pretty(&serde_json::json!({
        "directory": dir,
        "run": format!("sh {dir}/run.sh"),
        "files": names,
    }))
    .map_err(|e| e.to_string())
}

/// `roadlux optimise FILE`: the optimisation result JSON (same request and result as
/// POST /v1/jobs/optimise), run in this process on all cores; bad input gives the same
/// problem document as the API.
pub fn optimise(path: &str, limits: &Limits) -> Result<String, String> {
    limits.check()?;
    let bytes = read_input(path)?;
    let req: crate::api::dto::optimise::OptimiseRequest =
        parse_json(&bytes).map_err(problem_text)?;
    let catalog = Catalog::new(limits);
    let plan = crate::api::optimise_service::prepare_optimise(&req, &catalog, limits)
        .map_err(problem_text)?;
    let result = crate::api::optimise_service::run_optimise(&plan, &Ctl::new());
    serde_json::to_string_pretty(&result).map_err(|e| e.to_string())
}

/// `roadlux photometry FILE`: summary and validation report as JSON; a rejected file prints
/// the report too, and exits non-zero.
pub fn photometry(path: &str) -> Result<String, String> {
    let bytes = read_input(path)?;
    let text = decode_text(&bytes);
    let pretty = |r: &PhotometryReport| serde_json::to_string_pretty(r).unwrap_or_default();
    match photometry::parse(&text, &ParseOptions::default()) {
        Ok(p) => Ok(pretty(&PhotometryReport {
            ok: true,
            summary: Some(summary(content_id(&bytes), &p.photometry, &p.report)),
            errors: vec![],
            warnings: p.report.warnings.iter().map(IssueDto::from).collect(),
        })),
        Err(f) => Err(pretty(&PhotometryReport {
            ok: false,
            summary: None,
            errors: f.report.errors.iter().map(IssueDto::from).collect(),
            warnings: f.report.warnings.iter().map(IssueDto::from).collect(),
        })),
    }
}

/// `roadlux fit-surface FILE [--image PICTURE]… [--csv OUT] [--radiance OUT]`: the fit
/// report JSON of the request in FILE (the body of POST /v1/surfaces/fit), with each
/// `--image` file added to its pictures (the view from the picture's VIEW= line); the fitted
/// table is written as our CSV and/or a Radiance data file when asked. Bad input gives the
/// same problem document as the API.
pub fn fit_surface(
    path: &str,
    images: &[String],
    csv: Option<&str>,
    radiance: Option<&str>,
    limits: &Limits,
) -> Result<String, String> {
    use base64::Engine as _;
    limits.check()?;
    let bytes = read_input(path)?;
    let mut req: crate::api::dto::fit::FitRequestDto = parse_json(&bytes).map_err(problem_text)?;
    for p in images {
        let b = std::fs::read(p).map_err(|e| format!("cannot read {p}: {e}"))?;
        req.images.push(crate::api::dto::fit::FitImageDto {
            hdr: base64::engine::general_purpose::STANDARD.encode(b),
            view: None,
            mask: None,
        });
    }
    let catalog = Catalog::new(limits);
    let plan =
        crate::api::routes::fit::prepare_fit(&req, &catalog, limits).map_err(problem_text)?;
    let (rep, table, blob) = crate::api::routes::fit::fit_plan(&plan, &Ctl::new())
        .map_err(|p| serde_json::to_string_pretty(&p).unwrap_or_else(|_| p.detail.clone()))?;
    if let Some(out) = csv {
        std::fs::write(out, &blob).map_err(|e| format!("cannot write {out}: {e}"))?;
    }
    if let Some(out) = radiance {
        std::fs::write(out, crate::radiance::rtable::rtable_data_file(&table))
            .map_err(|e| format!("cannot write {out}: {e}"))?;
    }
    serde_json::to_string_pretty(&rep).map_err(|e| e.to_string())
}

fn picture_problem(f: crate::api::pictures::PictureFailure) -> String {
    use crate::api::pictures::PictureFailure;
    match f {
        PictureFailure::Invalid(errors) => {
            problem_text(ApiError::invalid("The request is not valid", errors))
        }
        PictureFailure::Cancelled => "cancelled".into(),
        PictureFailure::Internal(m) => format!("internal error: {m}"),
    }
}

fn format_of(out: &str) -> Option<crate::api::pictures::Format> {
    use crate::api::pictures::Format;
    let ext = std::path::Path::new(out)
        .extension()?
        .to_str()?
        .to_ascii_lowercase();
    Some(match ext.as_str() {
        "svg" => Format::Svg,
        "png" => Format::Png,
        "hdr" | "pic" => Format::Hdr,
        "csv" => Format::Csv,
        "html" | "htm" => Format::Html,
        "pdf" => Format::Pdf,
        _ => return None,
    })
}

/// `roadlux report SCHEME -o report.pdf|report.html`: the report of POST /v1/report.
pub fn report(path: &str, out: &str, limits: &Limits) -> Result<String, String> {
    use crate::api::pictures::{self, Format};
    limits.check()?;
    let format = match format_of(out) {
        Some(f @ (Format::Pdf | Format::Html)) => f,
        _ => return Err(format!("{out}: the report is written as .pdf or .html")),
    };
    let bytes = read_input(path)?;
    let req: SchemeRequest = parse_json(&bytes).map_err(problem_text)?;
    let catalog = Catalog::new(limits);
    let ctl = Ctl::new();
    let (p, parts) = pictures::evaluated(&req, &catalog, limits, &ctl).map_err(picture_problem)?;
    let body = pictures::report(&p, &parts, format, &ctl).map_err(picture_problem)?;
    std::fs::write(out, &body).map_err(|e| format!("cannot write {out}: {e}"))?;
    Ok(format!(
        "{{\"written\": {:?}, \"bytes\": {}}}",
        out,
        body.len()
    ))
}

/// What `roadlux picture` draws.
pub struct PictureArgs<'a> {
    pub area: &'a str,
    pub quantity: Option<&'a str>,
    pub observer: Option<&'a str>,
    pub colormap: Option<&'a str>,
    pub width: Option<&'a str>,
    pub height: Option<&'a str>,
    pub fov_deg: Option<&'a str>,
}

/// `roadlux picture SCHEME --area A --quantity Q -o out.svg|.png|.hdr|.csv`: the plan
/// picture (svg, png), the grid's CSV, or with `--quantity view` (or `.hdr`) the observer's
/// view (png, hdr), as the /v1/pictures routes draw them.
pub fn picture(
    path: &str,
    out: &str,
    a: &PictureArgs<'_>,
    limits: &Limits,
) -> Result<String, String> {
    use crate::api::pictures::{self, Format};
    limits.check()?;
    let format = format_of(out).ok_or_else(|| format!("{out}: write .svg, .png, .hdr or .csv"))?;
    let bytes = read_input(path)?;
    let req: SchemeRequest = parse_json(&bytes).map_err(problem_text)?;
    let catalog = Catalog::new(limits);
    let ctl = Ctl::new();
    let view = a.quantity == Some("view") || format == Format::Hdr;
    let body = if view {
        if !matches!(format, Format::Png | Format::Hdr) {
            return Err(format!(
                "{out}: the observer's view is written as .png or .hdr"
            ));
        }
        let spec = pictures::view_spec(Some(a.area), a.observer, a.width, a.height, a.fov_deg)
            .map_err(picture_problem)?;
        let (p, parts) =
            pictures::evaluated(&req, &catalog, limits, &ctl).map_err(picture_problem)?;
        pictures::observer_view(&p, &parts, &spec, format, &ctl).map_err(picture_problem)?
    } else {
        let spec = pictures::plan_spec(Some(a.area), a.quantity, a.observer, a.colormap)
            .map_err(picture_problem)?;
        let (p, parts) =
            pictures::evaluated(&req, &catalog, limits, &ctl).map_err(picture_problem)?;
        match format {
            Format::Svg | Format::Png => pictures::plan(&p, &parts, &spec, format),
            Format::Csv => pictures::csv(&p, &parts, Some(&spec)),
            _ => return Err(format!("{out}: a plan is written as .svg, .png or .csv")),
        }
        .map_err(picture_problem)?
    };
    std::fs::write(out, &body).map_err(|e| format!("cannot write {out}: {e}"))?;
    Ok(format!(
        "{{\"written\": {:?}, \"bytes\": {}}}",
        out,
        body.len()
    ))
}
