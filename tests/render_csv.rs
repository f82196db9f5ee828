//! CSV of the grids round-trips to the result's own values: the luminance and E_h grids to the
//! JSON result of POST /v1/evaluate (same scheme, same pipeline), the other illuminances and
//! the TI positions to the evaluation they come from.

use std::collections::HashMap;

use roadlux::api::dto::scheme::SchemeRequest;
use roadlux::api::service::{self, Catalog};
use roadlux::calc::Control;
use roadlux::config::Limits;
use roadlux::render::{ColorMap, PlanSpec, Quantity, csv};

struct Section {
    head: HashMap<String, String>,
    columns: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn sections(text: &str) -> Vec<Section> {
    let mut out: Vec<Section> = Vec::new();
    for block in text.split("\n\n") {
        let mut lines = block.lines();
        let head = lines.next().unwrap();
        assert!(head.starts_with("# "), "{head}");
        let head = head[2..]
            .split(' ')
            .map(|kv| match kv.split_once('=') {
                Some((k, v)) => (k.to_string(), v.to_string()),
                None => (kv.to_string(), String::new()),
            })
            .collect();
        let columns = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        out.push(Section {
            head,
            columns,
            rows,
        });
    }
    out
}

fn f(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s}"))
}

#[test]
fn every_grid_round_trips_to_the_result() {
    let path = format!(
        "{}/examples/two-lane-m-class.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let req: SchemeRequest = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let limits = Limits::default();
    let p = service::prepare(&req, &Catalog::new(&limits), &limits).unwrap();
    let parts = service::compute(&p, &Control::none()).unwrap_or_else(|_| panic!());
    let json = serde_json::to_value(service::to_result(&p, &parts)).unwrap();
    let text = csv::all_csv(&parts.ev);
    let secs = sections(&text);
    let n_obs: usize = parts
        .ev
        .carriageways
        .iter()
        .map(|c| c.observers.len())
        .sum();
    assert_eq!(secs.len(), n_obs + 6 * parts.ev.strips.len() + n_obs);
    let area_json = |id: &str| {
        json["areas"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["id"] == id)
            .unwrap_or_else(|| panic!("no area {id} in {}", &json["areas"].to_string()[..200]))
            .clone()
    };
    let mut checked = 0;
    for s in &secs {
        let area = &s.head["area"];
        if s.head.contains_key("ti_positions") {
            let o: usize = s.head["observer"].parse().unwrap();
            let tp = &area_json(area)["luminance"]["observers"][o]["ti_positions"];
            let tp = tp.as_array().unwrap();
            assert_eq!(s.rows.len(), tp.len());
            for (r, j) in s.rows.iter().zip(tp) {
                for k in 0..3 {
                    assert_eq!(f(&r[k]), j["eye"][k].as_f64().unwrap());
                }
                assert_eq!(f(&r[3]), j["lv"].as_f64().unwrap());
                assert_eq!(r[4].parse::<f64>().ok(), j["ti"].as_f64());
            }
            checked += 1;
            continue;
        }
        let q = Quantity::parse(&s.head["quantity"]).unwrap();
        assert_eq!(s.columns, ["x_m", "y_m", &csv::column(q)]);
        assert_eq!(s.head["unit"], q.unit_ascii());
        let grid_json = match q {
            Quantity::Luminance => {
                let o: usize = s.head["observer"].parse().unwrap();
                Some(area_json(area)["luminance"]["observers"][o]["grid"].clone())
            }
            Quantity::Eh => Some(area_json(area)["illuminance"]["grid"].clone()),
            _ => None,
        };
        match grid_json {
            Some(g) => {
                let (xs, ys) = (g["x"].as_array().unwrap(), g["y"].as_array().unwrap());
                assert_eq!(s.rows.len(), xs.len() * ys.len());
                for (k, r) in s.rows.iter().enumerate() {
                    let (i, j) = (k / ys.len(), k % ys.len());
                    assert_eq!(f(&r[0]), xs[i].as_f64().unwrap());
                    assert_eq!(f(&r[1]), ys[j].as_f64().unwrap());
                    assert_eq!(
                        f(&r[2]),
                        g["values"][i][j].as_f64().unwrap(),
                        "{area} {q:?}"
                    );
                }
            }
            None => {
                let st = parts.ev.strips.iter().find(|x| &x.id == area).unwrap();
                let g = match q {
                    Quantity::Ehs => &st.grids.ehs,
                    Quantity::EscPosX => &st.grids.esc_facing_pos_x,
                    Quantity::EscNegX => &st.grids.esc_facing_neg_x,
                    Quantity::EvPosX => &st.grids.ev_facing_pos_x,
                    _ => &st.grids.ev_facing_neg_x,
                };
                let vals: Vec<f64> = s.rows.iter().map(|r| f(&r[2])).collect();
                assert_eq!(vals, g.values);
            }
        }
        checked += 1;
    }
    assert_eq!(checked, secs.len());

    let one = csv::grid_csv(
        &p.scheme,
        &parts.ev,
        &PlanSpec {
            area: "road".into(),
            quantity: Quantity::Luminance,
            observer: Some(1),
            colormap: ColorMap::Viridis,
        },
    )
    .unwrap();
    let s = &sections(&one)[0];
    assert_eq!(s.head["observer"], "1");
    let g = &area_json("road")["luminance"]["observers"][1]["grid"]["values"];
    assert_eq!(f(&s.rows[0][2]), g[0][0].as_f64().unwrap());
}
