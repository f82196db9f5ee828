// Calls to the roadlux API. Every answer comes back as {ok, status, json?, blob?, problem?};
// problem+json answers (RFC 9457) carry `errors: [{path, message}]`.

/** Sends one request; `json` is sent as application/json, `body` as it is. */
export async function call(method, path, { json, body, contentType, accept } = {}) {
  const headers = {};
  if (json !== undefined) {
    headers['Content-Type'] = 'application/json';
    body = JSON.stringify(json);
  } else if (contentType) {
    headers['Content-Type'] = contentType;
  }
  if (accept) headers.Accept = accept;
  let res;
  try {
    res = await fetch(path, { method, headers, body });
  } catch (e) {
    return { ok: false, status: 0, problem: { title: 'The service did not answer', detail: String(e), errors: [] } };
  }
  const type = res.headers.get('Content-Type') || '';
  const out = { ok: res.ok, status: res.status, type, headers: res.headers };
  if (type.includes('problem+json')) {
    out.problem = await res.json();
  } else if (!res.ok) {
    out.problem = { title: `HTTP ${res.status}`, detail: await res.text(), errors: [] };
  } else if (type.includes('json')) {
    out.json = await res.json();
  } else {
    out.blob = await res.blob();
  }
  return out;
}

/** Whether an answer says the endpoint does not exist on this server (a 404 without a
 * problem naming an unknown id). */
export function missingEndpoint(r) {
  return r.status === 404 || r.status === 405;
}

export const surfaces = () => call('GET', '/v1/surfaces');
export const classes = () => call('GET', '/v1/classes');
export const examples = () => call('GET', '/playground/examples');
export const example = (name) => call('GET', `/playground/examples/${encodeURIComponent(name)}.json`);
export const evaluate = (scheme) => call('POST', '/v1/evaluate', { json: scheme });
export const uploadPhotometry = (file) =>
  call('POST', '/v1/photometry', { body: file, contentType: 'application/octet-stream' });
export const uploadPhotometryText = (text) =>
  call('POST', '/v1/photometry', { body: text, contentType: 'text/plain' });
export const uploadSurface = (file) =>
  call('POST', '/v1/surfaces', { body: file, contentType: 'text/plain' });
export const polar = (id) =>
  call('GET', `/v1/photometry/${encodeURIComponent(id)}/polar`, { accept: 'image/svg+xml' });
export const startOptimise = (request) => call('POST', '/v1/jobs/optimise', { json: request });
export const job = (id) => call('GET', `/v1/jobs/${encodeURIComponent(id)}`);
export const cancelJob = (id) => call('DELETE', `/v1/jobs/${encodeURIComponent(id)}`);

/** POST /v1/pictures/plan: a false-colour plan of one area. */
export function planPicture(scheme, { area, quantity, observer, colormap }) {
  const q = new URLSearchParams({ area, quantity, observer: String(observer), colormap });
  return call('POST', `/v1/pictures/plan?${q}`, { json: scheme, accept: 'image/svg+xml' });
}

/** POST /v1/pictures/observer-view: what an observer of a carriageway sees. */
export function observerView(scheme, { area, observer, width, height, fov }) {
  const q = new URLSearchParams({
    area, observer: String(observer), width: String(width), height: String(height), fov_deg: String(fov),
  });
  return call('POST', `/v1/pictures/observer-view?${q}`, { json: scheme, accept: 'image/png' });
}

/** The downloads: path, Accept, file name. */
export const DOWNLOADS = {
  csv: { path: '/v1/csv', accept: 'text/csv', file: 'roadlux-result.csv' },
  html: { path: '/v1/report', accept: 'text/html', file: 'roadlux-report.html' },
  pdf: { path: '/v1/report', accept: 'application/pdf', file: 'roadlux-report.pdf' },
  radiance: { path: '/v1/export/radiance', accept: 'application/x-tar', file: 'roadlux-radiance.tar' },
};

export const download = (kind, scheme) =>
  call('POST', DOWNLOADS[kind].path, { json: scheme, accept: DOWNLOADS[kind].accept });
