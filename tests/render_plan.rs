//! Plan pictures: the SVG parses (usvg, with the embedded font), has every part a reader needs,
//! and its isolines lie where a grid with known contours puts them.

use std::sync::Arc;

use roadlux::api::dto::scheme::SchemeRequest;
use roadlux::api::service::{self, Catalog, Parts, Prepared};
use roadlux::calc::Control;
use roadlux::config::Limits;
use roadlux::render::plan::{self, Layout};
use roadlux::render::{ColorMap, PlanSpec, Quantity, raster};

fn example(name: &str) -> (Prepared, Parts) {
    let path = format!("{}/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let req: SchemeRequest = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let limits = Limits::default();
    let catalog = Catalog::new(&limits);
    let p = service::prepare(&req, &catalog, &limits).unwrap_or_else(|e| panic!("{e:?}"));
    let parts = service::compute(&p, &Control::none()).unwrap_or_else(|_| panic!("cancelled"));
    (p, parts)
}

fn spec(area: &str, q: Quantity) -> PlanSpec {
    PlanSpec {
        area: area.into(),
        quantity: q,
        observer: None,
        colormap: ColorMap::Viridis,
    }
}

/// Every path of the tree with its id and its points in the drawing's user space.
fn paths(t: &resvg::usvg::Tree) -> Vec<(String, Vec<(f32, f32)>)> {
    fn walk(g: &resvg::usvg::Group, out: &mut Vec<(String, Vec<(f32, f32)>)>) {
        for node in g.children() {
            match node {
                resvg::usvg::Node::Group(g) => walk(g, out),
                resvg::usvg::Node::Path(p) => {
                    let ts = p.abs_transform();
                    let pts = p
                        .data()
                        .points()
                        .iter()
                        .map(|q| {
                            let mut q = *q;
                            ts.map_point(&mut q);
                            (q.x, q.y)
                        })
                        .collect();
                    out.push((p.id().to_string(), pts));
                }
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    walk(t.root(), &mut out);
    out
}

#[test]
fn every_grid_of_the_examples_draws_and_parses() {
    for name in [
        "two-lane-m-class.json",
        "dual-carriageway-twin-central.json",
        "residential-p-class.json",
    ] {
        let (p, parts) = example(name);
        for st in &p.scheme.strips {
            for q in Quantity::ALL {
                let r = plan::plan_svg(&p.scheme, &parts.ev, &spec(&st.id, q));
                let is_cw = parts.ev.carriageways.iter().any(|c| c.strip_id() == st.id);
                match r {
                    Ok(svg) => {
                        let t =
                            raster::tree(&svg).unwrap_or_else(|e| panic!("{name} {}: {e}", st.id));
                        assert!(t.size().width() > 500.0);
                        for part in [
                            "id=\"cells\"",
                            "id=\"isolines\"",
                            "id=\"legend\"",
                            "id=\"scale-bar\"",
                            "id=\"luminaires\"",
                            "id=\"strips\"",
                        ] {
                            assert!(svg.contains(part), "{name} {} {q:?}: no {part}", st.id);
                        }
                        assert!(svg.contains(&st.id));
                        assert!(svg.contains(q.unit()));
                    }
                    Err(e) => {
                        assert!(
                            q == Quantity::Luminance && !is_cw,
                            "{name} {} {q:?}: {e:?}",
                            st.id
                        );
                        assert_eq!(e.param, "area");
                    }
                }
            }
        }
    }
}

trait StripId {
    fn strip_id(&self) -> &str;
}
impl StripId for roadlux::calc::CarriagewayResult {
    fn strip_id(&self) -> &str {
        &self.id
    }
}

#[test]
fn the_title_carries_the_results_metrics() {
    let (p, parts) = example("two-lane-m-class.json");
    let svg = plan::plan_svg(&p.scheme, &parts.ev, &spec("road", Quantity::Luminance)).unwrap();
    let cw = &parts.ev.carriageways[0];
    let o = cw.worst.uo_observer;
    let m = cw.observers[o].metrics;
    assert!(
        svg.contains(&format!("Lav = {:.2} cd/m²", m.lav)),
        "{}",
        &svg[..600]
    );
    assert!(svg.contains(&format!("Uo = {:.2}", m.uo)));
    assert!(svg.contains(&format!("observer {o}")));
    let svg = plan::plan_svg(&p.scheme, &parts.ev, &spec("footway-south", Quantity::Eh)).unwrap();
    let m = parts.ev.strips[0].metrics;
    assert!(
        svg.contains(&format!("Eav = {:.2} lx", m.eav))
            || svg.contains(&format!("Eav = {:.1} lx", m.eav))
    );
}

/// E_h replaced by the ramp v = a·(x − x0): the isoline at level v lies at x = x0 + v/a, a
/// straight line across the whole grid (marching squares interpolates linear data exactly).
#[test]
fn a_linear_ramp_gives_straight_isolines_at_the_known_positions() {
    let (p, mut parts) = example("two-lane-m-class.json");
    let k = parts.ev.strips.iter().position(|s| s.id == "road").unwrap();
    let g = &mut parts.ev.strips[k].grids.eh;
    let (x0, a) = (g.x[0], 0.8);
    let ny = g.y.len();
    let xs: Arc<[f64]> = g.x.clone();
    for (i, x) in xs.iter().enumerate() {
        for j in 0..ny {
            g.values[i * ny + j] = a * (x - x0);
        }
    }
    let (gx_last, y_lo, y_hi) = (xs[xs.len() - 1], g.y[0], g.y[ny - 1]);
    let vmax = a * (gx_last - x0);
    let svg = plan::plan_svg(&p.scheme, &parts.ev, &spec("road", Quantity::Eh)).unwrap();
    let t = raster::tree(&svg).unwrap();
    let l: Layout = plan::layout(&p.scheme);
    let (step, levels) = {
        let s = plan::scale_of(&parts.ev.strips[k].grids.eh, ColorMap::Viridis);
        (s.step, s.levels)
    };
    assert!(levels.len() >= 4, "{levels:?}");
    assert!(step > 0.0 && vmax > 0.0);
    let ps = paths(&t);
    for lv in &levels {
        let id = format!("iso-{}", roadlux::render::svg::label_fixed(*lv, step));
        let (_, pts) = ps.iter().find(|(i, _)| *i == id).unwrap_or_else(|| {
            panic!(
                "no path {id}; have {:?}",
                ps.iter().map(|p| &p.0).collect::<Vec<_>>()
            )
        });
        let (want_x, _) = l.px(x0 + lv / a, 0.0);
        let (_, top) = l.px(0.0, y_hi);
        let (_, bottom) = l.px(0.0, y_lo);
        for &(x, _) in pts {
            assert!((x as f64 - want_x).abs() < 0.02, "{id}: x {x} ≠ {want_x}");
        }
        let ymin = pts.iter().map(|p| p.1).fold(f32::MAX, f32::min) as f64;
        let ymax = pts.iter().map(|p| p.1).fold(f32::MIN, f32::max) as f64;
        assert!(
            (ymin - top).abs() < 0.02 && (ymax - bottom).abs() < 0.02,
            "{id}: spans {ymin}..{ymax}, grid {top}..{bottom}"
        );
    }
}

#[test]
fn png_is_the_svg_rasterised() {
    let (p, parts) = example("two-lane-m-class.json");
    let svg = plan::plan_svg(&p.scheme, &parts.ev, &spec("road", Quantity::Luminance)).unwrap();
    let png = raster::png(&svg, 1.0).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // a cell's colour appears in the picture where the SVG puts it
    let pm = raster::pixmap(&svg, 1.0).unwrap();
    let l = plan::layout(&p.scheme);
    let cw = &parts.ev.carriageways[0];
    let g = &cw.observers[cw.worst.uo_observer].grid;
    let (px, py) = l.px(g.x[3], g.y[2]);
    let c = pm.pixel(px as u32, py as u32).unwrap();
    let want = plan::scale_of(g, ColorMap::Viridis).rgb(g.at(3, 2));
    let got = [c.red(), c.green(), c.blue()];
    for k in 0..3 {
        assert!(
            (got[k] as i32 - want[k] as i32).abs() <= 2,
            "{got:?} vs {want:?}"
        );
    }
}

#[test]
fn bad_choices_name_their_parameter() {
    let (p, parts) = example("two-lane-m-class.json");
    let e = plan::plan_svg(&p.scheme, &parts.ev, &spec("nowhere", Quantity::Eh)).unwrap_err();
    assert_eq!(e.param, "area");
    let e = plan::plan_svg(
        &p.scheme,
        &parts.ev,
        &spec("footway-south", Quantity::Luminance),
    )
    .unwrap_err();
    assert_eq!(e.param, "area");
    let mut s = spec("road", Quantity::Luminance);
    s.observer = Some(9);
    assert_eq!(
        plan::plan_svg(&p.scheme, &parts.ev, &s).unwrap_err().param,
        "observer"
    );
    let mut s = spec("road", Quantity::Eh);
    s.observer = Some(0);
    assert_eq!(
        plan::plan_svg(&p.scheme, &parts.ev, &s).unwrap_err().param,
        "observer"
    );
    assert!(Quantity::parse("lux").is_none());
}
