// #/jobs/{id}: one job. While it runs: live progress per start from its event stream; once it
// has succeeded: downloads, the certificate, the summary and every figure.

import { h, replace, num, kg, duration, timeCell, statusBadge, facts, table, parseCsv } from '../util.js';
import { getJson, getText, postEmpty, streamEvents, ApiError } from '../api.js';
import { errorCard, downloadLink, poll } from './common.js';
import { renderResult } from '../result-view.js';
import { figure, lineChart, mergeSeries, integerSplits, PALETTE } from '../plots.js';
import { runTime } from './jobs.js';

const FINISHED = ['succeeded', 'failed', 'cancelled'];

export function jobView(view, params, { signal }) {
  const id = params.id;
  const head = h('div.page-head', h('h1', 'Job'), h('code', id));
  const info = h('section.card', h('p.muted', 'Loading…'));
  const live = h('div#live');
  const downloads = h('div#downloads');
  const resultBox = h('div#result');
  view.append(head, info, live, downloads, resultBox);

  let job = null;
  let rendered = false;
  const iterations = new Map(); // start index (or 'refinement') -> Map(iteration -> dlcc)
  let liveChart = null;
  let liveTable = null;
  let livePhase = null;

  function showJob(j) {
    job = j;
    const cancellable = !FINISHED.includes(j.status);
    replace(head,
      h('h1', j.name || 'Job'),
      statusBadge(j.status),
      h('code', j.id),
      h('span.spacer'),
      cancellable
        ? h('button.danger#cancel', { type: 'button', disabled: j.cancel_requested, onclick: cancel }, j.cancel_requested ? 'Cancelling…' : 'Cancel job')
        : null,
    );
    head.dataset.status = j.status;
    replace(info,
      facts([
        ['Status', h('span#job-status', { dataset: { status: j.status } }, j.status, j.cancel_requested && cancellable ? ' (cancel requested)' : '')],
        ['Created', timeCell(j.created_at)],
        ['Started', timeCell(j.started_at)],
        ['Finished', timeCell(j.finished_at)],
        ['Run time', h('span#run-time', runTime(j))],
        ['Attempts', `${j.attempts} of at most ${j.max_attempts}`],
        ['Priority', String(j.priority)],
        ['Time limit', duration(j.time_limit_s)],
        j.sweep_id ? ['Sweep', h('span', h('a', { href: `#/sweeps/${j.sweep_id}` }, j.sweep_id), ` · job #${j.sweep_index}`, j.sweep_values ? h('span.muted', ` · ${Object.entries(j.sweep_values).map(([k, v]) => `${k} = ${JSON.stringify(v)}`).join(', ')}`) : null)] : null,
        j.status === 'succeeded' && j.summary ? ['Headline DLCC', h('strong', kg(j.summary.headline_dlcc_kg), j.summary.headline ? h('span.muted', ` (${j.summary.headline})`) : null)] : null,
      ]),
      j.error ? jobError(j.error) : null,
    );
    if (j.progress) showProgress(j.progress, j.status);
  }

  async function cancel() {
    const btn = document.getElementById('cancel');
    if (btn) btn.disabled = true;
    try {
      const res = await postEmpty(job.links.cancel);
      if (res.body) showJob(res.body);
    } catch (e) {
      info.append(errorCard(e, 'Could not cancel'));
    }
  }

  function record(key, it) {
    if (it?.iteration == null || it.dlcc_kg == null || it.iteration < 1) return;
    if (!iterations.has(key)) iterations.set(key, new Map());
    iterations.get(key).set(it.iteration, it.dlcc_kg);
  }

  function showProgress(p, status) {
    (p.starts || []).forEach((s) => record(s.index, s));
    if (p.refinement) record('refinement', p.refinement);
    const running = !FINISHED.includes(status);
    if (!p.starts?.length && !p.refinement) {
      replace(live, running ? h('section.card', h('h2', 'Progress'), h('p', `Phase ${p.phase}, ${duration(p.elapsed_s)} elapsed.`)) : '');
      return;
    }
    if (status === 'succeeded') {
      // The result shows everything; a failed or cancelled job keeps its last snapshot.
      replace(live);
      return;
    }
    const rows = (p.starts || []).map((s) => iterRow(s.label, s));
    if (p.refinement) rows.push(iterRow('refinement (continuous)', p.refinement));
    const t = table(['Start', { label: 'Iteration', class: 'num' }, { label: 'DLCC', class: 'num' }, { label: 'Defect', class: 'num' }, { label: 'Step', class: 'num' }, { label: 'Trust radius', class: 'num' }, 'LP status', 'Accepted'], rows, { class: 'live-table' });
    if (!liveTable) {
      livePhase = h('p');
      liveTable = h('div.table-wrap');
      const { fig, box } = figure('live-iterations', 'DLCC per iteration, live', 'Latest payload of each start as the ILPs iterate.');
      replace(live, h('section.card', { dataset: { section: 'progress' } }, h('h2', 'Progress'), livePhase, liveTable, h('div.plots', { style: { marginTop: '1rem' } }, fig)));
      liveChart = { box, u: null, keys: [] };
    }
    const rt = document.getElementById('run-time');
    if (rt && running) rt.textContent = `${duration(p.elapsed_s)} (running)`;
    replace(livePhase, `Phase `, h('strong', p.phase), ` · attempt ${p.attempt} · ${duration(p.elapsed_s)} elapsed`);
    replace(liveTable, t);
    drawLive(p);
  }

  function drawLive(p) {
    // One series per start (its colour by its index, as in the result's figures) and the refinement.
    const keys = (p.starts || []).map((s) => s.index);
    if (p.refinement || iterations.has('refinement')) keys.push('refinement');
    const series = keys.map((k) => {
      const m = iterations.get(k) || new Map();
      const its = [...m.keys()].sort((a, b) => a - b);
      const refinement = k === 'refinement';
      const label = refinement ? 'refinement (continuous)' : p.starts.find((s) => s.index === k)?.label ?? `start ${k}`;
      return { label, x: its, y: its.map((n) => m.get(n)), color: refinement ? '#39404d' : PALETTE[k % PALETTE.length], dash: refinement ? [6, 4] : null, points: true, width: 1.8 };
    });
    if (!series.some((s) => s.x.length)) return;
    if (liveChart.u && liveChart.keys.join() === keys.join()) {
      liveChart.u.setData(mergeSeries(series));
    } else {
      if (liveChart.u) liveChart.u.destroy();
      replace(liveChart.box);
      liveChart.u = lineChart(liveChart.box, series, { xLabel: 'LP iteration', yLabel: 'payload (kg)', height: 260, xSplits: integerSplits });
      liveChart.keys = keys;
    }
  }

  async function showResult() {
    if (rendered) return;
    rendered = true;
    const files = [
      ['result.json', 'result.json'],
      ['job.json', 'job.json'],
      ['given_path_series.csv', 'given path series (CSV)'],
    ];
    let result;
    try {
      result = await getJson(job.links.result, { signal });
    } catch (e) {
      if (!signal.aborted) replace(resultBox, errorCard(e, 'Could not load the result'));
      return;
    }
    if (signal.aborted) return;
    if (result.optimal?.trajectory) files.push(['optimal_trajectory.csv', 'optimal trajectory (CSV)'], ['optimal_history.csv', 'ILP history (CSV)']);
    replace(downloads,
      h(
        'section.card',
        { dataset: { section: 'downloads' } },
        h('h2', 'Downloads'),
        h(
          'div.actions',
          downloadLink(job.links.archive, `dlcc-${job.id}.tar.gz`, 'archive (tar.gz)'),
          files.map(([name, label]) => downloadLink(`/v1/jobs/${job.id}/files/${name}`, name === 'result.json' || name === 'job.json' ? `${job.id}-${name}` : name, label)),
        ),
      ),
    );
    const [jobDoc, history] = await Promise.all([
      getJson(`/v1/jobs/${job.id}/files/job.json`, { signal }).catch(() => null),
      result.optimal?.trajectory ? getText(`/v1/jobs/${job.id}/files/optimal_history.csv`, { signal }).then(parseCsv).catch(() => null) : null,
    ]);
    if (signal.aborted) return;
    replace(live);
    liveChart?.u?.destroy();
    liveChart = null;
    liveTable = null;
    const r = renderResult(result, { job: jobDoc, historyRows: history });
    replace(resultBox, r.el);
    r.draw();
    resultBox.dataset.ready = 'true';
  }

  function settle(j) {
    showJob(j);
    if (j.status === 'succeeded') showResult();
    else if (FINISHED.includes(j.status)) {
      replace(live);
      resultBox.dataset.ready = 'true';
    }
  }

  async function follow() {
    // Events while it runs; polling when streams are exhausted (429) or fail.
    for (let tries = 0; !signal.aborted; tries++) {
      try {
        let ended = false;
        await streamEvents(
          job.links.events,
          (name, data) => {
            if (signal.aborted) return;
            if (name === 'status') settle(data);
            else if (name === 'progress') showProgress(data.progress, data.status);
            else if (name === 'end') ended = true;
          },
          signal,
        );
        if (signal.aborted) return;
        const j = await getJson(`/v1/jobs/${id}`, { signal });
        settle(j);
        if (ended || FINISHED.includes(j.status)) return;
      } catch (e) {
        if (signal.aborted) return;
        if (e instanceof ApiError && e.status === 404) return replace(info, errorCard(e, 'No such job'));
        // Fall back to polling.
        return poll(
          async () => {
            const j = await getJson(`/v1/jobs/${id}`, { signal });
            if (signal.aborted) return;
            settle(j);
          },
          2000,
          stopWhenFinished(signal),
        );
      }
      await new Promise((r) => setTimeout(r, Math.min(5000, 500 * (tries + 1))));
    }
  }

  // A signal that also aborts once the job has finished (ends the polling).
  function stopWhenFinished(parent) {
    const c = new AbortController();
    parent.addEventListener('abort', () => c.abort());
    const check = setInterval(() => {
      if (job && FINISHED.includes(job.status)) {
        c.abort();
        clearInterval(check);
      }
    }, 500);
    c.signal.addEventListener('abort', () => clearInterval(check));
    return c.signal;
  }

  getJson(`/v1/jobs/${id}`, { signal })
    .then((j) => {
      if (signal.aborted) return;
      settle(j);
      if (!FINISHED.includes(j.status)) follow();
    })
    .catch((e) => {
      if (!signal.aborted) replace(info, errorCard(e, e.status === 404 ? 'No such job' : 'Could not load the job'));
    });
}

function iterRow(label, it) {
  return h(
    'tr',
    h('td', h('code', label)),
    h('td.num', it.iteration != null ? String(it.iteration) : '—'),
    h('td.num', kg(it.dlcc_kg)),
    h('td.num', num(it.defect, 3)),
    h('td.num', num(it.step, 3)),
    h('td.num', num(it.trust_radius, 3)),
    h('td', it.lp_status || '—'),
    h('td', it.accepted == null ? '—' : it.accepted ? 'yes' : 'no'),
  );
}

function jobError(err) {
  return h(
    'div.card.error',
    { style: { marginTop: '0.8rem' } },
    h('h3', `Error: ${err.code}`),
    h('p', err.message),
    err.problems?.length ? h('ul.problems', err.problems.map((p) => h('li', h('span.pointer', p.pointer || '(document)'), h('span.code', p.code), h('span.message', p.message)))) : null,
  );
}

