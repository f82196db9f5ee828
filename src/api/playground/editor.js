// The form: edits the scheme object in place. Every input carries the JSON path of the field
// it edits (data-path), so the API's problem+json errors can be shown next to it.

/** Creates an element: el('td', {class: 'x', text: '1'}, child, …). */
export function el(tag, attrs = {}, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'text') e.textContent = v;
    else if (k === 'class') e.className = v;
    else e.setAttribute(k, v === true ? '' : String(v));
  }
  for (const k of kids) if (k !== null && k !== undefined) e.append(k);
  return e;
}

/** Strip kinds of the API (StripKindDto). */
export const STRIP_KINDS = ['carriageway', 'footway', 'cycle_track', 'median', 'verge', 'parking_lane'];
/** Arrangement kinds of the API (ArrangementKindDto, EN 13201-3 Annex A). */
export const ARRANGEMENT_KINDS = ['single_left', 'single_right', 'opposite', 'staggered', 'twin_central', 'twin_central_opposite'];

const idOf = (path) => 'f-' + path.replace(/[^A-Za-z0-9]+/g, '-');

/** Catalogue lists shared by the selects (filled from GET /v1/surfaces and /v1/classes). */
export const catalogue = { surfaces: [], standards: [] };

function classesOf(scheme) {
  const std = scheme.standard || 'en13201-2_2015';
  const s = catalogue.standards.find((x) => x.id === std || x.title === std) || catalogue.standards[0];
  return s ? s.classes : [];
}

const carriagewayIds = (scheme) => (scheme.profile || []).filter((s) => s.kind === 'carriageway').map((s) => s.id);

const STRIP_FIELDS = [
  { key: 'id', label: 'Id', type: 'text' },
  { key: 'kind', label: 'Kind', type: 'select', options: () => STRIP_KINDS },
  { key: 'width', label: 'Width', type: 'number', unit: 'm', step: 0.1, required: true },
  { key: 'lanes', label: 'Lanes', type: 'number', unit: 'lanes', step: 1, when: (s) => s.kind === 'carriageway' },
  { key: 'surface', label: 'Surface', type: 'select', unit: 'r-table', when: (s) => s.kind === 'carriageway',
    options: (s) => withCurrent(catalogue.surfaces.map((x) => x.id || x.name), s.surface) },
  { key: 'class', label: 'Class', type: 'select', unit: 'class', blank: 'none',
    options: (s, scheme) => withCurrent(classesOf(scheme), s.class) },
];

const LUMINAIRE_FIELDS = [
  { key: 'spacing', label: 'Spacing', type: 'number', unit: 'm', step: 0.5, required: true },
  { key: 'height', label: 'Height', type: 'number', unit: 'm', step: 0.5, required: true },
  { key: 'x_offset', label: 'x offset', type: 'number', unit: 'm', step: 0.5 },
  { key: 'tilt', label: 'Tilt', type: 'number', unit: '°', step: 1 },
  { key: 'rotation', label: 'Rotation ψ', type: 'number', unit: '°', step: 1 },
  { key: 'maintenance_factor', label: 'MF', type: 'number', unit: '0.01–1', step: 0.01 },
  { key: 'flux_factor', label: 'Flux factor', type: 'number', unit: '×', step: 0.1 },
  { key: 'power_w', label: 'Power', type: 'number', unit: 'W', step: 1 },
];

const ROW_FIELDS = [
  { key: 'y', label: 'y across', type: 'number', unit: 'm', step: 0.1, required: true },
  ...LUMINAIRE_FIELDS,
  { key: 'facing', label: 'Facing', type: 'select', unit: 'side', blank: 'default (+y)', options: () => ['+y', '-y'] },
];

const ARRANGEMENT_FIELDS = [
  { key: 'kind', label: 'Kind', type: 'select', options: () => ARRANGEMENT_KINDS },
  { key: 'carriageway', label: 'Carriageway', type: 'select', options: (a, scheme) => withCurrent(carriagewayIds(scheme), a.carriageway) },
  { key: 'overhang', label: 'Overhang', type: 'number', unit: 'm', step: 0.1 },
  ...LUMINAIRE_FIELDS,
  { key: 'arm', label: 'Arm (twin)', type: 'number', unit: 'm', step: 0.1, when: (a) => a.kind.startsWith('twin') },
];

function withCurrent(list, current) {
  return current && typeof current === 'string' && !list.includes(current) ? [...list, current] : list;
}

