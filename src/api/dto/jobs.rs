//! Background job answers.

use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::api::dto::optimise::JobResultSchema;
use crate::api::error::Problem;
use crate::jobs::JobStatus;

/// Job state.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum JobStatusDto {
    Queued,
    Running,
    Done,
    Failed,
    Cancelled,
}

impl From<JobStatus> for JobStatusDto {
    fn from(s: JobStatus) -> Self {
        match s {
            JobStatus::Queued => JobStatusDto::Queued,
            JobStatus::Running => JobStatusDto::Running,
            JobStatus::Done => JobStatusDto::Done,
            JobStatus::Failed => JobStatusDto::Failed,
            JobStatus::Cancelled => JobStatusDto::Cancelled,
        }
    }
}

/// Answer of POST /v1/jobs.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"id": "01934e3c-7d1a-7c3e-9b2f-4f1f0c0e5a11", "status": "queued"}))]
pub struct JobAccepted {
    pub id: String,
    pub status: JobStatusDto,
}

/// A job and, once done, its result.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[schema(example = json!({"id": "01934e3c-7d1a-7c3e-9b2f-4f1f0c0e5a11", "status": "running", "progress": 0.42,
    "created_at": "2026-12-12T13:05:00.123Z"}))]
pub struct JobDto {
    pub id: String,
    pub status: JobStatusDto,
    /// Fraction of the calculation done, 0 … 1 (1 only when done).
    pub progress: f64,
    /// RFC 3339 UTC times.
    pub created_at: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finished_at: Option<String>,
    /// The result (status `done`; also a cancelled optimisation's or batch's partial result):
    /// an evaluation result (POST /v1/jobs), an optimisation result (`kind: optimise`) or a
    /// batch result (`kind: batch`, items paged).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<JobResultSchema>)]
    pub result: Option<Box<serde_json::value::RawValue>>,
    /// Why the job failed or was cancelled by the service (status `failed` / `cancelled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<Problem>,
}

/// `2026-12-12T13:05:00.123Z` (days-from-civil inverse, H. Hinnant's algorithm).
pub fn rfc3339(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs() as i64;
    let ms = d.subsec_millis();
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    let (h, m, s) = (rem / 3600, (rem % 3600) / 60, rem % 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = if month <= 2 { y + 1 } else { y };
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}.{ms:03}Z")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn rfc3339_of_known_instants() {
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        // 2000-02-29 12:34:56.789 UTC = 951 827 696.789 s after the epoch (leap day).
        let t = UNIX_EPOCH + Duration::from_millis(951_827_696_789);
        assert_eq!(rfc3339(t), "2000-02-29T12:34:56.789Z");
        // 2026-12-12 00:00:00 UTC = 20 799 days after the epoch.
        let t = UNIX_EPOCH + Duration::from_secs(20_799 * 86_400);
        assert_eq!(rfc3339(t), "2026-12-12T00:00:00.000Z");
    }
}
