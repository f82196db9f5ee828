//! From a validated [`Scheme`] to the Radiance scene: the same strips, luminaires (position,
//! rotation, tilt, flux factor, MF), observers, grids and luminaire windows as
//! [`crate::calc::evaluate`], so `run.sh` reproduces the engine's grids point by point.

use super::luminaire::PlacedLuminaire;
use super::rtable::AlphaMode;
use super::scene::{
    IlluminanceRun, LuminanceRun, LuminanceWindow, SceneLuminaire, SceneSpec, SceneStrip,
    StripMaterial, VeilingRules, VeilingRun, safe_name, write_scene,
};
use crate::calc::{luminance_points_across, observers_of};
use crate::photometry::Photometry;
use crate::scheme::{
    Direction, Scheme, Screening, State, StripKind, centred_points, illuminance_n_across, k_span,
};
use crate::surface::Surface;
use std::sync::Arc;

/// Export choices; the defaults reproduce the engine's maintained EN 13201 grids.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Installation state of the intensities: maintained (× f_Φ × MF, the EN figures, default)
    /// or initial (× f_Φ).
    pub state: State,
    /// Reflectance of strips without a surface of their own (Lambertian `plastic`) [0.2].
    pub default_reflectance: f64,
    /// Apply the engine's luminaire windows (STANDARDS.md §4.4) in the computed runs [true].
    /// Without them every exported luminaire lights every point (a physical scene).
    pub engine_windows: bool,
    /// Also export luminance runs at the real observation angle for r-tables with several α
    /// planes (the engine's informative `grid_real_alpha`) [true].
    pub real_alpha_runs: bool,
    /// Radius of the light spheres, m [0.01]; the engine's point source is the limit R → 0.
    pub source_radius_m: f64,
    /// Extra road length modelled beyond the luminaires and observers, m [20].
    pub margin_m: f64,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            state: State::Maintained,
            default_reflectance: 0.2,
            engine_windows: true,
            real_alpha_runs: true,
            source_radius_m: 0.01,
            margin_m: 20.0,
        }
    }
}

/// Why an export was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportError {
    /// Field the problem belongs to (JSON-style path).
    pub path: String,
    pub message: String,
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}
impl std::error::Error for ExportError {}

/// Names of the luminance runs of one observer: `L_<carriageway>_obs<k>` (and `…_alpha` for the
/// real-α run); illuminance: `E_<strip>`, `Ev_<strip>_pos_x` / `_neg_x` (vertical planes at
/// the vertical-plane height facing +x / −x), `E_<carriageway>_eir_{lo,hi}_{out,in}`.
pub fn luminance_run_name(carriageway: &str, observer: usize) -> String {
    format!("L_{}_obs{}", safe_name(carriageway), observer)
}

/// Build the scene description of `scheme` (no files yet). Stages: options, strips,
/// luminaires (every one any window of the engine can include), luminance runs, the moving
/// TI observer's veiling runs, illuminance runs, notes; the x range covers all of them.
pub fn scene_of(scheme: &Scheme, opt: &ExportOptions) -> Result<SceneSpec, ExportError> {
    check_options(opt)?;
    let field = scheme.field;
    let xs: Vec<f64> = (0..field.n).map(|i| field.x(i)).collect();
    let ti = TiPath::of(scheme);
    let (photometries, luminaires, extra_files) = scene_luminaires(scheme, opt, &ti)?;
    let luminance = luminance_runs(scheme, opt, &xs);
    let veiling = if scheme.rules.ti.enabled {
        veiling_runs(scheme, &ti)
    } else {
        Vec::new()
    };
    let (xmin, xmax) = x_extent(
        (field.x0, field.x1()),
        luminaires
            .iter()
            .map(|l| l.placed.position[0])
            .chain(luminance.iter().map(|r| r.eye[0]))
            .chain(veiling.iter().flat_map(|v| v.eyes.iter().map(|e| e[0]))),
    );
    let kinds: Vec<&str> = scheme
        .strips
        .iter()
        .map(|s| match s.kind {
            StripKind::Carriageway => "carriageway",
            k => k.name(),
        })
        .collect();
    Ok(SceneSpec {
        title: format!("roadlux scheme ({})", kinds.join(", ")),
        x_range: (xmin - opt.margin_m, xmax + opt.margin_m),
        strips: scene_strips(scheme, opt),
        photometries,
        luminaires,
        luminance,
        illuminance: illuminance_runs(scheme, opt, &xs),
        veiling,
        source_radius_m: opt.source_radius_m,
        notes: scene_notes(scheme, opt),
        extra_files,
    })
}