/** One labelled input editing obj[f.key]; `path` is its JSON path. */
function field(obj, f, path, scheme, onChange) {
  const id = idOf(path);
  const errId = `${id}-error`;
  let input;
  if (f.type === 'select') {
    input = el('select', { id, 'data-path': path });
    if (f.blank) input.append(el('option', { value: '', text: f.blank }));
    for (const o of f.options(obj, scheme)) input.append(el('option', { value: o, text: o }));
    input.value = obj[f.key] ?? '';
  } else {
    input = el('input', {
      id, 'data-path': path, type: f.type === 'number' ? 'number' : 'text',
      step: f.step, inputmode: f.type === 'number' ? 'decimal' : undefined,
    });
    const v = obj[f.key];
    input.value = v === undefined || v === null ? '' : String(v);
  }
  const update = () => {
    const raw = input.value.trim();
    if (f.type === 'number') {
      if (raw === '') {
        // a required number left empty is sent as null, so the API names the field
        if (f.required) obj[f.key] = null; else delete obj[f.key];
      } else {
        obj[f.key] = Number(raw);
      }
    } else if (raw === '' && f.key !== 'id') {
      delete obj[f.key];
    } else {
      obj[f.key] = raw;
    }
    onChange(f.type === 'select');
  };
  input.addEventListener(f.type === 'select' ? 'change' : 'input', update);
  const unit = f.unit ? el('span', { class: 'unit', text: f.unit, 'aria-hidden': 'true' }) : null;
  const label = el('label', { for: id, text: f.label });
  if (f.unit) label.append(el('span', { class: 'visually-hidden', text: ` (${f.unit})` }));
  return el('div', { class: 'field', 'data-path': path },
    label,
    el('div', { class: 'control' }, input, unit),
    el('p', { class: 'field-error', id: errId, hidden: true }));
}

function group(title, obj, fields, prefix, scheme, onChange, onRemove) {
  const fs = el('fieldset', { class: 'group' }, el('legend', { text: title }));
  const grid = el('div', { class: 'fields' });
  for (const f of fields) {
    if (f.when && !f.when(obj)) continue;
    grid.append(field(obj, f, `${prefix}.${f.key}`, scheme, onChange));
  }
  fs.append(grid);
  if (onRemove) {
    const b = el('button', { type: 'button', class: 'remove', text: `Remove ${title.toLowerCase()}` });
    b.addEventListener('click', onRemove);
    fs.append(b);
  }
  return fs;
}

/** Renders the whole form for `scheme`; `onChange(structural)` after every edit. */
export function renderEditor(scheme, onChange) {
  const rerender = () => { renderEditor(scheme, onChange); onChange(true); };
  const changed = (structural) => (structural ? rerender() : onChange(false));

  const top = document.getElementById('scheme-fields');
  top.replaceChildren(
    field(scheme, { key: 'name', label: 'Name', type: 'text' }, 'name', scheme, changed),
    field(scheme, { key: 'standard', label: 'Standard', type: 'select', unit: 'classes',
      blank: 'EN 13201-2:2015 (default)',
      options: () => catalogue.standards.map((s) => s.id) }, 'standard', scheme, changed),
  );

  const strips = document.getElementById('strips');
  strips.replaceChildren(...(scheme.profile || []).map((s, i) =>
    group(`Strip ${i + 1}`, s, STRIP_FIELDS, `profile[${i}]`, scheme, changed,
      () => { scheme.profile.splice(i, 1); rerender(); })));

  const rows = document.getElementById('rows');
  rows.replaceChildren(...(scheme.rows || []).map((r, i) =>
    group(`Row ${i + 1}`, r, ROW_FIELDS, `rows[${i}]`, scheme, changed,
      () => { scheme.rows.splice(i, 1); rerender(); })));

  const arr = document.getElementById('arrangements');
  arr.replaceChildren(...(scheme.arrangements || []).map((a, i) =>
    group(`Arrangement ${i + 1}`, a, ARRANGEMENT_FIELDS, `arrangements[${i}]`, scheme, changed,
      () => { scheme.arrangements.splice(i, 1); rerender(); })));
}

/** A photometry reference of the scheme (the first row's or arrangement's). */
export function firstPhotometry(scheme) {
  const all = [...(scheme.rows || []), ...(scheme.arrangements || [])];
  return all.length ? all[0].photometry : undefined;
}

export function addStrip(scheme) {
  scheme.profile = scheme.profile || [];
  const n = scheme.profile.length + 1;
  scheme.profile.push({ id: `strip-${n}`, kind: 'footway', width: 2.0 });
}

export function addRow(scheme) {
  scheme.rows = scheme.rows || [];
  const p = firstPhotometry(scheme) || {};
  scheme.rows.push({ photometry: { ...p }, y: 0, spacing: 30, height: 10, maintenance_factor: 0.8 });
}

