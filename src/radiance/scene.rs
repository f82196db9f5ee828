//! A road scene in plain geometric terms and its Radiance files. [`super::export`] builds a
//! [`SceneSpec`] from a validated scheme; this module only writes text.

use super::luminaire::{
    LUMINAIRE_CAL, PlacedLuminaire, Window, intensity_data_file, luminaire_cal,
    luminaire_primitives,
};
use super::rtable::{
    AlphaMode, RTABLE_CAL, num, plasdata_material, rtable_cal, rtable_data_file_with,
};
use crate::photometry::IntensityTable;
use crate::surface::{RTable, UndefinedCells};
use std::fmt::Write as _;
use std::sync::Arc;

/// How a strip reflects.
#[derive(Debug, Clone, PartialEq)]
pub enum StripMaterial {
    /// An r-table road (`plasdata`).
    Table {
        table: Arc<RTable>,
        alpha: AlphaMode,
        /// Treatment of "not defined" cells, as the engine's rules say (STANDARDS.md §3.3).
        undefined: UndefinedCells,
    },
    /// A Lambertian surface of reflectance ρ (Radiance `plastic`): L = ρ·E/π, i.e. q = ρ/π.
    Lambertian { reflectance: f64 },
}

/// One strip of the cross-section, a rectangle on z = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneStrip {
    pub id: String,
    pub y0: f64,
    pub y1: f64,
    pub material: StripMaterial,
}

/// One luminaire of the scene with what the windows need.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneLuminaire {
    /// Index into [`SceneSpec::photometries`].
    pub photometry: usize,
    pub placed: PlacedLuminaire,
    /// Height H above the road, m (the windows are in multiples of H).
    pub height_m: f64,
    /// Multiplier for the veiling-luminance runs (TI has its own installation state).
    pub ti_multiplier: f64,
}

/// Veiling-luminance rule values (STANDARDS.md §4.6, §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VeilingRules {
    pub k_age: f64,
    pub theta_min_deg: f64,
    pub theta_max_deg: f64,
    pub screen_angle_deg: f64,
    pub true_elevation: bool,
    pub max_distance_m: f64,
    pub sight_down_deg: f64,
}

/// One moving TI observer: eye positions (engine order) looking along ±x, 1° down by default.
/// `rtrace -I` at each eye, normal = line of sight, gives L_v (cd/m²).
#[derive(Debug, Clone, PartialEq)]
pub struct VeilingRun {
    pub name: String,
    pub eyes: Vec<[f64; 3]>,
    /// +1 looking towards +x, −1 towards −x.
    pub direction: f64,
    pub rules: VeilingRules,
}

/// Luminance window in multiples of each luminaire's H (STANDARDS.md §4.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuminanceWindow {
    pub towards_h: f64,
    pub beyond_h: f64,
    pub lateral_h: Option<f64>,
}

/// One luminance calculation: an observer and the points it looks at, in the engine's order.
#[derive(Debug, Clone, PartialEq)]
pub struct LuminanceRun {
    /// File-safe name (`L_<carriageway>_obs<k>`).
    pub name: String,
    /// Eye position, m.
    pub eye: [f64; 3],
    /// +1 looking towards +x, −1 towards −x.
    pub direction: f64,
    /// Road points (x, y), m.
    pub points: Vec<[f64; 2]>,
    pub window: Option<LuminanceWindow>,
    /// Use r at the real observation angle (multi-plane tables) instead of the reference plane.
    pub real_alpha: bool,
}

/// One horizontal-illuminance calculation on the road (z = 0), in the engine's order.
#[derive(Debug, Clone, PartialEq)]
pub struct IlluminanceRun {
    pub name: String,
    pub points: Vec<[f64; 2]>,
    /// Radial window in multiples of H; None = every luminaire.
    pub reach_h: Option<f64>,
    /// Height of the measuring points above the road, m (0 = on the road).
    pub height_m: f64,
    /// Normal of the measuring plane (unit vector): (0, 0, 1) horizontal, (±1, 0, 0) vertical.
    pub normal: [f64; 3],
}

