// Shows what the API answered: per-area metrics with required values, pass/fail and margins,
// the energy block, and the optimiser's options. Every number cell keeps the API's value in
// data-value; the text is that value rounded for reading.

import { el } from './editor.js';
import { drawScatter } from './draw.js';

/** The API's number rounded for reading (3 significant figures, at most 3 decimals). */
export function fmt(v) {
  if (typeof v !== 'number' || !Number.isFinite(v)) return '–';
  const a = Math.abs(v);
  if (v === 0) return '0';
  if (a < 1) return v.toPrecision(3);
  return v.toFixed(a >= 100 ? 0 : a >= 10 ? 1 : 2);
}

/** A table cell holding one number of the API. */
export function numCell(v, attrs = {}) {
  return el('td', { class: 'num', 'data-value': typeof v === 'number' ? String(v) : '', text: fmt(v), ...attrs });
}

const pct = (m) => (typeof m === 'number' && Number.isFinite(m) ? `${m >= 0 ? '+' : ''}${(m * 100).toFixed(1)} %` : '–');

function verdict(pass, counts = true) {
  const cls = !counts ? 'badge advisory' : pass ? 'badge pass' : 'badge fail';
  return el('span', { class: cls, text: pass ? 'pass' : 'fail' });
}

/** A unit after a number; the API writes `1` for ratios. */
const unit = (u) => (u && u !== '1' ? ` ${u}` : '');

function criteriaTable(area) {
  const c = area.compliance;
  const head = el('tr', {}, ...['Metric', 'Value', 'Required', 'Margin', 'Result'].map((h) => el('th', { scope: 'col', text: h })));
  const body = c.criteria.map((k, i) => el('tr', { 'data-metric': k.metric, 'data-criterion': i, class: k.counts ? '' : 'advisory' },
    el('th', { scope: 'row', class: 'metric', text: k.metric + (k.counts ? '' : ' (advisory)') }),
    el('td', { class: 'num', 'data-field': 'value', 'data-value': typeof k.value === 'number' ? String(k.value) : '', text: `${fmt(k.value)}${unit(k.unit)}` }),
    el('td', { class: 'num', 'data-value': String(k.required), 'data-field': 'required', text: `${k.op} ${fmt(k.required)}${unit(k.unit)}` }),
    el('td', { class: 'num', 'data-value': k.margin ?? '', 'data-field': 'margin', text: pct(k.margin) }),
    el('td', {}, verdict(k.pass, k.counts))));
  return el('table', { class: 'criteria' },
    el('caption', { text: `${c.class} (${c.standard})` }), el('thead', {}, head), el('tbody', {}, ...body));
}

/** Summary figures of an area (luminance of carriageways, illuminance of every strip). */
function figures(area) {
  const items = [];
  const L = area.luminance, E = area.illuminance;
  if (L) {
    items.push(['Lav', L.lav, 'cd/m²', 'lav'], ['Uo', L.uo, '', 'uo'], ['Ul', L.ul, '', 'ul'],
      ['TI', L.ti, '%', 'ti'], ['EIR', L.eir, '', 'eir']);
  }
  if (E) items.push(['Eav', E.eav, 'lx', 'eav'], ['Emin', E.emin, 'lx', 'emin'], ['Uo (E)', E.uo, '', 'uo_e']);
  return el('dl', { class: 'figures' }, ...items.map(([k, v, u, key]) => el('div', {},
    el('dt', { text: k }),
    el('dd', { 'data-figure': key, 'data-value': typeof v === 'number' ? String(v) : '', text: `${fmt(v)}${u ? ' ' + u : ''}` }))));
}

function energyBlock(e) {
  const rows = [
    ['D_P', e.dp_w_per_lx_m2, 'W/(lx·m²)', 'dp'], ['D_E', e.de_wh_per_m2, 'Wh/(m²·yr)', 'de'],
    ['Power per km', e.w_per_km, 'W/km', 'w_per_km'], ['Poles per km', e.poles_per_km, '1/km', 'poles_per_km'],
    ['Energy per km', e.kwh_per_km_year, 'kWh/(km·yr)', 'kwh_per_km_year'],
    ['System power per field', e.system_power_w, 'W', 'system_power_w'], ['Field length', e.repeat_length_m, 'm', 'repeat_length_m'],
  ];
  return el('section', { class: 'energy', 'aria-labelledby': 'h-energy' },
    el('h3', { id: 'h-energy', text: 'Energy (EN 13201-5)' }),
    el('table', {}, el('tbody', {}, ...rows.map(([k, v, u, key]) =>
      el('tr', { 'data-energy': key }, el('th', { scope: 'row', text: k }), numCell(v), el('td', { text: u }))))),
    e.notes && e.notes.length ? el('ul', { class: 'notes' }, ...e.notes.map((n) => el('li', { text: n }))) : null);
}

/** Renders an evaluation result. */
export function renderResult(box, res) {
  const parts = [];
  const allPass = res.areas.filter((a) => a.compliance).every((a) => a.compliance.pass);
  parts.push(el('p', { class: 'overall', id: 'overall' }, verdict(allPass),
    ` ${res.areas.filter((a) => a.compliance).length} classed strips`));
  for (const a of res.areas) {
    const sec = el('section', { class: 'area', 'data-area': a.id, 'aria-label': `Area ${a.id}` },
      el('h3', {}, `${a.id} `, el('small', { text: `${a.kind}${a.class ? ' · ' + a.class : ''}` }),
        a.compliance ? verdict(a.compliance.pass) : null),
      figures(a));
    if (a.compliance) {
      sec.append(el('div', { class: 'table-wrap' }, criteriaTable(a)));
      if (a.compliance.notes && a.compliance.notes.length) {
        sec.append(el('ul', { class: 'notes' }, ...a.compliance.notes.map((n) => el('li', { text: n }))));
      }
    }
    parts.push(sec);
  }
  if (res.energy) parts.push(energyBlock(res.energy));
  if (res.warnings && res.warnings.length) {
    parts.push(el('section', { class: 'warnings' }, el('h3', { text: 'Warnings' }),
      el('ul', {}, ...res.warnings.map((w) => el('li', { text: w })))));
  }
  box.replaceChildren(...parts);
}

