//! POST /v1/photometry, GET /v1/photometry/{id}.

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::{IntoParams, ToSchema};

use crate::api::AppState;
use crate::api::dto::photometry::{PhotometrySummary, report_errors, summary};
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::{RawBody, decode_text, parse_json};
use crate::api::routes::evaluate::upload_permit;
use crate::api::service::StoredPhotometry;
use crate::api::store::content_id;
use crate::jobs::{CancelOnDrop, Ctl};
use crate::persist::BlobKind;
use crate::photometry::{self, ParseOptions};

/// Options of a raw-text upload.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct UploadQuery {
    /// Lamp tilt angle in application, degrees (-360 … 360), at which an IES TILT table's
    /// multiplying factor is applied (default: no factor applied).
    #[param(minimum = -360.0, maximum = 360.0)]
    pub tilt_angle: Option<f64>,
}

/// JSON form of an upload (Content-Type: application/json), for files that need a tilt file.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PhotometryUpload {
    /// The IES LM-63 or EULUMDAT file text.
    pub text: String,
    /// Contents of the tilt file named by `TILT=<file>` in an IES file.
    #[serde(default)]
    pub tilt_data: Option<String>,
    /// Lamp tilt angle in application, degrees, -360 … 360 (see the query parameter).
    #[serde(default)]
    #[schema(minimum = -360.0, maximum = 360.0)]
    pub tilt_angle: Option<f64>,
}

/// Upload an IES LM-63 or EULUMDAT file.
///
/// The body is the raw file text (any Content-Type except JSON; the format is detected from
/// the content), or JSON `{"text", "tilt_data"?, "tilt_angle"?}`. The id is the SHA-256 of the
/// bytes (plus tilt options when given), so uploading the same file again returns the same id
/// (200 instead of 201) and stores it once.
///
/// The store is bounded: at most 256 files and 64 MiB of parsed tables by default
/// (`ROADLUX_PHOTOMETRY_STORE_MAX`, `ROADLUX_PHOTOMETRY_STORE_BYTES`); the least recently used
/// file is evicted first, after which its id answers 404 and must be uploaded again.
#[utoipa::path(post, path = "/v1/photometry", tag = "photometry", params(UploadQuery),
    request_body(content(
        (String = "text/plain", example = json!("IESNA:LM-63-2002\n…")),
        (PhotometryUpload = "application/json"))),
    responses(
        (status = 201, description = "Stored", body = PhotometrySummary,
            headers(("Location" = String, description = "/v1/photometry/{id}"))),
        (status = 200, description = "Already stored (same content)", body = PhotometrySummary),
        (status = 400, description = "Malformed JSON (JSON form)", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy (uploads share them with POST /v1/evaluate); retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The file was rejected (`errors` lists each problem with its line), or a bad query parameter", body = Problem, content_type = "application/problem+json")))]
pub async fn upload(
    State(s): State<Arc<AppState>>,
    RawQuery(raw): RawQuery,
    headers: HeaderMap,
    RawBody(bytes): RawBody,
) -> Result<Response, ApiError> {
    let q = parse_query(raw.as_deref())?;
    let is_json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.to_ascii_lowercase().contains("json"));
    let (text, opts, id) = if is_json {
        let u: PhotometryUpload = parse_json(&bytes)?;
        if let Some(a) = u.tilt_angle.filter(|a| !(-360.0..=360.0).contains(a)) {
            return Err(ApiError::invalid(
                "The upload is not valid",
                vec![FieldError::new(
                    "tilt_angle",
                    format!("must be a number of degrees in -360 … 360, got {a}"),
                )],
            ));
        }
        let mut key = u.text.as_bytes().to_vec();
        if u.tilt_data.is_some() || u.tilt_angle.is_some() {
            key.extend_from_slice(
                format!(
                    "\0tilt_data={:?}\0tilt_angle={:?}",
                    u.tilt_data, u.tilt_angle
                )
                .as_bytes(),
            );
        }
        let opts = ParseOptions {
            tilt_data: u.tilt_data,
            tilt_angle_deg: u.tilt_angle,
        };
        (u.text, opts, content_id(&key))
    } else {
        let mut key = bytes.to_vec();
        if let Some(a) = q.tilt_angle {
            key.extend_from_slice(format!("\0tilt_angle={a:?}").as_bytes());
        }
        let opts = ParseOptions {
            tilt_data: None,
            tilt_angle_deg: q.tilt_angle,
        };
        (decode_text(&bytes), opts, content_id(&key))
    };
    let size = text.len();
    let one_line = newlines_stripped(&text);
    if !s.catalog.photometry.fits(size) {
        return Err(too_large_for_store(size, s.catalog.photometry.max_bytes()));
    }
    if let Some(found) = s.catalog.photometry.get(&id) {
        return Ok(answer(StatusCode::OK, &found.summary));
    }
    let id2 = id.clone();
    let blob = crate::api::durable::photometry_blob(&text, &opts);
    let ctl = Ctl::new();
    // Dropped with this future (time limit, client gone): the reader then stops.
    let _guard = CancelOnDrop(ctl.clone());
    let parsed = s
        .pool
        .run(Some(upload_permit(&s)?), move || {
            crate::cancel::with_flag(ctl.shared_flag(), || {
                photometry::parse(&text, &opts).map(|p| {
                    let sm = summary(id2, &p.photometry, &p.report);
                    (p.photometry, sm)
                })
            })
        })
        .await
        .map_err(|e| ApiError::internal(format!("the photometry reader failed: {e:?}")))?;
    match parsed {
        Ok((p, sm)) => {
            if let Err(n) = crate::api::finite::check(&sm) {
                return Err(ApiError::invalid(
                    "The photometry file was rejected",
                    vec![FieldError::new(
                        "body",
                        format!(
                            "the summary value {n}: the intensities are too large for a finite flux"
                        ),
                    )],
                )
                .kind("invalid-photometry"));
            }
            let entry = StoredPhotometry {
                photometry: Arc::new(p),
                summary: sm,
            };
            let held = entry.held_bytes();
            if !s.catalog.photometry.fits(held) {
                return Err(too_large_for_store(held, s.catalog.photometry.max_bytes()));
            }
            persist(&s, BlobKind::Photometry, &id, blob).await?;
            let ins = s.catalog.photometry.insert(id, held, || entry);
            let code = if ins.created {
                StatusCode::CREATED
            } else {
                StatusCode::OK
            };
            Ok(answer(code, &ins.value.summary))
        }
        Err(f) => {
            let mut e = ApiError::invalid(
                "The photometry file was rejected",
                report_errors(&f.report, ""),
            )
            .kind("invalid-photometry");
            if one_line {
                e.problem.detail = format!("{} {}", ONE_LINE_HINT, e.problem.detail);
            }
            Err(e)
        }
    }
}

/// Shortest single-line text taken for a whole file whose line breaks were lost: a real IES
/// or EULUMDAT file has dozens of lines (LDT: 42 header lines alone), a few hundred bytes.
const ONE_LINE_MIN_BYTES: usize = 200;

const ONE_LINE_HINT: &str = "The upload is a single line with no line break, but IES and \
    EULUMDAT files have one record per line: the newlines were probably stripped on the way \
    (curl --data does that; send the file with curl --data-binary @FILE).";

/// True for a text of several records run together on one line, as `curl --data @file`
/// sends a file (it drops CR and LF).
fn newlines_stripped(text: &str) -> bool {
    text.len() >= ONE_LINE_MIN_BYTES && !text.contains(['\n', '\r'])
}

/// Writes an upload to the durable store before it is acknowledged (503 when it cannot be).
pub(crate) async fn persist(
    s: &Arc<AppState>,
    kind: BlobKind,
    id: &str,
    blob: Vec<u8>,
) -> Result<(), ApiError> {
    if s.catalog.durable.is_none() {
        return Ok(());
    }
    let (st, id) = (s.clone(), id.to_string());
    match tokio::task::spawn_blocking(move || st.catalog.persist(kind, &id, &blob)).await {
        Ok(Ok(())) => Ok(()),
        r => {
            tracing::error!(result = ?r.map(|_| ()), "could not store an upload");
            Err(crate::api::routes::jobs::store_unavailable())
        }
    }
}

/// The upload's query: `tilt_angle`, a finite number of degrees; anything else is a 422
/// naming the parameter (an unknown parameter is refused rather than silently ignored).
fn parse_query(raw: Option<&str>) -> Result<UploadQuery, ApiError> {
    let mut q = UploadQuery { tilt_angle: None };
    let mut errors = Vec::new();
    for pair in raw.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
        let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
        match k {
            "tilt_angle" => match v.parse::<f64>() {
                Ok(a) if a.is_finite() && (-360.0..=360.0).contains(&a) => q.tilt_angle = Some(a),
                _ => errors.push(FieldError::new(
                    "tilt_angle",
                    format!(
                        "must be a number of degrees in -360 … 360, got \"{}\"",
                        short(v)
                    ),
                )),
            },
            _ => errors.push(FieldError::new(
                short(k),
                "unknown query parameter (only tilt_angle)",
            )),
        }
    }
    if errors.is_empty() {
        Ok(q)
    } else {
        Err(ApiError::invalid("Bad query parameters", errors))
    }
}

