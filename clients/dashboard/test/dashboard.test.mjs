// Browser test of the dlcc dashboard and the offline report, in headless Chromium.
//
//   node test/dashboard.test.mjs PATH_TO_DLCCD
//
// Starts a real dlccd on port 0 with a temporary data directory. When the daemon serves the
// dashboard itself (GET / answers text/html) the browser talks to it directly; until then a small
// HTTP server here serves dist/dashboard.html at / and proxies /v1/* to the daemon.
// Environment: CHROMIUM (default /usr/bin/chromium), DLCC_SHOTS (screenshots, default
// /tmp/dlcc-dashboard-shots), DLCC_TEST_PROXY=1 forces the proxy even when dlccd serves /,
// DLCC_CHECK_ARCHIVE_REPORT=1 checks the archive's report.html even when dlccd was built from
// another dist/ (it is checked anyway when dlccd serves exactly dist/dashboard.html).
// Ends with the line "N passed, M failed" and exits 1 on any failure.

import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, readFileSync, writeFileSync, existsSync, rmSync } from 'node:fs';
import { createServer, request as httpRequest } from 'node:http';
import { tmpdir } from 'node:os';
import { gunzipSync } from 'node:zlib';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';
import { build, PLACEHOLDER } from '../build.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, '..');
// The built pages: DLCC_DASHBOARD_DIST (the C++ build's copy, which dlccd compiles in) or dist/.
const dist = process.env.DLCC_DASHBOARD_DIST || join(root, 'dist');
const repo = resolve(root, '..', '..');
const SHOTS = process.env.DLCC_SHOTS || '/tmp/dlcc-dashboard-shots';
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const SAMPLE = process.env.DLCC_REPORT_SAMPLE || '/tmp/dash-sample/biped10-line/result.json';
const BROWSER_ARGS = [
  '--headless',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];

let passed = 0;
let failed = 0;
function check(ok, what, detail) {
  if (ok) {
    passed++;
    console.log(`ok   ${what}`);
  } else {
    failed++;
    console.log(`FAIL ${what}${detail !== undefined ? `: ${typeof detail === 'string' ? detail : JSON.stringify(detail)}` : ''}`);
  }
  return ok;
}

const cleanups = [];
async function cleanup() {
  while (cleanups.length) {
    try {
      await cleanups.pop()();
    } catch (e) {
      console.log(`cleanup: ${e.message}`);
    }
  }
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function waitFor(fn, what, ms = 20000) {
  const end = Date.now() + ms;
  let last;
  while (Date.now() < end) {
    try {
      const v = await fn();
      if (v) return v;
    } catch (e) {
      last = e;
    }
    await sleep(100);
  }
  throw new Error(`timed out waiting for ${what}${last ? ` (${last.message})` : ''}`);
}

// ---- the daemon

async function startDaemon(binary, config = null) {
  const dir = mkdtempSync(join(tmpdir(), 'dlcc-dash-test-'));
  cleanups.push(() => rmSync(dir, { recursive: true, force: true }));
  const portFile = join(dir, 'port');
  const extra = [];
  if (config) {
    writeFileSync(join(dir, 'dlccd.toml'), config);
    extra.push('--config', join(dir, 'dlccd.toml'));
  }
  const child = spawn(binary, [...extra, '--data-dir', join(dir, 'data'), '--listen', '127.0.0.1:0', '--port-file', portFile, '--workers', '2', '--log-file', join(dir, 'dlccd.log')], {
    stdio: ['ignore', 'inherit', 'inherit'],
  });
  let exited = null;
  child.on('exit', (code, sig) => {
    exited = { code, sig };
  });
  cleanups.push(async () => {
    if (exited) return;
    child.kill('SIGTERM');
    const t = Date.now();
    while (!exited && Date.now() - t < 10000) await sleep(50);
    if (!exited) child.kill('SIGKILL');
  });
  const port = await waitFor(() => {
    if (exited) throw new Error(`dlccd exited: ${JSON.stringify(exited)}`);
    return existsSync(portFile) && readFileSync(portFile, 'utf8').trim();
  }, 'the port file');
  const base = `http://127.0.0.1:${Number(port)}`;
  await waitFor(async () => (await fetch(`${base}/readyz`)).ok, 'readyz');
  return { base, dir, log: join(dir, 'dlccd.log') };
}

// ---- the page server: dlccd itself, or dist/dashboard.html with /v1 proxied to it

// dlccd compiles dist/dashboard.html in: when it serves exactly that file the test uses dlccd
// itself; when it serves another one (a binary built before dist/ last changed) the test says so
// and tests dist/dashboard.html through the proxy.
async function pageServer(daemon, { forceProxy = false } = {}) {
  const html = readFileSync(join(dist, 'dashboard.html'));
  let served = 'none';
  if (!process.env.DLCC_TEST_PROXY && !forceProxy) {
    const res = await fetch(`${daemon}/`);
    const type = res.headers.get('content-type') || '';
    const body = Buffer.from(await res.arrayBuffer());
    if (res.ok && type.startsWith('text/html')) {
      if (body.equals(html)) return { base: daemon, proxied: false, inSync: true };
      served = 'stale';
      console.log('NOTE dlccd serves a dashboard other than dist/dashboard.html (built before dist/ changed?): testing dist/ through the proxy');
    }
  }
  const target = new URL(daemon);
  const server = createServer((req, res) => {
    if (req.url === '/' || req.url === '/index.html') {
      res.writeHead(200, { 'Content-Type': 'text/html; charset=utf-8', 'Content-Length': html.length, 'Cache-Control': 'no-store' });
      res.end(req.method === 'HEAD' ? undefined : html);
      return;
    }
    if (!/^\/(v1\/|healthz|readyz|metrics)/.test(req.url)) {
      res.writeHead(404, { 'Content-Type': 'text/plain' });
      res.end('not found');
      return;
    }
    const up = httpRequest({ host: target.hostname, port: target.port, method: req.method, path: req.url, headers: { ...req.headers, host: target.host } }, (upRes) => {
      res.writeHead(upRes.statusCode, upRes.headers);
      upRes.pipe(res);
    });
    up.on('error', (e) => {
      if (!res.headersSent) res.writeHead(502, { 'Content-Type': 'text/plain' });
      res.end(String(e.message));
    });
    res.on('close', () => up.destroy());
    req.pipe(up);
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  cleanups.push(() => new Promise((r) => server.close(r)));
  // SSE connections stay open: end them when the test ends.
  cleanups.push(() => server.closeAllConnections?.());
  return { base: `http://127.0.0.1:${server.address().port}`, proxied: true, inSync: false, served };
}

// ---- the browser

async function browserContext(opts = {}) {
  const profile = mkdtempSync(join(tmpdir(), 'dlcc-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: BROWSER_ARGS,
    viewport: { width: 1360, height: 900 },
    deviceScaleFactor: 1,
    ...opts,
  });
  cleanups.push(async () => {
    await context.close();
    rmSync(profile, { recursive: true, force: true });
  });
  return context;
}

// Collects console errors and page errors; `allow(msg)` may excuse an expected one.
function watch(page, label) {
  const errors = [];
  const state = { allow: () => false };
  page.on('console', (msg) => {
    if (msg.type() !== 'error') return;
    const entry = { text: msg.text(), url: msg.location()?.url || '' };
    if (state.allow(entry)) return;
    errors.push(`${label}: console error: ${entry.text} (${entry.url})`);
  });
  page.on('pageerror', (e) => errors.push(`${label}: page error: ${e.message}`));
  return { errors, state };
}

// Per figure: whether it has a canvas and how many of its pixels are coloured (the series; axes,
// grid and text are grey).
function plotPixels(page, scope = 'body') {
  return page.evaluate((scope) => {
    return [...document.querySelector(scope).querySelectorAll('figure.plot')].map((f) => {
      const c = f.querySelector('canvas');
      if (!c) return { id: f.dataset.plot, canvas: false, colored: 0 };
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let colored = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i + 3] < 40) continue;
        if (Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 60) colored++;
      }
      return { id: f.dataset.plot, canvas: true, width: c.width, height: c.height, colored };
    });
  }, scope);
}

