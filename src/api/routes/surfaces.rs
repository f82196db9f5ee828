//! GET /v1/surfaces, GET /v1/surfaces/{name}, POST /v1/surfaces.

use std::sync::Arc;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::AppState;
use crate::api::dto::surface::{SurfaceSummary, SurfaceTable, summary, table};
use crate::api::error::{ApiError, FieldError, Problem};
use crate::api::extract::{RawBody, decode_text};
use crate::api::routes::evaluate::upload_permit;
use crate::api::service::StoredSurface;
use crate::api::store::content_id;
use crate::jobs::{CancelOnDrop, Ctl};
use crate::persist::BlobKind;
use crate::surface;

/// The built-in tables.
#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct SurfaceList {
    pub surfaces: Vec<SurfaceSummary>,
}

/// Built-in road-surface tables (CIE R1–R4, C1, C2, W3, W4) with their descriptors.
#[utoipa::path(get, path = "/v1/surfaces", tag = "surfaces",
    responses((status = 200, description = "Built-in tables", body = SurfaceList)))]
pub async fn list() -> Json<SurfaceList> {
    let surfaces = surface::builtin_names()
        .iter()
        .filter_map(|n| surface::builtin(n))
        .map(|t| summary(&t, None))
        .collect();
    Json(SurfaceList { surfaces })
}

/// One table with its values: a built-in name (case-insensitive) or the id of an upload.
#[utoipa::path(get, path = "/v1/surfaces/{name}", tag = "surfaces",
    params(("name" = String, Path, description = "Built-in name (R3, C2 …) or upload id")),
    responses(
        (status = 200, description = "The table", body = SurfaceTable),
        (status = 404, description = "Unknown name or id", body = Problem, content_type = "application/problem+json")))]
pub async fn get_one(
    State(s): State<Arc<AppState>>,
    Path(name): Path<String>,
) -> Result<Json<SurfaceTable>, ApiError> {
    if let Some(t) = surface::builtin(&name) {
        return Ok(Json(table(&t, None)));
    }
    let (st, n2) = (s.clone(), name.clone());
    let found = tokio::task::spawn_blocking(move || st.catalog.surface_entry(&n2))
        .await
        .ok()
        .flatten();
    if let Some(u) = found {
        return Ok(Json(table(&u.table, Some(name))));
    }
    Err(ApiError::not_found(
        "Surface",
        format!(
            "no surface \"{name}\": built-in tables are {}; uploads are addressed by the id POST /v1/surfaces returned",
            surface::builtin_names().join(", ")
        ),
    ))
}

/// Upload an r-table: CSV (`tan_gamma\beta,…` header), a Radiance data file, or a DIALux
/// `RTable.v2` (.rtb) file; the format is detected from the content. The id is the SHA-256
/// of the bytes (re-uploading is idempotent). The store is bounded (128 tables, 16 MiB by
/// default; least recently used evicted).
#[utoipa::path(post, path = "/v1/surfaces", tag = "surfaces",
    request_body(content = String, content_type = "text/plain", description = "r-table file text"),
    responses(
        (status = 201, description = "Stored", body = SurfaceTable,
            headers(("Location" = String, description = "/v1/surfaces/{id}"))),
        (status = 200, description = "Already stored (same content)", body = SurfaceTable),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy (uploads share them with POST /v1/evaluate); retry after Retry-After seconds", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Not a readable r-table (with the line)", body = Problem, content_type = "application/problem+json")))]
pub async fn upload(
    State(s): State<Arc<AppState>>,
    RawBody(bytes): RawBody,
) -> Result<Response, ApiError> {
    let id = content_id(&bytes);
    let size = bytes.len();
    if !s.catalog.surfaces.fits(size) {
        return Err(ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "body-too-large",
            "r-table too large for the store",
            format!(
                "the file has {size} bytes; the surface store holds at most {} bytes",
                s.catalog.surfaces.max_bytes()
            ),
        ));
    }
    if let Some(u) = s.catalog.surfaces.get(&id) {
        return Ok(answer(StatusCode::OK, table(&u.table, Some(id))));
    }
    let text = decode_text(&bytes);
    let blob = bytes.to_vec();
    let ctl = Ctl::new();
    // Dropped with this future (time limit, client gone): the reader then stops.
    let _guard = CancelOnDrop(ctl.clone());
    let parsed = s
        .pool
        .run(Some(upload_permit(&s)?), move || {
            crate::cancel::with_flag(ctl.shared_flag(), || surface::parse(&text))
        })
        .await
        .map_err(|e| ApiError::internal(format!("the r-table reader failed: {e:?}")))?;
    match parsed {
        Ok(t) => {
            let entry = StoredSurface { table: Arc::new(t) };
            let held = entry.held_bytes();
            if !s.catalog.surfaces.fits(held) {
                return Err(ApiError::new(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    "body-too-large",
                    "r-table too large for the store",
                    format!(
                        "the parsed table holds {held} bytes; the surface store holds at most {} bytes",
                        s.catalog.surfaces.max_bytes()
                    ),
                ));
            }
            super::photometry::persist(&s, BlobKind::Surface, &id, blob).await?;
            let ins = s.catalog.surfaces.insert(id.clone(), held, || entry);
            let code = if ins.created {
                StatusCode::CREATED
            } else {
                StatusCode::OK
            };
            Ok(answer(code, table(&ins.value.table, Some(id))))
        }
        Err(e) => Err(ApiError::invalid(
            "The r-table was rejected",
            vec![FieldError {
                path: "body".into(),
                line: Some(e.line),
                message: e.message,
            }],
        )
        .kind("invalid-surface")),
    }
}

fn answer(code: StatusCode, t: SurfaceTable) -> Response {
    let loc = t.summary.id.clone().unwrap_or_default();
    let mut res = (code, Json(t)).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/surfaces/{loc}")) {
        res.headers_mut().insert(header::LOCATION, v);
    }
    res
}