/// A complete scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    pub title: String,
    /// Length of road modelled, m (x from, x to).
    pub x_range: (f64, f64),
    pub strips: Vec<SceneStrip>,
    /// (file-safe name, table) per distinct photometry.
    pub photometries: Vec<(String, IntensityTable)>,
    pub luminaires: Vec<SceneLuminaire>,
    pub luminance: Vec<LuminanceRun>,
    pub illuminance: Vec<IlluminanceRun>,
    pub veiling: Vec<VeilingRun>,
    /// Radius of each light sphere, m.
    pub source_radius_m: f64,
    /// Free text for the README (rules used, state, provenance).
    pub notes: Vec<String>,
    /// Further files copied into the export as they are (e.g. the photometry as IES).
    pub extra_files: Vec<(String, Vec<u8>)>,
}

/// rtrace options of `run.sh`: direct light only (no ambient bounce, ambient value 0), no
/// jitter or source subdivision (the source is sampled at its centre, as the engine's point
/// source), every source tested, no virtual sources.
pub const RTRACE_OPTIONS: &str = "-h -ab 0 -av 0 0 0 -dj 0 -ds 0 -dt 0 -dc 1 -dr 0 -lr 1";

/// Make `s` a safe file-name part: ASCII letters, digits, '-' and '_'.
pub fn safe_name(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if t.is_empty() { "x".into() } else { t }
}

fn window_tag(w: &Option<LuminanceWindow>, dir: f64) -> String {
    match w {
        None => "all".into(),
        Some(w) => format!(
            "L{}_{}_{}_{}",
            if dir > 0.0 { "pos" } else { "neg" },
            num(w.towards_h),
            num(w.beyond_h),
            w.lateral_h.map(num).unwrap_or_else(|| "none".into())
        )
        .replace('.', "p")
        .replace('-', "m"),
    }
}

fn reach_tag(r: Option<f64>) -> String {
    match r {
        None => "all".into(),
        Some(r) => format!("E_{}", num(r)).replace('.', "p"),
    }
}

/// Write every file of the scene: (relative path, contents). Stages, in file order: the .cal
/// files, road geometry and surfaces, photometry data, one luminaire file per window variant,
/// then the points and views of every run with run.sh and the manifest, the README.
pub fn write_scene(s: &SceneSpec) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    files.push((RTABLE_CAL.into(), rtable_cal().into_bytes()));
    files.push((LUMINAIRE_CAL.into(), luminaire_cal().into_bytes()));
    write_road_files(s, &mut files);
    let phot_files = write_photometry_files(s, &mut files);
    write_luminaire_variants(s, &phot_files, &mut files);

    let mut script = RunScript::new();
    script.octree("road", "all");
    write_luminance_runs(s, &mut script, &mut files);
    write_illuminance_runs(s, &mut script, &mut files);
    write_veiling_runs(s, &mut script, &mut files);
    files.push(("run.sh".into(), script.run.into_bytes()));
    files.push(("manifest.txt".into(), script.manifest.into_bytes()));
    files.push(("README.txt".into(), readme(s).into_bytes()));
    files.extend(s.extra_files.iter().cloned());
    files
}

/// road.rad (and road_alpha.rad when a run uses r at the real α), with the surfaces' data
/// files.
fn write_road_files(s: &SceneSpec, files: &mut Vec<(String, Vec<u8>)>) {
    let mut tables: Vec<(Arc<RTable>, UndefinedCells, String)> = Vec::new();
    let road = road_file(s, None, &mut tables, files);
    files.push(("road.rad".into(), road.into_bytes()));
    if s.luminance.iter().any(|l| l.real_alpha) {
        let road = road_file(s, Some(AlphaMode::Real), &mut tables, files);
        files.push(("road_alpha.rad".into(), road.into_bytes()));
    }
}

/// A photometry data file: its path, its γ range (degrees) and whether it is 1-D (one γ).
type PhotFile = (String, (f64, f64), bool);