export function addArrangement(scheme) {
  scheme.arrangements = scheme.arrangements || [];
  const p = firstPhotometry(scheme) || {};
  scheme.arrangements.push({ kind: 'single_left', carriageway: carriagewayIds(scheme)[0] || '', photometry: { ...p },
    spacing: 30, height: 10, overhang: 0, maintenance_factor: 0.8 });
}

/** Sets every row's and arrangement's photometry to an uploaded id. */
export function usePhotometry(scheme, id) {
  for (const r of [...(scheme.rows || []), ...(scheme.arrangements || [])]) r.photometry = { id };
}

// ---- errors next to their fields -------------------------------------------------------------

export function clearErrors(root = document) {
  for (const p of root.querySelectorAll('.field-error')) { p.hidden = true; p.textContent = ''; }
  for (const i of root.querySelectorAll('[aria-invalid]')) {
    i.removeAttribute('aria-invalid');
    i.removeAttribute('aria-describedby');
  }
}

/** Shortens a JSON path by its last component: `rows[0].photometry.id` → `rows[0].photometry`. */
function parent(path) {
  const m = path.match(/^(.*)(\.[^.[\]]+|\[\d+\])$/);
  return m ? m[1] : '';
}

/** Puts each {path, message} next to the input of that path (or of its nearest parent that
 * has one); returns the errors that have no field on the page. */
export function showErrors(errors, prefix = '') {
  const unplaced = [];
  for (const e of errors || []) {
    let path = prefix + (e.path || '');
    let box = null;
    while (path && !box) {
      box = document.querySelector(`.field[data-path="${CSS.escape(path)}"]`);
      if (!box) path = parent(path);
    }
    if (!box) { unplaced.push(e); continue; }
    const p = box.querySelector('.field-error');
    p.textContent = p.hidden ? e.message : `${p.textContent} ${e.message}`;
    p.hidden = false;
    const input = box.querySelector('input, select');
    input.setAttribute('aria-invalid', 'true');
    input.setAttribute('aria-describedby', p.id);
  }
  return unplaced;
}

// ---- the optimisation settings ---------------------------------------------------------------

/** Text of a ValuesDto: a list `8, 10, 12` or a range `1.5:2.5:0.5` (min:max:step). */
function valuesText(v) {
  if (!v) return '';
  if (Array.isArray(v)) return v.join(', ');
  return `${v.min}:${v.max}:${v.step}`;
}

function parseValues(text) {
  const t = text.trim();
  if (t === '') return undefined;
  const r = t.split(':');
  if (r.length === 3) return { min: Number(r[0]), max: Number(r[1]), step: Number(r[2]) };
  return t.split(/[,\s]+/).filter(Boolean).map(Number);
}

/** Renders the settings of the widest-spacing search (`opt` = the optimisation request minus
 * its base). */
export function renderOptimise(opt, onChange) {
  opt.spacing = opt.spacing || {};
  opt.spacing.max = opt.spacing.max || { min: 20, max: 50, step: 2, refine: 0.5 };
  opt.vary = opt.vary || {};
  const m = opt.spacing.max;
  const box = document.getElementById('optimise-fields');
  const num = (key, label, unit, step) =>
    field(m, { key, label, type: 'number', unit, step, required: key !== 'refine' }, `spacing.max.${key}`, {}, onChange);
  const values = (key, label, unit) => {
    const f = field({ v: valuesText(opt.vary[key]) }, { key: 'v', label, type: 'text', unit }, `vary.${key}`, {}, () => {});
    const input = f.querySelector('input');
    input.placeholder = 'base value';
    input.addEventListener('input', () => {
      const v = parseValues(input.value);
      if (v === undefined) delete opt.vary[key]; else opt.vary[key] = v;
      onChange(false);
    });
    return f;
  };
  const rank = field(opt, { key: 'rank_by', label: 'Rank by', type: 'select', unit: 'objective', blank: 'w_per_km (default)',
    options: () => ['spacing', 'dp', 'de', 'w_per_km', 'poles_per_km'] }, 'rank_by', {}, onChange);
  const topk = field(opt, { key: 'top_k', label: 'Options shown', type: 'number', unit: 'options', step: 1 }, 'top_k', {}, onChange);
  box.replaceChildren(
    num('min', 'Spacing from', 'm', 1), num('max', 'Spacing to', 'm', 1), num('step', 'Step', 'm', 0.5),
    num('refine', 'Refine to', 'm', 0.1),
    values('height', 'Heights', 'm'), values('flux_factor', 'Flux factors', '×'),
    values('tilt', 'Tilts', '°'), values('row_y', 'Row y', 'm'), rank, topk,
  );
  box.append(el('p', { class: 'note', text: 'Lists: 8, 10, 12 — ranges: min:max:step. Empty = the scheme\'s value.' }));
}
