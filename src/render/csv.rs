//! CSV of the result's grids: `x_m,y_m,<quantity>_<unit>` with one line per grid point in the
//! result's order (x-major), values in Rust's shortest round-trip form (the same digits as the
//! JSON result). Several grids are sections, each opened by a `# area=… quantity=… unit=…`
//! line and separated by a blank line; the per-observer TI positions follow the grids.

use std::fmt::Write;

use crate::calc::{Evaluation, Grid, TiResult};
use crate::render::plan::{self, PlanError, PlanSpec, Quantity};
use crate::scheme::Scheme;

/// The column name of a quantity: its name and unit, `luminance_cd_per_m2`, `eh_lx`.
pub fn column(q: Quantity) -> String {
    format!("{}_{}", q.name(), q.unit_ascii())
}

fn section(out: &mut String, area: &str, q: Quantity, observer: Option<usize>, g: &Grid) {
    let _ = write!(out, "# area={area} quantity={} ", q.name());
    if let Some(o) = observer {
        let _ = write!(out, "observer={o} ");
    }
    let _ = writeln!(out, "unit={} state=maintained", q.unit_ascii());
    let _ = writeln!(out, "x_m,y_m,{}", column(q));
    let ny = g.y.len();
    for (i, x) in g.x.iter().enumerate() {
        for (j, y) in g.y.iter().enumerate() {
            let _ = writeln!(out, "{x},{y},{}", g.values[i * ny + j]);
        }
    }
}

fn ti_section(out: &mut String, area: &str, observer: usize, ti: &TiResult) {
    let state = match ti.state {
        crate::scheme::State::Initial => "initial",
        crate::scheme::State::Maintained => "maintained",
    };
    let _ = writeln!(
        out,
        "# area={area} ti_positions observer={observer} unit=percent state={state}"
    );
    let _ = writeln!(
        out,
        "eye_x_m,eye_y_m,eye_z_m,lv_cd_per_m2,ti_percent,counted_luminaires,screened_luminaires"
    );
    for p in &ti.positions {
        let ti = p.ti.map(|t| t.to_string()).unwrap_or_default();
        let _ = writeln!(
            out,
            "{},{},{},{},{ti},{},{}",
            p.x,
            p.y,
            p.z,
            p.lv,
            p.counted,
            p.screened.len()
        );
    }
}

/// One grid, as chosen by `spec` (the colour map is ignored).
pub fn grid_csv(scheme: &Scheme, ev: &Evaluation, spec: &PlanSpec) -> Result<String, PlanError> {
    let sel = plan::select(scheme, ev, spec)?;
    let mut out = String::with_capacity(40 * sel.grid.values.len() + 128);
    section(&mut out, &spec.area, spec.quantity, sel.observer, sel.grid);
    Ok(out)
}

/// Every grid of the result: luminance per carriageway observer, then every strip's
/// illuminances, then the TI positions of every observer.
pub fn all_csv(ev: &Evaluation) -> String {
    let mut out = String::new();
    let mut first = true;
    let mut sep = |out: &mut String| {
        if !first {
            out.push('\n');
        }
        first = false;
    };
    for cw in &ev.carriageways {
        for (k, o) in cw.observers.iter().enumerate() {
            sep(&mut out);
            section(&mut out, &cw.id, Quantity::Luminance, Some(k), &o.grid);
        }
    }
    for s in &ev.strips {
        let g = &s.grids;
        for (q, grid) in [
            (Quantity::Eh, &g.eh),
            (Quantity::Ehs, &g.ehs),
            (Quantity::EscPosX, &g.esc_facing_pos_x),
            (Quantity::EscNegX, &g.esc_facing_neg_x),
            (Quantity::EvPosX, &g.ev_facing_pos_x),
            (Quantity::EvNegX, &g.ev_facing_neg_x),
        ] {
            sep(&mut out);
            section(&mut out, &s.id, q, None, grid);
        }
    }
    for cw in &ev.carriageways {
        for (k, o) in cw.observers.iter().enumerate() {
            if let Some(ti) = &o.ti {
                sep(&mut out);
                ti_section(&mut out, &cw.id, k, ti);
            }
        }
    }
    out
}
