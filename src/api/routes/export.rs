//! POST /v1/export/radiance: one scheme as a Radiance scene, answered as a tar archive (issue 7).

use std::sync::Arc;

use axum::extract::State;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

use crate::api::AppState;
use crate::api::dto::scheme::SchemeRequest;
use crate::api::error::{ApiError, Problem};
use crate::api::extract::ApiJson;
use crate::api::routes::evaluate::busy;
use crate::api::service::{self, RADIANCE_ARCHIVE_ROOT};
use crate::jobs::PoolError;
use crate::radiance;

/// The archive body of the 200 answer (documentation only: binary, `application/x-tar`).
#[derive(utoipa::ToSchema)]
#[schema(value_type = String, format = Binary)]
pub struct TarArchive(pub Vec<u8>);

/// Export a scheme as a Radiance scene (an uncompressed POSIX tar archive).
///
/// The body is the same scheme as for POST /v1/evaluate and is validated the same way: a
/// photometry, surface or class error is the same 422 with the JSON path of each bad field.
/// The archive unpacks into `roadlux-radiance/`: `road.rad` (one polygon per strip; r-table
/// carriageways as `plasdata` over `surfaces/*.dat`, values r × 10⁴ on the axes tan ε and β in
/// degrees, with the corrected angle file `road_rtable.cal`; other strips Lambertian, ρ = 0.2
/// unless they have a surface), `photometry/*.dat` (intensities in cd on C, γ in degrees) and
/// `photometry/*.ies` (the same tables as full 0–360° LM-63-2002 files), `luminaire.cal`,
/// `luminaires/*.rad`, `points/*.pts` (grid points in m with their view or normal directions),
/// `views/*.vf`, `manifest.txt` and `run.sh`. `sh run.sh` (Radiance's rtrace, oconv and rcalc
/// on PATH) computes with direct light only (`-ab 0`) the engine's maintained luminance grids
/// (cd/m²) per observer and illuminance grids (lx), written to `results/<run>.txt` as
/// `x y value` in the engine's order. Lengths are m, angles degrees.
///
/// The work runs on the calculation pool and shares the evaluation slots of POST /v1/evaluate
/// (503 with Retry-After when all are busy).
#[utoipa::path(post, path = "/v1/export/radiance", tag = "export",
    request_body = SchemeRequest,
    responses(
        (status = 200, description = "The scene as a POSIX ustar archive (Content-Disposition: attachment; filename=\"roadlux-radiance.tar\")",
            body = TarArchive, content_type = "application/x-tar"),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 408, description = "Over the time limit", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid scheme; `errors` gives the JSON path of each bad field", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "All evaluation slots busy; retry after Retry-After seconds", body = Problem, content_type = "application/problem+json")))]
pub async fn radiance(
    State(s): State<Arc<AppState>>,
    ApiJson(req): ApiJson<SchemeRequest>,
) -> Result<Response, ApiError> {
    let Ok(permit) = s.eval_permits.clone().try_acquire_owned() else {
        s.metrics.record_busy_rejection();
        return Err(busy());
    };
    let st = s.clone();
    let out = s
        .pool
        .run(Some(permit), move || {
            service::export_radiance(&req, &st.catalog, &st.limits)
                .map(|files| radiance::tar(RADIANCE_ARCHIVE_ROOT, &files))
        })
        .await;
    match out {
        Ok(Ok(Ok(archive))) => {
            let mut res = (StatusCode::OK, archive).into_response();
            let h = res.headers_mut();
            h.insert(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/x-tar"),
            );
            h.insert(
                header::CONTENT_DISPOSITION,
                HeaderValue::from_static("attachment; filename=\"roadlux-radiance.tar\""),
            );
            Ok(res)
        }
        Ok(Ok(Err(e))) => Err(ApiError::internal(format!(
            "could not pack the archive: {e}"
        ))),
        Ok(Err(errors)) => Err(ApiError::invalid("The scheme is not valid", errors)),
        Err(PoolError::Panicked(m)) => {
            tracing::error!(panic = %m, "radiance export panicked");
            Err(ApiError::internal(
                "the export failed unexpectedly; this is a bug, please report the scheme",
            ))
        }
        Err(PoolError::Lost) => Err(ApiError::internal(
            "the calculation pool dropped the export",
        )),
    }
}
