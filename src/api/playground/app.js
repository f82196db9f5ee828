// The playground: wires the form, the drawing and the results to the roadlux API. The scheme
// object is the single source of truth; it is kept in localStorage so a reload keeps it, and
// `?example=NAME` loads an example.

import * as api from './api.js';
import {
  el, catalogue, renderEditor, renderOptimise, addStrip, addRow, addArrangement, usePhotometry,
  firstPhotometry, clearErrors, showErrors,
} from './editor.js';
import { drawCrossSection } from './draw.js';
import { renderResult, renderPhotometry, renderOptimisation } from './results.js';

const STORE = 'roadlux.playground';
const $ = (id) => document.getElementById(id);
const state = { scheme: { profile: [] }, opt: {}, usedRows: null, job: null };

function setStatus(text, kind = 'done') {
  const s = $('status');
  s.textContent = text;
  s.dataset.state = kind;
}

function save() {
  try {
    localStorage.setItem(STORE, JSON.stringify({ scheme: state.scheme, opt: state.opt }));
  } catch (e) {
    setStatus(`The scheme could not be kept in this browser: ${e}`, 'error');
  }
}

function restore() {
  try {
    const v = JSON.parse(localStorage.getItem(STORE) || 'null');
    if (v && v.scheme && Array.isArray(v.scheme.profile)) return v;
  } catch (e) { /* a damaged entry is ignored */ }
  return null;
}

/** After every edit: keep, redraw, and drop `?example=` so a reload keeps the edits. */
function changed() {
  state.usedRows = null;
  save();
  draw();
  if (location.search) history.replaceState(null, '', location.pathname);
}

const draw = () => drawCrossSection($('drawing'), state.scheme, state.usedRows);

function renderAll() {
  renderEditor(state.scheme, changed);
  renderOptimise(state.opt, () => save());
  draw();
}

/** The body sent to /v1/evaluate and the downloads: the scheme without grids. */
const body = () => ({ ...state.scheme, include_grids: false });

// ---- problems --------------------------------------------------------------------------------

function showProblem(problem, mapPath = (p) => p) {
  const errors = (problem.errors || []).map((e) => ({ ...e, path: mapPath(e.path || '') }));
  const unplaced = showErrors(errors);
  const box = $('general-errors');
  const placed = errors.length - unplaced.length;
  const text = placed && !unplaced.length
    ? `${placed === 1 ? 'One field is' : `${placed} fields are`} marked below.` : problem.detail || '';
  box.replaceChildren(el('strong', { text: problem.title || 'Error' }), ' ', text);
  if (unplaced.length) {
    box.append(el('ul', {}, ...unplaced.map((e) => el('li', { text: `${e.path || '(body)'}: ${e.message}` }))));
  }
  box.hidden = false;
  const first = document.querySelector('[aria-invalid="true"]');
  if (first) first.focus();
}

function clearProblems() {
  clearErrors();
  $('general-errors').hidden = true;
  $('general-errors').replaceChildren();
}

// ---- examples --------------------------------------------------------------------------------

async function loadExample(name) {
  const r = await api.example(name);
  if (!r.ok) { showProblem(r.problem); return; }
  if (r.json.base) {
    const { base, ...opt } = r.json;
    state.scheme = base;
    state.opt = opt;
  } else {
    state.scheme = r.json;
    state.opt = {};
  }
  state.usedRows = null;
  clearProblems();
  renderAll();
  save();
  $('example').value = name;
  history.replaceState(null, '', `${location.pathname}?example=${encodeURIComponent(name)}`);
  $('results').replaceChildren(el('p', { class: 'note', text: 'Press Evaluate to calculate the scheme.' }));
  $('results').dataset.state = 'empty';
  setStatus(`Loaded example “${name}”.`);
  await describeInlinePhotometry();
}

/** Shows the summary of the scheme's photometry: an inline file is uploaded to get it (the
 * scheme keeps the inline text), an id is looked up. */
