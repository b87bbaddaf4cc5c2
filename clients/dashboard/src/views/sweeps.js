// #/sweeps and #/sweeps/{id}: sweeps with their jobs counted by status; one sweep's summary table
// and its DLCCs against each swept parameter.

import { h, replace, kg, duration, timeCell, statusBadge, table, isNumber } from '../util.js';
import { getJson, postEmpty, query } from '../api.js';
import { errorCard, downloadLink, Pager, poll, progressBar } from './common.js';
import { figure, lineChart, scatterChart, pruneCharts, padRange } from '../plots.js';
import { SOURCE } from '../result-view.js';
import { STATUSES } from './jobs.js';

const FINISHED = ['succeeded', 'failed', 'cancelled'];

function counts(c) {
  return h(
    'div.counts',
    STATUSES.map((s) => h('span.badge', { class: `st-${s}`, dataset: { count: s } }, `${s} ${c?.[s] ?? 0}`)),
  );
}

export function sweepsView(view, params, { signal }) {
  const body = h('div.table-wrap', h('p.muted', 'Loading…'));
  const pager = new Pager(() => refresh());
  view.append(h('div.page-head', h('h1', 'Sweeps'), h('span.muted', 'one job template over a grid of parameter values')), h('section.card', body, pager.el));
  async function refresh() {
    try {
      const page = await getJson(`/v1/sweeps${query({ limit: 25, page_token: pager.token, schedule: params.schedule })}`, { signal });
      if (signal.aborted) return;
      const rows = page.sweeps.map((s) =>
        h(
          'tr',
          { dataset: { sweep: s.id } },
          h('td', statusBadge(s.status)),
          h('td', h('a', { href: `#/sweeps/${s.id}` }, s.name || h('span.muted', '(unnamed)')), s.schedule_id ? h('div.muted', 'schedule ', h('a', { href: `#/schedules/${s.schedule_id}` }, s.schedule_id)) : null),
          h('td.num', String(s.job_count)),
          h('td', h('div.row', progressBar(s.progress.fraction), h('span.muted', `${s.progress.finished} / ${s.progress.total}`))),
          h('td', counts(s.counts)),
          h('td', timeCell(s.created_at)),
          h('td', timeCell(s.finished_at)),
        ),
      );
      replace(body, table(['Status', 'Name', { label: 'Jobs', class: 'num' }, 'Progress', 'By status', 'Created', 'Finished'], rows, { empty: 'No sweeps yet: submit one (schema dlcc.sweep/1) on the Submit page.' }));
      pager.update(page.next_page_token, page.sweeps.length);
    } catch (e) {
      if (!signal.aborted) replace(body, errorCard(e, 'Could not list the sweeps'));
    }
  }
  poll(refresh, 2000, signal);
}

const METRICS = [
  ['dlcc_given_path_kg', 'DLCC I (given path)', SOURCE.given.color],
  ['dlcc_optimal_kg', 'DLCC II (optimal, Euler)', SOURCE.optimal.color],
  ['dlcc_refined_kg', 'DLCC II refined', SOURCE.refined.color],
];

function valueText(v) {
  return typeof v === 'string' ? v : JSON.stringify(v);
}