fn check_options(opt: &ExportOptions) -> Result<(), ExportError> {
    if !(opt.source_radius_m.is_finite() && opt.source_radius_m > 0.0 && opt.source_radius_m < 1.0)
    {
        return Err(ExportError {
            path: "source_radius".into(),
            message: format!("must lie in (0, 1) m, got {}", opt.source_radius_m),
        });
    }
    if !(opt.default_reflectance.is_finite() && (0.0..=1.0).contains(&opt.default_reflectance)) {
        return Err(ExportError {
            path: "default_reflectance".into(),
            message: format!("must lie in [0, 1], got {}", opt.default_reflectance),
        });
    }
    Ok(())
}

/// The smallest and largest of `start` and every x of `xs`.
fn x_extent(start: (f64, f64), xs: impl Iterator<Item = f64>) -> (f64, f64) {
    xs.fold(start, |(lo, hi), x| (lo.min(x), hi.max(x)))
}

/// Each strip's material: its r-table, a Lambertian road (q = ρ/π), or the default
/// reflectance for strips without a surface.
fn scene_strips(scheme: &Scheme, opt: &ExportOptions) -> Vec<SceneStrip> {
    let rules = &scheme.rules;
    let mut strips = Vec::new();
    for s in &scheme.strips {
        let material = match &s.surface {
            Some((_, Surface::Table(t))) => StripMaterial::Table {
                table: t.clone(),
                alpha: AlphaMode::Reference,
                undefined: rules.undefined_cells,
            },
            // q = ρ/π (STANDARDS.md §2: a Lambertian road has r = q cos³ε)
            Some((_, Surface::Lambertian { q })) => StripMaterial::Lambertian {
                reflectance: q * std::f64::consts::PI,
            },
            None => StripMaterial::Lambertian {
                reflectance: opt.default_reflectance,
            },
        };
        strips.push(SceneStrip {
            id: s.id.clone(),
            y0: s.y0,
            y1: s.y1,
            material,
        });
    }

    strips
}

/// The moving TI observer's path (STANDARDS.md §4.6): the first eye factor·(H_ref − eye)
/// before the field start, then `positions` steps of `step` in the viewing direction.
struct TiPath {
    h_ref: f64,
    step: f64,
    positions: usize,
    /// How far before the field the path can start (m).
    back: f64,
}

impl TiPath {
    fn of(scheme: &Scheme) -> TiPath {
        let rules = &scheme.rules;
        let h_ref = scheme.rows[rules.reference_row].spec.height_m;
        let step = rules.ti.step_m.unwrap_or(scheme.field.d);
        let positions = rules.ti.positions.unwrap_or(scheme.field.n);
        let back = rules.ti.first_position_factor * (h_ref - rules.eye_height_m).max(0.0)
            + step * positions as f64;
        TiPath {
            h_ref,
            step,
            positions,
            back,
        }
    }
}

/// The scene's photometries (one per distinct table, each also written as an IES file for
/// ies2rad users), its luminaires and those files.
type SceneLuminaires = (
    Vec<(String, crate::photometry::IntensityTable)>,
    Vec<SceneLuminaire>,
    Vec<(String, Vec<u8>)>,
);

