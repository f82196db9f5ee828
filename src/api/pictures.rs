//! Pictures, CSV and reports of a scheme: the one pipeline of [`service`] (prepare → compute)
//! and then the engine-side renderers of `crate::render`. Shared by the routes of
//! `routes::pictures` and the CLI commands `report` and `picture`. Runs on the pool.

use crate::api::dto::scheme::SchemeRequest;
use crate::api::error::FieldError;
use crate::api::service::{self, EvalFailure, Parts, Prepared};
use crate::calc::Control;
use crate::config::Limits;
use crate::jobs::Ctl;
use crate::render::{self, PlanError, PlanSpec, csv, plan, raster, report, view};

/// Why no picture was made.
#[derive(Debug)]
pub enum PictureFailure {
    /// Bad scheme or bad parameter (JSON path / `query.<name>`).
    Invalid(Vec<FieldError>),
    Cancelled,
    /// Our own SVG failed to convert: a bug.
    Internal(String),
}

impl From<EvalFailure> for PictureFailure {
    fn from(e: EvalFailure) -> Self {
        match e {
            EvalFailure::Invalid(v) => Self::Invalid(v),
            EvalFailure::Cancelled => Self::Cancelled,
        }
    }
}

impl From<raster::RasterError> for PictureFailure {
    fn from(e: raster::RasterError) -> Self {
        Self::Internal(e.0)
    }
}

/// A parameter error as a field error `query.<param>`.
pub fn param_error(e: PlanError) -> PictureFailure {
    PictureFailure::Invalid(vec![FieldError::new(
        format!("query.{}", e.param),
        e.message,
    )])
}

/// Prepared scheme and its engine results, after `check` has accepted the prepared scheme
/// (a picture's own bounds, before the evaluation allocates anything).
pub fn evaluated_checked(
    req: &SchemeRequest,
    catalog: &dyn crate::api::dto::scheme::Resolver,
    limits: &Limits,
    ctl: &Ctl,
    check: impl FnOnce(&Prepared) -> Result<(), PlanError>,
) -> Result<(Prepared, Parts), PictureFailure> {
    let p = service::prepare(req, catalog, limits).map_err(PictureFailure::Invalid)?;
    check(&p).map_err(param_error)?;
    let control = Control {
        cancel: ctl.cancel_flag(),
        progress: None,
    };
    let parts = service::compute(&p, &control)?;
    Ok((p, parts))
}

/// Prepared scheme and its engine results.
pub fn evaluated(
    req: &SchemeRequest,
    catalog: &dyn crate::api::dto::scheme::Resolver,
    limits: &Limits,
    ctl: &Ctl,
) -> Result<(Prepared, Parts), PictureFailure> {
    let p = service::prepare(req, catalog, limits).map_err(PictureFailure::Invalid)?;
    let control = Control {
        cancel: ctl.cancel_flag(),
        progress: None,
    };
    let parts = service::compute(&p, &control)?;
    Ok((p, parts))
}

/// Output formats of a picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Svg,
    Png,
    Hdr,
    Csv,
    Html,
    Pdf,
}

impl Format {
    pub fn media_type(self) -> &'static str {
        match self {
            Format::Svg => "image/svg+xml",
            Format::Png => "image/png",
            Format::Hdr => "image/vnd.radiance",
            Format::Csv => "text/csv; charset=utf-8",
            Format::Html => "text/html; charset=utf-8",
            Format::Pdf => "application/pdf",
        }
    }
}

/// The plan picture of `spec` as SVG or PNG.
pub fn plan(
    p: &Prepared,
    parts: &Parts,
    spec: &PlanSpec,
    format: Format,
) -> Result<Vec<u8>, PictureFailure> {
    let svg = plan::plan_svg(&p.scheme, &parts.ev, spec).map_err(param_error)?;
    match format {
        Format::Png => Ok(raster::png(&svg, 1.5)?),
        _ => Ok(svg.into_bytes()),
    }
}

/// The observer's view as PNG or Radiance HDR.
pub fn observer_view(
    p: &Prepared,
    parts: &Parts,
    spec: &view::ViewSpec,
    format: Format,
    ctl: &Ctl,
) -> Result<Vec<u8>, PictureFailure> {
    let control = Control {
        cancel: ctl.cancel_flag(),
        progress: None,
    };
    let (_, _, cam) = view::camera(&p.scheme, &parts.ev, spec).map_err(param_error)?;
    let v = view::observer_view(&p.scheme, &parts.ev, spec, &control)
        .map_err(param_error)?
        .ok_or(PictureFailure::Cancelled)?;
    match format {
        Format::Hdr => Ok(view::hdr(&v, &cam.radiance_view(spec))),
        _ => Ok(view::png(&v)?),
    }
}