export function sweepView(view, params, { signal }) {
  const id = params.id;
  const head = h('div.page-head', h('h1', 'Sweep'), h('code', id));
  const info = h('section.card', h('p.muted', 'Loading…'));
  const tableBox = h('section.card', { dataset: { section: 'sweep-summary' } }, h('h2', 'Summary'), h('p.muted', 'Loading…'));
  const plotsBox = h('section.card.figures', { dataset: { section: 'sweep-plots' } });
  view.append(head, info, tableBox, plotsBox);
  let lastPlotKey = '';
  let finished = false;

  async function refresh() {
    try {
      const [s, summary] = await Promise.all([getJson(`/v1/sweeps/${id}`, { signal }), getJson(`/v1/sweeps/${id}/summary`, { signal })]);
      if (signal.aborted) return;
      finished = FINISHED.includes(s.status);
      replace(head,
        h('h1', s.name || 'Sweep'),
        statusBadge(s.status),
        h('code', s.id),
        h('span.spacer'),
        !finished ? h('button.danger', { type: 'button', onclick: () => cancel(s) }, 'Cancel sweep') : null,
      );
      head.dataset.status = s.status;
      replace(info,
        h('div.row', progressBar(s.progress.fraction), h('span', `${s.progress.finished} of ${s.progress.total} jobs finished`)),
        h('div', { style: { marginTop: '0.6rem' } }, counts(s.counts)),
        h('p.muted', 'Created ', timeCell(s.created_at), s.finished_at ? [' · finished ', timeCell(s.finished_at)] : null, s.schedule_id ? [' · by schedule ', h('a', { href: `#/schedules/${s.schedule_id}` }, s.schedule_id)] : null, ' · ', h('a', { href: `#/jobs?sweep=${s.id}` }, 'list its jobs')),
        h(
          'div.actions',
          finished ? downloadLink(s.links.archive, `dlcc-sweep-${s.id}.tar.gz`, 'sweep archive (tar.gz)') : h('button', { type: 'button', disabled: true, title: 'available once every job has finished' }, '⤓ sweep archive (when finished)'),
          downloadLink(`${s.links.summary}?format=csv`, `dlcc-sweep-${s.id}-summary.csv`, 'summary (CSV)'),
          downloadLink(s.links.summary, `dlcc-sweep-${s.id}-summary.json`, 'summary (JSON)'),
        ),
      );
      showSummary(summary);
      showPlots(summary);
      tableBox.dataset.ready = finished ? 'true' : 'false';
    } catch (e) {
      if (!signal.aborted) replace(info, errorCard(e, 'Could not load the sweep'));
    }
  }

  async function cancel(s) {
    try {
      await postEmpty(s.links.cancel);
      refresh();
    } catch (e) {
      info.append(errorCard(e, 'Could not cancel the sweep'));
    }
  }

  function showSummary(summary) {
    const headers = ['#', 'Job', ...summary.parameters.map((p) => ({ label: p, class: 'num' })), 'Status', { label: 'DLCC I', class: 'num' }, { label: 'DLCC II', class: 'num' }, { label: 'Refined', class: 'num' }, { label: 'Headline', class: 'num' }, 'Agreement', { label: 'Run time', class: 'num' }, 'Error'];
    const rows = summary.rows.map((r) =>
      h(
        'tr',
        { dataset: { job: r.job_id, status: r.status } },
        h('td.num', String(r.job_index)),
        h('td', h('a', { href: `#/jobs/${r.job_id}` }, h('code', r.job_id))),
        summary.parameters.map((p) => h('td.num', valueText(r.values?.[p]))),
        h('td', statusBadge(r.status)),
        h('td.num', kg(r.dlcc_given_path_kg), r.given_path_status && r.given_path_status !== 'ok' ? h('div.bad', { dataset: { givenStatus: r.given_path_status } }, r.given_path_status.replaceAll('_', ' ')) : null),
        h('td.num', kg(r.dlcc_optimal_kg)),
        h('td.num', kg(r.dlcc_refined_kg)),
        h('td.num', h('strong', kg(r.headline_dlcc_kg)), r.headline_kind ? h('div.muted', r.headline_kind.replace('_', ' ')) : null, r.refined_verified === false ? h('div.bad', '⚠ refined not verified') : null),
        h('td.agreement', r.agreement || '—'),
        h('td.num', duration(r.run_s)),
        h('td', r.error_code || ''),
      ),
    );
    replace(tableBox, h('h2', 'Summary'), h('div.table-wrap', table(headers, rows, { class: 'sweep-summary' })));
  }

  function showPlots(summary) {
    const key = JSON.stringify(summary.rows.map((r) => [r.status, r.dlcc_given_path_kg, r.dlcc_optimal_kg, r.dlcc_refined_kg]));
    if (key === lastPlotKey) return;
    lastPlotKey = key;
    replace(plotsBox, h('h2', 'DLCC against each swept parameter'));
    pruneCharts();
    const figs = [];
    const pending = [];
    const metrics = METRICS.filter(([k]) => summary.rows.some((r) => isNumber(r[k])));
    for (const p of summary.parameters) {
      const numeric = summary.rows.every((r) => isNumber(r.values?.[p]));
      if (!numeric) {
        figs.push(h('p.muted', `${p}: not numeric, see the table.`));
        continue;
      }
      if (!metrics.length) {
        figs.push(h('p.muted', 'No DLCC yet: the plots appear as jobs succeed.'));
        break;
      }
      const single = summary.parameters.length === 1;
      const { fig, box } = figure(`sweep:${p}`, `DLCC against ${p}`, single ? null : 'Every job of the grid; the other parameters vary too.');
      figs.push(fig);
      pending.push(() => {
        const series = metrics.map(([k, label, color]) => {
          const pts = summary.rows.filter((r) => isNumber(r[k])).map((r) => [r.values[p], r[k]]);
          pts.sort((a, b) => a[0] - b[0]);
          return { label, x: pts.map((q) => q[0]), y: pts.map((q) => q[1]), color, width: 2, points: true };
        });
        const label = p.split('/').pop();
        return single ? lineChart(box, series, { xLabel: label, yLabel: 'DLCC (kg)', xRange: padRange, yRange: padRange }) : scatterChart(box, series, { xLabel: label, yLabel: 'DLCC (kg)' });
      });
    }
    plotsBox.append(h('div.plots', figs));
    pending.forEach((f) => f());
  }

  poll(
    async () => {
      if (finished) return;
      await refresh();
    },
    2000,
    signal,
  );
}
