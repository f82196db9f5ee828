//! HTTP boundary: routes, DTOs (serde + utoipa), problem+json errors, OpenAPI. Only this module knows HTTP/JSON.