async function checkPlots(page, expected, label, scope = 'body') {
  let plots = [];
  try {
    await waitFor(async () => {
      plots = await plotPixels(page, scope);
      return expected.every((id) => plots.some((p) => p.id === id && p.colored > 150));
    }, `${label} plots to draw`, 15000);
  } catch {
    /* reported below */
  }
  for (const id of expected) {
    const p = plots.find((q) => q.id === id);
    check(!!p, `${label}: figure ${id} exists`);
    if (p) check(p.canvas && p.colored > 150 && p.width > 200 && p.height > 100, `${label}: figure ${id} has a drawn canvas`, p);
  }
  const extra = plots.filter((p) => !expected.includes(p.id));
  for (const p of extra) check(p.canvas && p.colored > 150, `${label}: extra figure ${p.id} is drawn`, p);
  return plots;
}

async function shot(page, name) {
  mkdirSync(SHOTS, { recursive: true });
  const path = join(SHOTS, name);
  await page.screenshot({ path, fullPage: true });
  console.log(`     screenshot ${path}`);
}

// ---- the steps

async function testDashboard(daemon, server) {
  const context = await browserContext();
  const page = await context.newPage();
  const { errors, state } = watch(page, 'dashboard');
  // Goes to a page and waits until the router has shown it (a hash change is handled later).
  const go = async (hash) => {
    await page.goto(`${server.base}/${hash}`);
    await page.waitForFunction((h) => document.body.dataset.route === h, hash);
  };

  // Jobs list (empty at first).
  await go('#/jobs');
  await page.waitForSelector('table.jobs');
  check((await page.textContent('main')).includes('No jobs yet'), 'jobs page lists no jobs at first');

  // The header links the API's description, which the daemon serves: the repository's own.
  const apiHref = await page.getAttribute('#nav a[href="/openapi.yaml"]', 'href');
  check(apiHref === '/openapi.yaml', 'the header links the OpenAPI document', apiHref);
  const openapi = await fetch(`${daemon}/openapi.yaml`);
  const openapiText = await openapi.text();
  check(openapi.status === 200 && openapiText === readFileSync(join(root, '..', '..', 'schemas', 'openapi.yaml'), 'utf8'),
    'GET /openapi.yaml serves schemas/openapi.yaml', openapi.status);

  // Submit the arm2-line example through the form.
  await go('#/submit');
  await page.waitForSelector('#example option[value="arm2-line"]', { state: 'attached' });
  await page.selectOption('#example', 'arm2-line');
  await page.waitForFunction(() => document.querySelector('#job-text').value.includes('arm2 line task'));
  await page.click('#submit');
  await page.waitForFunction(() => /^#\/jobs\/j[a-z0-9]+$/.test(location.hash), null, { timeout: 15000 });
  const jobId = (await page.evaluate(() => location.hash)).split('/')[2];
  check(/^j[a-z0-9]+$/.test(jobId), 'submitting the example goes to its job page', jobId);
  await page.waitForSelector('#job-status[data-status="succeeded"]', { timeout: 180000 });
  check(true, 'the job page shows succeeded');
  await page.waitForSelector('#result[data-ready="true"]', { timeout: 30000 });
  const expected = ['ee-path', 'dlcc-iterations', 'starts-agreement', 'joint-angles:0', 'joint-angles:1', 'joint-velocities:0', 'joint-velocities:1', 'jerk:0', 'jerk:1', 'torque:0', 'torque:1', 'euler-vs-refined'];
  await checkPlots(page, expected, 'job page', '#result');
  check(!(await page.$('figure.plot[data-plot="zmp"]')), 'job page: no ZMP figure for arm2 (no support)');
  const summaryRows = await page.$$eval('table.summary tr[data-row]', (rows) => rows.map((r) => [r.dataset.row, r.querySelector('td.num').textContent]));
  for (const key of ['dlcc_i', 'torque_only', 'dlcc_ii', 'refined', 'ipopt', 'agreement', 'headline']) {
    const row = summaryRows.find(([k]) => k === key);
    check(row && row[1] !== '—', `summary table has ${key}`, row);
  }
  // The answer on the user's path comes first; the refined optimum is verified (✓), the Euler
  // optimum, which misses its target on the continuous robot, is not (a warning, never a ✓).
  const summaryText = await page.textContent('section[data-section="summary"] .summary-text');
  check(/^On your path: \d+\.\d+ kg \(limited by .*\)\. On the best trajectory between the same end poses: \d+\.\d+ kg \(refined, verified in continuous time\), which leaves your path by up to \d+\.\d cm\.$/.test(summaryText), 'the summary states the path first, then the verified optimum and its distance from the path', summaryText);
  // Where the job's time went: every stage that ran, and the whole.
  const timings = await page.textContent('section[data-section="summary"] p.muted');
  check(/^Timings: given path [^,]+ s, starts [^,]+ s, verification [^,]+ s, refinement [^,]+ s, Ipopt cold [^,]+ s, Ipopt warm [^,]+ s, documents [^,]+ s \([^)]+ s in all\)\.$/.test(timings.replace(/\u2009/g, ' ')), 'the summary says where the time went, stage by stage', timings);
  const verdicts = await page.$$eval('section[data-section="verification"] .verif h3', (hs) => hs.map((x) => x.textContent));
  check(verdicts.length === 2 && verdicts[0].includes('⚠ not verified') && !verdicts[0].includes('✓') && verdicts[1].includes('✓ verified'), 'verification: the Euler optimum warns, the refined one is verified', verdicts);
  const explanation = await page.textContent('.certificate .explanation');
  check(/limited to .* kg/.test(explanation), 'the certificate explains what limits the payload', explanation);
  const starts = await page.$$('section[data-section="starts"] tbody tr');
  check(starts.length === 4, 'the starts table lists 4 starts', starts.length);
  // Fig. 5 holds every start (from optimal_history.csv) and the refinement.
  const legend = await page.$$eval('figure[data-plot="dlcc-iterations"] .u-legend .u-series', (s) => s.length);
  check(legend >= 6, 'Fig. 5 has a series per start plus the refinement', legend);
  const jerkLegend = await page.textContent('figure[data-plot="jerk:0"] .u-legend');
  check(jerkLegend.includes('+jerk_max') && jerkLegend.includes('−jerk_max'), 'the jerk figure has ±jerk_max', jerkLegend);
  // The certificate's time on the plots: arm2-line's DLCC I is limited by joint2's torque-speed
  // line at t = 0.482 s. Named in full on that joint's torque plot, a line on every time plot.
  const markers = await page.$$eval('#result figure.plot', (fs) => fs.map((f) => [f.dataset.plot, f.querySelector('.chart')?.dataset.markers || '']));
  const named = markers.filter(([, m]) => m.includes('DLCC I limited here'));
  check(named.length === 1 && named[0][0] === 'torque:1' && /torque_speed.*joint2.*0\.482/.test(named[0][1]), 'the limiting torque plot names the certificate at its time', named);
  const timePlots = markers.filter(([id]) => /^(joint-|jerk:|torque:|euler-vs-refined)/.test(id));
  check(timePlots.length === 9 && timePlots.every(([, m]) => /@0\.48/.test(m)), 'every time plot marks the certificate\'s time', timePlots);
  const markerPixels = await page.evaluate(() => {
    const c = document.querySelector('figure[data-plot="torque:1"] canvas');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 184) < 12 && Math.abs(d[i + 1] - 50) < 12 && Math.abs(d[i + 2] - 122) < 12) n++;
    return n;
  });
  check(markerPixels > 40, 'the certificate marker is drawn on the torque plot', markerPixels);
  // Idle legends do not start with "time (s): —"; hovering a plot shows the time there.
  const idleFirst = await page.$$eval('#result figure.plot', (fs) => fs.filter((f) => /^(joint-|jerk:|torque:)/.test(f.dataset.plot)).map((f) => f.querySelector('.u-legend .u-series')?.style.display));
  check(idleFirst.length === 8 && idleFirst.every((d) => d === 'none'), 'idle legends leave out the x entry', idleFirst);
  const over = await page.$('figure[data-plot="torque:1"] .u-over');
  await over.hover();
  const hovered = await page.$eval('figure[data-plot="torque:1"] .u-legend .u-series', (e) => [e.style.display, e.textContent]);
  check(hovered[0] === '' && /time \(s\)\s*\d/.test(hovered[1]), 'hovering a plot shows the time under the cursor in its legend', hovered);
  await page.mouse.move(0, 0);
  // Every download answers.
  const downloads = await page.$$eval('[data-section="downloads"] a[data-download]', (as) => as.map((a) => a.getAttribute('href')));
  check(downloads.length >= 6, 'downloads: archive, result.json, job.json and the CSVs', downloads);
  const statuses = await page.evaluate(async (urls) => Promise.all(urls.map(async (u) => (await fetch(u)).status)), downloads);
  check(statuses.every((s) => s === 200), 'every download link answers 200', statuses);
  await shot(page, '02-job.png');

  // An invalid job: the problem list names /task/duration_s and its line is marked.
  await go('#/submit');
  await page.waitForSelector('#example option[value="arm2-line"]', { state: 'attached' });
  await page.selectOption('#example', 'arm2-line');
  await page.waitForFunction(() => document.querySelector('#job-text').value.includes('arm2 line task'));
  const text = await page.inputValue('#job-text');
  const bad = text.replace(/"duration_s":\s*[0-9.]+/, '"duration_s": -1');
  check(bad !== text, 'the example has a duration to break');
  await page.fill('#job-text', bad);
  state.allow = (e) => /status of 400/.test(e.text) && /\/v1\/jobs(\?|$)/.test(e.url);
  await page.click('#submit');
  const li = await page.waitForSelector('#problems li[data-pointer="/task/duration_s"]', { timeout: 15000 });
  state.allow = () => false;
  const liText = await li.textContent();
  check(liText.includes('/task/duration_s') && /must be > 0/.test(liText), 'the problem list shows /task/duration_s with its message', liText);
  const expectLine = bad.split('\n').findIndex((l) => l.includes('"duration_s"')) + 1;
  check(Number(await li.getAttribute('data-line')) === expectLine, 'the problem points at the duration line', { line: await li.getAttribute('data-line'), expectLine });
  const marked = await page.$$eval('.editor .backdrop span.bad', (s) => s.map((x) => x.dataset.problemLine));
  check(marked.includes(String(expectLine)), 'the editor highlights the offending line', marked);
  check((await page.evaluate(() => location.hash)) === '#/submit', 'an invalid job stays on the submit page');
  await li.click();
  await shot(page, '03-submit-invalid.png');

  // A slow job: live progress per start from its event stream, then the cancel button.
  const slow = JSON.parse(await (await fetch(`${daemon}/v1/examples/biped10-line`)).text());
  slow.name = 'slow biped10 line (cancelled by the test)';
  slow.discretization = { set_points: 300 };
  const slowRes = await fetch(`${daemon}/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(slow) });
  const slowJob = await slowRes.json();
  check(slowRes.status === 201, 'the slow job is accepted', slowJob);
  await go(`#/jobs/${slowJob.id}`);
  await page.waitForFunction(() => document.querySelectorAll('[data-section="progress"] tbody tr').length >= 4, null, { timeout: 60000 });
  const liveRows = await page.$$eval('[data-section="progress"] tbody tr', (trs) => trs.map((t) => [...t.cells].map((c) => c.textContent.trim())));
  check(liveRows.length >= 4 && liveRows.every((r) => r.length === 8), 'live progress lists every start with iteration, DLCC and defect', liveRows);
  await checkPlots(page, ['live-iterations'], 'running job');
  await shot(page, '09-job-running.png');
  await page.click('#cancel');
  await page.waitForSelector('#job-status[data-status="cancelled"]', { timeout: 120000 });
  check((await page.textContent('main')).includes('Error: cancelled'), 'the cancelled job shows its error code');

  // A sweep of 2 jobs without the solver, submitted through the API.
  const template = JSON.parse(text);
  template.solver = { enabled: false };
  const sweepRes = await fetch(`${daemon}/v1/sweeps`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    // Two starts each (no cross-check or refinement, to stay quick), so rows have an agreement.
    body: JSON.stringify({ schema: 'dlcc.sweep/1', name: 'duration sweep', template: { ...template, solver: { starts: [{ type: 'given_path' }, { type: 'joint_line' }], ipopt_crosscheck: false }, refine: { enabled: false } }, parameters: [{ pointer: '/task/duration_s', values: [1.0, 1.5] }] }),
  });
  const sweep = await sweepRes.json();
  check(sweepRes.status === 201, 'the sweep is accepted', sweep);
  await go('#/sweeps');
  await page.waitForSelector(`tr[data-sweep="${sweep.id}"]`);
  check(true, 'the sweeps page lists the sweep');
  await go(`#/sweeps/${sweep.id}`);
  await page.waitForSelector('[data-section="sweep-summary"][data-ready="true"]', { timeout: 60000 });
  const rows = await page.$$eval('table.sweep-summary tbody tr', (trs) => trs.map((tr) => [...tr.querySelectorAll('td')].map((td) => td.textContent.trim())));
  check(rows.length === 2, 'the sweep summary has 2 rows', rows);
  check(rows.every((r) => r.includes('succeeded') && r.some((c) => /\d\s*kg$/.test(c))), 'each row succeeded with a DLCC', rows);
  check(rows[0]?.includes('1') && rows[1]?.includes('1.5'), 'the rows carry the swept durations', rows);
  // The whole table, agreement column included, fits the page: nothing is cut off.
  const fit = await page.$eval('[data-section="sweep-summary"] .table-wrap', (w) => {
    const cell = w.querySelector('td.agreement');
    return { scroll: w.scrollWidth, client: w.clientWidth, cellRight: cell.getBoundingClientRect().right, wrapRight: w.getBoundingClientRect().right, text: cell.textContent };
  });
  check(fit.scroll <= fit.client + 1 && fit.cellRight <= fit.wrapRight + 1 && fit.text.length > 10, 'the sweep summary fits, its agreement column in view', fit);
  const counts = await page.textContent('[data-count="succeeded"]');
  check(counts.includes('2'), 'the sweep counts 2 succeeded', counts);
  await checkPlots(page, ['sweep:/task/duration_s'], 'sweep page');
  const sweepLinks = await page.$$eval('a[data-download]', (as) => as.map((a) => a.getAttribute('href')));
  const sweepStatuses = await page.evaluate(async (urls) => Promise.all(urls.map(async (u) => (await fetch(u)).status)), sweepLinks);
  check(sweepLinks.length === 3 && sweepStatuses.every((s) => s === 200), 'sweep archive and summary downloads answer 200', { sweepLinks, sweepStatuses });
  await shot(page, '04-sweep.png');
  await go('#/sweeps');
  await page.waitForSelector(`tr[data-sweep="${sweep.id}"] .badge.st-succeeded`);
  await shot(page, '05-sweeps.png');

  // A schedule run twice by hand: its runs and trend.
  const schedRes = await fetch(`${daemon}/v1/schedules`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ schema: 'dlcc.schedule/1', name: 'nightly durations', cron: '0 3 * * *', time_zone: 'Europe/Berlin', sweep: { schema: 'dlcc.sweep/1', name: 'nightly', template, parameters: [{ pointer: '/task/duration_s', values: [1.0, 1.5] }] } }),
  });
  const sched = await schedRes.json();
  check(schedRes.status === 201, 'the schedule is accepted', sched);
  for (let i = 0; i < 2; i++) {
    const t = await fetch(`${daemon}/v1/schedules/${sched.id}/trigger`, { method: 'POST', });  // bodiless, as curl -X POST sends it
    await t.arrayBuffer();
    check(t.status === 201 || t.status === 200, `schedule trigger ${i + 1} answers`, t.status);
    await waitFor(async () => {
      const tr = await (await fetch(`${daemon}/v1/schedules/${sched.id}/trend`)).json();
      return tr.runs.length === i + 1 && tr.runs.every((r) => r.status === 'finished');
    }, 'the scheduled sweep to finish', 60000);
  }
  await go('#/schedules');
  await page.waitForSelector(`tr[data-schedule="${sched.id}"]`);
  const schedRow = await page.textContent(`tr[data-schedule="${sched.id}"]`);
  check(schedRow.includes('0 3 * * *') && schedRow.includes('Europe/Berlin'), 'the schedules page shows cron and zone', schedRow);
  await shot(page, '06-schedules.png');
  await go(`#/schedules/${sched.id}`);
  await page.waitForSelector('figure[data-plot="schedule-trend"]', { timeout: 20000 });
  await checkPlots(page, ['schedule-trend'], 'schedule page');
  const runRows = await page.$$('[data-section="runs"] tbody tr');
  check(runRows.length === 2, 'the schedule page lists its 2 runs', runRows.length);
  const runStatuses = await page.$$eval('[data-section="runs"] tbody tr span[data-status]', (s) => s.map((x) => x.dataset.status));
  check(runStatuses.length === 2 && runStatuses.every((x) => x === 'succeeded'), 'each run shows what became of its job: succeeded', runStatuses);
  await shot(page, '07-schedule.png');
  // Its jobs, told apart from jobs submitted by hand: "started by schedule", and a filter.
  await page.click('a[data-link="schedule-jobs"]');
  await page.waitForFunction((id) => location.hash === `#/jobs?schedule=${id}`, sched.id);
  await page.waitForSelector('table.jobs tbody tr[data-job] .started-by');
  const scheduled = await page.$$eval('table.jobs tbody tr[data-job]', (trs) => trs.map((t) => t.querySelector('.started-by')?.textContent || ''));
  check(scheduled.length === 4 && scheduled.every((t) => t.includes(sched.id)), 'the jobs a schedule started (2 runs x 2 jobs) say so, and only those are listed', scheduled);

  // The jobs list now: the submitted job with its headline DLCC; the status filter.
  await go('#/jobs');
  await page.waitForSelector(`tr[data-job="${jobId}"]`);
  const jobRowText = await page.textContent(`tr[data-job="${jobId}"]`);
  check(/succeeded/.test(jobRowText) && /\d\s*kg/.test(jobRowText), 'the jobs list shows the job with its headline DLCC', jobRowText);
  check(!(await page.$(`tr[data-job="${jobId}"] .started-by`)), 'a job submitted by hand says no schedule started it');
  await page.selectOption('#status-filter', 'succeeded');
  await page.waitForFunction(() => location.hash === '#/jobs?status=succeeded');
  await page.waitForSelector('table.jobs tbody tr[data-status]');
  const listed = await page.$$eval('table.jobs tbody tr[data-status]', (trs) => trs.map((t) => t.dataset.status));
  check(listed.length >= 7 && listed.every((s) => s === 'succeeded'), 'the status filter lists only succeeded jobs', listed);
  await page.selectOption('#status-filter', '');
  await page.waitForSelector(`tr[data-job="${jobId}"]`);
  await shot(page, '01-jobs.png');

  // Pages of 3 jobs: next_page_token forward and back.
  await go('#/jobs?limit=3');
  const pageIds = () => page.$$eval('table.jobs tbody tr[data-job]', (trs) => trs.map((t) => t.dataset.job));
  await page.waitForSelector('table.jobs tbody tr[data-job]');
  const first = await pageIds();
  check(first.length === 3, 'a page holds 3 jobs with limit=3', first);
  await page.click('[data-pager="older"]');
  await waitFor(async () => (await page.textContent('.pager')).includes('page 2'), 'page 2');
  await page.waitForFunction((ids) => [...document.querySelectorAll('table.jobs tbody tr[data-job]')].every((t) => !ids.includes(t.dataset.job)), first);
  const second = await pageIds();
  check(second.length === 3 && second.every((id) => !first.includes(id)), 'the older page shows the next 3 jobs', { first, second });
  await page.click('[data-pager="newer"]');
  await waitFor(async () => (await page.textContent('.pager')).includes('page 1'), 'page 1 again');
  await page.waitForFunction((ids) => [...document.querySelectorAll('table.jobs tbody tr[data-job]')].map((t) => t.dataset.job).join() === ids.join(), first);
  check(true, 'the newer button goes back to the first page');

  check(errors.length === 0, 'the dashboard logged no console or page error', errors);
  return { jobId };
}

