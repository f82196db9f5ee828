//! Isolines by marching squares on a calculation grid (Lorensen & Cline's squares in 2-D):
//! each cell of four neighbouring points is crossed where the level lies between two corner
//! values, at the linearly interpolated position; saddles are resolved by the cell's mean.
//! The segments are then joined into polylines. Coordinates are the grid's own (m).

use crate::calc::Grid;

/// A polyline in grid coordinates (x, y) in m.
pub type Polyline = Vec<[f64; 2]>;

/// Segments of the isoline at `level` over `g`, one per crossed cell edge pair.
pub fn segments(g: &Grid, level: f64) -> Vec<[[f64; 2]; 2]> {
    let (nx, ny) = (g.x.len(), g.y.len());
    let mut out = Vec::new();
    if nx < 2 || ny < 2 {
        return out;
    }
    for i in 0..nx - 1 {
        for j in 0..ny - 1 {
            cell(g, i, j, level, &mut out);
        }
    }
    out
}

/// The crossing on the edge from corner `a` (value va) to `b` (value vb).
/// Computed from the lexicographically lower corner, so that the two cells sharing an edge
/// find bit-identical points (and the joining below matches them).
fn cross(a: [f64; 2], va: f64, b: [f64; 2], vb: f64, level: f64) -> [f64; 2] {
    let (a, va, b, vb) = if (a[0], a[1]) <= (b[0], b[1]) {
        (a, va, b, vb)
    } else {
        (b, vb, a, va)
    };
    let t = if vb == va {
        0.5
    } else {
        (level - va) / (vb - va)
    };
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

fn cell(g: &Grid, i: usize, j: usize, level: f64, out: &mut Vec<[[f64; 2]; 2]>) {
    // corners counter-clockwise: 0 = (i, j), 1 = (i+1, j), 2 = (i+1, j+1), 3 = (i, j+1)
    let p = [
        [g.x[i], g.y[j]],
        [g.x[i + 1], g.y[j]],
        [g.x[i + 1], g.y[j + 1]],
        [g.x[i], g.y[j + 1]],
    ];
    let v = [
        g.at(i, j),
        g.at(i + 1, j),
        g.at(i + 1, j + 1),
        g.at(i, j + 1),
    ];
    if v.iter().any(|x| !x.is_finite()) {
        return;
    }
    let above: Vec<bool> = v.iter().map(|&x| x >= level).collect();
    // crossings on edges k = (k, k+1)
    let mut xs: Vec<(usize, [f64; 2])> = Vec::with_capacity(4);
    for k in 0..4 {
        let l = (k + 1) % 4;
        if above[k] != above[l] {
            xs.push((k, cross(p[k], v[k], p[l], v[l], level)));
        }
    }
    match xs.len() {
        2 => out.push([xs[0].1, xs[1].1]),
        4 => {
            // saddle: corners 0 and 2 on one side. If the centre is on the side of corner 0,
            // the high (or low) corners 0 and 2 are joined: pair edges (0,1)+(1,2) and (2,3)+(3,0)
            // cut corner 1 and corner 3 off; otherwise cut corners 0 and 2 off.
            let centre = (v[0] + v[1] + v[2] + v[3]) / 4.0;
            if (centre >= level) == above[0] {
                out.push([xs[0].1, xs[1].1]);
                out.push([xs[2].1, xs[3].1]);
            } else {
                out.push([xs[3].1, xs[0].1]);
                out.push([xs[1].1, xs[2].1]);
            }
        }
        _ => {}
    }
}

/// The isoline at `level` as polylines (segments joined end to end).
pub fn isolines(g: &Grid, level: f64) -> Vec<Polyline> {
    join(segments(g, level))
}

fn key(p: [f64; 2]) -> (i64, i64) {
    ((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64)
}

/// Joins segments sharing end points into polylines.
fn join(segs: Vec<[[f64; 2]; 2]>) -> Vec<Polyline> {
    use std::collections::HashMap;
    let mut ends: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, s) in segs.iter().enumerate() {
        ends.entry(key(s[0])).or_default().push(k);
        ends.entry(key(s[1])).or_default().push(k);
    }
    let mut used = vec![false; segs.len()];
    let mut lines = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line: std::collections::VecDeque<[f64; 2]> =
            [segs[start][0], segs[start][1]].into_iter().collect();
        for forward in [true, false] {
            loop {
                let tip = if forward {
                    *line.back().unwrap_or(&[0.0, 0.0])
                } else {
                    *line.front().unwrap_or(&[0.0, 0.0])
                };
                let next = ends
                    .get(&key(tip))
                    .and_then(|c| c.iter().copied().find(|&k| !used[k]));
                let Some(k) = next else { break };
                used[k] = true;
                let s = segs[k];
                let other = if key(s[0]) == key(tip) { s[1] } else { s[0] };
                if forward {
                    line.push_back(other);
                } else {
                    line.push_front(other);
                }
            }
        }
        lines.push(line.into_iter().collect());
    }
    lines
}

/// Length of a polyline, m.
pub fn length(l: &Polyline) -> f64 {
    l.windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn grid(nx: usize, ny: usize, f: impl Fn(f64, f64) -> f64) -> Grid {
        let x: Arc<[f64]> = (0..nx).map(|i| i as f64 + 0.5).collect();
        let y: Arc<[f64]> = (0..ny).map(|j| j as f64 * 0.5 + 0.25).collect();
        let mut values = Vec::new();
        for &xi in x.iter() {
            for &yj in y.iter() {
                values.push(f(xi, yj));
            }
        }
        Grid { x, y, values }
    }

    #[test]
    fn a_ramp_gives_one_straight_line_at_the_level() {
        // v = 2x: the level 7 lies at x = 3.5, across the whole grid in y
        let g = grid(10, 6, |x, _| 2.0 * x);
        let lines = isolines(&g, 7.0);
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert_eq!(l.len(), 6);
        for p in l {
            assert!((p[0] - 3.5).abs() < 1e-12, "{p:?}");
        }
        let ys: Vec<f64> = l.iter().map(|p| p[1]).collect();
        let (lo, hi) = (
            ys.iter().cloned().fold(9.0, f64::min),
            ys.iter().cloned().fold(-9.0, f64::max),
        );
        assert_eq!((lo, hi), (0.25, 2.75));
    }

    #[test]
    fn a_bump_gives_a_closed_ring_at_its_radius() {
        let g = grid(41, 81, |x, y| {
            100.0 - ((x - 20.5).powi(2) + (y - 20.25).powi(2))
        });
        let lines = isolines(&g, 100.0 - 6.1 * 6.1); // r = 6.1, through no grid point
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert_eq!(key(l[0]), key(*l.last().unwrap()), "closed");
        for p in l {
            let r = ((p[0] - 20.5).powi(2) + (p[1] - 20.25).powi(2)).sqrt();
            assert!((r - 6.1).abs() < 0.05, "r = {r}");
        }
    }

    #[test]
    fn no_crossing_no_line() {
        let g = grid(5, 5, |x, _| x);
        assert!(isolines(&g, 100.0).is_empty());
    }
}
