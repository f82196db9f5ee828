//! POST /v1/surfaces/fit (a job) and the downloads of a stored table,
//! GET /v1/surfaces/{name}/csv and GET /v1/surfaces/{name}/radiance (docs/SURFACE-FIT.md).

use std::sync::Arc;

use axum::Extension;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use base64::Engine as _;
use serde_json::value::RawValue;

use crate::api::auth::Owner;
use crate::api::dto::fit::{
    FitImageUse, FitPlaneDto, FitReportDto, FitRequestDto, FitResidualDto, MAX_ALPHA_PLANES,
    MAX_FIT_IMAGES, MAX_SPOT_READINGS,
};
use crate::api::dto::jobs::JobAccepted;
use crate::api::dto::scheme::Resolver;
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::ApiJson;
use crate::api::routes::jobs::{submit_kind, to_json};
use crate::api::service::{self, StoredSurface};
use crate::api::store::content_id;
use crate::api::{AppState, JobResult};
use crate::fit::image::{parse_view, read_hdr, readings_from_image};
use crate::fit::{FitError, FitRequest, MAX_READINGS, Prior, Reading, fit};
use crate::jobs::Ctl;
use crate::persist::{BlobKind, JobKind};
use crate::scheme::{Scheme, State as InstallState, StripKind};
use crate::surface::{self, Surface};

/// Fit a road surface's r-table from calibrated HDR pictures (or luminance-meter readings).
///
/// JSON (pictures base64 inside it, within the body limit, 4 MiB by default): the scheme as it
/// was when measured, the carriageway, up to 16 Radiance pictures (RGBE or XYZE; EXPOSURE is
/// divided out; luminance = 179 × (0.265 R + 0.670 G + 0.065 B)) each with its `-vtv` view
/// (default: its `VIEW=` line) and an optional mask, and/or spot readings. Every pixel whose
/// ray meets the carriageway is a reading; readings go to the nearest requested α plane. The
/// pictures and views are checked before the job is accepted: not a picture, a truncated one,
/// a bad view, a view that misses the road or too few road pixels is 422 naming
/// `images[i]…`. The job's result is the fit report; the fitted table is stored like an
/// upload and its id is usable as `surface` in any scheme. A fit whose data decide no cell of
/// a plane fails with 422 `uninformative-fit` naming the plane (no table is made). Progress:
/// readings made, then planes solved. DELETE /v1/jobs/{id} cancels.
#[utoipa::path(post, path = "/v1/surfaces/fit", tag = "surfaces",
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes retries safe: the same key and request give the same job. 1–255 visible ASCII characters (422 otherwise)", pattern = r"^[!-~]{1,255}$")),
    request_body = FitRequestDto,
    responses(
        (status = 202, description = "Accepted; the result (GET /v1/jobs/{id}) is a FitReportDto", body = JobAccepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme, picture, view or readings (the path names the part)", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Job queue full; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, validation slots busy, or the store unavailable", body = Problem, content_type = "application/problem+json")))]
pub async fn submit_fit(
    State(s): State<Arc<AppState>>,
    Extension(owner): Extension<Owner>,
    headers: HeaderMap,
    ApiJson(body): ApiJson<Box<RawValue>>,
) -> Result<Response, ApiError> {
    submit_kind(s, JobKind::Fit, owner, &headers, body).await
}

/// A validated fit: the scheme, the engine request with every reading, and what the report
/// needs about where the readings came from.
pub struct FitPlan {
    scheme: Scheme,
    request: FitRequest,
    carriageway: String,
    images: Vec<FitImageUse>,
    /// Per picture: the pixel (row-major index) of each of its readings.
    pixels: Vec<Vec<usize>>,
    spots: usize,
    name: String,
}

fn invalid(path: impl Into<String>, message: impl Into<String>) -> ApiError {
    ApiError::invalid(
        "The fit request is not valid",
        vec![FieldError::new(path, message)],
    )
    .kind("invalid-fit")
}

