// Builds the dlccd web dashboard and the offline report template, each one self-contained HTML
// file (every style and script inlined, nothing fetched from the network at run time):
//
//   dist/dashboard.html   the dashboard dlccd serves at `/`
//   dist/report.html.in   the offline report of one job; dlccd replaces the one line
//                         <script id="dlcc-data" type="application/json">@DLCC_DATA@</script>
//                         with the job's result JSON (with every `</` written `<\/`).
//
// The sources are plain ES modules in src/. This file links them without a bundler: each module
// becomes a function in one classic script, its `import {a, b as c} from './x.js'` a
// destructuring of that module's exports and its `export function/const/class/let` plain
// declarations whose names it returns. Only those two forms of import and export are allowed
// (the build fails on any other), which keeps the linking exact.
//
// Usage: node build.mjs [--out DIR] [--check]   (DIR defaults to dist/; --check: fail if DIR
// differs from what would be written). The C++ build runs it with --out in its build tree and
// compiles the result into dlccd; nothing it writes is kept in the repository.

import { readFileSync, writeFileSync, mkdirSync, existsSync } from 'node:fs';
import { dirname, join, normalize, relative } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = dirname(fileURLToPath(import.meta.url));
const src = join(root, 'src');
const outAt = process.argv.indexOf('--out');
const dist = outAt > 0 && process.argv[outAt + 1] ? process.argv[outAt + 1] : join(root, 'dist');
const uplotDir = join(root, 'node_modules', 'uplot', 'dist');

export const PLACEHOLDER = '<script id="dlcc-data" type="application/json">@DLCC_DATA@</script>';

function read(path) {
  return readFileSync(path, 'utf8');
}

const IMPORT_RE = /^import\s*\{([^}]*)\}\s*from\s*'(\.[^']+)';?\s*$/;
const EXPORT_RE = /^export\s+(async\s+function\*?|function\*?|const|let|class)\s+([A-Za-z_$][\w$]*)/;

// Turns one module into `[deps, body]`: the module's source with its import lines replaced by
// destructurings of the linked modules and `export ` dropped, plus the list of exported names.
function linkModule(file, modules, order, stack = []) {
  const id = relative(src, file);
  if (modules.has(id)) return id;
  if (stack.includes(id)) throw new Error(`import cycle: ${[...stack, id].join(' -> ')}`);
  const lines = read(file).split('\n');
  const exported = [];
  const out = [];
  lines.forEach((line, n) => {
    const where = `${id}:${n + 1}`;
    if (/^\s*import\b/.test(line)) {
      const m = IMPORT_RE.exec(line);
      if (!m) throw new Error(`${where}: only "import { a, b as c } from './x.js';" is supported`);
      const depFile = normalize(join(dirname(file), m[2]));
      const depId = linkModule(depFile, modules, order, [...stack, id]);
      const names = m[1].split(',').map((s) => s.trim()).filter(Boolean).map((s) => {
        const [a, b] = s.split(/\s+as\s+/);
        return b ? `${a}: ${b}` : a;
      });
      out.push(`const { ${names.join(', ')} } = __modules[${JSON.stringify(depId)}];`);
      return;
    }
    if (/^\s*export\b/.test(line)) {
      const m = EXPORT_RE.exec(line);
      if (!m) throw new Error(`${where}: only "export function|const|let|class NAME" is supported`);
      exported.push(m[2]);
      out.push(line.replace(/^export\s+/, ''));
      return;
    }
    out.push(line);
  });
  modules.set(id, { body: out.join('\n'), exported });
  order.push(id);
  return id;
}

// Links the entry module and its imports into one classic script.
export function bundle(entry) {
  const modules = new Map();
  const order = [];
  linkModule(join(src, entry), modules, order);
  const parts = ['(() => {', '"use strict";', 'const __modules = {};'];
  for (const id of order) {
    const { body, exported } = modules.get(id);
    parts.push(`// ---- ${id}`);
    parts.push(`__modules[${JSON.stringify(id)}] = (() => {\n${body}\nreturn { ${exported.join(', ')} };\n})();`);
  }
  parts.push('})();');
  return parts.join('\n');
}

// A script's text must not close its <script> element early.
function scriptSafe(js) {
  return js.replace(/<\/(script)/gi, '<\\/$1').replace(/<!--/g, '<\\!--');
}

function page(shell, { css, js, title }) {
  const uplotJs = read(join(uplotDir, 'uPlot.iife.min.js'));
  const uplotCss = read(join(uplotDir, 'uPlot.min.css'));
  const replacements = {
    '<!--TITLE-->': title,
    '<!--STYLE-->': `<style>\n${uplotCss}\n${css}\n</style>`,
    '<!--SCRIPT-->':
      `<script>\n${scriptSafe(uplotJs)}\n</script>\n<script>\n${scriptSafe(js)}\n</script>`,
  };
  let html = shell;
  for (const [k, v] of Object.entries(replacements)) {
    if (html.split(k).length !== 2) throw new Error(`shell must contain ${k} exactly once`);
    html = html.replace(k, () => v);
  }
  return html;
}

export function build() {
  const css = read(join(src, 'style.css'));
  const dashboard = page(read(join(src, 'dashboard.html')), {
    css,
    js: bundle('app.js'),
    title: 'dlcc dashboard',
  });
  const report = page(read(join(src, 'report.html')), {
    css,
    js: bundle('report.js'),
    title: 'dlcc report',
  });
  const count = report.split(PLACEHOLDER).length - 1;
  const lines = report.split('\n').filter((l) => l.includes('@DLCC_DATA@'));
  if (count !== 1 || lines.length !== 1 || lines[0].trim() !== PLACEHOLDER) {
    throw new Error('report.html.in must hold the placeholder exactly once, on a line of its own');
  }
  if (dashboard.includes('@DLCC_DATA@')) throw new Error('dashboard.html must not hold the placeholder');
  for (const [name, html] of [['dashboard.html', dashboard], ['report.html.in', report]]) {
    // No run-time network: no external scripts, styles, fonts or images.
    if (/<(script|link|img)\b[^>]*\b(src|href)\s*=\s*["']?(https?:)?\/\//i.test(html)) {
      throw new Error(`${name} references an external resource`);
    }
  }
  return { 'dashboard.html': dashboard, 'report.html.in': report };
}

if (process.argv[1] && normalize(process.argv[1]) === fileURLToPath(import.meta.url)) {
  if (!existsSync(join(uplotDir, 'uPlot.iife.min.js'))) {
    console.error('node_modules/uplot is missing: run `npm ci` first');
    process.exit(1);
  }
  const files = build();
  const check = process.argv.includes('--check');
  let stale = 0;
  mkdirSync(dist, { recursive: true });
  for (const [name, text] of Object.entries(files)) {
    const path = join(dist, name);
    if (check) {
      const same = existsSync(path) && read(path) === text;
      if (!same) {
        console.error(`${path} is out of date: run node build.mjs`);
        stale++;
      }
      continue;
    }
    writeFileSync(path, text);
    console.log(`wrote ${path} (${(Buffer.byteLength(text) / 1024).toFixed(1)} KiB)`);
  }
  if (stale) process.exit(1);
}