async function describeInlinePhotometry() {
  const p = firstPhotometry(state.scheme);
  if (!p) { $('photometry').replaceChildren(); return; }
  const text = p.ies || p.ldt;
  const r = text ? await api.uploadPhotometryText(text) : p.id ? await api.call('GET', `/v1/photometry/${encodeURIComponent(p.id)}`) : null;
  if (r && r.ok) await showPhotometry(r.json);
  else if (r) $('photometry').replaceChildren(el('p', { class: 'note', text: `Photometry: ${r.problem.detail}` }));
}

// ---- photometry ------------------------------------------------------------------------------

async function showPhotometry(summary) {
  const box = $('photometry');
  const table = el('div', {});
  renderPhotometry(table, summary);
  const polar = el('figure', { class: 'polar' });
  box.replaceChildren(table, polar);
  const r = await api.polar(summary.id);
  if (r.ok && r.blob) {
    polar.append(el('img', { src: URL.createObjectURL(r.blob), alt: `Polar intensity curve of ${summary.luminaire}`, id: 'polar-img' }),
      el('figcaption', { text: 'Polar curve, cd (GET /v1/photometry/{id}/polar)' }));
  } else {
    polar.append(el('p', { class: 'note', id: 'polar-note',
      text: api.missingEndpoint(r) ? 'The polar curve is not available on this server (GET /v1/photometry/{id}/polar answered 404).'
        : `Polar curve: ${r.problem.detail}` }));
  }
}

async function uploadPhotometry(file) {
  const err = $('photometry-errors');
  err.hidden = true;
  setStatus(`Reading ${file.name}…`, 'busy');
  const r = await api.uploadPhotometry(file);
  if (!r.ok) {
    err.replaceChildren(el('strong', { text: `${file.name}: ${r.problem.title}` }),
      el('ul', {}, ...(r.problem.errors || [{ message: r.problem.detail }]).map((e) =>
        el('li', { text: `${e.line ? 'line ' + e.line + ': ' : ''}${e.path ? e.path + ': ' : ''}${e.message}` }))));
    err.hidden = false;
    setStatus('The photometry file was rejected.', 'error');
    return;
  }
  usePhotometry(state.scheme, r.json.id);
  changed();
  await showPhotometry(r.json);
  setStatus(`${file.name} uploaded; every row and arrangement uses it.`);
}

function wireDrop() {
  const drop = $('drop');
  for (const ev of ['dragenter', 'dragover']) drop.addEventListener(ev, (e) => { e.preventDefault(); drop.classList.add('over'); });
  for (const ev of ['dragleave', 'drop']) drop.addEventListener(ev, () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => {
    e.preventDefault();
    if (e.dataTransfer.files.length) uploadPhotometry(e.dataTransfer.files[0]);
  });
  $('photometry-file').addEventListener('change', (e) => {
    if (e.target.files.length) uploadPhotometry(e.target.files[0]);
    e.target.value = '';
  });
  $('surface-file').addEventListener('change', async (e) => {
    const f = e.target.files[0];
    e.target.value = '';
    if (!f) return;
    const r = await api.uploadSurface(f);
    const note = $('surface-upload-note');
    note.hidden = false;
    if (!r.ok) { note.textContent = `${f.name}: ${r.problem.detail}`; return; }
    catalogue.surfaces.push(r.json);
    renderEditor(state.scheme, changed);
    note.textContent = `Uploaded r-table ${r.json.name} (Q0 ${r.json.q0} sr⁻¹${r.json.class ? ', class ' + r.json.class : ''}); choose it as a carriageway surface.`;
  });
}

// ---- evaluate and pictures -------------------------------------------------------------------

async function evaluate() {
  clearProblems();
  setStatus('Evaluating…', 'busy');
  $('results').dataset.state = 'busy';
  const b = body();
  const r = await api.evaluate(b);
  if (!r.ok) {
    showProblem(r.problem);
    $('results').replaceChildren(el('p', { class: 'note', text: 'No result: the API refused the scheme (see the marked fields).' }));
    $('results').dataset.state = 'error';
    setStatus(`The API refused the scheme: ${r.problem.title}.`, 'error');
    return;
  }
  renderResult($('results'), r.json);
  $('results').dataset.state = 'done';
  state.usedRows = r.json.rows;
  draw();
  setStatus('Evaluated.');
  await pictures(b, r.json);
}