/// One intensity data file per photometry.
fn write_photometry_files(s: &SceneSpec, files: &mut Vec<(String, Vec<u8>)>) -> Vec<PhotFile> {
    let mut phot_files = Vec::new();
    for (name, t) in &s.photometries {
        let f = format!("photometry/{}.dat", safe_name(name));
        files.push((f.clone(), intensity_data_file(t).into_bytes()));
        let g = t.gamma_angles();
        phot_files.push((f, (g[0], g[g.len() - 1]), g.len() == 1));
    }
    phot_files
}

/// Every luminaire of the scene under the window `w` gives it.
fn luminaire_file(
    s: &SceneSpec,
    phot_files: &[PhotFile],
    w: &dyn Fn(&SceneLuminaire) -> Window,
) -> String {
    let mut out = String::from("# luminaires (brightdata over the engine's intensity tables)\n");
    for (k, l) in s.luminaires.iter().enumerate() {
        let (file, gr, one_d) = &phot_files[l.photometry];
        out.push_str(&luminaire_primitives(
            &format!("lum{k}"),
            &l.placed,
            file,
            *gr,
            *one_d,
            s.source_radius_m,
            w(l),
        ));
    }
    out
}

/// luminaires/<variant>.rad, one per window the runs use: all, each luminance window and
/// direction, each illuminance reach, each set of veiling rules.
fn write_luminaire_variants(
    s: &SceneSpec,
    phot_files: &[PhotFile],
    files: &mut Vec<(String, Vec<u8>)>,
) {
    let mut variants: Vec<String> = Vec::new();
    files.push((
        "luminaires/all.rad".into(),
        luminaire_file(s, phot_files, &|_| Window::All).into_bytes(),
    ));
    variants.push("all".into());
    for run in &s.luminance {
        let tag = window_tag(&run.window, run.direction);
        if variants.contains(&tag) {
            continue;
        }
        let w = run.window.unwrap();
        let dir = run.direction;
        files.push((
            format!("luminaires/{tag}.rad"),
            luminaire_file(s, phot_files, &|l: &SceneLuminaire| {
                let (lo, hi) = if dir > 0.0 {
                    (-w.towards_h * l.height_m, w.beyond_h * l.height_m)
                } else {
                    (-w.beyond_h * l.height_m, w.towards_h * l.height_m)
                };
                Window::Longitudinal {
                    lo,
                    hi,
                    lateral: w.lateral_h.map(|k| k * l.height_m),
                }
            })
            .into_bytes(),
        ));
        variants.push(tag);
    }
    for run in &s.illuminance {
        let tag = reach_tag(run.reach_h);
        if variants.contains(&tag) {
            continue;
        }
        let k = run.reach_h.unwrap();
        files.push((
            format!("luminaires/{tag}.rad"),
            luminaire_file(s, phot_files, &|l: &SceneLuminaire| Window::Radial {
                reach: k * l.height_m,
            })
            .into_bytes(),
        ));
        variants.push(tag);
    }
    for v in &s.veiling {
        let tag = veil_tag(v);
        if variants.contains(&tag) {
            continue;
        }
        files.push((
            format!("luminaires/{tag}.rad"),
            veiling_luminaire_file(s, phot_files, v).into_bytes(),
        ));
        variants.push(tag);
    }
}

/// The name of a set of veiling rules (direction and every parameter).
fn veil_tag(v: &VeilingRun) -> String {
    format!(
        "TI_{}_{}_{}_{}_{}_{}_{}_{}",
        if v.direction > 0.0 { "pos" } else { "neg" },
        num(v.rules.k_age),
        num(v.rules.theta_min_deg),
        num(v.rules.theta_max_deg),
        num(v.rules.screen_angle_deg),
        v.rules.true_elevation as u8,
        num(v.rules.max_distance_m),
        num(v.rules.sight_down_deg)
    )
    .replace('.', "p")
    .replace('-', "m")
}