/** Renders the photometry summary of POST /v1/photometry. */
export function renderPhotometry(box, s) {
  const rows = [
    ['Luminaire', s.luminaire], ['Manufacturer', s.manufacturer], ['Format', s.format],
    ['Flux', s.flux_lm, 'lm'], ['Lamp flux', s.lamp_flux_lm, 'lm'], ['LOR', s.lor, ''],
    ['Max intensity', s.max_intensity_cd, 'cd'], ['at C', s.max_intensity_at && s.max_intensity_at.c, '°'],
    ['at γ', s.max_intensity_at && s.max_intensity_at.gamma, '°'], ['Symmetry', s.symmetry],
    ['Throw C', s.throw_c, '°'], ['Input power', s.input_watts, 'W'],
  ];
  const table = el('table', { class: 'summary', 'aria-label': 'Photometry summary' }, el('tbody', {}, ...rows.map(([k, v, u]) =>
    el('tr', {}, el('th', { scope: 'row', text: k }),
      u === undefined ? el('td', { text: v ?? '–' }) : numCell(v), el('td', { text: u ?? '' })))));
  const warn = s.warnings.length
    ? el('ul', { class: 'notes', 'aria-label': 'Photometry warnings' }, ...s.warnings.map((w) =>
      el('li', { text: `${w.line ? 'line ' + w.line + ': ' : ''}${w.field}: ${w.message}` })))
    : el('p', { class: 'note', text: 'No warnings.' });
  box.replaceChildren(el('p', { class: 'note', text: `id ${s.id.slice(0, 16)}…` }), table, warn);
}

const OBJECTIVE = {
  spacing: ['Spacing', 'm'], dp: ['D_P', 'W/(lx·m²)'], de: ['D_E', 'Wh/(m²·yr)'],
  w_per_km: ['Power per km', 'W/km'], poles_per_km: ['Poles per km', '1/km'],
};

/** Renders an optimisation result: table of the best options and the Pareto scatter. */
export function renderOptimisation(box, job, paretoAxes) {
  const r = job.result;
  const parts = [el('p', { class: 'note', id: 'optimise-summary' },
    `${job.status}${r.partial ? ' (partial)' : ''}: ${r.done} of ${r.total} combinations, ${r.passing} passing, `
    + `${r.layouts_evaluated} layouts scored, ranked by ${r.rank_by}.`)];
  const cols = ['#', 'Spacing (m)', 'Height (m)', 'Flux factor', 'Row y (m)', 'Tilt (°)', 'W/km', 'D_P (W/(lx·m²))', 'D_E (Wh/(m²·yr))', 'Poles/km', 'Min margin'];
  const row = (o, i) => el('tr', { 'data-option': i },
    el('th', { scope: 'row', text: String(i + 1) }), numCell(o.spacing, { 'data-field': 'spacing' }),
    numCell(o.combination.height), numCell(o.combination.flux_factor), numCell(o.combination.row_y),
    numCell(o.combination.tilt), numCell(o.objectives.w_per_km), numCell(o.objectives.dp),
    numCell(o.objectives.de), numCell(o.objectives.poles_per_km),
    el('td', { class: 'num', 'data-value': o.min_margin ?? '', text: pct(o.min_margin) }));
  if (r.top.length) {
    parts.push(el('div', { class: 'table-wrap' }, el('table', { class: 'options', id: 'options-table' },
      el('caption', { text: `Best ${r.top.length} options by ${r.rank_by}` }),
      el('thead', {}, el('tr', {}, ...cols.map((c) => el('th', { scope: 'col', text: c })))),
      el('tbody', {}, ...r.top.map(row)))));
  } else {
    parts.push(el('p', { class: 'note', text: 'No passing option in the searched range.' }));
  }
  const [xa, ya] = paretoAxes;
  const pts = [];
  const add = (o, front) => {
    const x = o.objectives[xa], y = o.objectives[ya];
    if (typeof x === 'number' && typeof y === 'number') {
      pts.push({ x, y, front, label: `${OBJECTIVE[xa][0]} ${fmt(x)}, ${OBJECTIVE[ya][0]} ${fmt(y)}` });
    }
  };
  r.top.forEach((o) => add(o, false));
  r.pareto.forEach((o) => add(o, true));
  if (pts.length) {
    const plot = el('figure', { class: 'scatter-box' });
    const cap = el('figcaption', { text: `Pareto front (${r.pareto.length} options, highlighted) and the best options` });
    const holder = el('div', {});
    plot.append(holder, cap);
    parts.push(plot);
    drawScatter(holder, pts, `${OBJECTIVE[xa][0]} (${OBJECTIVE[xa][1]})`, `${OBJECTIVE[ya][0]} (${OBJECTIVE[ya][1]})`);
  }
  if (r.notes && r.notes.length) parts.push(el('ul', { class: 'notes' }, ...r.notes.map((n) => el('li', { text: n }))));
  box.replaceChildren(...parts);
}