// A biped10-line result: the sample when it exists, else one the daemon computes now.
async function reportSample(daemon) {
  if (existsSync(SAMPLE)) return { json: readFileSync(SAMPLE, 'utf8'), from: SAMPLE };
  const job = await (await fetch(`${daemon}/v1/examples/biped10-line`)).text();
  const res = await fetch(`${daemon}/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: job });
  const { id } = await res.json();
  await waitFor(async () => (await (await fetch(`${daemon}/v1/jobs/${id}`)).json()).status === 'succeeded', 'the biped10-line job', 180000);
  return { json: await (await fetch(`${daemon}/v1/jobs/${id}/result`)).text(), from: `job ${id}` };
}

// A support schedule (the split-stance example: the left foot until 0.2 s, then both): the ZMP
// figure's bounds move with the phases, each phase's start is marked, the caption names them.
async function testSupportPhases(daemon) {
  const job = await (await fetch(`${daemon}/v1/examples/biped10-line-split-stance`)).text();
  const res = await fetch(`${daemon}/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: job });
  const { id } = await res.json();
  await waitFor(async () => (await (await fetch(`${daemon}/v1/jobs/${id}`)).json()).status === 'succeeded', 'the split-stance job', 180000);
  const result = await (await fetch(`${daemon}/v1/jobs/${id}/result`)).text();
  const template = readFileSync(join(dist, 'report.html.in'), 'utf8');
  const dir = mkdtempSync(join(tmpdir(), 'dlcc-phases-'));
  cleanups.push(() => rmSync(dir, { recursive: true, force: true }));
  const file = join(dir, 'report.html');
  writeFileSync(file, template.replace(PLACEHOLDER, () => PLACEHOLDER.replace('@DLCC_DATA@', result.replace(/<\//g, '<\\/'))));
  const page = await openReport(file, ['zmp'], 'support phases report');
  const markers = await page.getAttribute('figure[data-plot="zmp"] .chart', 'data-markers');
  check(markers && markers.includes('left foot@0') && markers.includes('both feet@0.2'),
        'support phases: the ZMP figure marks each phase start', markers);
  const caption = await page.textContent('figure[data-plot="zmp"] figcaption');
  check(caption.includes('single support (left foot), then double support'), 'support phases: the ZMP caption names the phases', caption);
  const bounds = JSON.parse(result).given_path.series.zmp_upper_m;
  check(bounds[0] < 0.08 && bounds[bounds.length - 1] > 0.17, 'support phases: the upper bound moves from the left toe to the right toe', [bounds[0], bounds[bounds.length - 1]]);
}

// The envelope form of the report data: the job adds the jerk limit from its constraints, the
// history CSV every start's iterations. And the bare template says it has no data.
async function testReportEnvelope(daemon, jobId) {
  const template = readFileSync(join(dist, 'report.html.in'), 'utf8');
  const get = async (name) => (await fetch(`${daemon}/v1/jobs/${jobId}/files/${name}`)).text();
  const envelope = { id: jobId, result: JSON.parse(await get('result.json')), job: JSON.parse(await get('job.json')), optimal_history_csv: await get('optimal_history.csv') };
  const dir = mkdtempSync(join(tmpdir(), 'dlcc-envelope-'));
  cleanups.push(() => rmSync(dir, { recursive: true, force: true }));
  const file = join(dir, 'report.html');
  // Escaped as dlccd does it: every '<' as \u003c (so neither </script> nor <!-- can occur).
  envelope.result.job_name += ' <!--<script> </script>';
  const data = JSON.stringify(envelope).replace(/</g, '\\u003c');
  writeFileSync(file, template.replace('@DLCC_DATA@', () => data));
  const page = await openReport(file, ['ee-path', 'dlcc-iterations', 'jerk:0', 'jerk:1'], 'envelope report');
  check((await page.textContent('h1')).endsWith(' <!--<script> </script>'), 'envelope report: a name with <!--<script> survives \\u003c escaping');
  const series = await page.$$eval('figure[data-plot="dlcc-iterations"] .u-legend .u-series', (x) => x.length);
  check(series >= 6, 'envelope report: Fig. 5 has every start from the history CSV', series);
  const caption = await page.textContent('figure[data-plot="jerk:0"] figcaption');
  check(caption.includes('job’s constraints'), 'envelope report: the jerk limit comes from the job', caption);
  check((await page.textContent('main')).includes(`job ${jobId}`), 'envelope report: names the job id');

  const empty = join(dir, 'empty.html');
  writeFileSync(empty, template);
  const context = await browserContext({ offline: true });
  const p2 = await context.newPage();
  const { errors } = watch(p2, 'unfilled template');
  await p2.goto(pathToFileURL(empty).href);
  await p2.waitForSelector('section.error');
  check((await p2.textContent('main')).includes('No report data'), 'the unfilled template says it has no data');
  check(errors.length === 0, 'the unfilled template logs no error', errors);
}

async function testReport(daemon) {
  const template = readFileSync(join(dist, 'report.html.in'), 'utf8');
  check(template.split(PLACEHOLDER).length === 2, 'the report template holds the placeholder exactly once');
  const sample = await reportSample(daemon);
  console.log(`     report data from ${sample.from}`);
  // A job name that would end the <script> early unless `</` is escaped as the contract says.
  const doc = JSON.parse(sample.json);
  doc.job_name = `${doc.job_name} </script><!-- x`;
  const json = JSON.stringify(doc);
  const filled = template.replace(PLACEHOLDER, () => PLACEHOLDER.replace('@DLCC_DATA@', json.replace(/<\//g, '<\\/')));
  const dir = mkdtempSync(join(tmpdir(), 'dlcc-report-'));
  cleanups.push(() => rmSync(dir, { recursive: true, force: true }));
  const file = join(dir, 'report.html');
  writeFileSync(file, filled);

  const expected = ['ee-path', 'dlcc-iterations', 'starts-agreement', 'joint-angles:0', 'joint-angles:1', 'joint-velocities:0', 'joint-velocities:1', 'zmp', 'jerk:0', 'jerk:1', 'torque:0', 'torque:1', 'euler-vs-refined'];
  const page = await openReport(file, expected, 'report', '08-report.png');
  const title = await page.textContent('h1');
  check(title.includes('biped10 line task </script><!-- x'), 'the report is titled with the job name, </script> and all', title);
  const cert = await page.textContent('.certificate .explanation');
  check(cert.includes('zmp'), 'the report certificate names the ZMP bound', cert);
  const zmpLegend = await page.textContent('figure[data-plot="zmp"] .u-legend');
  check(zmpLegend.includes('lower bound') && zmpLegend.includes('upper bound'), 'the ZMP figure has its support bounds', zmpLegend);
}

// A daemon with authentication on: the page asks for a token; with it typed in, every call
// (lists, submission, the event stream, downloads) carries it.
const TOKEN = 'dashboard-test-token-0123456789abcdef';
async function testAuth(binary) {
  const daemon = await startDaemon(binary, `[[auth.tokens]]\nname = "tester"\ntoken = "${TOKEN}"\nrole = "submit"\n`);
  const server = await pageServer(daemon.base, { forceProxy: true });
  const caps = await fetch(`${daemon.base}/v1/capabilities`);
  await caps.arrayBuffer();
  check(caps.status === 401, 'the auth daemon wants a token', caps.status);
  const context = await browserContext();
  const page = await context.newPage();
  const { errors, state } = watch(page, 'auth');
  state.allow = (e) => /status of 401/.test(e.text) && /\/v1\/(jobs|capabilities)/.test(e.url);
  await page.goto(`${server.base}/#/jobs`);
  await page.waitForSelector('[data-error="401"]');
  check((await page.textContent('[data-error="401"]')).includes('Token'), 'without a token the page says to enter one');
  await page.fill('#token', TOKEN);
  await page.click('#token-form button');
  state.allow = () => false;
  await page.waitForSelector('table.jobs');
  check((await page.textContent('#token-state')) === 'token set', 'the token is kept');
  check((await page.evaluate(() => localStorage.getItem('dlcc.token'))) === TOKEN, 'the token is in localStorage');
  await page.goto(`${server.base}/#/submit`);
  await page.waitForSelector('#example option[value="arm2-line"]', { state: 'attached' });
  await page.selectOption('#example', 'arm2-line');
  await page.waitForFunction(() => document.querySelector('#job-text').value.includes('arm2 line task'));
  await page.click('#submit');
  await page.waitForSelector('#job-status[data-status="succeeded"]', { timeout: 180000 });
  await page.waitForSelector('#result[data-ready="true"]', { timeout: 30000 });
  await checkPlots(page, ['ee-path', 'dlcc-iterations', 'torque:0'], 'auth job page', '#result');
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('[data-download$="result.json"]')]);
  const saved = join(daemon.dir, 'downloaded-result.json');
  await dl.saveAs(saved);
  const doc = JSON.parse(readFileSync(saved, 'utf8'));
  check(doc.schema === 'dlcc.result/1', 'a download with the token saves the result', doc.schema);
  check(errors.length === 0, 'auth: no console or page error', errors);
}

// The members of a .tar.gz: {name: Buffer}.
function untar(gz) {
  const tar = gunzipSync(gz);
  const out = {};
  for (let off = 0; off + 512 <= tar.length; ) {
    const header = tar.subarray(off, off + 512);
    if (header.every((b) => b === 0)) break;
    const str = (a, b) => header.subarray(a, b).toString('utf8').replace(/\0.*$/s, '');
    const size = parseInt(str(124, 136).trim() || '0', 8);
    const prefix = str(345, 500);
    const name = (prefix ? `${prefix}/` : '') + str(0, 100);
    if (header[156] === 0 || header[156] === 48) out[name] = tar.subarray(off + 512, off + 512 + size);
    off += 512 + Math.ceil(size / 512) * 512;
  }
  return out;
}

// Renders an HTML report file offline (no network at all): every figure drawn, no error.
async function openReport(file, expected, label, shotName) {
  const context = await browserContext({ offline: true });
  const page = await context.newPage();
  const { errors } = watch(page, label);
  const requests = [];
  page.on('request', (r) => {
    if (!/^(file|blob|data):/.test(r.url())) requests.push(r.url());
  });
  await page.goto(pathToFileURL(file).href);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 20000 });
  await checkPlots(page, expected, label);
  check(requests.length === 0, `${label}: no network request`, requests);
  if (shotName) await shot(page, shotName);
  check(errors.length === 0, `${label}: no console or page error`, errors);
  return page;
}

// The report.html dlccd puts into a job's archive (once it does), opened offline.
async function testArchiveReport(daemon, server, jobId) {
  const res = await fetch(`${daemon}/v1/jobs/${jobId}/archive`);
  const members = untar(Buffer.from(await res.arrayBuffer()));
  const name = Object.keys(members).find((n) => n.endsWith('/report.html'));
  if (!server.inSync && !process.env.DLCC_CHECK_ARCHIVE_REPORT) {
    console.log(`NOTE archive report ${name ? 'present' : 'absent'}; not checked: dlccd was built from another dist/`);
    return;
  }
  if (!check(!!name, 'the job archive holds report.html', Object.keys(members))) return;
  const dir = mkdtempSync(join(tmpdir(), 'dlcc-archive-'));
  cleanups.push(() => rmSync(dir, { recursive: true, force: true }));
  const file = join(dir, 'report.html');
  writeFileSync(file, members[name]);
  check(!members[name].toString('utf8').includes('@DLCC_DATA@'), 'the archive report has its data filled in');
  const expected = ['ee-path', 'dlcc-iterations', 'starts-agreement', 'joint-angles:0', 'joint-angles:1', 'jerk:0', 'torque:0', 'euler-vs-refined'];
  await openReport(file, expected, 'archive report', '10-archive-report.png');
}

// A job whose optimum breaks its jerk limit on the continuous robot (tests/jobs/README.md): no ✓
// anywhere on its page or in its offline report, a warning at each verification, the summary
// names the failing constraint and the headline is the given path's DLCC I, labelled so.
async function testUnverified(daemon, server) {
  const text = readFileSync(join(repo, 'tests', 'jobs', 'arm3-jerk80-unverified.json'), 'utf8');
  const res = await fetch(`${daemon}/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: text });
  const job = await res.json();
  if (!check(res.status === 201, 'the unverified job is accepted', job)) return;
  const context = await browserContext();
  const page = await context.newPage();
  const { errors } = watch(page, 'unverified job');
  await page.goto(`${server.base}/#/jobs/${job.id}`);
  await page.waitForSelector('#job-status[data-status="succeeded"]', { timeout: 180000 });
  await page.waitForSelector('#result[data-ready="true"]', { timeout: 30000 });
  const noTick = async (where) => {
    const body = await page.innerText('body');  // what is shown, not the page's script
    check(!body.includes('✓ verified') && !body.includes('verification ok'), `${where}: no ✓ verified anywhere`, body.match(/.{0,60}✓ verified.{0,60}/)?.[0]);
    const verdicts = await page.$$eval('section[data-section="verification"] .verif h3', (hs) => hs.map((x) => x.textContent));
    check(verdicts.length === 2 && verdicts.every((v) => v.includes('⚠ not verified')), `${where}: both verifications warn`, verdicts);
    const summary = await page.textContent('section[data-section="summary"] .summary-text');
    check(/^On your path: .* NOT verified: jerk .* exceeds its limit by .* The headline is therefore given path/.test(summary), `${where}: the summary names the failing jerk limit and labels the headline`, summary);
    const headline = await page.textContent('table.summary tr[data-row="headline"]');
    check(headline.includes('given path'), `${where}: the headline row says it is the given path's`, headline);
  };
  await noTick('job page');
  await shot(page, '11-job-unverified.png');
  check(errors.length === 0, 'unverified job page: no console or page error', errors);
  await context.close();
  // The offline report of the same job, from its archive.
  if (!server.inSync && !process.env.DLCC_CHECK_ARCHIVE_REPORT) return;
  const archive = await fetch(`${daemon}/v1/jobs/${job.id}/archive`);
  const members = untar(Buffer.from(await archive.arrayBuffer()));
  const name = Object.keys(members).find((n) => n.endsWith('/report.html'));
  if (!check(!!name, 'the unverified job archive holds report.html', Object.keys(members))) return;
  const dir = mkdtempSync(join(tmpdir(), 'dlcc-unverified-'));
  cleanups.push(() => rmSync(dir, { recursive: true, force: true }));
  writeFileSync(join(dir, 'report.html'), members[name]);
  const report = await openReport(join(dir, 'report.html'), ['ee-path', 'jerk:0'], 'unverified report', '12-report-unverified.png');
  const body = await report.innerText('body');
  check(!body.includes('✓ verified') && body.includes('⚠ not verified'), 'unverified report: a warning, no ✓ verified', body.match(/.{0,60}verified.{0,60}/)?.[0]);
}

// The time axis's tick labels: the 24-hour clock, as the tables show times (not "9:58pm").
async function testClockTicks() {
  const { clockTicks } = await import('../src/plots.js');
  const at = (h, m, s = 0) => new Date(2026, 11, 24, h, m, s).getTime() / 1000;
  const hours = clockTicks(null, [at(21, 58), at(22, 58), at(23, 58)], 0, 50, 3600);
  check(JSON.stringify(hours) === JSON.stringify(['21:58\n2026-12-24', '22:58', '23:58']), 'time ticks: hours on the 24-hour clock, the date under the first', hours);
  const seconds = clockTicks(null, [at(21, 58, 0), at(21, 58, 30)], 0, 50, 30);
  check(JSON.stringify(seconds) === JSON.stringify(['21:58:00\n2026-12-24', '21:58:30']), 'time ticks: seconds when they are seconds apart', seconds);
  const days = clockTicks(null, [at(0, 0), at(24, 0)], 0, 50, 86400);
  check(JSON.stringify(days) === JSON.stringify(['2026-12-24', '2026-12-25']), 'time ticks: dates when days apart', days);
}

async function main() {
  const binary = process.argv[2];
  if (!binary || !existsSync(binary)) {
    console.error('usage: node test/dashboard.test.mjs PATH_TO_DLCCD');
    process.exit(2);
  }
  if (!existsSync(CHROMIUM)) {
    console.error(`no Chromium at ${CHROMIUM} (apt-get install chromium, or set CHROMIUM)`);
    process.exit(2);
  }
  // dist/ must be what build.mjs makes of src/ now.
  const built = build();
  for (const [name, text] of Object.entries(built)) {
    const path = join(dist, name);
    check(existsSync(path) && readFileSync(path, 'utf8') === text, `${path} is up to date (node build.mjs)`);
  }
  await testClockTicks();
  const daemon = await startDaemon(resolve(binary));
  const server = await pageServer(daemon.base);
  const how = !server.proxied ? 'served by dlccd' : server.served === 'stale' ? 'test proxy: dlccd serves an older build' : process.env.DLCC_TEST_PROXY ? 'test proxy (DLCC_TEST_PROXY)' : 'test proxy: dlccd does not serve / yet';
  console.log(`dlccd at ${daemon.base}; dashboard at ${server.base} (${how})`);
  const { jobId } = await testDashboard(daemon.base, server);
  await testArchiveReport(daemon.base, server, jobId);
  await testReport(daemon.base);
  await testReportEnvelope(daemon.base, jobId);
  await testSupportPhases(daemon.base);
  await testUnverified(daemon.base, server);
  await testAuth(resolve(binary));
}

try {
  await main();
} catch (e) {
  check(false, 'the test ran to the end', e.stack || e.message);
} finally {
  await cleanup();
  console.log(`${passed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}
