//! Pictures, CSV and reports: POST /v1/pictures/plan, POST /v1/pictures/observer-view,
//! POST /v1/csv, POST /v1/report, GET /v1/photometry/{id}/polar and /isocandela. The body is
//! the scheme of POST /v1/evaluate; the format is chosen by `Accept`. Bounded like evaluate:
//! the body limit, the request time limit (the work is cancelled), the evaluation slots and
//! the pool; bad parameters are 422 problem+json naming `query.<param>`.

use std::sync::Arc;

use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::IntoParams;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::api::AppState;
use crate::api::dto::scheme::SchemeRequest;
use crate::api::error::{ApiError, Problem};
use crate::api::extract::ApiJson;
use crate::api::pictures::{self, Format, PictureFailure};
use crate::api::routes::evaluate::busy;
use crate::jobs::{CancelOnDrop, Ctl, PoolError};
use crate::render::{polar, raster};

/// The routes of this module (merged into the API router).
pub fn router() -> OpenApiRouter<Arc<AppState>> {
    OpenApiRouter::new()
        .routes(routes!(plan))
        .routes(routes!(observer_view))
        .routes(routes!(csv))
        .routes(routes!(report))
        .routes(routes!(polar_curve))
        .routes(routes!(isocandela))
}

/// A binary or text body (documentation only).
#[derive(utoipa::ToSchema)]
#[schema(value_type = String, format = Binary)]
pub struct Picture(pub Vec<u8>);

/// The first of `offered` that `Accept` names (`*/*` and `type/*` match the first of their
/// kind; q-values are not weighed); no `Accept` = the first offered. 406 otherwise.
fn negotiate(headers: &HeaderMap, offered: &[(&str, Format)]) -> Result<Format, ApiError> {
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return Ok(offered[0].1);
    };
    for range in accept.split(',') {
        let m = range
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        if m.is_empty() {
            continue;
        }
        if m == "*/*" {
            return Ok(offered[0].1);
        }
        if let Some(t) = m.strip_suffix("/*")
            && let Some((_, f)) = offered
                .iter()
                .find(|(o, _)| o.starts_with(&format!("{t}/")))
        {
            return Ok(*f);
        }
        if let Some((_, f)) = offered.iter().find(|(o, _)| *o == m) {
            return Ok(*f);
        }
    }
    let names: Vec<&str> = offered.iter().map(|(o, _)| *o).collect();
    Err(ApiError::new(
        StatusCode::NOT_ACCEPTABLE,
        "not-acceptable",
        "No acceptable media type",
        format!(
            "Accept: {accept}; this resource is available as {}",
            names.join(", ")
        ),
    ))
}

fn answer(body: Vec<u8>, format: Format) -> Response {
    let mut res = (StatusCode::OK, body).into_response();
    res.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(format.media_type()),
    );
    res
}

/// Runs `f` on the pool with an evaluation slot; cancelled when the request is dropped.
async fn on_pool<F>(s: &Arc<AppState>, f: F) -> Result<Vec<u8>, ApiError>
where
    F: FnOnce(&AppState, &Ctl) -> Result<Vec<u8>, PictureFailure> + Send + 'static,
{
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(busy());
    };
    let ctl = Ctl::new();
    let _guard = CancelOnDrop(ctl.clone());
    let st = s.clone();
    match s.pool.run(Some(permit), move || f(&st, &ctl)).await {
        Ok(Ok(body)) => Ok(body),
        Ok(Err(PictureFailure::Invalid(errors))) => {
            Err(ApiError::invalid("The request is not valid", errors))
        }
        Ok(Err(PictureFailure::Cancelled)) => Err(ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "cancelled",
            "The work was cancelled",
            "the picture was stopped (the service is shutting down)",
        )),
        Ok(Err(PictureFailure::Internal(m))) => {
            tracing::error!(error = %m, "picture conversion failed");
            Err(ApiError::internal(format!(
                "the picture could not be made: {m}"
            )))
        }
        Err(PoolError::Panicked(m)) => {
            tracing::error!(panic = %m, "picture panicked");
            Err(ApiError::internal(
                "the picture failed unexpectedly; this is a bug, please report the scheme",
            ))
        }
        Err(PoolError::Lost) => Err(ApiError::internal("the calculation pool dropped the work")),
    }
}

/// Plan picture parameters.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlanQuery {
    /// Strip id (`profile[].id`).
    pub area: Option<String>,
    /// `luminance` (carriageways, per observer, cd/m²), `eh`, `ehs`, `esc_pos_x`, `esc_neg_x`,
    /// `ev_pos_x`, `ev_neg_x` (lx). Default `luminance`.
    pub quantity: Option<String>,
    /// Observer index in the carriageway's `observers` (luminance only); default: the one with
    /// the lowest Uo (`worst`).
    pub observer: Option<String>,
    /// `viridis` (default, perceptually uniform) or `classic` (stepped blue → red).
    pub colormap: Option<String>,
}

