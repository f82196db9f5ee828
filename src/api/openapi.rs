//! The fixed parts of the OpenAPI document; paths and schemas come from the route attributes.

use utoipa::OpenApi;

use super::error::{FieldError, Problem};

#[derive(OpenApi)]
#[openapi(
    info(
        title = "roadlux",
        description = "Road-lighting calculations per EN 13201-3 / CIE 140 (luminance, illuminance, \
threshold increment TI, edge illuminance ratio EIR) with EN 13201-2 compliance, as a REST service.\n\n\
Units everywhere: lengths m, angles degrees, intensity cd, flux lm, illuminance lx, luminance cd/m², \
TI in %, power W.\n\n\
Errors are `application/problem+json` (RFC 9457); validation problems list each bad field with its \
JSON path (for example `profile[1].width`).",
        license(name = "Apache-2.0", identifier = "Apache-2.0"),
    ),
    components(schemas(Problem, FieldError)),
    tags(
        (name = "system", description = "Health, readiness, metrics"),
        (name = "photometry", description = "Luminaire photometry (IES LM-63, EULUMDAT)"),
        (name = "surfaces", description = "Road-surface reflection tables (r-tables)"),
        (name = "evaluate", description = "Synchronous evaluation of one scheme"),
        (name = "export", description = "A scheme as a Radiance scene (archive)"),
        (name = "jobs", description = "Background jobs: evaluation (POST /v1/jobs), optimisation (POST /v1/jobs/optimise), batch (POST /v1/jobs/batch); one GET / DELETE for all"),
        (name = "classes", description = "Lighting classes of the supported standards"),
    )
)]
pub struct BaseDoc;

pub fn base() -> utoipa::openapi::OpenApi {
    BaseDoc::openapi()
}
