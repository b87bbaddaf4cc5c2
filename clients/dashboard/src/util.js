// DOM and formatting helpers shared by the dashboard and the report.

// h('div.card#id', {attrs}, ...children): creates an element. Children may be strings, nodes,
// arrays of them, null or false (skipped). Attributes starting with "on" become listeners;
// `class` may be an array; `dataset` an object.
export function h(tag, attrs, ...children) {
  const m = /^([a-z0-9-]+)?((?:[.#][\w-]+)*)$/i.exec(tag);
  const el = document.createElement((m && m[1]) || 'div');
  if (m && m[2]) {
    for (const part of m[2].match(/[.#][\w-]+/g)) {
      if (part[0] === '.') el.classList.add(part.slice(1));
      else el.id = part.slice(1);
    }
  }
  if (attrs && (typeof attrs !== 'object' || attrs instanceof Node || Array.isArray(attrs))) {
    children.unshift(attrs);
    attrs = null;
  }
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v == null || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'class') [].concat(v).filter(Boolean).forEach((c) => el.classList.add(c));
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
    else if (k in el && typeof v !== 'string') el[k] = v;
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  append(el, children);
  return el;
}

export function append(el, children) {
  for (const c of [].concat(children)) {
    if (c == null || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export function clear(el) {
  while (el.firstChild) el.removeChild(el.firstChild);
  return el;
}

const isNum = (v) => typeof v === 'number' && Number.isFinite(v);

// A number for people: `digits` significant digits, no trailing zeros, exponent notation for
// very small or large magnitudes. null/undefined is an em dash.
export function num(v, digits = 4) {
  if (!isNum(v)) return v == null ? '—' : String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a < 1e-3 || a >= 1e6) {
    const [mant, exp] = v.toExponential(Math.max(0, digits - 2)).split('e');
    return `${trimZeros(mant)}×10${superscript(Number(exp))}`;
  }
  if (a >= 10 ** digits) return Math.round(v).toLocaleString('en-US');
  return trimZeros(v.toPrecision(digits));
}

function trimZeros(s) {
  return s.includes('.') ? s.replace(/\.?0+$/, '') : s;
}

function superscript(n) {
  const map = { '-': '⁻', 0: '⁰', 1: '¹', 2: '²', 3: '³', 4: '⁴', 5: '⁵', 6: '⁶', 7: '⁷', 8: '⁸', 9: '⁹' };
  return String(n).split('').map((c) => map[c] ?? c).join('');
}

// A value with its unit, separated by a thin space; an em dash when missing.
export function withUnit(v, unit, digits = 4) {
  if (!isNum(v)) return '—';
  return unit ? `${num(v, digits)}\u2009${unit}` : num(v, digits);
}

export const kg = (v, digits = 4) => withUnit(v, 'kg', digits);

export function percent(v, digits = 3) {
  return isNum(v) ? `${num(v, digits)}\u2009%` : '—';
}

// A duration in seconds: "0.43 s", "12.3 s", "4 min 05 s", "2 h 03 min".
export function duration(s) {
  if (!isNum(s)) return '—';
  if (s < 60) return `${num(s, 3)}\u2009s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m}\u2009min ${String(Math.round(s - 60 * m)).padStart(2, '0')}\u2009s`;
  const hh = Math.floor(m / 60);
  return `${hh}\u2009h ${String(m - 60 * hh).padStart(2, '0')}\u2009min`;
}

// An RFC 3339 time in the viewer's zone: "2026-12-16 15:03:07".
export function dateTime(iso) {
  if (!iso) return '—';
  const d = new Date(iso);
  if (Number.isNaN(d.getTime())) return iso;
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())}`;
}

export function ago(iso, now = Date.now()) {
  if (!iso) return '';
  const s = (now - new Date(iso).getTime()) / 1000;
  if (!Number.isFinite(s)) return '';
  const f = (v, u) => `${Math.round(v)} ${u}${Math.round(v) === 1 ? '' : 's'}`;
  const future = s < 0;
  const a = Math.abs(s);
  const text = a < 60 ? f(a, 'second') : a < 3600 ? f(a / 60, 'minute') : a < 86400 ? f(a / 3600, 'hour') : f(a / 86400, 'day');
  return future ? `in ${text}` : `${text} ago`;
}

// A time cell: local time, with UTC and "… ago" as its tooltip.
export function timeCell(iso) {
  return h('time', { datetime: iso || '', title: iso ? `${iso} (${ago(iso)})` : '' }, dateTime(iso));
}

export function statusBadge(status) {
  return h('span.badge', { class: `st-${status || 'unknown'}`, dataset: { status: status || '' } }, status || '—');
}

export function table(headers, rows, opts = {}) {
  return h(
    'table.grid',
    { class: opts.class },
    h('thead', h('tr', headers.map((c) => h('th', typeof c === 'object' && !(c instanceof Node) ? { class: c.class, title: c.title } : null, typeof c === 'object' && !(c instanceof Node) ? c.label : c)))),
    h('tbody', rows.length ? rows : h('tr', h('td.muted', { colSpan: headers.length }, opts.empty || 'Nothing here yet.'))),
  );
}

// A key/value list.
export function facts(pairs) {
  return h(
    'dl.facts',
    pairs.filter(Boolean).map(([k, v, title]) => [h('dt', { title }, k), h('dd', v == null || v === '' ? '—' : v)]),
  );
}

export function isNumber(v) {
  return isNum(v);
}

// Largest and smallest finite value over nested arrays.
export function extent(...arrays) {
  let lo = Infinity;
  let hi = -Infinity;
  const walk = (a) => {
    for (const v of a) {
      if (Array.isArray(v)) walk(v);
      else if (isNum(v)) {
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
  };
  arrays.filter(Boolean).forEach(walk);
  return lo <= hi ? [lo, hi] : null;
}

// Column `j` of a per-sample array of rows.
export function col(rows, j) {
  return rows ? rows.map((r) => (Array.isArray(r) ? r[j] : null)) : [];
}

// Minimal CSV parser (RFC 4180: quoted fields with "" escapes); returns an array of objects.
export function parseCsv(text) {
  const rows = [];
  let row = [];
  let field = '';
  let q = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (q) {
      if (c === '"' && text[i + 1] === '"') {
        field += '"';
        i++;
      } else if (c === '"') q = false;
      else field += c;
    } else if (c === '"') q = true;
    else if (c === ',') {
      row.push(field);
      field = '';
    } else if (c === '\n' || c === '\r') {
      if (c === '\r' && text[i + 1] === '\n') i++;
      row.push(field);
      rows.push(row);
      row = [];
      field = '';
    } else field += c;
  }
  if (field !== '' || row.length) {
    row.push(field);
    rows.push(row);
  }
  const [head, ...body] = rows.filter((r) => r.length > 1 || r[0] !== '');
  if (!head) return [];
  return body.map((r) => Object.fromEntries(head.map((k, i) => [k, r[i] ?? ''])));
}

// Replaces an element's children (arrays flattened; null, undefined and false skipped).
export function replace(el, ...children) {
  clear(el);
  return append(el, children);
}