/// Validates a fit request: the scheme, the carriageway, every picture (decoded, its view
/// parsed, its road pixels made readings), the spots and the options (blocking: pool work).
pub fn prepare_fit(
    req: &FitRequestDto,
    catalog: &dyn Resolver,
    limits: &crate::config::Limits,
) -> Result<FitPlan, ApiError> {
    if req.images.len() > MAX_FIT_IMAGES {
        return Err(invalid(
            "images",
            format!("{} pictures; at most {MAX_FIT_IMAGES}", req.images.len()),
        ));
    }
    if req.readings.len() > MAX_SPOT_READINGS {
        return Err(invalid(
            "readings",
            format!(
                "{} readings; at most {MAX_SPOT_READINGS}",
                req.readings.len()
            ),
        ));
    }
    if req.alpha_planes.len() > MAX_ALPHA_PLANES {
        return Err(invalid(
            "alpha_planes",
            format!("at most {MAX_ALPHA_PLANES} planes"),
        ));
    }
    if req.images.is_empty() && req.readings.is_empty() {
        return Err(invalid(
            "images",
            "give at least one picture (images) or spot readings (readings)",
        ));
    }
    let prepared = service::prepare(&req.scheme, catalog, limits)
        .map_err(|e| ApiError::invalid("The scheme is not valid", prefixed("scheme", e)))?;
    let scheme = prepared.scheme;
    let cw = carriageway_index(&scheme, req.carriageway.as_deref())?;
    // spots first: the engine's `readings[i]` is then the request's `readings[i]`
    let mut readings: Vec<Reading> = req
        .readings
        .iter()
        .map(|r| Reading {
            eye: r.eye,
            point: r.point,
            luminance: r.luminance,
        })
        .collect();
    let (mut images, mut pixels) = (Vec::new(), Vec::new());
    for (i, im) in req.images.iter().enumerate() {
        let (rs, px, used) = image_readings(&scheme, cw, im, i)?;
        if readings.len() + rs.len() > MAX_READINGS {
            return Err(invalid(
                format!("images[{i}]"),
                format!(
                    "the pictures give more than {MAX_READINGS} road pixels; use smaller pictures or masks"
                ),
            ));
        }
        images.push(FitImageUse {
            first_reading: readings.len(),
            ..used
        });
        readings.extend(rs);
        pixels.push(px);
    }
    let mut request = FitRequest::new(cw, readings);
    request.alpha_planes_deg = req.alpha_planes.clone();
    if let Some(v) = req.smoothness {
        request.smoothness = v;
    }
    if let Some(v) = req.prior_weight {
        request.prior_weight = v;
    }
    request.state = match req.state.as_deref() {
        None | Some("maintained") => InstallState::Maintained,
        Some("initial") => InstallState::Initial,
        Some(o) => {
            return Err(invalid(
                "state",
                format!("`{o}`: `maintained` or `initial`"),
            ));
        }
    };
    if let Some(p) = &req.prior {
        request.prior = match catalog.surface(p) {
            Some(Surface::Table(t)) => Prior::Table(Box::new((*t).clone())),
            _ => {
                return Err(invalid(
                    "prior",
                    format!(
                        "no r-table \"{p}\": a built-in name ({}) or an upload id",
                        surface::builtin_names().join(", ")
                    ),
                ));
            }
        };
    }
    crate::fit::check_inputs(&scheme, &request).map_err(|e| match e {
        FitError::Input { path, message } => invalid(path, message),
        other => invalid("readings", other.to_string()),
    })?;
    let name = req.name.clone().unwrap_or_else(|| "fitted".into());
    if name.len() > 200 || name.contains(['\n', '\r']) {
        return Err(invalid("name", "one line of at most 200 bytes"));
    }
    Ok(FitPlan {
        carriageway: scheme.strips[cw].id.clone(),
        scheme,
        request,
        images,
        pixels,
        spots: req.readings.len(),
        name,
    })
}

fn prefixed(prefix: &str, errors: Vec<FieldError>) -> Vec<FieldError> {
    errors
        .into_iter()
        .map(|mut e| {
            e.path = if e.path.is_empty() {
                prefix.to_string()
            } else {
                format!("{prefix}.{}", e.path)
            };
            e
        })
        .collect()
}

fn carriageway_index(scheme: &Scheme, id: Option<&str>) -> Result<usize, ApiError> {
    let found = scheme
        .strips
        .iter()
        .position(|s| s.kind == StripKind::Carriageway && id.is_none_or(|want| s.id == want));
    found.ok_or_else(|| match id {
        Some(want) => invalid(
            "carriageway",
            format!("no carriageway \"{want}\" in the scheme's profile"),
        ),
        None => invalid("carriageway", "the scheme has no carriageway"),
    })
}

