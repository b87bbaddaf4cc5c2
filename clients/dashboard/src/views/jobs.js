// #/jobs: every job, newest first, refreshed every 2 s; filter by status; pages.

import { h, replace, kg, duration, timeCell, statusBadge, table } from '../util.js';
import { getJson, query } from '../api.js';
import { errorCard, downloadLink, Pager, poll } from './common.js';

export const STATUSES = ['queued', 'running', 'succeeded', 'failed', 'cancelled'];

export function runTime(job, now = Date.now()) {
  if (job.run_s != null) return duration(job.run_s);
  if (job.status === 'running' && job.started_at) return `${duration((now - new Date(job.started_at).getTime()) / 1000)} (running)`;
  return '—';
}

export function jobRow(job) {
  const done = job.status === 'succeeded';
  return h(
    'tr',
    { dataset: { job: job.id, status: job.status } },
    h('td', statusBadge(job.status)),
    h(
      'td',
      h('a', { href: `#/jobs/${job.id}` }, job.name || h('span.muted', '(unnamed)')),
      job.sweep_id ? h('div.muted', 'sweep ', h('a', { href: `#/sweeps/${job.sweep_id}` }, `#${job.sweep_index ?? ''}`)) : null,
      job.schedule_id ? h('div.muted.started-by', 'started by schedule ', h('a', { href: `#/schedules/${job.schedule_id}` }, h('code', job.schedule_id))) : null,
    ),
    h('td', timeCell(job.created_at)),
    h('td.num', runTime(job)),
    h('td.num', done ? kg(job.summary?.headline_dlcc_kg) : '—', done && job.summary?.headline ? h('div.muted', job.summary.headline) : null),
    h(
      'td',
      h(
        'div.row',
        h('a', { href: `#/jobs/${job.id}` }, 'open'),
        done ? downloadLink(job.links.result, `${job.id}-result.json`, 'result.json') : null,
        done ? downloadLink(job.links.archive, `dlcc-${job.id}.tar.gz`, 'archive') : null,
      ),
    ),
  );
}

export function jobsTable(jobs, empty) {
  return table(['Status', 'Name', 'Created', { label: 'Run time', class: 'num' }, { label: 'Headline DLCC', class: 'num' }, 'Links'], jobs.map(jobRow), { class: 'jobs', empty });
}

export function jobsView(view, params, { signal }) {
  const status = STATUSES.includes(params.status) ? params.status : '';
  const limit = /^[1-9][0-9]{0,3}$/.test(params.limit || '') ? Number(params.limit) : 25;
  const select = h(
    'select#status-filter',
    {
      onchange: () => {
        location.hash = `#/jobs${query({ status: select.value, sweep: params.sweep, schedule: params.schedule, limit: params.limit })}`;
      },
    },
    h('option', { value: '' }, 'all statuses'),
    STATUSES.map((s) => h('option', { value: s, selected: s === status }, s)),
  );
  const body = h('div.table-wrap', h('p.muted', 'Loading…'));
  const stamp = h('span.muted');
  const pager = new Pager(() => refresh());
  view.append(
    h('div.page-head', h('h1', 'Jobs'), params.sweep ? h('span', 'of sweep ', h('a', { href: `#/sweeps/${params.sweep}` }, h('code', params.sweep)), ' · ', h('a', { href: '#/jobs' }, 'all jobs')) : null, params.schedule ? h('span', 'started by schedule ', h('a', { href: `#/schedules/${params.schedule}` }, h('code', params.schedule)), ' · ', h('a', { href: '#/jobs' }, 'all jobs')) : null, h('label', 'Status ', select), h('span.spacer'), stamp, h('a.button', { href: '#/submit' }, '+ Submit a job')),
    h('section.card', body, pager.el),
  );
  async function refresh() {
    try {
      const page = await getJson(`/v1/jobs${query({ status, sweep: params.sweep, schedule: params.schedule, limit, page_token: pager.token })}`, { signal });
      if (signal.aborted) return;
      replace(body, jobsTable(page.jobs, status ? `No ${status} jobs.` : 'No jobs yet: submit one.'));
      pager.update(page.next_page_token, page.jobs.length);
      stamp.textContent = `updated ${new Date().toLocaleTimeString()}`;
    } catch (e) {
      if (signal.aborted) return;
      replace(body, errorCard(e, 'Could not list the jobs'));
    }
  }
  poll(refresh, 2000, signal);
}