const QUANTITIES = ['luminance', 'eh', 'ehs', 'esc_pos_x', 'esc_neg_x', 'ev_pos_x', 'ev_neg_x'];

function select(id, label, options, value, unit) {
  const s = el('select', { id });
  for (const o of options) s.append(el('option', { value: o, text: o }));
  if (value !== undefined) s.value = value;
  return [s, el('div', { class: 'field' }, el('label', { for: id, text: label }),
    el('div', { class: 'control' }, s, unit ? el('span', { class: 'unit', text: unit }) : null))];
}

async function pictures(b, res) {
  const box = $('pictures');
  const areas = res.areas.map((a) => a.id);
  const road = res.areas.find((a) => a.luminance) || res.areas[0];
  const [area, fa] = select('pic-area', 'Area', areas, road.id, 'strip');
  const [qty, fq] = select('pic-quantity', 'Quantity', QUANTITIES, road.luminance ? 'luminance' : 'eh', 'cd/m² or lx');
  const [cmap, fc] = select('pic-colormap', 'Colours', ['viridis', 'classic'], 'viridis');
  const obsCount = road.luminance ? road.luminance.observers.length : 1;
  const [obs, fo] = select('pic-observer', 'Observer', [...Array(Math.max(obsCount, 1)).keys()].map(String), '0', 'index');
  const plan = el('figure', { class: 'picture' });
  const view = el('figure', { class: 'picture' });
  const drawBtn = el('button', { type: 'button', id: 'pic-draw', text: 'Draw' });
  box.replaceChildren(el('div', { class: 'fields' }, fa, fq, fc, fo), drawBtn, plan, view);
  const show = async () => {
    const a = res.areas.find((x) => x.id === area.value);
    const pr = await api.planPicture(b, { area: area.value, quantity: qty.value, observer: obs.value, colormap: cmap.value });
    plan.replaceChildren(...pictureOrNote(pr, `Plan of ${area.value}: ${qty.value}`, 'POST /v1/pictures/plan'));
    if (a && a.luminance) {
      const vr = await api.observerView(b, { area: area.value, observer: obs.value, width: 640, height: 360, fov: 60 });
      view.replaceChildren(...pictureOrNote(vr, `Observer ${obs.value}'s view of ${area.value}`, 'POST /v1/pictures/observer-view'));
    } else {
      view.replaceChildren(el('p', { class: 'note', text: 'The observer\'s view is drawn for carriageways.' }));
    }
  };
  drawBtn.addEventListener('click', show);
  await show();
}

function pictureOrNote(r, alt, what) {
  if (r.ok && r.blob) {
    return [el('img', { src: URL.createObjectURL(r.blob), alt }), el('figcaption', { text: alt })];
  }
  const text = api.missingEndpoint(r) ? `Not available on this server (${what} answered ${r.status}).` : `${what}: ${r.problem.detail}`;
  return [el('p', { class: 'note picture-missing', text })];
}

// ---- widest spacing --------------------------------------------------------------------------

const sleep = (ms) => new Promise((ok) => { setTimeout(ok, ms); });
const TERMINAL = ['done', 'failed', 'cancelled'];

async function optimise() {
  if (state.job) return;
  clearProblems();
  const req = { ...state.opt, base: body() };
  setStatus('Starting the widest-spacing search…', 'busy');
  const r = await api.startOptimise(req);
  if (!r.ok) {
    showProblem(r.problem, (p) => p.replace(/^base\./, ''));
    setStatus(`The API refused the search: ${r.problem.title}.`, 'error');
    return;
  }
  const id = r.json.id;
  state.job = id;
  const run = $('optimise-run');
  run.hidden = false;
  run.dataset.state = 'running';
  run.dataset.job = id;
  $('optimise-cancel').disabled = false;
  $('optimise-results').replaceChildren();
  let j;
  for (;;) {
    const g = await api.job(id);
    if (!g.ok) { showProblem(g.problem); break; }
    j = g.json;
    $('optimise-progress').value = j.progress;
    $('optimise-percent').textContent = `${(j.progress * 100).toFixed(0)} % · ${j.status}`;
    if (TERMINAL.includes(j.status)) break;
    await sleep(250);
  }
  state.job = null;
  run.dataset.state = j ? j.status : 'error';
  $('optimise-cancel').disabled = true;
  if (j && j.result) {
    const axes = state.opt.pareto && state.opt.pareto.length >= 2 ? state.opt.pareto : ['spacing', state.opt.rank_by || 'w_per_km'];
    renderOptimisation($('optimise-results'), j, axes.slice(0, 2));
  } else if (j) {
    const why = j.error ? j.error.detail : 'no combination had finished';
    $('optimise-results').replaceChildren(el('p', { class: 'note', id: 'optimise-summary', text: `${j.status}: ${why}` }));
  }
  setStatus(j ? `Widest-spacing search ${j.status}.` : 'The search was lost.', j && j.status !== 'failed' ? 'done' : 'error');
}