/// At most 64 characters of a client's text, for an error message.
fn short(s: &str) -> String {
    s.chars().take(64).collect()
}

fn too_large_for_store(bytes: usize, max: usize) -> ApiError {
    ApiError::new(
        StatusCode::PAYLOAD_TOO_LARGE,
        "body-too-large",
        "Photometry file too large for the store",
        format!("the file needs {bytes} bytes; the photometry store holds at most {max} bytes"),
    )
}

fn answer(code: StatusCode, sm: &PhotometrySummary) -> Response {
    let mut res = (code, Json(sm)).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/photometry/{}", sm.id)) {
        res.headers_mut().insert(header::LOCATION, v);
    }
    res
}

/// A stored photometry file's summary.
#[utoipa::path(get, path = "/v1/photometry/{id}", tag = "photometry",
    params(("id" = String, Path, description = "Id returned by POST /v1/photometry")),
    responses(
        (status = 200, description = "Summary", body = PhotometrySummary),
        (status = 404, description = "Unknown or evicted id", body = Problem, content_type = "application/problem+json")))]
pub async fn get_one(
    State(s): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<PhotometrySummary>, ApiError> {
    let (st, id2) = (s.clone(), id.clone());
    tokio::task::spawn_blocking(move || st.catalog.photometry_entry(&id2))
        .await
        .ok()
        .flatten()
        .map(|p| Json(p.summary.clone()))
        .ok_or_else(|| {
            ApiError::not_found(
                "Photometry",
                format!("no photometry with id \"{id}\"; it was never uploaded or has been evicted from the bounded store"),
            )
        })
}