/// Every luminaire weighted for the veiling luminance of the TI observer (STANDARDS.md 4.6,
/// 5), at the TI state's flux.
fn veiling_luminaire_file(s: &SceneSpec, phot_files: &[PhotFile], v: &VeilingRun) -> String {
    let r = v.rules;
    let sigma = v.direction;
    let mut out =
        String::from("# luminaires weighted for the veiling luminance (STANDARDS.md 4.6, 5)\n");
    for (k, l) in s.luminaires.iter().enumerate() {
        let (file, gr, one_d) = &phot_files[l.photometry];
        let placed = PlacedLuminaire {
            multiplier: l.ti_multiplier,
            ..l.placed.clone()
        };
        out.push_str(&luminaire_primitives(
            &format!("lum{k}"),
            &placed,
            file,
            *gr,
            *one_d,
            s.source_radius_m,
            Window::Veiling {
                sigma,
                k_age: r.k_age,
                theta_min_deg: r.theta_min_deg,
                theta_max_deg: r.theta_max_deg,
                tan_screen: r.screen_angle_deg.to_radians().tan(),
                true_elevation: r.true_elevation,
                max_distance_m: r.max_distance_m,
                sight_down_deg: r.sight_down_deg,
            },
        ));
    }
    out
}

/// run.sh as it is written, the manifest, and the octrees already built (road, luminaires).
struct RunScript {
    run: String,
    manifest: String,
    octrees: Vec<(String, String)>,
}

impl RunScript {
    fn new() -> RunScript {
        RunScript {
            run: run_script_header(),
            manifest: String::from("# kind name octree points\n"),
            octrees: Vec::new(),
        }
    }

    /// The octree of `road` with `lum`; its oconv line is written the first time.
    fn octree(&mut self, road: &str, lum: &str) -> String {
        let name = format!("{road}_{lum}");
        if !self.octrees.iter().any(|(r, l)| r == road && l == lum) {
            let _ = writeln!(
                self.run,
                "oconv {road}.rad luminaires/{lum}.rad > octrees/{name}.oct"
            );
            self.octrees.push((road.to_string(), lum.to_string()));
        }
        name
    }
}

/// The start of run.sh: tool checks, RAYPATH, rtrace options, the RGB → luminance formula.
fn run_script_header() -> String {
    let mut run = String::new();
    let _ = write!(
        run,
        r#"#!/bin/sh
# Computes the engine's luminance and illuminance grids with Radiance, direct light only.
# Needs rtrace, oconv and rcalc on PATH (e.g. `pip install pyradiance`, its bin directory).
# Results: results/<run>.txt with columns x y value (cd/m2 or lx), in the engine's order.
set -eu
cd "$(dirname "$0")"
for t in oconv rtrace rcalc; do
  command -v "$t" >/dev/null 2>&1 || {{ echo "run.sh: $t not found on PATH" >&2; exit 2; }}
done
# RAYPATH: as given, else the lib directory next to rtrace when it holds rayinit.cal (the
# pyradiance wheel), else Radiance's compiled-in default; "." first for the scene's own files
if [ -z "${{RAYPATH:-}}" ]; then
  d="$(dirname "$(command -v rtrace)")/../lib"
  if [ -f "$d/rayinit.cal" ]; then RAYPATH="$d"; fi
fi
if [ -n "${{RAYPATH:-}}" ]; then RAYPATH=".:$RAYPATH"; export RAYPATH; fi
RTOPTS="${{RTOPTS:-{opts}}}"
TO_PHOT='$1=$1;$2=$2;$3=179*(.265*$4+.670*$5+.065*$6)'
mkdir -p octrees results
"#,
        opts = RTRACE_OPTIONS,
    );
    run
}

