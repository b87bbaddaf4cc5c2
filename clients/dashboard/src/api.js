// The dlccd API on the same origin: fetch with the optional bearer token, problem documents
// (RFC 9457) as errors, downloads and server-sent events over fetch (EventSource cannot send
// an Authorization header).

const TOKEN_KEY = 'dlcc.token';

export function getToken() {
  try {
    return localStorage.getItem(TOKEN_KEY) || '';
  } catch {
    return '';
  }
}

export function setToken(token) {
  try {
    if (token) localStorage.setItem(TOKEN_KEY, token);
    else localStorage.removeItem(TOKEN_KEY);
  } catch {
    /* storage unavailable: keep none */
  }
}

function headers(extra = {}) {
  const out = { ...extra };
  const token = getToken();
  if (token) out.Authorization = `Bearer ${token}`;
  return out;
}

// An HTTP error with the server's problem document when it sent one.
export class ApiError extends Error {
  constructor(status, problem, url) {
    const title = problem?.title || `HTTP ${status}`;
    super(problem?.detail ? `${title}: ${problem.detail}` : title);
    this.status = status;
    this.problem = problem || null;
    this.url = url;
  }
}

async function failure(res, url) {
  let problem = null;
  const type = res.headers.get('Content-Type') || '';
  try {
    if (type.includes('json')) problem = await res.json();
    else {
      const text = await res.text();
      problem = { title: `HTTP ${res.status}`, detail: text.slice(0, 300) };
    }
  } catch {
    /* no readable body */
  }
  return new ApiError(res.status, problem, url);
}

export async function request(method, url, { body, json, accept, signal } = {}) {
  const init = { method, headers: headers(accept ? { Accept: accept } : {}), signal };
  if (json !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = typeof json === 'string' ? json : JSON.stringify(json);
  } else if (body !== undefined) {
    init.body = body;
  }
  const res = await fetch(url, init);
  if (!res.ok) throw await failure(res, url);
  return res;
}

export async function getJson(url, opts) {
  const res = await request('GET', url, opts);
  return res.json();
}

export async function getText(url, opts) {
  const res = await request('GET', url, opts);
  return res.text();
}

// POST a JSON body (a string is sent as it is); answers {status, body, headers}.
export async function postJson(url, json) {
  const res = await request('POST', url, { json });
  return { status: res.status, body: await res.json(), headers: res.headers };
}

// POST with no body (the server wants Content-Length: 0, which fetch sends for an empty body).
export async function postEmpty(url) {
  const res = await request('POST', url, { body: '' });
  return { status: res.status, body: await res.json().catch(() => null) };
}

export async function patchJson(url, json) {
  const res = await request('PATCH', url, { json });
  return res.json();
}

// Saves a file from the API under `name`, sending the token.
export async function download(url, name) {
  const res = await request('GET', url);
  const blob = await res.blob();
  saveBlob(blob, name);
}

export function saveBlob(blob, name) {
  const href = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(href), 10000);
}

// Follows a server-sent event stream; calls onEvent(name, data) for each event (data parsed as
// JSON when it is). Resolves when the stream ends, rejects on an HTTP error; abort with `signal`.
export async function streamEvents(url, onEvent, signal) {
  const res = await request('GET', url, { accept: 'text/event-stream', signal });
  const reader = res.body.getReader();
  const decoder = new TextDecoder();
  let buffer = '';
  let name = 'message';
  let data = [];
  const dispatch = () => {
    if (data.length) {
      const text = data.join('\n');
      let value = text;
      try {
        value = JSON.parse(text);
      } catch {
        /* not JSON: pass the text */
      }
      onEvent(name, value);
    }
    name = 'message';
    data = [];
  };
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buffer += decoder.decode(value, { stream: true });
    let nl;
    while ((nl = buffer.search(/\r\n|\n|\r/)) >= 0) {
      const line = buffer.slice(0, nl);
      buffer = buffer.slice(nl + (buffer[nl] === '\r' && buffer[nl + 1] === '\n' ? 2 : 1));
      if (line === '') dispatch();
      else if (line.startsWith(':')) continue;
      else {
        const colon = line.indexOf(':');
        const field = colon < 0 ? line : line.slice(0, colon);
        let v = colon < 0 ? '' : line.slice(colon + 1);
        if (v.startsWith(' ')) v = v.slice(1);
        if (field === 'event') name = v;
        else if (field === 'data') data.push(v);
      }
    }
  }
  dispatch();
}

export function query(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v != null && v !== '') q.set(k, v);
  const s = q.toString();
  return s ? `?${s}` : '';
}
