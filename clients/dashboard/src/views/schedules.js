// #/schedules and #/schedules/{id}: cron schedules that submit sweeps or jobs; one schedule's runs
// and the trend of its headline DLCC (min / mean / max per run) over time.

import { h, replace, kg, timeCell, ago, table, isNumber } from '../util.js';
import { getJson, postEmpty, patchJson } from '../api.js';
import { errorCard, Pager, poll } from './common.js';
import { figure, lineChart, pruneCharts, padRange } from '../plots.js';

function pausedBadge(paused) {
  return paused ? h('span.badge.st-cancelled', 'paused') : h('span.badge.st-succeeded', 'active');
}

export function schedulesView(view, params, { signal }) {
  const body = h('div.table-wrap', h('p.muted', 'Loading…'));
  const pager = new Pager(() => refresh());
  view.append(
    h('div.page-head', h('h1', 'Schedules'), h('span.muted', 'sweeps or jobs submitted whenever a cron expression fires in a time zone')),
    h('section.card', body, pager.el),
  );
  async function refresh() {
    try {
      const page = await getJson(`/v1/schedules?limit=25${pager.token ? `&page_token=${encodeURIComponent(pager.token)}` : ''}`, { signal });
      if (signal.aborted) return;
      const rows = page.schedules.map((s) =>
        h(
          'tr',
          { dataset: { schedule: s.id } },
          h('td', pausedBadge(s.paused)),
          h('td', h('a', { href: `#/schedules/${s.id}` }, s.name || h('span.muted', '(unnamed)'))),
          h('td', s.target),
          h('td', h('code', s.cron)),
          h('td', s.time_zone),
          h('td', s.paused ? h('span.muted', 'paused') : timeCell(s.next_fire_at), !s.paused && s.next_fire_at ? h('div.muted', ago(s.next_fire_at)) : null),
          h('td', timeCell(s.last_slot_at)),
          h('td', s.concurrency),
        ),
      );
      replace(body, table(['State', 'Name', 'Target', 'Cron', 'Zone', 'Next fire', 'Last slot', 'Concurrency'], rows, { empty: 'No schedules yet: submit one (schema dlcc.schedule/1) on the Submit page.' }));
      pager.update(page.next_page_token, page.schedules.length);
    } catch (e) {
      if (!signal.aborted) replace(body, errorCard(e, 'Could not list the schedules'));
    }
  }
  poll(refresh, 5000, signal);
}

