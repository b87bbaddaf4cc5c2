// The dlccd dashboard: a hash router over the pages, the token field and the footer.

import { h, clear } from './util.js';
import { getToken, setToken, getJson } from './api.js';
import { destroyCharts } from './plots.js';
import { jobsView } from './views/jobs.js';
import { submitView } from './views/submit.js';
import { jobView } from './views/job.js';
import { sweepsView, sweepView } from './views/sweeps.js';
import { schedulesView, scheduleView } from './views/schedules.js';

const ROUTES = [
  [/^\/jobs$/, 'jobs', jobsView],
  [/^\/submit$/, 'submit', submitView],
  [/^\/jobs\/([a-z0-9]{1,64})$/, 'jobs', jobView],
  [/^\/sweeps$/, 'sweeps', sweepsView],
  [/^\/sweeps\/([a-z0-9]{1,64})$/, 'sweeps', sweepView],
  [/^\/schedules$/, 'schedules', schedulesView],
  [/^\/schedules\/([a-z0-9]{1,64})$/, 'schedules', scheduleView],
];

let current = null;

function parseHash() {
  const raw = location.hash.replace(/^#/, '') || '/jobs';
  const [path, q] = raw.split('?');
  return { path: path || '/jobs', params: Object.fromEntries(new URLSearchParams(q || '')) };
}

function route() {
  const { path, params } = parseHash();
  if (current) current.abort();
  const view = document.getElementById('view');
  destroyCharts();
  clear(view);
  window.scrollTo(0, 0);
  const controller = new AbortController();
  current = controller;
  const found = ROUTES.find(([re]) => re.test(path));
  document.querySelectorAll('#nav a').forEach((a) => a.classList.toggle('active', !!found && a.dataset.nav === found[1]));
  if (!found) {
    view.append(h('section.card.error', h('h2', 'No such page'), h('p', `Nothing at #${path}. `, h('a', { href: '#/jobs' }, 'Go to the jobs.'))));
    return;
  }
  const [re, , fn] = found;
  const m = re.exec(path);
  if (m[1]) params.id = m[1];
  document.body.dataset.page = path.split('/')[1] + (m[1] ? '-detail' : '');
  document.body.dataset.route = location.hash;
  fn(view, params, { signal: controller.signal });
}

function tokenForm() {
  const form = document.getElementById('token-form');
  const input = document.getElementById('token');
  const state = document.getElementById('token-state');
  const show = () => {
    state.textContent = getToken() ? 'token set' : 'no token';
  };
  input.value = getToken();
  show();
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    setToken(input.value.trim());
    show();
    route();
    footer();
  });
}

async function footer() {
  const foot = document.getElementById('foot');
  try {
    const c = await getJson('/v1/capabilities');
    foot.textContent = `dlccd API ${c.api_version} · ${c.workers} workers · LP ${c.lp_backends.join(', ')} · Ipopt ${c.nlp_crosscheck.ipopt ? 'on' : 'off'} · authentication ${c.auth ? 'on' : 'off'} · ${c.job_schema}`;
  } catch (e) {
    foot.textContent = e.status === 401 ? 'This server needs a bearer token: enter it above.' : `Server capabilities unavailable: ${e.message}`;
  }
}

tokenForm();
window.addEventListener('hashchange', route);
route();
footer();
