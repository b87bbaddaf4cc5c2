// Renders one result document (schemas/result.schema.json): the certificate, the summary table,
// the starts and every figure. Used by the dashboard's job page and by the offline report.

import { h, num, kg, percent, duration, withUnit, facts, table, col, extent, isNumber } from './util.js';
import { figure, lineChart, xyChart, barChart, integerSplits, padRange, PALETTE, GREY, MARKER } from './plots.js';

// One colour per source, the same in every figure.
export const SOURCE = {
  given: { color: '#1f6fd1', label: 'given path' },
  optimal: { color: '#d1342f', label: 'optimal (Euler)' },
  refined: { color: '#2b9a3e', label: 'refined (continuous)' },
  bound: { color: GREY, label: 'bound' },
  certificate: { color: MARKER, label: 'when DLCC I is limited (the certificate)' },
};

const yes = (ok) => (ok === true ? h('span.ok', '✓ ok') : ok === false ? h('span.bad', '✗ violated') : '—');
// A continuous-time verification's verdict: a ✓ only when it is verified (every constraint and
// the end state within the tolerance), a warning otherwise.
const verdict = (v) => (v?.verified === true ? h('span.ok', '✓ verified') : v ? h('span.bad', '⚠ not verified') : '—');

function where(w) {
  if (!w) return '—';
  if (w.description) return w.description;
  const parts = [w.constraint, w.joint ? `joint ${w.joint}` : null, w.side ? `${w.side} side` : null, isNumber(w.time_s) ? `t = ${withUnit(w.time_s, 's')}` : null];
  return parts.filter(Boolean).join(', ');
}

// The given path's certificate: what limits the payload, where and when.
export function certificate(result) {
  const g = result.given_path || {};
  const lb = g.limited_by || {};
  const checks = g.checks || {};
  const sc = g.static_capacity || {};
  const byc = g.dlcc_by_constraint_kg || {};
  return h(
    'section.card.certificate',
    { dataset: { section: 'certificate' } },
    h('h2', 'Certificate — given path (DLCC I)'),
    h('p.explanation', g.explanation || '—'),
    facts([
      ['DLCC on the given path', h('strong', kg(g.dlcc_kg))],
      ['Status', g.status || '—'],
      ['Limited by', lb.constraint ? h('span', h('code', lb.constraint), lb.joint ? [' at joint ', h('code', lb.joint)] : null) : '—'],
      ['Side', lb.side || '—'],
      ['At time', withUnit(lb.time_s, 's')],
      ['Bound from torque–speed alone', kg(byc.torque_speed ?? g.torque_only_dlcc_kg)],
      'zmp' in byc ? ['Bound from ZMP alone', kg(byc.zmp)] : null,
      ['Static capacity (start / end)', `${kg(sc.start_kg)} / ${kg(sc.end_kg)}`],
      ['Joint limits', h('span', yes(checks.joint_limits?.ok), ' · worst margin ', withUnit(checks.joint_limits?.worst_margin_rad, 'rad'))],
      ['Jerk limit', h('span', yes(checks.jerk?.ok), ' · worst margin ', withUnit(checks.jerk?.worst_margin_rad_s3, 'rad/s³'))],
      ['Samples', isNumber(g.samples) ? String(g.samples) : '—'],
    ]),
  );
}

function relDiff(v) {
  return isNumber(v) ? num(v, 3) : '—';
}

