// The offline report: renders the job whose data dlccd put into <script id="dlcc-data">.
// The data is either a result document (schemas/result.schema.json) or an envelope
//   {"result": <result>, "job": <job.json>, "id": "<job id>", "optimal_history_csv": "<text>"}
// where every key but "result" is optional (the job adds the jerk limit from its constraints,
// the CSV the iterations of every start). Nothing is fetched: the page works from file://.

import { h, clear, parseCsv, dateTime } from './util.js';
import { renderResult } from './result-view.js';
import { saveBlob } from './api.js';

function readData() {
  const el = document.getElementById('dlcc-data');
  const text = el ? el.textContent.trim() : '';
  if (!text || text === '@DLCC_' + 'DATA@') throw new Error('this report template holds no data (the placeholder was not replaced)');
  const data = JSON.parse(text);
  if (data && typeof data === 'object' && data.result && typeof data.result === 'object') return data;
  return { result: data };
}

function main() {
  const view = document.getElementById('view');
  let data;
  try {
    data = readData();
  } catch (e) {
    clear(view).append(h('section.card.error', h('h2', 'No report data'), h('p', String(e.message || e))));
    return;
  }
  const { result, job } = data;
  const historyRows = typeof data.optimal_history_csv === 'string' ? parseCsv(data.optimal_history_csv) : null;
  const title = result.job_name || job?.name || 'dlcc result';
  document.title = `${title} — dlcc report`;
  const rendered = renderResult(result, { job, historyRows });
  const head = h(
    'section.card.head',
    h('h1', title),
    h(
      'p.muted',
      [
        data.id ? `job ${data.id}` : null,
        result.robot ? `robot ${result.robot.name} (${result.robot.dof} active joints: ${(result.robot.active_joints || []).join(', ')})` : null,
        result.schema,
        data.generated_at ? `generated ${dateTime(data.generated_at)}` : null,
      ]
        .filter(Boolean)
        .join(' · '),
    ),
    h(
      'div.actions',
      h('button', { type: 'button', onclick: () => saveBlob(new Blob([JSON.stringify(result, null, 1)], { type: 'application/json' }), 'result.json') }, 'Save result.json'),
      h('button', { type: 'button', onclick: () => window.print() }, 'Print'),
    ),
  );
  clear(view).append(head, rendered.el);
  rendered.draw();
  document.getElementById('foot').textContent = 'dlcc offline report — rendered in the browser from the embedded result; no network needed.';
  document.body.dataset.ready = 'true';
}

main();
