//! The offline commands `roadlux evaluate`, `roadlux optimise`, `roadlux export-radiance` and
//! `roadlux photometry`: the same conversions and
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
