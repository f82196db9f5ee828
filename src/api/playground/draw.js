// Inline SVG drawings: the live cross-section with its dimensions and the Pareto scatter plot.
// They draw what the user typed (dimensions) or what the API answered (results); they compute
// no lighting quantity.

const NS = 'http://www.w3.org/2000/svg';

function svg(tag, attrs = {}, text) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text !== undefined) e.textContent = text;
  return e;
}

const KIND_CLASS = {
  carriageway: 'k-road', footway: 'k-foot', cycle_track: 'k-cycle', median: 'k-median',
  verge: 'k-verge', parking_lane: 'k-parking',
};

const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);
const label = (v) => (num(v) === null ? '?' : String(v));

/** Luminaire rows to draw: the scheme's explicit rows, and the rows that the last evaluation
 * reports (which include the expanded arrangements) when it is of this scheme. */
function luminaires(scheme, usedRows) {
  if (usedRows && usedRows.length) return usedRows.map((r) => ({ y: r.y, h: r.height, origin: r.origin }));
  return (scheme.rows || []).map((r, i) => ({ y: r.y, h: r.height, origin: `rows[${i}]` }));
}

/** Draws the cross-section of `scheme` into `box`: strips to scale with their widths, lane
 * lines, luminaires at their y and height, and a legend naming each strip. */
export function drawCrossSection(box, scheme, usedRows) {
  const strips = scheme.profile || [];
  const widths = strips.map((s) => Math.max(num(s.width) ?? 0, 0));
  const total = widths.reduce((a, b) => a + b, 0);
  const lum = luminaires(scheme, usedRows).filter((l) => num(l.y) !== null && num(l.h) !== null);
  const maxH = Math.max(1, ...lum.map((l) => l.h));
  // the drawing's own width follows its box, so that its text stays readable on a phone
  const W = Math.max(320, Math.min(800, box.clientWidth || 800)), left = 30;
  const scale = Math.min((W - 2 * left) / Math.max(total, 1), 180 / maxH);
  const ground = 36 + maxH * scale;
  const H = ground + 84;
  const x0 = left + ((W - 2 * left) - total * scale) / 2;
  const root = svg('svg', {
    viewBox: `0 0 ${W} ${H}`, role: 'img', class: 'cross-section',
    'aria-label': `Cross-section: ${strips.length} strips, ${total} m in all, ${lum.length} luminaire rows`,
  });
  let y = 0;
  strips.forEach((s, i) => {
    const x = x0 + y * scale, w = widths[i] * scale;
    root.append(svg('rect', { x, y: ground, width: Math.max(w, 0.5), height: 22, class: `strip ${KIND_CLASS[s.kind] || ''}` }));
    if (s.kind === 'carriageway' && (s.lanes || 0) > 1) {
      for (let k = 1; k < s.lanes; k++) {
        const lx = x + (w * k) / s.lanes;
        root.append(svg('line', { x1: lx, y1: ground + 3, x2: lx, y2: ground + 19, class: 'lane-mark' }));
      }
    }
    // the strip's number (named in the legend), clear of the lane lines
    const nx = w > 40 ? x + 10 : x + w / 2;
    root.append(svg('text', { x: nx, y: ground + 15, class: s.kind === 'carriageway' ? 'strip-no light' : 'strip-no' }, String(i + 1)));
    y += widths[i];
    if (!(num(s.width) > 0)) return; // no dimension for a width that is not valid (yet)
    // dimension line and its label (the width the user entered)
    root.append(svg('line', { x1: x, y1: ground + 34, x2: x + w, y2: ground + 34, class: 'dim' }));
    root.append(svg('line', { x1: x, y1: ground + 28, x2: x, y2: ground + 40, class: 'dim' }));
    root.append(svg('line', { x1: x + w, y1: ground + 28, x2: x + w, y2: ground + 40, class: 'dim' }));
    root.append(svg('text', { x: x + w / 2, y: ground + 54, class: 'dim-text' }, `${label(s.width)} m`));
  });
  root.append(svg('text', { x: W / 2, y: ground + 76, class: 'dim-text total' }, `total ${Math.round(total * 1000) / 1000} m`));
  for (const l of lum) {
    const px = x0 + l.y * scale, top = ground - l.h * scale;
    root.append(svg('line', { x1: px, y1: ground, x2: px, y2: top, class: 'pole' }));
    root.append(svg('circle', { cx: px, cy: top, r: 6, class: 'lantern' }));
    // labels on the outer side of the pole, so that two rows near the middle stay legible
    const side = px < W / 2 ? { x: px - 10, 'text-anchor': 'end' } : { x: px + 10, 'text-anchor': 'start' };
    root.append(svg('text', { ...side, y: top + 5, class: 'pole-text' }, `h ${l.h} m`));
    root.append(svg('text', { ...side, y: top + 21, class: 'pole-y' }, `y ${l.y} m`));
  }
  root.append(svg('text', { x: 8, y: 18, class: 'axis-note' },
    usedRows && usedRows.length ? 'luminaires as used in the last evaluation' : 'luminaire rows as entered (arrangements: after Evaluate)'));
  const legend = document.createElement('ol');
  legend.className = 'legend';
  strips.forEach((s, i) => {
    const li = document.createElement('li');
    const bad = num(s.width) > 0 ? '' : ' · width not valid';
    li.textContent = `${i + 1} ${s.id} · ${s.kind}${s.class ? ' · ' + s.class : ''}${bad}`;
    legend.append(li);
  });
  box.replaceChildren(root, legend);
}