// The headline numbers: DLCC I, torque-only, DLCC II, refined, Ipopt, agreement.
export function summaryTable(result) {
  const s = result.summary || {};
  const g = result.given_path || {};
  const o = result.optimal;
  const r = result.refined;
  const ip = result.crosscheck?.ipopt;
  const rows = [];
  const row = (key, label, value, detail, cls) =>
    rows.push(h('tr', { dataset: { row: key }, class: cls }, h('th', { scope: 'row' }, label), h('td.num', value), h('td', detail || '')));
  row('dlcc_i', 'DLCC I — given path', kg(s.dlcc_given_path_kg ?? g.dlcc_kg), g.limited_by ? `limited by ${where(g.limited_by)}` : '');
  row('torque_only', 'Torque-only DLCC — given path', kg(g.torque_only_dlcc_kg), 'torque–speed constraint alone');
  if (o) {
    row('dlcc_ii', 'DLCC II — optimal trajectory (Euler)', kg(o.dlcc_kg), [o.status, o.best_start ? `best start ${o.best_start}` : null, isNumber(o.iterations) ? `${o.iterations} LPs` : null, isNumber(o.set_points) ? `${o.set_points} intervals` : null].filter(Boolean).join(' · '));
    if (isNumber(s.gain_percent)) row('gain', 'Gain of DLCC II over DLCC I', percent(s.gain_percent), '100 (II − I) / I');
  }
  if (r) row('refined', 'Refined DLCC II — continuous model', kg(r.dlcc_kg), h('span', [r.status, isNumber(r.iterations) ? `${r.iterations} LPs` : null].filter(Boolean).join(' · '), r.verification ? [' · ', verdict(r.verification)] : null, r.verification && !r.verification.verified && r.verification.failures?.length ? ` — ${r.verification.failures[0].description}` : null));
  if (isNumber(s.max_path_deviation_m)) row('deviation', 'Largest distance of the optimum from your path', withUnit(100 * s.max_path_deviation_m, 'cm'), 'tool position of the optimal trajectory shown above against the given path');
  if (ip) {
    row('ipopt', 'Ipopt cross-check (warm start)', kg(ip.dlcc_kg), `${ip.status}${ip.converged ? '' : ' (not converged)'} · relative difference ${relDiff(ip.relative_difference)} · ${ip.iterations} iterations`);
    if (ip.cold) row('ipopt_cold', 'Ipopt cross-check (cold start)', kg(ip.cold.dlcc_kg), `${ip.cold.status}${ip.cold.converged ? '' : ' (not converged)'} · relative difference ${relDiff(ip.cold.relative_difference)} · ${ip.cold.iterations} iterations`);
  }
  if (o?.agreement || s.agreement) row('agreement', 'Agreement of the starts', o?.agreement ? `${o.agreement.agreeing} of ${o.agreement.total}` : '—', s.agreement || o?.agreement?.verdict);
  row('headline', 'Headline DLCC', h('strong', kg(s.headline_dlcc_kg)), s.headline || '', 'headline');
  return h(
    'section.card',
    { dataset: { section: 'summary' } },
    h('h2', 'Summary'),
    s.text ? h('p.summary-text', s.text) : null,
    h('table.grid.summary', h('thead', h('tr', h('th', 'Quantity'), h('th.num', 'Value'), h('th', 'Details'))), h('tbody', rows)),
    result.timings ? h('p.muted', timingsText(result.timings)) : null,
  );
}

// Where the job's time went, stage by stage (the result's `timings`; stages that ran only).
export function timingsText(t) {
  const stages = [
    ['given_path_s', 'given path'], ['starts_s', 'starts'], ['verification_s', 'verification'],
    ['refinement_s', 'refinement'], ['crosscheck_cold_s', 'Ipopt cold'], ['crosscheck_warm_s', 'Ipopt warm'],
    ['mesh_study_s', 'mesh study'], ['documents_s', 'documents'],
  ];
  const parts = stages.filter(([key]) => isNumber(t[key]) && t[key] > 0).map(([key, label]) => `${label} ${duration(t[key])}`);
  const total = isNumber(t.total_s) ? ` (${duration(t.total_s)} in all)` : '';
  return `Timings: ${parts.join(', ')}${total}.`;
}