/// CSV of one grid (`spec` given) or of every grid and the TI positions.
pub fn csv(
    p: &Prepared,
    parts: &Parts,
    spec: Option<&PlanSpec>,
) -> Result<Vec<u8>, PictureFailure> {
    match spec {
        Some(s) => csv::grid_csv(&p.scheme, &parts.ev, s)
            .map(String::into_bytes)
            .map_err(param_error),
        None => Ok(csv::all_csv(&parts.ev).into_bytes()),
    }
}

/// The report as HTML or PDF, printing the numbers of `parts` (the result's own structs).
pub fn report(
    p: &Prepared,
    parts: &Parts,
    format: Format,
    ctl: &Ctl,
) -> Result<Vec<u8>, PictureFailure> {
    let result = service::to_result(p, parts);
    let compliance = parts.compliance.as_deref().unwrap_or(&[]);
    let input = report::ReportInput {
        name: p.name.as_deref(),
        scheme: &p.scheme,
        ev: &parts.ev,
        compliance,
        energy: parts.energy.as_ref().ok(),
        luminaires_per_pole: p.energy.luminaires_per_pole,
        warnings: &result.warnings,
        version: env!("CARGO_PKG_VERSION"),
    };
    let control = Control {
        cancel: ctl.cancel_flag(),
        progress: None,
    };
    let blocks = report::blocks(&input, &control).ok_or(PictureFailure::Cancelled)?;
    match format {
        Format::Pdf => Ok(report::pdf(&blocks)?),
        _ => Ok(report::html(&blocks).into_bytes()),
    }
}

/// Parses the plan parameters (`area`, `quantity`, `observer`, `colormap`); errors name
/// `query.<param>`.
pub fn plan_spec(
    area: Option<&str>,
    quantity: Option<&str>,
    observer: Option<&str>,
    colormap: Option<&str>,
) -> Result<PlanSpec, PictureFailure> {
    let bad = |p: &str, m: String| {
        PictureFailure::Invalid(vec![FieldError::new(format!("query.{p}"), m)])
    };
    let area = area
        .filter(|a| !a.is_empty())
        .ok_or_else(|| bad("area", "required: the id of a strip of the profile".into()))?;
    let names: Vec<&str> = render::Quantity::ALL.iter().map(|q| q.name()).collect();
    let quantity = match quantity {
        None => render::Quantity::Luminance,
        Some(q) => render::Quantity::parse(q).ok_or_else(|| {
            bad(
                "quantity",
                format!("unknown quantity `{q}`; one of {}", names.join(", ")),
            )
        })?,
    };
    let observer = match observer {
        None | Some("") | Some("worst") => None,
        Some(o) => Some(o.parse::<usize>().map_err(|_| {
            bad(
                "observer",
                format!("must be an observer index (0, 1, …) or `worst`, got `{o}`"),
            )
        })?),
    };
    let colormap = match colormap {
        None => render::ColorMap::Viridis,
        Some(c) => render::ColorMap::parse(c).ok_or_else(|| {
            bad(
                "colormap",
                format!("unknown colour map `{c}`; viridis or classic"),
            )
        })?,
    };
    Ok(PlanSpec {
        area: area.to_string(),
        quantity,
        observer,
        colormap,
    })
}

/// Parses the observer-view parameters.
pub fn view_spec(
    area: Option<&str>,
    observer: Option<&str>,
    width: Option<&str>,
    height: Option<&str>,
    fov_deg: Option<&str>,
) -> Result<view::ViewSpec, PictureFailure> {
    let bad = |p: &str, m: String| {
        PictureFailure::Invalid(vec![FieldError::new(format!("query.{p}"), m)])
    };
    let plan = plan_spec(area, None, observer, None)?;
    let d = view::ViewSpec::default();
    let int = |name: &str, v: Option<&str>, default: usize| -> Result<usize, PictureFailure> {
        match v {
            None => Ok(default),
            Some(s) => s
                .parse::<usize>()
                .map_err(|_| bad(name, format!("must be a whole number of pixels, got `{s}`"))),
        }
    };
    let fov = match fov_deg {
        None => d.fov_deg,
        Some(s) => s
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad("fov_deg", format!("must be a number of degrees, got `{s}`")))?,
    };
    let spec = view::ViewSpec {
        area: plan.area,
        observer: plan.observer,
        width: int("width", width, d.width)?,
        height: int("height", height, d.height)?,
        fov_deg: fov,
    };
    view::check(&spec).map_err(param_error)?;
    Ok(spec)
}