async function cancel() {
  if (!state.job) return;
  $('optimise-cancel').disabled = true;
  setStatus('Cancelling…', 'busy');
  const r = await api.cancelJob(state.job);
  if (!r.ok) showProblem(r.problem);
}

// ---- downloads -------------------------------------------------------------------------------

function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = el('a', { href: url, download: name, hidden: true });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
  const note = $('download-note');
  note.textContent = `Saved ${name} (${blob.size} bytes).`;
  note.dataset.file = name;
}

async function downloadKind(kind, button) {
  clearProblems();
  const r = await api.download(kind, body());
  if (r.ok && r.blob) { saveBlob(r.blob, api.DOWNLOADS[kind].file); return; }
  if (api.missingEndpoint(r)) {
    button.disabled = true;
    $('download-note').textContent = `${button.textContent} is not available on this server (${api.DOWNLOADS[kind].path} answered ${r.status}).`;
    return;
  }
  showProblem(r.problem);
}

function wireDownloads() {
  $('dl-scheme').addEventListener('click', () =>
    saveBlob(new Blob([JSON.stringify(state.scheme, null, 2)], { type: 'application/json' }), 'roadlux-scheme.json'));
  for (const kind of ['csv', 'html', 'pdf', 'radiance']) {
    const b = $(`dl-${kind}`);
    b.addEventListener('click', () => downloadKind(kind, b));
  }
}

// ---- start -----------------------------------------------------------------------------------

async function start() {
  const [s, c, ex] = await Promise.all([api.surfaces(), api.classes(), api.examples()]);
  if (s.ok) catalogue.surfaces = s.json.surfaces;
  if (c.ok) catalogue.standards = c.json.standards;
  const pick = $('example');
  for (const e of ex.ok ? ex.json : []) pick.append(el('option', { value: e.name, text: `${e.title} (${e.kind})` }));
  $('load-example').addEventListener('click', () => loadExample(pick.value));
  $('add-strip').addEventListener('click', () => { addStrip(state.scheme); renderEditor(state.scheme, changed); changed(); });
  $('add-row').addEventListener('click', () => { addRow(state.scheme); renderEditor(state.scheme, changed); changed(); });
  $('add-arrangement').addEventListener('click', () => { addArrangement(state.scheme); renderEditor(state.scheme, changed); changed(); });
  $('evaluate').addEventListener('click', evaluate);
  $('optimise').addEventListener('click', optimise);
  $('optimise-cancel').addEventListener('click', cancel);
  document.addEventListener('keydown', (e) => {
    if ((e.ctrlKey || e.metaKey) && e.key === 'Enter') { e.preventDefault(); evaluate(); }
  });
  wireDrop();
  wireDownloads();
  let resize;
  window.addEventListener('resize', () => { clearTimeout(resize); resize = setTimeout(draw, 150); });
  const wanted = new URLSearchParams(location.search).get('example');
  const kept = restore();
  if (wanted) {
    await loadExample(wanted);
  } else if (kept) {
    state.scheme = kept.scheme;
    state.opt = kept.opt || {};
    renderAll();
    setStatus('Restored the scheme kept in this browser.');
    await describeInlinePhotometry();
  } else {
    await loadExample('two-lane-m-class');
  }
  document.body.dataset.ready = 'true';
}

start();