/// Every luminaire that any window of the engine can include, row by row; bounded by the
/// luminaire limit per row and in total.
fn scene_luminaires(
    scheme: &Scheme,
    opt: &ExportOptions,
    ti: &TiPath,
) -> Result<SceneLuminaires, ExportError> {
    let rules = &scheme.rules;
    let field = scheme.field;
    let mut photometries: Vec<(String, crate::photometry::IntensityTable)> = Vec::new();
    let mut extra_files = Vec::new();
    let mut phot_ptrs: Vec<*const Photometry> = Vec::new();
    let mut luminaires = Vec::new();
    for (ri, row) in scheme.rows.iter().enumerate() {
        let spec = &row.spec;
        let ptr = Arc::as_ptr(&spec.photometry);
        let pi = match phot_ptrs.iter().position(|p| *p == ptr) {
            Some(i) => i,
            None => {
                let base = if spec.photometry.meta.luminaire.trim().is_empty() {
                    "luminaire".to_string()
                } else {
                    spec.photometry.meta.luminaire.clone()
                };
                let name = format!("{}_{}", photometries.len(), safe_name(&base));
                // informative: the same table as a full 0–360 LM-63-2002 file for ies2rad users
                extra_files.push((
                    format!("photometry/{name}.ies"),
                    crate::photometry::write_ies(&spec.photometry).into_bytes(),
                ));
                photometries.push((name, spec.photometry.table.clone()));
                phot_ptrs.push(ptr);
                photometries.len() - 1
            }
        };
        let h = spec.height_m;
        let reach = rules
            .window_beyond_h
            .max(rules.window_towards_h)
            .max(rules.illum_window_h)
            * h
            + 1.0;
        let (mut lo, mut hi) = (field.x0 - reach, field.x1() + reach);
        if rules.ti.enabled {
            // the moving TI observer counts luminaires up to max_distance ahead of its eye
            let back = rules.observer_distance_m.max(ti.back);
            lo = lo.min(field.x0 - back - rules.ti.max_distance_m);
            hi = hi.max(field.x1() + back + rules.ti.max_distance_m);
        }
        let (k0, k1) = k_span(spec, lo, hi);
        if k1 >= k0 && (k1 - k0 + 1) as usize > scheme.limits.max_luminaires {
            return Err(ExportError {
                path: format!("rows[{ri}]"),
                message: format!(
                    "{} luminaires exceed the limit of {}",
                    k1 - k0 + 1,
                    scheme.limits.max_luminaires
                ),
            });
        }
        let factor = |st: State| match st {
            State::Initial => spec.flux_factor,
            State::Maintained => spec.flux_factor * spec.maintenance_factor,
        };
        let multiplier = factor(opt.state);
        let ti_multiplier = factor(rules.ti.state);
        for k in k0..=k1 {
            let x = spec.x_offset_m + k as f64 * spec.spacing_m;
            luminaires.push(SceneLuminaire {
                photometry: pi,
                placed: PlacedLuminaire {
                    position: [x, spec.y_m, h],
                    rotation_deg: row.rotation_deg,
                    street_side_c_deg: row.street_side_c_deg,
                    tilt_deg: row.tilt_delta_deg,
                    roll_deg: row.roll_deg,
                    multiplier,
                },
                height_m: h,
                ti_multiplier,
            });
        }
    }
    if luminaires.len() > scheme.limits.max_luminaires {
        return Err(ExportError {
            path: "rows".into(),
            message: format!(
                "{} luminaires exceed the limit of {}",
                luminaires.len(),
                scheme.limits.max_luminaires
            ),
        });
    }
    Ok((photometries, luminaires, extra_files))
}

/// Luminance runs: per carriageway with a surface, per observer, in the engine's order (and
/// a real-α twin of each for tables with several α planes).
fn luminance_runs(scheme: &Scheme, opt: &ExportOptions, xs: &[f64]) -> Vec<LuminanceRun> {
    let rules = &scheme.rules;
    let window = opt.engine_windows.then_some(LuminanceWindow {
        towards_h: rules.window_towards_h,
        beyond_h: rules.window_beyond_h,
        lateral_h: rules.window_lateral_h,
    });
    let mut luminance = Vec::new();
    for (_, strip) in scheme.carriageways() {
        let Some((_, surface)) = &strip.surface else {
            continue;
        };
        let ys = luminance_points_across(strip, rules);
        let points: Vec<[f64; 2]> = xs
            .iter()
            .flat_map(|&x| ys.iter().map(move |&y| [x, y]))
            .collect();
        let multi_alpha = matches!(surface, Surface::Table(t) if t.planes().len() > 1);
        for (o, obs) in observers_of(scheme, strip).iter().enumerate() {
            let base = LuminanceRun {
                name: luminance_run_name(&strip.id, o),
                eye: [obs.x, obs.y, obs.z],
                direction: match obs.direction {
                    Direction::PosX => 1.0,
                    Direction::NegX => -1.0,
                },
                points: points.clone(),
                window,
                real_alpha: false,
            };
            if multi_alpha && opt.real_alpha_runs {
                luminance.push(LuminanceRun {
                    name: format!("{}_alpha", base.name),
                    real_alpha: true,
                    ..base.clone()
                });
            }
            luminance.push(base);
        }
    }

    luminance
}

/// Veiling luminance of the moving TI observer, per luminance observer (STANDARDS.md §5).
fn veiling_runs(scheme: &Scheme, ti: &TiPath) -> Vec<VeilingRun> {
    let rules = &scheme.rules;
    let field = scheme.field;
    let mut veiling = Vec::new();
    let vr = VeilingRules {
        k_age: crate::calc::age_factor(rules.ti.age_years),
        theta_min_deg: rules.ti.theta_min_deg,
        theta_max_deg: rules.ti.theta_max_deg,
        screen_angle_deg: rules.ti.screen_angle_deg,
        true_elevation: rules.ti.screening == Screening::TrueElevation,
        max_distance_m: rules.ti.max_distance_m,
        sight_down_deg: rules.ti.sight_down_deg,
    };
    for (_, strip) in scheme.carriageways() {
        if strip.surface.is_none() {
            continue;
        }
        for (o, obs) in observers_of(scheme, strip).iter().enumerate() {
            let sigma = obs.direction.sign();
            let start = match obs.direction {
                Direction::PosX => field.x0,
                Direction::NegX => field.x1(),
            };
            let first = start - sigma * rules.ti.first_position_factor * (ti.h_ref - obs.z);
            let eyes: Vec<[f64; 3]> = (0..ti.positions)
                .map(|i| [first + sigma * ti.step * i as f64, obs.y, obs.z])
                .collect();
            veiling.push(VeilingRun {
                name: format!("TI_{}_obs{o}", safe_name(&strip.id)),
                eyes,
                direction: sigma,
                rules: vr,
            });
        }
    }
    veiling
}