/** A few round tick values covering [lo, hi]. */
function ticks(lo, hi, n = 4) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / n;
  const p = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) out.push(Number(v.toPrecision(12)));
  return out;
}

/** Scatter of options: `points` = [{x, y, front, label}], axes named `xName`, `yName`. */
export function drawScatter(box, points, xName, yName) {
  const W = 520, H = 320, l = 64, r = 16, t = 16, b = 48;
  const xs = points.map((p) => p.x), ys = points.map((p) => p.y);
  const pad = (lo, hi) => (hi > lo ? [lo - (hi - lo) * 0.05, hi + (hi - lo) * 0.05] : [lo - 1, hi + 1]);
  const [x0, x1] = pad(Math.min(...xs), Math.max(...xs));
  const [y0, y1] = pad(Math.min(...ys), Math.max(...ys));
  const sx = (v) => l + ((v - x0) / (x1 - x0)) * (W - l - r);
  const sy = (v) => H - b - ((v - y0) / (y1 - y0)) * (H - t - b);
  const root = svg('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', class: 'scatter',
    'aria-label': `Options: ${yName} against ${xName}; the Pareto front is highlighted` });
  root.append(svg('rect', { x: l, y: t, width: W - l - r, height: H - t - b, class: 'plot-area' }));
  for (const v of ticks(x0, x1)) {
    root.append(svg('line', { x1: sx(v), y1: H - b, x2: sx(v), y2: H - b + 5, class: 'axis' }));
    root.append(svg('text', { x: sx(v), y: H - b + 18, class: 'tick' }, String(v)));
  }
  for (const v of ticks(y0, y1)) {
    root.append(svg('line', { x1: l - 5, y1: sy(v), x2: l, y2: sy(v), class: 'axis' }));
    root.append(svg('text', { x: l - 8, y: sy(v) + 4, class: 'tick y' }, String(v)));
  }
  root.append(svg('text', { x: l + (W - l - r) / 2, y: H - 8, class: 'axis-name' }, xName));
  root.append(svg('text', { x: 14, y: t + (H - t - b) / 2, class: 'axis-name', transform: `rotate(-90 14 ${t + (H - t - b) / 2})` }, yName));
  const front = points.filter((p) => p.front).sort((a, c) => a.x - c.x);
  if (front.length > 1) {
    root.append(svg('polyline', { points: front.map((p) => `${sx(p.x)},${sy(p.y)}`).join(' '), class: 'front-line' }));
  }
  for (const p of points) {
    const c = svg('circle', { cx: sx(p.x), cy: sy(p.y), r: p.front ? 5 : 4, class: p.front ? 'pt front' : 'pt' });
    c.append(svg('title', {}, p.label));
    root.append(c);
  }
  box.replaceChildren(root);
}