/// Plan view of one grid of the result: false colour per grid cell, isolines at round values
/// with labels, strips with ids and classes, luminaires with their street-side mark,
/// observers, scale bar, x/y arrows, legend (unit, min, max, mean) and a title with the
/// area's metrics. SVG by default, PNG (1.5 × the SVG's size) with `Accept: image/png`.
/// Grids over 100 000 points are refused (422 `query.area`).
#[utoipa::path(post, path = "/v1/pictures/plan", tag = "pictures", params(PlanQuery),
    request_body = SchemeRequest,
    responses(
        (status = 200, description = "The picture", content(
            (Picture = "image/svg+xml"), (Picture = "image/png"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "Accept names no offered type", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Over the time limit", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme or parameter (`query.area`, `query.quantity`, `query.observer`, `query.colormap`)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn plan(
    State(s): State<Arc<AppState>>,
    Query(q): Query<PlanQuery>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    let format = negotiate(
        &headers,
        &[("image/svg+xml", Format::Svg), ("image/png", Format::Png)],
    )?;
    let spec = pictures::plan_spec(
        q.area.as_deref(),
        q.quantity.as_deref(),
        q.observer.as_deref(),
        q.colormap.as_deref(),
    )
    .map_err(failure)?;
    let body = on_pool(&s, move |st, ctl| {
        let (p, parts) = pictures::evaluated_checked(&req, &st.catalog, &st.limits, ctl, |p| {
            crate::render::plan::check_size(&p.scheme, &spec)
        })?;
        pictures::plan(&p, &parts, &spec, format)
    })
    .await?;
    Ok(answer(body, format))
}

fn failure(f: PictureFailure) -> ApiError {
    match f {
        PictureFailure::Invalid(e) => ApiError::invalid("The request is not valid", e),
        PictureFailure::Cancelled => ApiError::internal("cancelled"),
        PictureFailure::Internal(m) => ApiError::internal(m),
    }
}

/// Observer view parameters.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ViewQuery {
    /// Carriageway id (`profile[].id`).
    pub area: Option<String>,
    /// Observer index; default the one with the lowest Uo.
    pub observer: Option<String>,
    /// Picture width, pixels (16 … 4096, default 640; width × height ≤ 4 194 304).
    pub width: Option<String>,
    /// Picture height, pixels (16 … 4096, default 360).
    pub height: Option<String>,
    /// Horizontal field of view, degrees (0.5 … 120, default 12).
    pub fov_deg: Option<String>,
}

/// The observer's view of the carriageway: each pixel's ray from the EN 13201-3 observer's
/// eye (at its position, 1.5 m high, 60 m before the field by default) to the road plane, L
/// there as the engine computes it (maintained, r at α = 1°). `image/png` (default): false
/// colour with legend; `image/vnd.radiance`: a Radiance RGBE picture of absolute luminance
/// (R = G = B = L/179, so `pvalue`/`falsecolor` read cd/m²), with its `VIEW=` in the header.
#[utoipa::path(post, path = "/v1/pictures/observer-view", tag = "pictures", params(ViewQuery),
    request_body = SchemeRequest,
    responses(
        (status = 200, description = "The picture", content(
            (Picture = "image/png"), (Picture = "image/vnd.radiance"))),
        (status = 406, description = "Accept names no offered type", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Over the time limit", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme or parameter (`query.area`, `query.observer`, `query.width`, `query.height`, `query.fov_deg`)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn observer_view(
    State(s): State<Arc<AppState>>,
    Query(q): Query<ViewQuery>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    let format = negotiate(
        &headers,
        &[
            ("image/png", Format::Png),
            ("image/vnd.radiance", Format::Hdr),
        ],
    )?;
    let spec = pictures::view_spec(
        q.area.as_deref(),
        q.observer.as_deref(),
        q.width.as_deref(),
        q.height.as_deref(),
        q.fov_deg.as_deref(),
    )
    .map_err(failure)?;
    let body = on_pool(&s, move |st, ctl| {
        let (p, parts) = pictures::evaluated_checked(&req, &st.catalog, &st.limits, ctl, |p| {
            crate::render::plan::strip_index(&p.scheme, &spec.area).map(|_| ())
        })?;
        pictures::observer_view(&p, &parts, &spec, format, ctl)
    })
    .await?;
    Ok(answer(body, format))
}

/// CSV of the result's grids: with `area`, the one grid of `quantity` (and `observer`);
/// without, every grid (luminance per observer, every strip's illuminances) as sections
/// opened by `# area=… quantity=… unit=…`, then the TI positions of every observer. Columns
/// `x_m,y_m,<quantity>_<unit>`; values in the JSON result's digits.
#[utoipa::path(post, path = "/v1/csv", tag = "pictures", params(PlanQuery),
    request_body = SchemeRequest,
    responses(
        (status = 200, description = "CSV", body = String, content_type = "text/csv"),
        (status = 408, description = "Over the time limit", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme or parameter", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn csv(
    State(s): State<Arc<AppState>>,
    Query(q): Query<PlanQuery>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    let format = negotiate(&headers, &[("text/csv", Format::Csv)])?;
    let spec = match q.area.as_deref() {
        None => None,
        Some(_) => Some(
            pictures::plan_spec(
                q.area.as_deref(),
                q.quantity.as_deref(),
                q.observer.as_deref(),
                None,
            )
            .map_err(failure)?,
        ),
    };
    let body = on_pool(&s, move |st, ctl| {
        let (p, parts) = pictures::evaluated(&req, &st.catalog, &st.limits, ctl)?;
        pictures::csv(&p, &parts, spec.as_ref())
    })
    .await?;
    Ok(answer(body, format))
}

/// The report of the scheme: summary per area, cross-section, luminaire table, photometry
/// with its polar curve, per area the criteria against the class with pass/fail, margins and
/// the worst observer, plan pictures and the observer's view, EN 13201-5 energy with its
/// assumptions, conventions, warnings and the roadlux version. `text/html` (default): one
/// self-contained page (inline SVG and CSS, A4 print rules); `application/pdf`: the same
/// content on A4 pages (text embedded with DejaVu Sans).
#[utoipa::path(post, path = "/v1/report", tag = "pictures",
    request_body = SchemeRequest,
    responses(
        (status = 200, description = "The report", content(
            (String = "text/html"), (Picture = "application/pdf"))),
        (status = 406, description = "Accept names no offered type", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Over the time limit", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy", body = Problem, content_type = "application/problem+json")))]
pub async fn report(
    State(s): State<Arc<AppState>>,
    headers: HeaderMap,
    ApiJson(req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    let format = negotiate(
        &headers,
        &[
            ("text/html", Format::Html),
            ("application/pdf", Format::Pdf),
        ],
    )?;
    let body = on_pool(&s, move |st, ctl| {
        let (p, parts) = pictures::evaluated(&req, &st.catalog, &st.limits, ctl)?;
        pictures::report(&p, &parts, format, ctl)
    })
    .await?;
    Ok(answer(body, format))
}

fn stored(s: &AppState, id: &str) -> Result<Arc<crate::photometry::Photometry>, ApiError> {
    s.catalog
        .photometry
        .get(id)
        .map(|p| p.photometry.clone())
        .ok_or_else(|| {
            ApiError::not_found(
                "Photometry",
                format!(
                    "no photometry with id \"{id}\"; it was never uploaded or has been evicted"
                ),
            )
        })
}

async fn photometry_picture(
    s: Arc<AppState>,
    id: String,
    headers: HeaderMap,
    draw: fn(&crate::photometry::Photometry) -> String,
) -> Result<Response, ApiError> {
    let format = negotiate(
        &headers,
        &[("image/svg+xml", Format::Svg), ("image/png", Format::Png)],
    )?;
    let p = stored(&s, &id)?;
    let body = on_pool(&s, move |_, _| {
        let svg = draw(&p);
        match format {
            Format::Png => Ok(raster::png(&svg, 1.5)?),
            _ => Ok(svg.into_bytes()),
        }
    })
    .await?;
    Ok(answer(body, format))
}

/// Polar intensity curve of uploaded photometry: C0–C180, C90–C270 and the plane of I_max,
/// rings in cd/klm of the reference flux (the lamp flux, or the luminaire flux for absolute
/// photometry) with the cd beside. SVG by default, PNG with `Accept: image/png`.
#[utoipa::path(get, path = "/v1/photometry/{id}/polar", tag = "photometry",
    params(("id" = String, Path, description = "Photometry id from POST /v1/photometry")),
    responses(
        (status = 200, description = "The curve", content((Picture = "image/svg+xml"), (Picture = "image/png"))),
        (status = 404, description = "Unknown or evicted id", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "Accept names no offered type", body = Problem, content_type = "application/problem+json")))]
pub async fn polar_curve(
    State(s): State<Arc<AppState>>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    photometry_picture(s, id, headers, polar::polar_svg).await
}

/// Isocandela diagram of uploaded photometry: I(C, γ) in false colour on C 0–360°, γ 0–180°,
/// with isocandela lines at round cd values.
#[utoipa::path(get, path = "/v1/photometry/{id}/isocandela", tag = "photometry",
    params(("id" = String, Path, description = "Photometry id from POST /v1/photometry")),
    responses(
        (status = 200, description = "The diagram", content((Picture = "image/svg+xml"), (Picture = "image/png"))),
        (status = 404, description = "Unknown or evicted id", body = Problem, content_type = "application/problem+json"),
        (status = 406, description = "Accept names no offered type", body = Problem, content_type = "application/problem+json")))]
pub async fn isocandela(
    State(s): State<Arc<AppState>>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    photometry_picture(s, id, headers, polar::isocandela_svg).await
}
