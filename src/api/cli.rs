//! The offline commands `roadlux evaluate` and `roadlux photometry`: the same conversions and
//! engine calls as the HTTP routes, without a server.

/// `roadlux evaluate FILE`: the result JSON, or the problem (as JSON) for bad input.
pub fn evaluate(path: &str) -> Result<String, String> {
    Err(format!(
        "roadlux evaluate {path}: the evaluator is not built into this version yet"
    ))
}

/// `roadlux photometry FILE`: summary and validation report as JSON.
pub fn photometry(path: &str) -> Result<String, String> {
    Err(format!(
        "roadlux photometry {path}: the photometry reader is not built into this version yet"
    ))
}