/// Points, a view and an rtrace line per luminance run.
fn write_luminance_runs(s: &SceneSpec, script: &mut RunScript, files: &mut Vec<(String, Vec<u8>)>) {
    for l in &s.luminance {
        let name = safe_name(&l.name);
        let mut pts = String::new();
        for p in &l.points {
            let _ = writeln!(
                pts,
                "{} {} {} {} {} {}",
                num(l.eye[0]),
                num(l.eye[1]),
                num(l.eye[2]),
                num(p[0] - l.eye[0]),
                num(p[1] - l.eye[1]),
                num(-l.eye[2])
            );
        }
        files.push((format!("points/{name}.pts"), pts.into_bytes()));
        let tag = window_tag(&l.window, l.direction);
        let oct = script.octree(if l.real_alpha { "road_alpha" } else { "road" }, &tag);
        let _ = writeln!(
            script.run,
            "rtrace $RTOPTS -opv octrees/{oct}.oct < points/{name}.pts | rcalc -e \"$TO_PHOT\" > results/{name}.txt"
        );
        let _ = writeln!(script.manifest, "luminance {name} {tag} {}", l.points.len());
        // a view file per observer: towards the middle of its points
        let (mut cx, mut cy) = (0.0, 0.0);
        for p in &l.points {
            cx += p[0];
            cy += p[1];
        }
        let n = l.points.len().max(1) as f64;
        let (cx, cy) = (cx / n, cy / n);
        files.push((
            format!("views/{name}.vf"),
            format!(
                "rview -vtv -vp {} {} {} -vd {} {} {} -vu 0 0 1 -vh 24 -vv 12\n",
                num(l.eye[0]),
                num(l.eye[1]),
                num(l.eye[2]),
                num(cx - l.eye[0]),
                num(cy - l.eye[1]),
                num(-l.eye[2])
            )
            .into_bytes(),
        ));
    }
}

/// Points and an `rtrace -I` line per illuminance run.
fn write_illuminance_runs(
    s: &SceneSpec,
    script: &mut RunScript,
    files: &mut Vec<(String, Vec<u8>)>,
) {
    for e in &s.illuminance {
        let name = safe_name(&e.name);
        let mut pts = String::new();
        for p in &e.points {
            let _ = writeln!(
                pts,
                "{} {} {} {} {} {}",
                num(p[0]),
                num(p[1]),
                num(e.height_m),
                num(e.normal[0]),
                num(e.normal[1]),
                num(e.normal[2])
            );
        }
        files.push((format!("points/{name}.pts"), pts.into_bytes()));
        let tag = reach_tag(e.reach_h);
        let oct = script.octree("road", &tag);
        let _ = writeln!(
            script.run,
            "rtrace -I $RTOPTS -opv octrees/{oct}.oct < points/{name}.pts | rcalc -e \"$TO_PHOT\" > results/{name}.txt"
        );
        let _ = writeln!(
            script.manifest,
            "illuminance {name} {tag} {}",
            e.points.len()
        );
    }
}

/// The TI observer's eyes and an `rtrace -I` line per veiling run.
fn write_veiling_runs(s: &SceneSpec, script: &mut RunScript, files: &mut Vec<(String, Vec<u8>)>) {
    for v in &s.veiling {
        let name = safe_name(&v.name);
        let (sd, cd) = v.rules.sight_down_deg.to_radians().sin_cos();
        let mut pts = String::new();
        for e in &v.eyes {
            let _ = writeln!(
                pts,
                "{} {} {} {} 0 {}",
                num(e[0]),
                num(e[1]),
                num(e[2]),
                num(v.direction * cd),
                num(-sd)
            );
        }
        files.push((format!("points/{name}.pts"), pts.into_bytes()));
        let tag = veil_tag(v);
        let oct = script.octree("road", &tag);
        let _ = writeln!(
            script.run,
            "rtrace -I $RTOPTS -opv octrees/{oct}.oct < points/{name}.pts | rcalc -e \"$TO_PHOT\" > results/{name}.txt"
        );
        let _ = writeln!(script.manifest, "veiling {name} {tag} {}", v.eyes.len());
    }
}