/// Illuminance runs: E_h per strip (and E_v at the vertical-plane height), and the EIR strips
/// of every carriageway (STANDARDS.md §6).
fn illuminance_runs(scheme: &Scheme, opt: &ExportOptions, xs: &[f64]) -> Vec<IlluminanceRun> {
    let rules = &scheme.rules;
    let reach_h = opt.engine_windows.then_some(rules.illum_window_h);
    let mut illuminance = Vec::new();
    let grid = |y0: f64, w: f64, n: usize| -> Vec<[f64; 2]> {
        let ys = centred_points(y0, w, n);
        xs.iter()
            .flat_map(|&x| ys.iter().map(move |&y| [x, y]))
            .collect()
    };
    for s in &scheme.strips {
        let pts = grid(s.y0, s.width(), illuminance_n_across(s.width(), rules));
        illuminance.push(IlluminanceRun {
            name: format!("E_{}", safe_name(&s.id)),
            points: pts.clone(),
            reach_h,
            height_m: 0.0,
            normal: [0.0, 0.0, 1.0],
        });
        if rules.vertical_plane_height_m > 0.0 {
            for (tag, nx) in [("pos_x", 1.0), ("neg_x", -1.0)] {
                illuminance.push(IlluminanceRun {
                    name: format!("Ev_{}_{tag}", safe_name(&s.id)),
                    points: pts.clone(),
                    reach_h,
                    height_m: rules.vertical_plane_height_m,
                    normal: [nx, 0.0, 0.0],
                });
            }
        }
    }
    for (_, strip) in scheme.carriageways() {
        let w = rules.eir_width_m(strip.width());
        let n = illuminance_n_across(w, rules);
        for (tag, y0) in [
            ("lo_out", strip.y0 - w),
            ("lo_in", strip.y0),
            ("hi_in", strip.y1 - w),
            ("hi_out", strip.y1),
        ] {
            illuminance.push(IlluminanceRun {
                name: format!("E_{}_eir_{tag}", safe_name(&strip.id)),
                points: grid(y0, w, n),
                reach_h,
                height_m: 0.0,
                normal: [0.0, 0.0, 1.0],
            });
        }
    }

    illuminance
}

/// What the scene assumes: state, windows, interpolation, undefined cells, the field.
fn scene_notes(scheme: &Scheme, opt: &ExportOptions) -> Vec<String> {
    let rules = &scheme.rules;
    let field = scheme.field;
    let mut notes = vec![
        format!(
            "State: {}. Windows: {}. r-table interpolation: bilinear in (tan eps, beta) \
             (engine rule {:?}); undefined cells: {:?}.",
            match opt.state {
                State::Initial => "initial (x flux factor)",
                State::Maintained => "maintained (x flux factor x MF)",
            },
            if opt.engine_windows {
                format!(
                    "luminance {}H towards the observer / {}H beyond{}; illuminance {}H radial",
                    rules.window_towards_h,
                    rules.window_beyond_h,
                    rules
                        .window_lateral_h
                        .map(|l| format!(", lateral {l}H"))
                        .unwrap_or_default(),
                    rules.illum_window_h
                )
            } else {
                "none (every luminaire lights every point)".into()
            },
            rules.interpolation,
            rules.undefined_cells
        ),
        format!(
            "Field x {} .. {} m, N = {}, D = {} m.",
            field.x0,
            field.x1(),
            field.n,
            field.d
        ),
    ];
    if rules.interpolation != crate::surface::RInterpolation::Bilinear {
        // Radiance's data files interpolate linearly; the scene stays valid but run.sh then
        // gives the bilinear values, not the engine's quadratic ones.
        notes.push(
            "WARNING: the scheme's rules ask for quadratic r-table interpolation; Radiance \
             interpolates data files linearly, so run.sh reproduces the engine only at table \
             nodes (re-evaluate with bilinear interpolation to compare point by point)."
                .into(),
        );
    }
    notes
}

/// Export `scheme` as a Radiance scene: (relative path, contents) for every file, to be written
/// into a directory or packed into an archive. `run.sh` in it computes the engine's grids.
pub fn export(scheme: &Scheme, opt: &ExportOptions) -> Result<Vec<(String, Vec<u8>)>, ExportError> {
    Ok(write_scene(&scene_of(scheme, opt)?))
}
