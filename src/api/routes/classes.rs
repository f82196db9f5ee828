//! GET /v1/classes, GET /v1/classes/{standard}: the lighting classes as data.

use axum::Json;
use axum::extract::Path;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::error::{ApiError, Problem};
use crate::compliance::{self, Class, Standard};

/// A standard edition and the names of its classes.
#[derive(Debug, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"id": "en13201-2_2015", "title": "EN 13201-2:2015", "classes": ["M1", "M2", "M3"]}))]
pub struct StandardSummary {
    /// Id to use in `standard` of a scheme and in /v1/classes/{standard}.
    pub id: String,
    pub title: String,
    pub classes: Vec<String>,
}

#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct StandardList {
    pub standards: Vec<StandardSummary>,
}

/// One requirement of a class.
#[derive(Debug, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"metric": "Lav", "op": ">=", "value": 1.0, "unit": "cd/m²", "confidence": "H", "kind": "requirement", "note": ""}))]
pub struct CriterionInfo {
    /// Quantity symbol.
    pub metric: String,
    pub op: String,
    /// Required value in `unit`.
    pub value: f64,
    pub unit: String,
    /// How sure the value is: H (checked against the standard), M, L.
    pub confidence: String,
    pub kind: String,
    pub note: String,
}

/// One class.
#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct ClassInfo {
    pub name: String,
    /// Family (M, C, P, HS, SC, EV, ME, CE, S, RP8).
    pub family: String,
    pub performance_determined: bool,
    pub criteria: Vec<CriterionInfo>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

/// A standard edition with all its classes.
#[derive(Debug, Serialize, Deserialize, ToSchema)]
pub struct StandardDetail {
    pub id: String,
    pub title: String,
    pub sources: Vec<String>,
    pub notes: Vec<String>,
    pub classes: Vec<ClassInfo>,
}

fn class_info(c: &Class) -> ClassInfo {
    ClassInfo {
        name: c.name.clone(),
        family: c.family.as_str().to_string(),
        performance_determined: c.performance_determined,
        criteria: c
            .criteria
            .iter()
            .map(|k| CriterionInfo {
                metric: k.metric.symbol().to_string(),
                op: k.op.symbol().to_string(),
                value: k.value,
                unit: k.metric.unit().to_string(),
                confidence: k.confidence.as_str().to_string(),
                kind: k.kind.as_str().to_string(),
                note: k.note.clone(),
            })
            .collect(),
        note: c.note.clone(),
    }
}

fn detail(s: &Standard) -> StandardDetail {
    StandardDetail {
        id: s.id.clone(),
        title: s.title.clone(),
        sources: s.sources.clone(),
        notes: s.notes.clone(),
        classes: s.classes.iter().map(class_info).collect(),
    }
}

/// The built-in standard editions and their class names.
#[utoipa::path(get, path = "/v1/classes", tag = "classes",
    responses((status = 200, description = "Standards", body = StandardList)))]
pub async fn list() -> Json<StandardList> {
    Json(StandardList {
        standards: compliance::standards()
            .iter()
            .map(|s| StandardSummary {
                id: s.id.clone(),
                title: s.title.clone(),
                classes: s.classes.iter().map(|c| c.name.clone()).collect(),
            })
            .collect(),
    })
}

/// All classes of one standard edition with their requirements.
#[utoipa::path(get, path = "/v1/classes/{standard}", tag = "classes",
    params(("standard" = String, Path, description = "Standard id or title, e.g. en13201-2_2015")),
    responses(
        (status = 200, description = "The standard", body = StandardDetail),
        (status = 404, description = "Unknown standard", body = Problem, content_type = "application/problem+json")))]
pub async fn get_one(Path(standard): Path<String>) -> Result<Json<StandardDetail>, ApiError> {
    compliance::find_standard(&standard)
        .map(|s| Json(detail(s)))
        .ok_or_else(|| {
            let known: Vec<&str> = compliance::standards()
                .iter()
                .map(|s| s.id.as_str())
                .collect();
            ApiError::not_found(
                "Standard",
                format!("no standard \"{standard}\"; known: {}", known.join(", ")),
            )
        })
}