export function scheduleView(view, params, { signal }) {
  const id = params.id;
  const head = h('div.page-head', h('h1', 'Schedule'), h('code', id));
  const info = h('section.card', h('p.muted', 'Loading…'));
  const trendBox = h('section.card.figures', { dataset: { section: 'trend' } });
  const runsBox = h('section.card', { dataset: { section: 'runs' } }, h('h2', 'Runs'), h('p.muted', 'Loading…'));
  view.append(head, info, trendBox, runsBox);
  let schedule = null;
  let trendKey = '';

  async function refresh() {
    try {
      const [s, runs, trend] = await Promise.all([
        getJson(`/v1/schedules/${id}`, { signal }),
        getJson(`/v1/schedules/${id}/runs?limit=100`, { signal }),
        getJson(`/v1/schedules/${id}/trend`, { signal }),
      ]);
      if (signal.aborted) return;
      schedule = s;
      replace(head,
        h('h1', s.name || 'Schedule'),
        pausedBadge(s.paused),
        h('code', s.id),
        h('span.spacer'),
        h('button', { type: 'button', onclick: trigger }, '▶ Run now'),
        h('button', { type: 'button', onclick: togglePause }, s.paused ? 'Resume' : 'Pause'),
      );
      replace(info,
        h(
          'dl.facts',
          [
            ['Target', s.target],
            ['Cron', h('code', s.cron)],
            ['Time zone', s.time_zone],
            ['Next fire', s.paused ? 'paused' : h('span', timeCell(s.next_fire_at), ' ', h('span.muted', ago(s.next_fire_at)))],
            ['Last slot', timeCell(s.last_slot_at)],
            ['Concurrency', s.concurrency],
            ['Missed runs', s.missed],
            ['History kept', `${s.history_limit} runs`],
            ['Created', timeCell(s.created_at)],
            ['Updated', timeCell(s.updated_at)],
          ].map(([k, v]) => [h('dt', k), h('dd', v ?? '—')]),
        ),
        h('p.row', s.target === 'sweep' ? h('a', { href: `#/sweeps?schedule=${s.id}` }, 'the sweeps it submitted') : null, h('a', { href: `#/jobs?schedule=${s.id}`, dataset: { link: 'schedule-jobs' } }, 'the jobs it started')),
      );
      showRuns(runs.runs);
      showTrend(trend.runs);
    } catch (e) {
      if (!signal.aborted) replace(info, errorCard(e, 'Could not load the schedule'));
    }
  }

  async function trigger() {
    try {
      await postEmpty(`/v1/schedules/${id}/trigger`);
      refresh();
    } catch (e) {
      info.append(errorCard(e, 'Could not run the schedule'));
    }
  }

  async function togglePause() {
    try {
      await patchJson(`/v1/schedules/${id}`, { paused: !schedule.paused });
      refresh();
    } catch (e) {
      info.append(errorCard(e, 'Could not change the schedule'));
    }
  }

  function showRuns(runs) {
    const rows = runs.map((r) =>
      h(
        'tr',
        h('td', timeCell(r.slot_at)),
        h('td', timeCell(r.fired_at)),
        h('td', r.trigger),
        h('td', r.outcome),
        h('td', r.status ? h('span', { 'data-status': r.status }, r.status) : '—'),
        h('td', r.sweep_id ? h('a', { href: `#/sweeps/${r.sweep_id}` }, h('code', r.sweep_id)) : r.job_id ? h('a', { href: `#/jobs/${r.job_id}` }, h('code', r.job_id)) : '—'),
        h('td', typeof r.detail === 'string' ? r.detail : JSON.stringify(r.detail)),
      ),
    );
    replace(runsBox, h('h2', 'Runs'), h('div.table-wrap', table(['Slot', 'Fired', 'Trigger', 'Outcome', 'Status', 'Submitted', 'Detail'], rows, { empty: 'It has not fired yet.' })));
  }

  function showTrend(runs) {
    const pts = runs.filter((r) => isNumber(r.headline?.mean_kg));
    const key = JSON.stringify(pts.map((r) => [r.fired_at, r.headline]));
    if (key === trendKey) return;
    trendKey = key;
    pruneCharts();
    replace(trendBox, h('h2', 'Trend of the headline DLCC'));
    if (!pts.length) {
      trendBox.append(h('p.muted', 'No finished run with a DLCC yet.'));
      return;
    }
    const last = pts[pts.length - 1].headline;
    const { fig, box } = figure('schedule-trend', 'Headline DLCC per run', `Smallest, mean and largest headline DLCC over each run’s jobs. Latest: mean ${kg(last.mean_kg)} (${kg(last.min_kg)} to ${kg(last.max_kg)}).`);
    trendBox.append(h('div.plots.wide', fig));
    const t = pts.map((r) => new Date(r.fired_at).getTime() / 1000);
    lineChart(
      box,
      [
        { label: 'max', x: t, y: pts.map((r) => r.headline.max_kg), color: '#8a4fd1', width: 1.5, points: true },
        { label: 'mean', x: t, y: pts.map((r) => r.headline.mean_kg), color: '#1f6fd1', width: 2.5, points: true },
        { label: 'min', x: t, y: pts.map((r) => r.headline.min_kg), color: '#e07b00', width: 1.5, points: true },
      ],
      { xLabel: 'fired at', yLabel: 'headline DLCC (kg)', time: true, yRange: padRange, bands: [{ series: [1, 3], fill: 'rgba(31,111,209,0.08)' }] },
    );
  }

  poll(refresh, 5000, signal);
}