/// One picture's readings, every failure named `images[i].hdr` / `.view` / `.mask`.
fn image_readings(
    scheme: &Scheme,
    cw: usize,
    im: &crate::api::dto::fit::FitImageDto,
    i: usize,
) -> Result<(Vec<Reading>, Vec<usize>, FitImageUse), ApiError> {
    let decode = |field: &str, text: &str| -> Result<Vec<u8>, ApiError> {
        let t = text.trim_end_matches('=');
        base64::engine::general_purpose::STANDARD_NO_PAD
            .decode(t)
            .map_err(|e| invalid(format!("images[{i}].{field}"), format!("not base64: {e}")))
    };
    let named = |field: &str, e: crate::fit::image::ImageError| {
        invalid(format!("images[{i}].{field}"), e.to_string())
    };
    let pic = read_hdr(&decode("hdr", &im.hdr)?).map_err(|e| named("hdr", e))?;
    let mask = match &im.mask {
        Some(m) => Some(read_hdr(&decode("mask", m)?).map_err(|e| named("mask", e))?),
        None => None,
    };
    let view_text = match (&im.view, &pic.view) {
        (Some(v), _) => v.clone(),
        (None, Some(v)) => v.clone(),
        (None, None) => {
            return Err(invalid(
                format!("images[{i}].view"),
                "the picture has no VIEW= line: give the camera as `view`",
            ));
        }
    };
    let view = parse_view(&view_text).map_err(|e| named("view", e))?;
    let (rs, px, c) = readings_from_image(scheme, cw, &pic, &view, mask.as_ref())
        .map_err(|e| named(if e.part == "mask" { "mask" } else { "view" }, e))?;
    let used = FitImageUse {
        width: pic.width,
        height: pic.height,
        exposure: pic.exposure,
        on_road_plane: c.on_road_plane,
        on_carriageway: c.on_carriageway,
        used: c.used,
        first_reading: 0,
    };
    Ok((rs, px, used))
}

/// The fit of a plan: the report (its `surface` the content id of the CSV), the table and
/// its CSV bytes (what is stored). Progress: 1 of 2 when the fit starts, 2 when it ends.
// The error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
pub fn fit_plan(
    plan: &FitPlan,
    ctl: &Ctl,
) -> Result<(FitReportDto, Arc<surface::RTable>, Vec<u8>), Problem> {
    ctl.set_total(2);
    ctl.done_counter()
        .store(1, std::sync::atomic::Ordering::Relaxed);
    let rep = fit(&plan.scheme, &plan.request, ctl.cancel_flag()).map_err(|e| fit_problem(&e))?;
    let mut table = rep.table.clone();
    table.name = plan.name.clone();
    table.provenance = format!(
        "fitted by roadlux from {} pictures and {} spot readings on carriageway {}",
        plan.images.len(),
        plan.spots,
        plan.carriageway
    );
    let blob = surface::write_csv(&table).into_bytes();
    let id = content_id(&blob);
    ctl.done_counter()
        .store(2, std::sync::atomic::Ordering::Relaxed);
    Ok((report(plan, &rep, id), Arc::new(table), blob))
}

/// Runs a fit job: the fit, the table stored like an upload, the report.
// The error is stored as the job's problem document; its size does not matter here.
#[allow(clippy::result_large_err)]
pub fn run_fit(st: &AppState, plan: &FitPlan, ctl: &Ctl) -> Result<JobResult, Problem> {
    let (rep, table, blob) = fit_plan(plan, ctl)?;
    let id = rep.surface.clone();
    st.catalog
        .persist(BlobKind::Surface, &id, &blob)
        .map_err(|e| {
            *ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "store-unavailable",
                "The store is unavailable",
                format!("the fitted table could not be stored: {}", e.0),
            )
            .problem
        })?;
    st.catalog
        .surfaces
        .insert(id, blob.len(), || StoredSurface { table });
    to_json(&rep)
}

fn fit_problem(e: &FitError) -> Problem {
    let (kind, title, path) = match e {
        FitError::Input { path, .. } => {
            ("invalid-fit", "The fit request is not valid", path.clone())
        }
        FitError::TooFewReadings { .. } => {
            ("too-few-readings", "Too few readings", "readings".into())
        }
        FitError::Uninformative { .. } => (
            "uninformative-fit",
            "The data decide no cell of the table",
            "alpha_planes".into(),
        ),
        FitError::Cancelled => {
            return *ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "cancelled",
                "Cancelled",
                "the job was cancelled",
            )
            .problem;
        }
    };
    let mut msg = e.to_string();
    if matches!(e, FitError::Uninformative { .. }) {
        msg.push_str("; every cell of the plane is unconstrained");
    }
    *ApiError::invalid(title, vec![FieldError::new(path, msg)])
        .kind(kind)
        .problem
}