/// README.txt: how to run and render, what each file is, and the scene's notes.
fn readme(s: &SceneSpec) -> String {
    let mut readme = format!(
        "Radiance model of \"{}\" exported by roadlux.\n\n\
         Run:   sh run.sh  (rtrace, oconv, rcalc on PATH; RAYPATH if rayinit.cal is not found)\n\
                results/<run>.txt: x y value (cd/m2, lx; TI runs: L_v in cd/m2), engine order\n\
         Render: oconv road.rad luminaires/all.rad > all.oct; rpict -vf views/<run>.vf -ab 0 all.oct > view.hdr\n\n\
         road.rad            strips as polygons; r-table roads as plasdata over surfaces/*.dat with {}\n\
         luminaires/all.rad  every luminaire lights every point (physical scene)\n\
         luminaires/L*.rad   the engine's luminance window (5H/12H by default, STANDARDS.md 4.4)\n\
         luminaires/E*.rad   the engine's illuminance window (horizontal distance <= k H)\n\
         luminaires/TI*.rad  weighted by k_age/theta^2 for the veiling luminance of the TI observer\n\
         photometry/*.dat    intensity tables (cd, as rated) over (C, gamma) for {}\n\
         photometry/*.ies    the same tables as full 0-360 LM-63-2002 files (informative, not used\n\
                             by the scene). With ies2rad: it scales by the candela multiplier, the\n\
                             ballast factor and the lamp colour (use -t default), and turns files\n\
                             whose horizontal angles run 90-270 by 180 degrees; these files are\n\
                             0-360 so that last pitfall does not arise.\n\
         points/*.pts        rtrace input: luminance rays from the observer's eye to each grid point,\n\
                             illuminance points (x y 0, normal up) for rtrace -I\n\
         views/*.vf          one view per observer\n\
         Luminance uses r at the table's reference alpha (EN convention, alpha = 1 deg) unless the\n\
         material's alpha mode is 1; values are direct light only (-ab 0).\n",
        s.title.replace('\n', " "),
        RTABLE_CAL,
        LUMINAIRE_CAL
    );
    for n in &s.notes {
        readme.push_str(n);
        readme.push('\n');
    }
    readme
}

/// road.rad: one polygon per strip and its material; r-table data files are added to `files`
/// once per distinct table. `alpha` overrides the α mode of every r-table material.
fn road_file(
    s: &SceneSpec,
    alpha_override: Option<AlphaMode>,
    tables: &mut Vec<(Arc<RTable>, UndefinedCells, String)>,
    files: &mut Vec<(String, Vec<u8>)>,
) -> String {
    let mut road = String::new();
    let _ = writeln!(
        road,
        "# road surface of \"{}\": one polygon per strip on z = 0, x {} .. {} m{}",
        s.title.replace('\n', " "),
        num(s.x_range.0),
        num(s.x_range.1),
        if alpha_override == Some(AlphaMode::Real) {
            "; r at the real observation angle"
        } else {
            ""
        }
    );
    for (i, st) in s.strips.iter().enumerate() {
        let mat = format!("mat_{}_{}", i, safe_name(&st.id));
        match &st.material {
            StripMaterial::Table {
                table,
                alpha,
                undefined,
            } => {
                let file = match tables
                    .iter()
                    .find(|(t, u, _)| (Arc::ptr_eq(t, table) || **t == **table) && u == undefined)
                {
                    Some((_, _, f)) => f.clone(),
                    None => {
                        let f = format!("surfaces/{}_{}.dat", tables.len(), safe_name(&table.name));
                        files.push((
                            f.clone(),
                            rtable_data_file_with(table, *undefined).into_bytes(),
                        ));
                        tables.push((table.clone(), *undefined, f.clone()));
                        f
                    }
                };
                let spec = table
                    .q0_nominal
                    .map(|q0| (std::f64::consts::PI * q0).clamp(0.01, 1.0))
                    .unwrap_or(0.2);
                road.push_str(&plasdata_material(
                    &mat,
                    &file,
                    table,
                    spec,
                    alpha_override.unwrap_or(*alpha),
                ));
            }
            StripMaterial::Lambertian { reflectance } => {
                let _ = writeln!(
                    road,
                    "# Lambertian, reflectance {rho} (q = rho/pi)\nvoid plastic {mat}\n0\n0\n5 {rho} {rho} {rho} 0 0",
                    rho = num(*reflectance)
                );
            }
        }
        let (x0, x1) = s.x_range;
        let _ = writeln!(
            road,
            "\n{mat} polygon strip_{i}_{id}\n0\n0\n12\n  {x0} {y0} 0\n  {x1} {y0} 0\n  {x1} {y1} 0\n  {x0} {y1} 0\n",
            id = safe_name(&st.id),
            x0 = num(x0),
            x1 = num(x1),
            y0 = num(st.y0),
            y1 = num(st.y1),
        );
    }
    road
}
