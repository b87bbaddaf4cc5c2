// Pieces every page uses: error cards, download links, pagers, polling.

import { h, replace } from '../util.js';
import { download, getToken, ApiError } from '../api.js';

export function errorCard(e, what = 'Request failed') {
  const p = e instanceof ApiError ? e.problem : null;
  const hint =
    e instanceof ApiError && e.status === 401
      ? 'This server needs a bearer token: enter it in the Token field above.'
      : e instanceof ApiError && e.status === 403
        ? 'Your token’s role is too low for this.'
        : null;
  return h(
    'section.card.error',
    { dataset: { error: e?.status || 'error' } },
    h('h2', what),
    h('p', String(e?.message || e)),
    hint ? h('p', hint) : null,
    p?.request_id ? h('p.muted', `request id ${p.request_id}`) : null,
  );
}

// A download of an API file: a plain link without a token, a fetch with the Authorization
// header (and a saved blob) with one.
export function downloadLink(url, name, label) {
  return h(
    'a.button',
    {
      href: url,
      download: name,
      dataset: { download: name },
      onclick: (ev) => {
        if (!getToken()) return;
        ev.preventDefault();
        download(url, name).catch((e) => alert(`Download failed: ${e.message}`));
      },
    },
    '⤓ ',
    label || name,
  );
}

// A pager over next_page_token: remembers the tokens of the pages before.
export class Pager {
  constructor(onChange) {
    this.stack = [];
    this.token = null;
    this.next = null;
    this.onChange = onChange;
    this.el = h('div.pager');
  }
  reset() {
    this.stack = [];
    this.token = null;
  }
  update(next, count) {
    this.next = next;
    const page = this.stack.length + 1;
    replace(this.el,
      h('button', { type: 'button', disabled: !this.stack.length, dataset: { pager: 'newer' }, onclick: () => this.back() }, '← Newer'),
      h('span.muted', `page ${page}${count != null ? ` · ${count} shown` : ''}`),
      h('button', { type: 'button', disabled: !next, dataset: { pager: 'older' }, onclick: () => this.forward() }, 'Older →'),
    );
  }
  forward() {
    if (!this.next) return;
    this.stack.push(this.token);
    this.token = this.next;
    this.onChange();
  }
  back() {
    if (!this.stack.length) return;
    this.token = this.stack.pop();
    this.onChange();
  }
}

// Calls `fn` now and then every `ms` after each call has settled, until `signal` aborts.
export function poll(fn, ms, signal) {
  let timer = null;
  const run = async () => {
    if (signal.aborted) return;
    try {
      await fn();
    } catch {
      /* fn shows its own errors */
    } finally {
      if (!signal.aborted) timer = setTimeout(run, ms);
    }
  };
  signal.addEventListener('abort', () => clearTimeout(timer));
  run();
}

export function progressBar(fraction) {
  const pct = Math.round(Math.max(0, Math.min(1, fraction || 0)) * 100);
  return h('div.progress', { title: `${pct} %`, role: 'progressbar', 'aria-valuenow': pct }, h('div', { style: { width: `${pct}%` } }));
}