fn report(plan: &FitPlan, rep: &crate::fit::FitReport, id: String) -> FitReportDto {
    let nb = rep.beta.len();
    let locate = |reading: usize| -> (Option<usize>, Option<[usize; 2]>) {
        for (k, im) in plan.images.iter().enumerate() {
            if (im.first_reading..im.first_reading + im.used).contains(&reading) {
                let p = plan.pixels[k][reading - im.first_reading];
                return (Some(k), Some([p % im.width, p / im.width]));
            }
        }
        (None, None)
    };
    let planes = rep
        .planes
        .iter()
        .map(|p| {
            let d = &p.descriptors;
            let opt = |v: f64| v.is_finite().then_some(v);
            FitPlaneDto {
                alpha_deg: p.alpha_deg,
                readings_used: p.readings_used,
                r: p.r.chunks(nb).map(<[f64]>::to_vec).collect(),
                constrained: p.constrained.chunks(nb).map(<[bool]>::to_vec).collect(),
                constrained_cells: p.constrained.iter().filter(|&&c| c).count(),
                unconstrained: p
                    .constrained
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| !**c)
                    .map(|(k, _)| [rep.tan_eps[k / nb], rep.beta[k % nb]])
                    .collect(),
                prior: p.prior_name.clone(),
                prior_scale: p.prior_scale,
                rms_relative: p.rms_relative,
                worst: p
                    .worst
                    .iter()
                    .map(|w| {
                        let (image, pixel) = locate(w.reading);
                        FitResidualDto {
                            reading: w.reading,
                            image,
                            pixel,
                            measured: w.measured,
                            fitted: w.fitted,
                            relative: w.relative,
                        }
                    })
                    .collect(),
                q0: d.q0,
                s1: opt(d.s1),
                s2: opt(d.s2),
                class: d.class.map(String::from),
            }
        })
        .collect();
    FitReportDto {
        surface: id,
        carriageway: plan.carriageway.clone(),
        images: plan.images.clone(),
        spot_readings: plan.spots,
        tan_eps: rep.tan_eps.clone(),
        beta: rep.beta.clone(),
        planes,
    }
}

/// A stored or built-in table as our CSV (r × 10⁴; an `# alpha:` block per plane).
#[utoipa::path(get, path = "/v1/surfaces/{name}/csv", tag = "surfaces",
    params(("name" = String, Path, description = "Built-in name or upload / fit id")),
    responses(
        (status = 200, description = "The table as CSV", body = String, content_type = "text/csv"),
        (status = 404, description = "Unknown name or id", body = Problem, content_type = "application/problem+json")))]
pub async fn download_csv(
    State(s): State<Arc<AppState>>,
    Path(name): Path<String>,
) -> Result<Response, ApiError> {
    let t = lookup(&s, name).await?;
    Ok((
        [(header::CONTENT_TYPE, "text/csv; charset=utf-8")],
        surface::write_csv(&t),
    )
        .into_response())
}

/// A stored or built-in table as a Radiance data file for `plasdata` (axes tan ε, β; with
/// several α planes 3-D: α, tan ε, β; values r × 10⁴), as the scene export writes it.
#[utoipa::path(get, path = "/v1/surfaces/{name}/radiance", tag = "surfaces",
    params(("name" = String, Path, description = "Built-in name or upload / fit id")),
    responses(
        (status = 200, description = "The Radiance data file", body = String, content_type = "text/plain"),
        (status = 404, description = "Unknown name or id", body = Problem, content_type = "application/problem+json")))]
pub async fn download_radiance(
    State(s): State<Arc<AppState>>,
    Path(name): Path<String>,
) -> Result<Response, ApiError> {
    let t = lookup(&s, name).await?;
    Ok((
        [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
        crate::radiance::rtable::rtable_data_file(&t),
    )
        .into_response())
}

async fn lookup(s: &Arc<AppState>, name: String) -> Result<Arc<surface::RTable>, ApiError> {
    if let Some(t) = surface::builtin(&name) {
        return Ok(t);
    }
    let (st, n2) = (s.clone(), name.clone());
    let found = tokio::task::spawn_blocking(move || st.catalog.surface_entry(&n2))
        .await
        .ok()
        .flatten();
    found.map(|u| u.table.clone()).ok_or_else(|| {
        ApiError::not_found(
            "Surface",
            format!("no surface \"{name}\": a built-in name or the id an upload or fit returned"),
        )
    })
}