export function startsTable(result) {
  const o = result.optimal;
  if (!o?.starts?.length) return null;
  const agrees = o.agreement?.agrees || [];
  const rows = o.starts.map((s, i) =>
    h(
      'tr',
      { class: s.label === o.best_start ? 'best' : null },
      h('td', h('code', s.label)),
      h('td', s.type || '—'),
      h('td', s.status || '—'),
      h('td', s.stopped_by || '—'),
      h('td.num', kg(s.dlcc_kg)),
      h('td.num', isNumber(s.iterations) ? String(s.iterations) : '—'),
      h('td.num', duration(s.time_s)),
      h('td.num', num(s.defect, 3)),
      h('td', agrees[i] === true ? h('span.ok', 'agrees') : agrees[i] === false ? h('span.bad', 'differs') : '—'),
    ),
  );
  return h(
    'section.card',
    { dataset: { section: 'starts' } },
    h('h2', 'Starts of the optimal-trajectory study'),
    o.agreement?.verdict ? h('p', o.agreement.verdict) : null,
    table(['Start', 'Type', 'Status', 'Stopped by', { label: 'DLCC', class: 'num' }, { label: 'LPs', class: 'num' }, { label: 'Time', class: 'num' }, { label: 'Defect', class: 'num', title: 'final scaled infeasibility' }, 'Agreement'], rows),
    o.explanation ? h('p.muted', o.explanation) : null,
  );
}

export function verificationCard(result) {
  const items = [];
  const add = (name, v) => {
    if (!v) return;
    items.push(h('div.verif', h('h3', name, ' ', verdict(v)), h('p', v.message || ''), facts([
      ['Largest violation', `${num(v.max_violation, 4)} at ${where(v.where)}`],
      v.failures?.length ? ['Failing', h('ul', v.failures.map((f) => h('li', f.description)))] : null,
      ['End-state error', num(v.final_state_error, 3)],
      ['Integrator', v.integrator ? `${v.integrator.steps} steps, ${duration(v.integrator.time_s)}` : '—'],
    ])));
  };
  add('Optimal trajectory (Euler) integrated in continuous time', result.optimal?.verification);
  add('Refined trajectory integrated in continuous time', result.refined?.verification);
  if (!items.length) return null;
  return h('section.card', { dataset: { section: 'verification' } }, h('h2', 'Verification'), items);
}

// ---- figures

const jointName = (result, j) => result.robot?.active_joints?.[j] ?? `joint ${j + 1}`;
const dofOf = (result) => result.robot?.dof ?? result.given_path?.series?.q_rad?.[0]?.length ?? 0;

// Interval quantities are held over [t_j, t_j+1): repeat the last value at the end node so the
// step reaches the end.
function heldOver(traj, values) {
  if (!traj || !values?.length) return { x: [], y: [] };
  const x = (traj.interval_t_s || traj.t_s.slice(0, values.length)).slice();
  const y = values.slice();
  const end = traj.t_s?.[traj.t_s.length - 1];
  if (isNumber(end) && x.length && end > x[x.length - 1]) {
    x.push(end);
    y.push(y[y.length - 1]);
  }
  return { x, y };
}

// Jerks of a trajectory: each interval's mean jerk at its midpoint (qddd_t_s; older results: the
// finite differences of the node speeds at the middle node t_j+1).
function jerkTimes(traj) {
  if (traj.qddd_t_s) return traj.qddd_t_s;  // each interval's mean jerk, at its midpoint
  return traj.qddd_rad_s3.map((_, j) => traj.t_s[j + 1]);
}

// The jerk limit per joint: from the job's constraints when known, else derived from the given
// path's check (worst margin + largest |jerk|: exact for one limit for every joint).
export function jerkLimits(result, job) {
  const dof = dofOf(result);
  const c = job?.constraints?.jerk_max_rad_s3;
  if (isNumber(c)) return { values: new Array(dof).fill(c), source: 'job' };
  if (Array.isArray(c)) return { values: c, source: 'job' };
  if (job && job.constraints && c == null) return null;
  const margin = result.given_path?.checks?.jerk?.worst_margin_rad_s3;
  const jerk = result.given_path?.series?.qddd_rad_s3;
  if (!isNumber(margin) || !jerk?.length) return null;
  const e = extent(jerk);
  const peak = Math.max(Math.abs(e[0]), Math.abs(e[1]));
  return { values: new Array(dof).fill(margin + peak), source: 'derived' };
}

