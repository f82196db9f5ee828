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

use utoipa::openapi::path::Operation;
use utoipa::openapi::{ContentBuilder, Ref, RefOr, ResponseBuilder};

/// Answers that layers (not handlers) can give, added to every operation that can get them
/// so that the document lists every status a route can return:
/// 408 (request time limit, `TimeoutLayer`) and 421 (Host allow-list) on every route, 400 and
/// 413 on every route with a body, 415 on the routes whose body must be JSON.
pub fn add_layer_responses(doc: &mut utoipa::openapi::OpenApi) {
    add_bearer_scheme(doc);
    for (path, item) in doc.paths.paths.iter_mut() {
        let ops = [
            item.get.as_mut(),
            item.put.as_mut(),
            item.post.as_mut(),
            item.delete.as_mut(),
            item.patch.as_mut(),
        ];
        for op in ops.into_iter().flatten() {
            add_to(op);
            if path.starts_with("/v1/") {
                add_auth(op);
            } else if path == "/metrics" {
                add_401(
                    op,
                    "No or an unknown bearer token (only with ROADLUX_AUTH_METRICS)",
                );
            }
        }
    }
}

/// The `bearer` security scheme (`api::auth`): used when the service has API tokens.
fn add_bearer_scheme(doc: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
    let scheme = HttpBuilder::new()
        .scheme(HttpAuthScheme::Bearer)
        .description(Some(
            "Required on every /v1 route when the service runs with API tokens \
             (ROADLUX_API_TOKENS or ROADLUX_API_TOKENS_FILE); without tokens the routes are open. \
             Jobs belong to the token that submitted them.",
        ))
        .build();
    doc.components
        .get_or_insert_with(Default::default)
        .add_security_scheme("bearer", SecurityScheme::Http(scheme));
}

/// Security of a /v1 operation: none (a service without tokens) or the bearer token, and
/// its 401.
fn add_auth(op: &mut Operation) {
    use utoipa::openapi::security::SecurityRequirement;
    op.security = Some(vec![
        SecurityRequirement::default(),
        SecurityRequirement::new("bearer", Vec::<String>::new()),
    ]);
    add_401(
        op,
        "No or an unknown bearer token (the service runs with ROADLUX_API_TOKENS); \
         the answer carries WWW-Authenticate",
    );
}

fn add_401(op: &mut Operation, text: &str) {
    op.responses
        .responses
        .entry("401".to_string())
        .or_insert_with(|| problem_response(text));
}

fn add_to(op: &mut Operation) {
    let has_body = op.request_body.is_some();
    let json_only = op.request_body.as_ref().is_some_and(|b| match b {
        RefOr::T(b) => !b.content.is_empty() && b.content.keys().all(|k| k == "application/json"),
        RefOr::Ref(_) => false,
    });
    let mut add = |code: &str, text: &str| {
        op.responses
            .responses
            .entry(code.to_string())
            .or_insert_with(|| problem_response(text));
    };
    add(
        "408",
        "Over the request time limit (ROADLUX_REQUEST_TIMEOUT_S)",
    );
    add(
        "421",
        "The Host header names no host this service answers for (ROADLUX_ALLOWED_HOSTS)",
    );
    if has_body {
        add("400", "Malformed body");
        add("413", "Body over the limit (ROADLUX_MAX_BODY_BYTES)");
    }
    if json_only {
        add(
            "415",
            "Body is not JSON (Content-Type must be application/json)",
        );
    }
}

fn problem_response(description: &str) -> RefOr<utoipa::openapi::Response> {
    RefOr::T(
        ResponseBuilder::new()
            .description(description)
            .content(
                super::error::PROBLEM_JSON,
                ContentBuilder::new()
                    .schema(Some(Ref::from_schema_name("Problem")))
                    .build(),
            )
            .build(),
    )
}
