// #/submit: load an example or paste a document, submit it; on 400 list every problem and mark
// its line in the editor. A job goes to POST /v1/jobs, a sweep (schema dlcc.sweep/1) to
// POST /v1/sweeps and a schedule (dlcc.schedule/1) to POST /v1/schedules.

import { h, replace } from '../util.js';
import { getJson, getText, request, ApiError, query } from '../api.js';
import { errorCard } from './common.js';
import { locateAll, problemLine } from '../jsonpos.js';

const DRAFT_KEY = 'dlcc.draft';

function targetOf(text) {
  try {
    const doc = JSON.parse(text);
    if (doc?.schema === 'dlcc.sweep/1') return { url: '/v1/sweeps', kind: 'sweep', page: 'sweeps' };
    if (doc?.schema === 'dlcc.schedule/1') return { url: '/v1/schedules', kind: 'schedule', page: 'schedules' };
  } catch {
    /* the server says what is wrong */
  }
  return { url: '/v1/jobs', kind: 'job', page: 'jobs' };
}

export function submitView(view, params, { signal }) {
  const examples = h('select#example', h('option', { value: '' }, 'Loading examples…'));
  const textarea = h('textarea#job-text', { spellcheck: false, wrap: 'off', 'aria-label': 'job document (JSON)' });
  const gutter = h('pre.gutter', { 'aria-hidden': 'true' });
  const backdrop = h('pre.backdrop', { 'aria-hidden': 'true' });
  const priority = h('input#priority', { type: 'text', inputmode: 'numeric', placeholder: '0', size: 4 });
  const timeLimit = h('input#time-limit', { type: 'text', inputmode: 'decimal', placeholder: 'default', size: 8 });
  const submit = h('button.primary#submit', { type: 'submit' }, 'Submit');
  const status = h('span#submit-status.muted');
  const problemsBox = h('div#problems', h('p.muted', 'Problems the server finds are listed here, each with the JSON pointer of the offending value; click one to go to its line.'));
  let marks = new Map(); // line -> problem count
  let focusLine = 0;

  let draft = '';
  try {
    draft = sessionStorage.getItem(DRAFT_KEY) || '';
  } catch {
    /* none */
  }
  textarea.value = draft;

  function paint() {
    const lines = textarea.value.split('\n');
    replace(gutter, ...lines.map((_, i) => h('span', { class: marks.has(i + 1) ? 'bad' : null }, String(i + 1))));
    replace(backdrop,
      ...lines.map((l, i) => h('span', { class: [marks.has(i + 1) ? 'bad' : null, focusLine === i + 1 ? 'focus' : null], dataset: marks.has(i + 1) ? { problemLine: String(i + 1) } : {} }, l || ' ')),
    );
    sync();
  }
  function sync() {
    gutter.scrollTop = textarea.scrollTop;
    backdrop.scrollTop = textarea.scrollTop;
    backdrop.scrollLeft = textarea.scrollLeft;
  }
  textarea.addEventListener('scroll', sync);
  textarea.addEventListener('input', () => {
    marks = new Map();
    focusLine = 0;
    paint();
    try {
      sessionStorage.setItem(DRAFT_KEY, textarea.value);
    } catch {
      /* none */
    }
  });

  function goToLine(line, offset, end) {
    focusLine = line;
    paint();
    const lines = textarea.value.split('\n');
    const start = offset ?? lines.slice(0, line - 1).reduce((n, l) => n + l.length + 1, 0);
    textarea.focus();
    textarea.setSelectionRange(start, end ?? start + (lines[line - 1] || '').length);
    const lh = 18;
    textarea.scrollTop = Math.max(0, (line - 1) * lh - textarea.clientHeight / 3);
    sync();
  }

  function showProblems(problem) {
    const text = textarea.value;
    const located = locateAll(text);
    marks = new Map();
    const items = (problem.problems || []).map((p) => {
      const at = problemLine(text, p.pointer, located, p.message);
      marks.set(at.line, (marks.get(at.line) || 0) + 1);
      return h(
        'li',
        {
          dataset: { pointer: p.pointer, line: String(at.line) },
          title: at.exact ? 'go to this value' : 'the key is missing: go to where it belongs',
          onclick: () => goToLine(at.line, at.exact ? at.offset : undefined, at.exact ? at.end : undefined),
        },
        h('span.line', `line ${at.line}`),
        h('span.pointer', p.pointer === '' ? '(document)' : p.pointer),
        h('span.code', p.code),
        p.job_index != null ? h('span.code', `job ${p.job_index}`) : null,
        h('span.message', p.message),
      );
    });
    replace(problemsBox,
      h('h2', `${items.length} problem${items.length === 1 ? '' : 's'}`),
      h('p.muted', problem.title || ''),
      h('ul.problems', items),
    );
    paint();
  }

  async function loadExample(name) {
    if (!name) return;
    status.textContent = `loading ${name}…`;
    try {
      const text = await getText(`/v1/examples/${encodeURIComponent(name)}`, { signal });
      if (signal.aborted) return;
      let pretty = text;
      try {
        pretty = JSON.stringify(JSON.parse(text), null, 2);
      } catch {
        /* keep as sent */
      }
      textarea.value = pretty;
      textarea.dispatchEvent(new Event('input'));
      status.textContent = `loaded example ${name}`;
      replace(problemsBox, h('p.muted', 'Edit the document, then submit it.'));
    } catch (e) {
      if (!signal.aborted) status.textContent = `could not load ${name}: ${e.message}`;
    }
  }
  examples.addEventListener('change', () => loadExample(examples.value));

  const form = h(
    'form#submit-form',
    {
      onsubmit: async (ev) => {
        ev.preventDefault();
        const text = textarea.value;
        const target = targetOf(text);
        submit.disabled = true;
        status.textContent = `submitting the ${target.kind}…`;
        try {
          const q = target.kind === 'schedule' ? '' : query({ priority: priority.value.trim(), time_limit_s: timeLimit.value.trim() });
          const res = await request('POST', `${target.url}${q}`, { json: text, signal });
          const body = await res.json();
          status.textContent = `${target.kind} ${body.id} created`;
          location.hash = `#/${target.page}/${body.id}`;
        } catch (e) {
          if (signal.aborted) return;
          status.textContent = '';
          if (e instanceof ApiError && e.status === 400 && e.problem?.problems) showProblems(e.problem);
          else {
            marks = new Map();
            paint();
            replace(problemsBox, errorCard(e, `The ${target.kind} was not accepted`));
          }
        } finally {
          submit.disabled = false;
        }
      },
    },
    h(
      'div.submit-grid',
      h(
        'section.card',
        h('div.row', h('label', 'Example ', examples), h('span.spacer'), status),
        h('div.editor', { style: { marginTop: '0.6rem' } }, gutter, h('div.pane', backdrop, textarea)),
        h('div.row', { style: { marginTop: '0.6rem' } }, h('label', 'Priority ', priority), h('label', 'Time limit (s) ', timeLimit), h('span.spacer'), submit),
      ),
      h('section.card', problemsBox),
    ),
  );
  view.append(h('div.page-head', h('h1', 'Submit'), h('span.muted', 'a job (dlcc.job/1), a sweep (dlcc.sweep/1) or a schedule (dlcc.schedule/1), as JSON')), form);
  paint();

  getJson('/v1/examples', { signal })
    .then((list) => {
      if (signal.aborted) return;
      replace(examples,
        h('option', { value: '' }, '— pick an example —'),
        list.examples.map((x) => h('option', { value: x.name }, x.title ? `${x.name} — ${x.title}` : x.name)),
      );
      if (params.example) {
        examples.value = params.example;
        loadExample(params.example);
      }
    })
    .catch((e) => {
      if (signal.aborted) return;
      replace(examples, h('option', { value: '' }, 'examples unavailable'));
      status.textContent = e.message;
    });
}