// Iterations of each start: from optimal_history.csv rows when given, else the starts' own
// history, else the best start's.
export function iterationHistories(result, historyRows) {
  const o = result.optimal;
  const out = [];
  if (historyRows?.length) {
    const by = new Map();
    for (const r of historyRows) {
      if (!by.has(r.start)) by.set(r.start, []);
      by.get(r.start).push({ iteration: Number(r.iteration), dlcc_kg: r.dlcc_kg === '' ? null : Number(r.dlcc_kg) });
    }
    for (const [label, hist] of by) out.push({ label, history: hist });
  } else if (o?.starts?.some((s) => Array.isArray(s.history))) {
    for (const s of o.starts) if (Array.isArray(s.history)) out.push({ label: s.label, history: s.history });
  } else if (o?.history?.length) {
    out.push({ label: o.best_start || 'best start', history: o.history });
  }
  return out;
}

export function renderFigures(result, ctx = {}) {
  const g = result.given_path || {};
  const gs = g.series || {};
  const o = result.optimal;
  const ot = o?.trajectory;
  const rt = result.refined?.trajectory;
  const dof = dofOf(result);
  const groups = [];
  const pending = [];
  // The certificate's time (what limits the payload on the given path, and when) is marked on
  // every time plot, and named in full on the plot of the limiting quantity.
  const lb = g.limited_by || {};
  const limitJoint = lb.joint != null ? [...Array(dof).keys()].find((j) => jointName(result, j) === lb.joint) : undefined;
  const limitPlot = { torque_speed: 'torque', zmp: 'zmp', jerk: 'jerk', joint_limits: 'joint-angles' }[lb.constraint];
  const markersFor = (id, j) => {
    if (!isNumber(lb.time_s)) return [];
    const main = id === limitPlot && (j === undefined || limitJoint === undefined || j === limitJoint);
    return [{ x: lb.time_s, label: main ? `DLCC I limited here: ${where(lb)}` : `DLCC I limit, t = ${num(lb.time_s, 3)} s` }];
  };
  // Charts are made once their boxes are in the document (uPlot needs their width).
  const plot = (list, id, title, caption, make) => {
    const { fig, box } = figure(id, title, caption);
    list.push(fig);
    pending.push(() => make(box));
  };

  // Fig. 4: end-effector path.
  const pathFigs = [];
  if (gs.ee_m?.length) {
    const n = gs.ee_m[0].length;
    const names = n === 2 ? ['x', 'z'] : ['x', 'y', 'z'];
    const spread = names.map((_, i) => {
      const e = extent(col(gs.ee_m, i), ot ? col(ot.ee_m, i) : null);
      return e ? e[1] - e[0] : 0;
    });
    const axes = names.map((_, i) => i).sort((a, b) => spread[b] - spread[a]).slice(0, 2).sort((a, b) => a - b);
    const [a, b] = axes;
    plot(pathFigs, 'ee-path', 'End-effector path (Fig. 4)', `Tool point in the ${names[a]}–${names[b]} plane, equal scales; markers are the optimal trajectory's nodes.`, (box) => {
      const series = [{ label: SOURCE.given.label, x: col(gs.ee_m, a), y: col(gs.ee_m, b), color: SOURCE.given.color, width: 2 }];
      if (ot?.ee_m) series.push({ label: SOURCE.optimal.label, x: col(ot.ee_m, a), y: col(ot.ee_m, b), color: SOURCE.optimal.color, width: 2, marker: 3 });
      if (rt?.ee_m) series.push({ label: SOURCE.refined.label, x: col(rt.ee_m, a), y: col(rt.ee_m, b), color: SOURCE.refined.color, width: 2, dash: [7, 5] });
      return xyChart(box, series, { xLabel: `${names[a]} (m)`, yLabel: `${names[b]} (m)` });
    });
  }
  groups.push({ title: null, figs: pathFigs, wide: true });

  // Fig. 5 and the starts' agreement.
  const ilpFigs = [];
  const hists = iterationHistories(result, ctx.historyRows);
  if (hists.length || result.refined?.history?.length) {
    plot(ilpFigs, 'dlcc-iterations', 'DLCC per ILP iteration (Fig. 5)', hists.length > 1 || !o?.starts?.length || ctx.historyRows ? 'Payload of each LP solve, every start; the refinement on the continuous model dashed.' : `Payload of each LP solve of the best start, ${o.best_start} (result.json keeps only its history; optimal_history.csv has every start’s); the refinement on the continuous model dashed.`, (box) => {
      const series = hists.map((s, i) => ({
        label: s.label,
        x: s.history.map((it) => it.iteration),
        y: s.history.map((it) => it.dlcc_kg),
        color: PALETTE[i % PALETTE.length],
        width: 1.8,
        points: true,
      }));
      const rh = result.refined?.history;
      if (rh?.length) series.push({ label: 'refined (continuous)', x: rh.map((it) => it.iteration), y: rh.map((it) => it.dlcc_kg), color: '#39404d', dash: [6, 4], width: 1.8, points: true });
      return lineChart(box, series, { xLabel: 'LP iteration', yLabel: 'payload (kg)', xSplits: integerSplits });
    });
  }
  if (o?.starts?.length) {
    plot(ilpFigs, 'starts-agreement', 'Agreement of the starts', o.agreement?.verdict || 'DLCC II reached from each start.', (box) => {
      const agrees = o.agreement?.agrees || [];
      const cats = o.starts.map((s) => s.label);
      const bars = [
        { label: 'agrees with the best', values: o.starts.map((s, i) => (agrees[i] !== false ? s.dlcc_kg : null)), color: '#2b9a3e' },
        { label: 'differs', values: o.starts.map((s, i) => (agrees[i] === false ? s.dlcc_kg : null)), color: '#d1342f' },
      ];
      const lines = isNumber(g.dlcc_kg) ? [{ label: 'DLCC I (given path)', value: g.dlcc_kg, color: SOURCE.given.color }] : [];
      return barChart(box, cats.map(shortLabel), bars.filter((b) => b.values.some((v) => v != null)), { xLabel: 'start', yLabel: 'DLCC II (kg)', lines, height: 280, xAxisSize: 64 });
    });
  }
  groups.push({ title: null, figs: ilpFigs });

  const perJoint = (id, title, caption, make) => {
    const figs = [];
    for (let j = 0; j < dof; j++) plot(figs, `${id}:${j}`, `${title} — ${jointName(result, j)}`, caption, (box) => make(box, j));
    return figs;
  };

  const threeWay = (id, key, unit, yLabel) => (box, j) => {
    const series = [{ label: SOURCE.given.label, x: gs.t_s, y: col(gs[key], j), color: SOURCE.given.color, width: 2 }];
    if (ot?.[key]) series.push({ label: SOURCE.optimal.label, x: ot.t_s, y: col(ot[key], j), color: SOURCE.optimal.color, width: 1.8, points: true });
    if (rt?.[key]) series.push({ label: SOURCE.refined.label, x: rt.t_s, y: col(rt[key], j), color: SOURCE.refined.color, width: 1.8, dash: [7, 5] });
    return lineChart(box, series, { xLabel: 'time (s)', yLabel: `${yLabel} (${unit})`, markers: markersFor(id, j) });
  };

  // Figs. 7 and 8.
  if (gs.q_rad) groups.push({ title: 'Joint angles (Fig. 7)', figs: perJoint('joint-angles', 'Joint angle', null, threeWay('joint-angles', 'q_rad', 'rad', 'q')) });
  if (gs.qd_rad_s) groups.push({ title: 'Joint velocities (Fig. 8)', figs: perJoint('joint-velocities', 'Joint velocity', null, threeWay('joint-velocities', 'qd_rad_s', 'rad/s', 'q̇')) });

  // Fig. 9: ZMP with its support bounds; with a support schedule (robot.support_phases) the
  // bounds move with the phases, whose starts are marked along the time axis.
  if (gs.zmp_x_m?.length) {
    const figs = [];
    const phases = Array.isArray(result.robot?.support_phases) ? result.robot.support_phases : [];
    const stanceText = (p) => (p.stance === 'double' ? 'double support' : `single support (${p.stance} foot)`);
    const stanceShort = (p) => (p.stance === 'double' ? 'both feet' : `${p.stance} foot`);
    const phaseMarkers = phases.map((p, k) => ({ x: k === 0 ? 0 : phases[k - 1].until_s, label: stanceShort(p) }));
    const caption = phases.length
      ? `ZMP x coordinate with the support bounds of each phase (${phases.map(stanceText).join(', then ')}; in double support from the rear heel to the front toe); each phase's start is marked with the feet that stand.`
      : 'ZMP x coordinate with the support bounds (ankle − heel, ankle + toe).';
    plot(figs, 'zmp', 'Zero-moment point (Fig. 9)', caption, (box) => {
      const series = [
        { label: SOURCE.given.label, x: gs.t_s, y: gs.zmp_x_m, color: SOURCE.given.color, width: 2 },
      ];
      if (ot?.zmp_x_m) series.push({ label: SOURCE.optimal.label, ...heldOver(ot, ot.zmp_x_m), color: SOURCE.optimal.color, width: 1.8, stepped: true });
      if (rt?.zmp_x_m) series.push({ label: SOURCE.refined.label, ...heldOver(rt, rt.zmp_x_m), color: SOURCE.refined.color, width: 1.8, stepped: true, dash: [7, 5] });
      if (gs.zmp_lower_m) series.push({ label: 'lower bound', x: gs.t_s, y: gs.zmp_lower_m, color: GREY, dash: [4, 4], width: 1.5 });
      if (gs.zmp_upper_m) series.push({ label: 'upper bound', x: gs.t_s, y: gs.zmp_upper_m, color: GREY, dash: [10, 4], width: 1.5 });
      return lineChart(box, series, { xLabel: 'time (s)', yLabel: 'ZMP x (m)', yRange: padRange, markers: [...markersFor('zmp'), ...phaseMarkers] });
    });
    groups.push({ title: null, figs });
  }

  // Fig. 10: jerk with its bounds.
  if (gs.qddd_rad_s3) {
    const limits = jerkLimits(result, ctx.job);
    const caption = limits ? (limits.source === 'job' ? '±jerk_max from the job’s constraints.jerk_max_rad_s3.' : '±jerk limit derived from the given path’s jerk check (worst margin + largest |jerk|).') : 'The job sets no jerk limit.';
    groups.push({
      title: 'Joint jerks (Fig. 10)',
      figs: perJoint('jerk', 'Joint jerk', caption, (box, j) => {
        const series = [{ label: SOURCE.given.label, x: gs.t_s, y: col(gs.qddd_rad_s3, j), color: SOURCE.given.color, width: 2 }];
        if (ot?.qddd_rad_s3) series.push({ label: SOURCE.optimal.label, x: jerkTimes(ot), y: col(ot.qddd_rad_s3, j), color: SOURCE.optimal.color, width: 1.8, points: true });
        if (rt?.qddd_rad_s3) series.push({ label: SOURCE.refined.label, x: jerkTimes(rt), y: col(rt.qddd_rad_s3, j), color: SOURCE.refined.color, width: 1.8, dash: [7, 5] });
        const lim = limits?.values?.[j];
        if (isNumber(lim)) {
          const t = [gs.t_s[0], gs.t_s[gs.t_s.length - 1]];
          series.push({ label: '+jerk_max', x: t, y: [lim, lim], color: GREY, dash: [10, 4], width: 1.5 });
          series.push({ label: '−jerk_max', x: t, y: [-lim, -lim], color: GREY, dash: [4, 4], width: 1.5 });
        }
        return lineChart(box, series, { xLabel: 'time (s)', yLabel: 'jerk (rad/s³)', yRange: padRange, markers: markersFor('jerk', j) });
      }),
    });
  }

  // Fig. 11: torques with their speed-dependent bounds.
  if (gs.tau_Nm) {
    groups.push({
      title: 'Joint torques (Fig. 11)',
      figs: perJoint('torque', 'Joint torque', 'Torque with the speed-dependent motor bounds (grey: given path, dotted: optimal trajectory).', (box, j) => {
        const series = [{ label: SOURCE.given.label, x: gs.t_s, y: col(gs.tau_Nm, j), color: SOURCE.given.color, width: 2 }];
        if (ot?.tau_Nm) series.push({ label: SOURCE.optimal.label, ...heldOver(ot, col(ot.tau_Nm, j)), color: SOURCE.optimal.color, width: 1.8, stepped: true });
        if (rt?.tau_Nm) series.push({ label: SOURCE.refined.label, ...heldOver(rt, col(rt.tau_Nm, j)), color: SOURCE.refined.color, width: 1.8, stepped: true, dash: [7, 5] });
        if (gs.tau_lower_Nm) series.push({ label: 'lower bound (given)', x: gs.t_s, y: col(gs.tau_lower_Nm, j), color: GREY, dash: [4, 4], width: 1.5 });
        if (gs.tau_upper_Nm) series.push({ label: 'upper bound (given)', x: gs.t_s, y: col(gs.tau_upper_Nm, j), color: GREY, dash: [10, 4], width: 1.5 });
        if (ot?.tau_lower_Nm) series.push({ label: 'lower bound (optimal)', ...heldOver(ot, col(ot.tau_lower_Nm, j)), color: '#b07a7a', dash: [2, 3], width: 1.2, stepped: true });
        if (ot?.tau_upper_Nm) series.push({ label: 'upper bound (optimal)', ...heldOver(ot, col(ot.tau_upper_Nm, j)), color: '#b07a7a', dash: [2, 3], width: 1.2, stepped: true });
        return lineChart(box, series, { xLabel: 'time (s)', yLabel: 'torque (N m)', yRange: padRange, markers: markersFor('torque', j) });
      }),
    });
  }

  // Euler vs refined joint angles.
  if (ot?.q_rad && rt?.q_rad) {
    const figs = [];
    plot(figs, 'euler-vs-refined', 'Euler vs refined trajectory', 'Joint angles of the optimum on the explicit-Euler model (solid, markers) and after refinement on the continuous model (dashed).', (box) => {
      const series = [];
      for (let j = 0; j < dof; j++) {
        const c = PALETTE[(j + 3) % PALETTE.length];
        series.push({ label: `${jointName(result, j)} Euler`, x: ot.t_s, y: col(ot.q_rad, j), color: c, width: 1.8, points: true });
        series.push({ label: `${jointName(result, j)} refined`, x: rt.t_s, y: col(rt.q_rad, j), color: c, width: 1.8, dash: [7, 5] });
      }
      return lineChart(box, series, { xLabel: 'time (s)', yLabel: 'q (rad)', markers: markersFor('euler-vs-refined') });
    });
    groups.push({ title: null, figs });
  }

  const sections = groups
    .filter((gr) => gr.figs.length)
    .map((gr) => h('div.plot-group', gr.title ? h('h3.group', gr.title) : null, h('div.plots', { class: gr.wide ? 'wide' : null }, gr.figs)));
  const el = h('section.card.figures', { dataset: { section: 'figures' } }, h('h2', 'Figures'), legendKey(!!ot, !!rt, isNumber(lb.time_s)), sections);
  return { el, draw: () => pending.splice(0).forEach((f) => f()) };
}

function legendKey(optimal, refined, certificate) {
  const item = (s, dash) => h('span.key', h('i', { style: { borderTopColor: s.color, borderTopStyle: dash ? 'dashed' : 'solid' } }), s.label);
  return h('p.keys', item(SOURCE.given), optimal ? item(SOURCE.optimal) : null, refined ? item(SOURCE.refined, true) : null, item(SOURCE.bound, true), certificate ? item(SOURCE.certificate, true) : null);
}

// A start's label on two lines: "perturbed(given_path, seed 1)" -> "perturbed" / "given_path, seed 1".
function shortLabel(label) {
  const cut = (s) => (s.length > 20 ? `${s.slice(0, 19)}…` : s);
  const m = /^([^(]+)\((.*)\)$/.exec(label);
  return m ? `${cut(m[1])}\n${cut(m[2])}` : cut(label);
}

// Everything for one result: summary, certificate, starts, verification and figures.
export function renderResult(result, ctx = {}) {
  const figs = renderFigures(result, ctx);
  const el = h('div.result', summaryTable(result), certificate(result), startsTable(result), verificationCard(result), figs.el);
  return { el, draw: figs.draw };
}
