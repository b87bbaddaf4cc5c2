// Checks schemas/openapi.yaml against the real daemon.
//
//   node tests/schema/check_openapi.mjs PATH_TO_DLCCD
//
// 1. The document parses, is a valid OpenAPI 3.1 document (the OAS 3.1 JSON Schema) and every
//    operation has an operationId, summary, description, tags, x-dlcc-role and responses; every
//    $ref resolves.
// 2. `dlccd --print-routes` lists exactly the document's operations (METHOD PATH), and each
//    operation's x-dlcc-role and security match the printed ROLE (public: `security: []`;
//    read, submit, admin: bearerAuth).
// 3. A fresh daemon (`--listen 127.0.0.1:0 --port-file ... --workers 1`) is exercised over HTTP
//    through every documented operation, and every response is checked: its status is
//    documented for the operation, its content type is documented for that status, its
//    required headers are present, and a JSON body validates (ajv 2020-12, allErrors,
//    ajv-formats) against the documented schema; server-sent events validate against the
//    schemas of x-dlcc-events. The main daemon's scheduler runs on a test clock (--clock-file:
//    the Unix seconds in a file), which the schedule scenario moves past a cron slot; every
//    example of schemas/examples/schedules must be accepted (201). A second daemon with bearer
//    tokens checks 401 and 403. Every operation must be called at least once, so a new route
//    needs a scenario here. (Request bodies are not validated against the request schemas.)
// 4. The daemons are stopped (SIGTERM) and the temporary folders removed, whatever happened.
// Prints every failure, then one summary line; exits 1 on any failure.

import Ajv2020 from "ajv/dist/2020.js";
import addFormats from "ajv-formats";
import YAML from "yaml";
import { execFileSync, spawn } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, renameSync, rmSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "..", "..");
const docPath = resolve(here, "..", "..", "schemas", "openapi.yaml");
const docUrl = pathToFileURL(docPath).href;
const require = createRequire(import.meta.url);

const kMethods = ["get", "put", "post", "delete", "options", "head", "patch", "trace"];
const kRoles = ["public", "read", "submit", "admin"];
const kStartTimeoutMs = 20000;

// ---------------------------------------------------------------------------------------------
// Bookkeeping

const failures = [];
let responsesChecked = 0;
let eventsChecked = 0;
const exercised = new Map(); // "METHOD /path" -> Set of statuses seen

function fail(where, what) {
  failures.push(`${where}: ${what}`);
}

function describeAjvErrors(errors) {
  return (errors || [])
    .map((e) => {
      const at = e.instancePath || "(root)";
      let extra = "";
      if (e.keyword === "additionalProperties") extra = ` '${e.params.additionalProperty}'`;
      else if (e.keyword === "required") extra = ` '${e.params.missingProperty}'`;
      else if (e.keyword === "enum" || e.keyword === "const") {
        extra = ` (allowed: ${JSON.stringify(e.params.allowedValues ?? e.params.allowedValue)})`;
      }
      return `${at} ${e.message}${extra}`;
    })
    .join("; ");
}

// ---------------------------------------------------------------------------------------------
// The document

const escapeToken = (s) => String(s).replace(/~/g, "~0").replace(/\//g, "~1");
const unescapeToken = (s) => s.replace(/~1/g, "/").replace(/~0/g, "~");
const pointerOf = (tokens) => tokens.map((t) => "/" + escapeToken(t)).join("");
// A pointer as a URI fragment (ajv percent-decodes, then unescapes the pointer).
const fragmentOf = (tokens) => tokens.map((t) => "/" + encodeURIComponent(escapeToken(t))).join("");

function loadDocument() {
  let text;
  try {
    text = readFileSync(docPath, "utf8");
  } catch (err) {
    throw new Error(`cannot read ${docPath}: ${err.message}`);
  }
  const parsed = YAML.parseDocument(text, { uniqueKeys: true, strict: true, prettyErrors: true });
  if (parsed.errors.length) {
    throw new Error(`${docPath} is not valid YAML:\n${parsed.errors.map((e) => e.message).join("\n")}`);
  }
  for (const w of parsed.warnings) fail("openapi.yaml", `YAML warning: ${w.message}`);
  return parsed.toJS({ maxAliasCount: 0 });
}

function getPointer(doc, pointer) {
  if (pointer === "") return doc;
  let node = doc;
  for (const raw of pointer.slice(1).split("/")) {
    const token = unescapeToken(decodeURIComponent(raw));
    if (node === null || typeof node !== "object" || !(token in node)) return undefined;
    node = node[token];
  }
  return node;
}

// Follows a Reference Object (internal refs only) to the object and its token path.
function deref(doc, node, tokens) {
  const seen = new Set();
  while (node && typeof node === "object" && typeof node.$ref === "string" && node.$ref.startsWith("#")) {
    if (seen.has(node.$ref)) throw new Error(`$ref cycle at ${node.$ref}`);
    seen.add(node.$ref);
    const pointer = node.$ref.slice(1);
    const target = getPointer(doc, pointer);
    if (target === undefined) throw new Error(`$ref ${node.$ref} does not resolve`);
    tokens = pointer === "" ? [] : pointer.slice(1).split("/").map((t) => unescapeToken(decodeURIComponent(t)));
    node = target;
  }
  return { node, tokens };
}

// Every $ref in the document: internal ones must resolve, external ones must name a file.
function collectRefs(node, tokens, out) {
  if (Array.isArray(node)) {
    node.forEach((x, i) => collectRefs(x, [...tokens, String(i)], out));
  } else if (node && typeof node === "object") {
    for (const [k, v] of Object.entries(node)) {
      if (k === "$ref" && typeof v === "string") out.push({ ref: v, at: pointerOf(tokens) });
      else collectRefs(v, [...tokens, k], out);
    }
  }
  return out;
}

function lintDocument(doc) {
  // The OAS 3.1 JSON Schema (structure of the document; Schema Objects are checked by ajv when
  // they are compiled below).
  const oasAjv = new Ajv2020({ allErrors: true, strict: false, validateFormats: false });
  // ajv supports $dynamicAnchor only at a schema's root; this schema has its "meta" anchor at
  // $defs/schema and no other, so every $dynamicRef "#meta" is a plain $ref to it.
  const oasText = readFileSync(require.resolve("@apidevtools/openapi-schemas/schemas/v3.1/schema.json"), "utf8");
  const oasSchema = JSON.parse(oasText, (k, v) => {
    if (v && typeof v === "object" && v.$dynamicRef === "#meta") {
      const { $dynamicRef, ...rest } = v;
      return { ...rest, $ref: "#/$defs/schema" };
    }
    if (v && typeof v === "object" && v.$dynamicAnchor === "meta") {
      const { $dynamicAnchor, ...rest } = v;
      return rest;
    }
    return v;
  });
  const validateOas = oasAjv.compile(oasSchema);
  if (!validateOas(doc)) {
    fail("openapi.yaml", `not a valid OpenAPI 3.1 document: ${describeAjvErrors(validateOas.errors)}`);
  }
  if (doc.openapi !== "3.1.0") fail("openapi.yaml", `openapi must be 3.1.0, got ${doc.openapi}`);

  const externals = new Set();
  for (const { ref, at } of collectRefs(doc, [], [])) {
    if (ref.startsWith("#")) {
      if (getPointer(doc, ref.slice(1)) === undefined) fail("openapi.yaml", `${at}: $ref ${ref} does not resolve`);
    } else {
      const file = new URL(ref.split("#")[0], docUrl);
      if (!existsSync(fileURLToPath(file))) fail("openapi.yaml", `${at}: $ref ${ref}: no file ${fileURLToPath(file)}`);
      else externals.add(file.href);
    }
  }

  const bearer = doc.components?.securitySchemes?.bearerAuth;
  if (!bearer || bearer.type !== "http" || String(bearer.scheme).toLowerCase() !== "bearer") {
    fail("openapi.yaml", "components.securitySchemes.bearerAuth must be {type: http, scheme: bearer}");
  }

  const ids = new Map();
  for (const [path, rawItem] of Object.entries(doc.paths || {})) {
    const { node: item } = deref(doc, rawItem, ["paths", path]);
    const templateParams = [...path.matchAll(/\{([^}]+)\}/g)].map((m) => m[1]);
    for (const method of kMethods) {
      const op = item[method];
      if (!op) continue;
      const where = `${method.toUpperCase()} ${path}`;
      for (const key of ["operationId", "summary", "description"]) {
        if (typeof op[key] !== "string" || !op[key].trim()) fail(where, `no ${key}`);
      }
      if (!Array.isArray(op.tags) || op.tags.length === 0) fail(where, "no tags");
      if (op.operationId) {
        if (ids.has(op.operationId)) fail(where, `operationId ${op.operationId} also used by ${ids.get(op.operationId)}`);
        ids.set(op.operationId, where);
      }
      if (!kRoles.includes(op["x-dlcc-role"])) fail(where, `x-dlcc-role must be one of ${kRoles.join(", ")}, got ${op["x-dlcc-role"]}`);
      if (!op.responses || Object.keys(op.responses).length === 0) fail(where, "no responses");
      for (const [status, raw] of Object.entries(op.responses || {})) {
        const { node: response } = deref(doc, raw, []);
        if (typeof response.description !== "string" || !response.description.trim()) {
          fail(where, `response ${status} has no description`);
        }
      }
      const declared = new Set(
        [...(item.parameters || []), ...(op.parameters || [])]
          .map((p) => deref(doc, p, []).node)
          .filter((p) => p.in === "path")
          .map((p) => p.name));
      for (const name of templateParams) {
        if (!declared.has(name)) fail(where, `path parameter {${name}} is not declared`);
      }
      for (const name of declared) {
        if (!templateParams.includes(name)) fail(where, `path parameter ${name} is not in the path`);
      }
    }
  }
  return externals;
}

// Operations of the document: "METHOD /path" -> {method, path, op, item}.
function documentOperations(doc) {
  const ops = new Map();
  for (const [path, rawItem] of Object.entries(doc.paths || {})) {
    const { node: item } = deref(doc, rawItem, ["paths", path]);
    for (const method of kMethods) {
      if (item[method]) ops.set(`${method.toUpperCase()} ${path}`, { method, path, op: item[method], item });
    }
  }
  return ops;
}

// ---------------------------------------------------------------------------------------------
// Routes

function checkRoutes(dlccd, ops, scratch) {
  let text;
  try {
    text = execFileSync(dlccd, ["--print-routes", "--data-dir", join(scratch, "routes")], {
      encoding: "utf8",
      timeout: 20000,
      stdio: ["ignore", "pipe", "pipe"],
    });
  } catch (err) {
    fail("--print-routes", `${dlccd} --print-routes failed: ${err.message}`);
    return;
  }
  const routes = new Map();
  for (const line of text.split("\n").map((l) => l.trim()).filter(Boolean)) {
    const parts = line.split(/\s+/);
    if (parts.length !== 3) {
      fail("--print-routes", `cannot read the line "${line}" (expected METHOD PATH ROLE)`);
      continue;
    }
    routes.set(`${parts[0]} ${parts[1]}`, parts[2]);
  }
  const notDocumented = [...routes.keys()].filter((k) => !ops.has(k));
  const notServed = [...ops.keys()].filter((k) => !routes.has(k));
  if (notDocumented.length) fail("routes", `served by dlccd but not in openapi.yaml: ${notDocumented.join(", ")}`);
  if (notServed.length) fail("routes", `in openapi.yaml but not served by dlccd: ${notServed.join(", ")}`);
  for (const [key, role] of routes) {
    const entry = ops.get(key);
    if (!entry) continue;
    const { op } = entry;
    if (op["x-dlcc-role"] !== role) fail(key, `x-dlcc-role is ${op["x-dlcc-role"]}, dlccd says ${role}`);
    const security = op.security;
    if (role === "public") {
      if (!Array.isArray(security) || security.length !== 0) {
        fail(key, "a public route must have `security: []`");
      }
    } else {
      const bearer = Array.isArray(security) && security.some((req) => req && "bearerAuth" in req);
      const anonymous = Array.isArray(security) && security.some((req) => req && Object.keys(req).length === 0);
      if (!bearer || anonymous) fail(key, `a ${role} route must have \`security: [{bearerAuth: []}]\``);
    }
  }
  return routes.size;
}

// ---------------------------------------------------------------------------------------------
// Schemas

class Validators {
  constructor(doc, externals) {
    this.doc = doc;
    // Strict (unknown keywords and formats, types stated with their keywords), except that
    // `required` may name keys defined elsewhere (if/then, not, allOf branches).
    this.ajv = new Ajv2020({ allErrors: true, strict: true, strictRequired: false, allowUnionTypes: true });
    addFormats(this.ajv);
    // The document's own top-level keys, so that ajv can hold the whole document as a schema
    // resource and resolve "#/components/..." and "./job.schema.json" against its URL.
    this.ajv.addVocabulary(["openapi", "info", "servers", "paths", "components", "tags", "security",
      "webhooks", "jsonSchemaDialect", "externalDocs"]);
    for (const href of externals) {
      this.ajv.addSchema(JSON.parse(readFileSync(fileURLToPath(href), "utf8")), href);
    }
    this.ajv.addSchema(doc, docUrl);
    this.cache = new Map();
  }

  // The validator of the schema at the token path, or a string saying why there is none.
  at(tokens) {
    const key = fragmentOf(tokens);
    if (!this.cache.has(key)) {
      let v;
      try {
        v = this.ajv.getSchema(docUrl + "#" + key) || `no schema at #${pointerOf(tokens)}`;
      } catch (err) {
        v = `the schema at #${pointerOf(tokens)} does not compile: ${err.message}`;
      }
      this.cache.set(key, v);
    }
    return this.cache.get(key);
  }

  // Compiles every schema of every operation now, so that a broken one fails even if no
  // response reaches it.
  compileAll(ops) {
    for (const [key, { op, path, method }] of ops) {
      for (const [status, raw] of Object.entries(op.responses || {})) {
        const { node: response, tokens } = deref(this.doc, raw, ["paths", path, method, "responses", status]);
        for (const [media, mt] of Object.entries(response.content || {})) {
          if (mt.schema !== undefined) {
            const v = this.at([...tokens, "content", media, "schema"]);
            if (typeof v === "string") fail(key, `${status} ${media}: ${v}`);
          }
          for (const ev of Object.keys(mt["x-dlcc-events"] || {})) {
            const v = this.at([...tokens, "content", media, "x-dlcc-events", ev]);
            if (typeof v === "string") fail(key, `${status} ${media} event ${ev}: ${v}`);
          }
        }
        for (const name of Object.keys(response.headers || {})) {
          const { node: header, tokens: ht } = deref(this.doc, response.headers[name], [...tokens, "headers", name]);
          if (header.schema !== undefined) {
            const v = this.at([...ht, "schema"]);
            if (typeof v === "string") fail(key, `${status} header ${name}: ${v}`);
          }
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The daemon

function sleep(ms) {
  return new Promise((r) => setTimeout(r, ms));
}

// A promise that resolves to `value` after `ms`, without keeping the process alive.
function delay(ms, value) {
  return new Promise((r) => setTimeout(r, ms, value).unref());
}

class Daemon {
  constructor(dlccd, dir, extraArgs = []) {
    this.dir = dir;
    this.portFile = join(dir, "port");
    this.log = [];
    this.proc = spawn(dlccd, ["--data-dir", join(dir, "data"), "--listen", "127.0.0.1:0", "--port-file",
      this.portFile, "--workers", "1", ...extraArgs], { stdio: ["ignore", "pipe", "pipe"] });
    const keep = (chunk) => {
      this.log.push(chunk.toString());
      if (this.log.length > 400) this.log.shift();
    };
    this.proc.stdout.on("data", keep);
    this.proc.stderr.on("data", keep);
    this.exited = new Promise((r) => this.proc.on("exit", (code, signal) => r({ code, signal })));
    this.proc.on("error", (err) => keep(`spawn failed: ${err.message}\n`));
    this.exitCode = undefined;
    this.exited.then((x) => (this.exitCode = x));
  }

  async waitForPort() {
    const deadline = Date.now() + kStartTimeoutMs;
    while (Date.now() < deadline) {
      if (this.exitCode) {
        throw new Error(`dlccd exited (${JSON.stringify(this.exitCode)}) before listening:\n${this.log.join("")}`);
      }
      if (existsSync(this.portFile)) {
        const port = Number.parseInt(readFileSync(this.portFile, "utf8").trim(), 10);
        if (Number.isInteger(port) && port > 0) {
          this.base = `http://127.0.0.1:${port}`;
          return this.base;
        }
      }
      await sleep(50);
    }
    throw new Error(`no port file ${this.portFile} after ${kStartTimeoutMs / 1000} s:\n${this.log.join("")}`);
  }

  async stop() {
    if (this.exitCode) return this.exitCode;
    this.proc.kill("SIGTERM");
    // Waits for the exit (an event); the deadline only ends a daemon that never exits, and is
    // no claim about how fast it shuts down.
    const outcome = await Promise.race([this.exited, delay(120000, "timeout")]);
    if (outcome === "timeout") {
      fail("shutdown", "dlccd did not exit within 120 s of SIGTERM; killed");
      this.proc.kill("SIGKILL");
      return this.exited;
    }
    return outcome;
  }
}

// ---------------------------------------------------------------------------------------------
// Calling operations and checking the answers

const essence = (mediaType) => String(mediaType || "").split(";")[0].trim().toLowerCase();
const normalised = (mediaType) =>
  String(mediaType || "").split(";").map((p) => p.trim().toLowerCase()).filter(Boolean).join("; ");
const isJson = (mediaType) => {
  const e = essence(mediaType);
  return e === "application/json" || e.endsWith("+json");
};

class Client {
  constructor(doc, ops, validators, base, label) {
    this.doc = doc;
    this.ops = ops;
    this.validators = validators;
    this.base = base;
    this.label = label;
  }

  url(key, params = {}, query = {}) {
    const { path } = this.ops.get(key);
    const filled = path.replace(/\{([^}]+)\}/g, (_, name) => {
      if (!(name in params)) throw new Error(`${key}: no value for {${name}}`);
      return encodeURIComponent(params[name]);
    });
    const qs = new URLSearchParams(query).toString();
    return this.base + filled + (qs ? "?" + qs : "");
  }

  // The documented response of `key` for `status`, with its token path.
  response(key, status) {
    const { op, path, method } = this.ops.get(key);
    const responses = op.responses || {};
    const code = String(status);
    const name = code in responses ? code : `${code[0]}XX` in responses ? `${code[0]}XX` : "default" in responses ? "default" : null;
    if (!name) return null;
    return deref(this.doc, responses[name], ["paths", path, method, "responses", name]);
  }

  mediaEntry(response, contentType) {
    const content = response.content || {};
    const keys = Object.keys(content);
    const exact = keys.find((k) => normalised(k) === normalised(contentType));
    const byEssence = keys.find((k) => essence(k) === essence(contentType));
    const key = exact ?? byEssence;
    return key === undefined ? null : { key, media: content[key] };
  }

  checkHeaders(where, response, tokens, headers) {
    for (const [name, raw] of Object.entries(response.headers || {})) {
      if (name.toLowerCase() === "content-type") continue;
      const { node: header, tokens: ht } = deref(this.doc, raw, [...tokens, "headers", name]);
      const value = headers.get(name);
      if (value === null) {
        if (header.required) fail(where, `required header ${name} is missing`);
        continue;
      }
      if (header.schema === undefined) continue;
      const v = this.validators.at([...ht, "schema"]);
      if (typeof v === "string") continue; // reported by compileAll
      const type = header.schema.type;
      const typed = type === "integer" || type === "number" ? Number(value) : value;
      if (!v(typed)) fail(where, `header ${name}: ${JSON.stringify(value)} ${describeAjvErrors(v.errors)}`);
    }
  }

  // Checks one response against the document. Returns the parsed JSON body (if JSON).
  check(key, res, text, expect) {
    responsesChecked++;
    const status = res.status;
    const where = `${this.label}${key} -> ${status}`;
    if (!exercised.has(key)) exercised.set(key, new Set());
    exercised.get(key).add(status);
    if (expect && !expect.includes(status)) {
      fail(where, `the scenario expected ${expect.join(" or ")}; body: ${text.slice(0, 300)}`);
    }
    const found = this.response(key, status);
    if (!found) {
      const documented = Object.keys(this.ops.get(key).op.responses || {}).join(", ");
      fail(where, `status ${status} is not documented (documented: ${documented}); body: ${text.slice(0, 300)}`);
      return undefined;
    }
    const { node: response, tokens } = found;
    this.checkHeaders(where, response, tokens, res.headers);
    const contentType = res.headers.get("content-type");
    const hasContent = response.content && Object.keys(response.content).length > 0;
    if (!contentType) {
      if (hasContent && text.length) fail(where, "the response has a body but no Content-Type");
      return undefined;
    }
    const entry = this.mediaEntry(response, contentType);
    if (!entry) {
      const documented = Object.keys(response.content || {}).join(", ") || "none";
      fail(where, `content type ${contentType} is not documented (documented: ${documented})`);
      return undefined;
    }
    if (!isJson(contentType)) return undefined;
    let body;
    try {
      body = JSON.parse(text);
    } catch (err) {
      fail(where, `the body is not JSON (${err.message}): ${text.slice(0, 200)}`);
      return undefined;
    }
    if (entry.media.schema !== undefined) {
      const v = this.validators.at([...tokens, "content", entry.key, "schema"]);
      // A schema that does not compile was reported by compileAll.
      if (typeof v !== "string" && !v(body)) fail(where, `the ${entry.key} body does not match the schema: ${describeAjvErrors(v.errors)}`);
    }
    if (essence(contentType) === "application/problem+json" && body && typeof body === "object") {
      if (body.status !== status) fail(where, `problem status ${body.status} differs from the HTTP status`);
      const rid = res.headers.get("x-request-id");
      if (body.request_id !== undefined && rid !== null && body.request_id !== rid) {
        fail(where, `problem request_id ${body.request_id} differs from X-Request-Id ${rid}`);
      }
    }
    return body;
  }

  // Calls an operation and checks the answer. Returns {status, headers, text, json}.
  async call(key, { params, query, headers = {}, body, json, expect, raw = false } = {}) {
    if (!this.ops.has(key)) {
      fail(key, "the scenario calls an operation the document does not have");
      return { status: 0, headers: new Headers(), text: "", json: undefined };
    }
    const { method } = this.ops.get(key);
    const init = { method: method.toUpperCase(), headers: { ...headers }, signal: AbortSignal.timeout(30000) };
    if (json !== undefined) {
      init.body = JSON.stringify(json);
      if (!Object.keys(init.headers).some((h) => h.toLowerCase() === "content-type")) {
        init.headers["Content-Type"] = "application/json";
      }
    } else if (body !== undefined) {
      init.body = body;
    } else if (method === "post") {
      init.body = ""; // Content-Length: 0
    }
    let res;
    try {
      res = await fetch(this.url(key, params, query), init);
    } catch (err) {
      fail(`${this.label}${key}`, `request failed: ${err.cause?.code || ""} ${err.message}`);
      return { status: 0, headers: new Headers(), text: "", json: undefined };
    }
    let text = "";
    let bytes = null;
    if (raw) {
      bytes = Buffer.from(await res.arrayBuffer());
    } else {
      text = await res.text();
    }
    const parsed = this.check(key, res, text, expect);
    return { status: res.status, headers: res.headers, text, bytes, json: parsed };
  }

  // Reads an event stream to its end; checks the response and every event.
  async events(key, params, { expect, timeoutMs = 60000, onEvent } = {}) {
    const where = `${this.label}${key}`;
    let res;
    const controller = new AbortController();
    const timer = setTimeout(() => controller.abort(), timeoutMs);
    try {
      res = await fetch(this.url(key, params), { signal: controller.signal, headers: { Accept: "text/event-stream" } });
    } catch (err) {
      clearTimeout(timer);
      fail(where, `request failed: ${err.message}`);
      return [];
    }
    if (res.status !== 200 || !(res.headers.get("content-type") || "").startsWith("text/event-stream")) {
      const text = await res.text();
      clearTimeout(timer);
      this.check(key, res, text, expect);
      return [];
    }
    this.check(key, res, "", expect);
    const found = this.response(key, res.status);
    const entry = found && this.mediaEntry(found.node, res.headers.get("content-type"));
    const schemas = (entry && entry.media["x-dlcc-events"]) || {};
    const events = [];
    let buffer = "";
    const decoder = new TextDecoder();
    const handle = (block) => {
      let name = "message";
      const data = [];
      for (const line of block.split("\n")) {
        if (line === "" || line.startsWith(":")) continue;
        const colon = line.indexOf(":");
        const field = colon < 0 ? line : line.slice(0, colon);
        let value = colon < 0 ? "" : line.slice(colon + 1);
        if (value.startsWith(" ")) value = value.slice(1);
        if (field === "event") name = value;
        else if (field === "data") data.push(value);
        else fail(where, `unexpected SSE field "${field}"`);
      }
      if (data.length === 0) return;
      eventsChecked++;
      const ew = `${where} event ${name}`;
      let parsed;
      try {
        parsed = JSON.parse(data.join("\n"));
      } catch (err) {
        fail(ew, `data is not JSON: ${err.message}`);
        return;
      }
      events.push({ name, data: parsed });
      if (!(name in schemas)) {
        fail(ew, `event "${name}" is not documented (x-dlcc-events: ${Object.keys(schemas).join(", ") || "none"})`);
        return;
      }
      const v = this.validators.at([...found.tokens, "content", entry.key, "x-dlcc-events", name]);
      if (typeof v !== "string" && !v(parsed)) fail(ew, `data does not match the schema: ${describeAjvErrors(v.errors)}`);
      if (onEvent) onEvent(name, parsed);
    };
    try {
      const reader = res.body.getReader();
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += decoder.decode(value, { stream: true }).replace(/\r\n?/g, "\n");
        let at;
        while ((at = buffer.indexOf("\n\n")) >= 0) {
          handle(buffer.slice(0, at));
          buffer = buffer.slice(at + 2);
        }
      }
      if (buffer.trim()) handle(buffer);
    } catch (err) {
      fail(where, controller.signal.aborted ? `the stream did not end within ${timeoutMs / 1000} s` : `reading the stream failed: ${err.message}`);
    } finally {
      clearTimeout(timer);
    }
    const last = events[events.length - 1];
    if (!last || last.name !== "end") fail(where, `the stream ended without an end event (events: ${events.map((e) => e.name).join(", ")})`);
    const endIndex = events.findIndex((e) => e.name === "end");
    if (endIndex >= 0 && endIndex !== events.length - 1) fail(where, "events after the end event");
    return events;
  }
}

// ---------------------------------------------------------------------------------------------
// Scenarios

function smallJob(name) {
  const job = JSON.parse(readFileSync(join(root, "schemas", "examples", "valid", "arm2-line.json"), "utf8"));
  job.given_path = { samples: 101 };
  job.solver = { enabled: false };
  if (name) job.name = name;
  return job;
}

// A job that runs for seconds (the optimal trajectory on a fine grid), to be cancelled.
function slowJob() {
  const job = JSON.parse(readFileSync(join(root, "schemas", "examples", "valid", "arm2-line.json"), "utf8"));
  job.name = "openapi check: slow job to cancel";
  // It must still run when the script cancels it, well after the queued sweep's checks: at 400
  // set points it took 5 s and once finished first on a loaded CI machine (the queued sweep then
  // ran and could not be cancelled); at 1000 it takes about a minute, and the cancel ends it
  // within an LP.
  job.discretization = { set_points: 1000 };
  return job;
}

// A sweep of two small jobs (two durations).
function smallSweep(name) {
  return {
    schema: "dlcc.sweep/1",
    name,
    combine: "product",
    parameters: [{ pointer: "/task/duration_s", values: [1.0, 1.2] }],
    template: smallJob(),
  };
}

async function waitSweepFinished(api, id, timeoutMs = 60000) {
  const deadline = Date.now() + timeoutMs;
  let sweep;
  while (Date.now() < deadline) {
    const r = await api.call("GET /v1/sweeps/{id}", { params: { id }, expect: [200] });
    sweep = r.json;
    if (!sweep || sweep.finished_at) return sweep;
    await sleep(100);
  }
  fail(`sweep ${id}`, `not finished after ${timeoutMs / 1000} s (status ${sweep?.status})`);
  return sweep;
}

async function waitFinished(api, id, timeoutMs = 60000) {
  const deadline = Date.now() + timeoutMs;
  let job;
  while (Date.now() < deadline) {
    const r = await api.call("GET /v1/jobs/{id}", { params: { id }, expect: [200] });
    job = r.json;
    if (!job || ["succeeded", "failed", "cancelled"].includes(job.status)) return job;
    await sleep(100);
  }
  fail(`job ${id}`, `not finished after ${timeoutMs / 1000} s (status ${job?.status})`);
  return job;
}

async function mainScenario(api) {
  const unknownId = "nosuchjob0";

  // The dashboard, health and discovery.
  const page = await api.call("GET /", { expect: [200] });
  if (page.status === 200 && !/<html/i.test(page.text)) fail("GET /", "not an HTML page");
  await api.call("GET /healthz", { expect: [200] });
  // The served description is this very document.
  const served = await api.call("GET /openapi.yaml", { expect: [200] });
  if (served.status === 200 && served.text !== readFileSync(docPath, "utf8")) {
    fail("GET /openapi.yaml", "differs from schemas/openapi.yaml");
  }
  await api.call("GET /readyz", { expect: [200] });
  const metrics = await api.call("GET /metrics", { expect: [200] });
  if (metrics.status === 200 && !/^dlcc_jobs\{status="queued"\} \d+$/m.test(metrics.text)) {
    fail("GET /metrics", "no dlcc_jobs{status=\"queued\"} sample");
  }
  const caps = await api.call("GET /v1/capabilities", { expect: [200] });
  if (caps.json && caps.json.auth !== false) fail("GET /v1/capabilities", "auth should be false without tokens");
  await api.call("GET /v1/presets", { expect: [200] });
  const examples = await api.call("GET /v1/examples", { expect: [200] });
  const names = (examples.json?.examples || []).map((e) => e.name);
  if (names.length === 0) fail("GET /v1/examples", "no examples listed");
  const exampleName = names.includes("arm2-line") ? "arm2-line" : names[0];
  if (exampleName) await api.call("GET /v1/examples/{name}", { params: { name: exampleName }, expect: [200] });
  await api.call("GET /v1/examples/{name}", { params: { name: "no-such-example" }, expect: [404] });

  // Submitting.
  const job = smallJob("openapi check: small job");
  const key = `openapi-check-${process.pid}-${Date.now()}`;
  const created = await api.call("POST /v1/jobs", {
    json: job, headers: { "Idempotency-Key": key, "X-Request-Id": "openapi-check-submit" },
    query: { priority: "5", time_limit_s: "120" }, expect: [201] });
  const id = created.json?.id;
  if (!id) throw new Error(`POST /v1/jobs did not create the job: ${created.status} ${created.text.slice(0, 300)}`);
  if (created.headers.get("location") !== `/v1/jobs/${id}`) {
    fail("POST /v1/jobs", `Location ${created.headers.get("location")} is not /v1/jobs/${id}`);
  }
  if (created.headers.get("x-request-id") !== "openapi-check-submit") {
    fail("POST /v1/jobs", `X-Request-Id not echoed: ${created.headers.get("x-request-id")}`);
  }
  const replay = await api.call("POST /v1/jobs", { json: job, headers: { "Idempotency-Key": key },
    query: { priority: "5", time_limit_s: "120" }, expect: [201] });
  if (replay.json && replay.json.id !== id) fail("POST /v1/jobs (replay)", `a new job ${replay.json.id} instead of ${id}`);
  if (replay.status === 201 && replay.headers.get("idempotent-replayed") !== "true") {
    fail("POST /v1/jobs (replay)", "no Idempotent-Replayed: true");
  }
  await api.call("POST /v1/jobs", { json: { ...job, name: "another job" }, headers: { "Idempotency-Key": key }, expect: [409] });

  const invalid = await api.call("POST /v1/jobs", {
    json: { schema: "dlcc.job/2", robot: {}, task: { time_law: "linear" } }, expect: [400] });
  if (invalid.json && !(invalid.json.problems?.length > 0)) fail("POST /v1/jobs (invalid)", "no problems listed");
  await api.call("POST /v1/jobs", { body: "{ not json", headers: { "Content-Type": "application/json" }, expect: [400] });
  await api.call("POST /v1/jobs", { body: JSON.stringify(job), headers: { "Content-Type": "text/plain" }, expect: [415] });
  await api.call("POST /v1/jobs", { json: job, query: { colour: "blue" }, expect: [400] });
  await api.call("POST /v1/jobs", { json: job, query: { priority: "high" }, expect: [400] });
  await api.call("POST /v1/jobs", { json: job, query: { time_limit_s: "-1" }, expect: [400] });
  await api.call("POST /v1/jobs", { json: job, headers: { "Idempotency-Key": "has spaces" }, expect: [400] });
  const maxBody = caps.json?.limits?.max_body_bytes ?? 4 << 20;
  await api.call("POST /v1/jobs", { body: " ".repeat(maxBody + 1), headers: { "Content-Type": "application/json" }, expect: [413] });

  // Listing and one job.
  await api.call("GET /v1/jobs", { expect: [200] });
  await api.call("GET /v1/jobs/{id}", { params: { id }, expect: [200] });
  await api.call("GET /v1/jobs/{id}", { params: { id: unknownId }, expect: [404] });
  await api.call("GET /v1/jobs/{id}", { params: { id: "Not-An-Id" }, expect: [404] });

  const finished = await waitFinished(api, id);
  if (finished?.status !== "succeeded") {
    fail(`job ${id}`, `ended ${finished?.status}: ${JSON.stringify(finished?.error)}`);
  }

  // Results.
  await api.call("GET /v1/jobs/{id}/result", { params: { id }, expect: [200] });
  const csv = await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id, name: "given_path_series.csv" }, expect: [200] });
  if (csv.status === 200 && !csv.headers.get("content-type")?.startsWith("text/csv")) fail("files/given_path_series.csv", "not text/csv");
  await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id, name: "job.json" }, expect: [200] });
  await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id, name: "no-such-file.csv" }, expect: [404] });
  await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id, name: ".hidden" }, expect: [404] });
  await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id: unknownId, name: "result.json" }, expect: [404] });
  const archive = await api.call("GET /v1/jobs/{id}/archive", { params: { id }, raw: true, expect: [200] });
  if (archive.status === 200 && !(archive.bytes?.length > 2 && archive.bytes[0] === 0x1f && archive.bytes[1] === 0x8b)) {
    fail("GET /v1/jobs/{id}/archive", "the body is not gzip (no 1f 8b magic)");
  }
  await api.call("GET /v1/jobs/{id}/archive", { params: { id: unknownId }, expect: [404] });
  await api.call("GET /v1/jobs/{id}/result", { params: { id: unknownId }, expect: [404] });
  const events = await api.events("GET /v1/jobs/{id}/events", { id }, { expect: [200] });
  const end = events.find((e) => e.name === "end");
  if (end && end.data.status !== "succeeded") fail("events", `end says ${end.data.status}`);
  await api.events("GET /v1/jobs/{id}/events", { id: unknownId }, { expect: [404] });

  // Cancelling: a finished job, an unknown one.
  await api.call("POST /v1/jobs/{id}/cancel", { params: { id }, expect: [409] });
  await api.call("POST /v1/jobs/{id}/cancel", { params: { id: unknownId }, expect: [404] });

  // A slow job (running), and a small one queued behind it on the single worker.
  const slow = await api.call("POST /v1/jobs", { json: slowJob(), expect: [201] });
  const queued = await api.call("POST /v1/jobs", { json: smallJob("openapi check: queued job"), expect: [201] });
  const slowId = slow.json?.id;
  const queuedId = queued.json?.id;

  // Sweeps, queued behind the slow job: one to cancel while queued, one to run.
  const sweepKey = `openapi-check-sweep-${process.pid}-${Date.now()}`;
  const sweepA = await api.call("POST /v1/sweeps", { json: smallSweep("openapi check: sweep to cancel"),
    headers: { "Idempotency-Key": sweepKey }, query: { priority: "1", time_limit_s: "60" }, expect: [201] });
  const sweepAId = sweepA.json?.id;
  if (sweepAId && sweepA.headers.get("location") !== `/v1/sweeps/${sweepAId}`) {
    fail("POST /v1/sweeps", `Location ${sweepA.headers.get("location")} is not /v1/sweeps/${sweepAId}`);
  }
  if (sweepA.json && sweepA.json.job_count !== 2) fail("POST /v1/sweeps", `job_count ${sweepA.json.job_count}, expected 2`);
  const sweepReplay = await api.call("POST /v1/sweeps", { json: smallSweep("openapi check: sweep to cancel"),
    headers: { "Idempotency-Key": sweepKey }, query: { priority: "1", time_limit_s: "60" }, expect: [201] });
  if (sweepReplay.json && sweepReplay.json.id !== sweepAId) fail("POST /v1/sweeps (replay)", "a new sweep");
  if (sweepReplay.status === 201 && sweepReplay.headers.get("idempotent-replayed") !== "true") {
    fail("POST /v1/sweeps (replay)", "no Idempotent-Replayed: true");
  }
  await api.call("POST /v1/sweeps", { json: smallSweep("another sweep"), headers: { "Idempotency-Key": sweepKey }, expect: [409] });
  const sweepB = await api.call("POST /v1/sweeps", { json: smallSweep("openapi check: sweep to run"), expect: [201] });
  const sweepBId = sweepB.json?.id;
  const badSweep = smallSweep("bad");
  badSweep.parameters = [{ pointer: "/task/duration_s", values: [1.0, -1.0] }, { pointer: "/no/such/key", values: [1] }];
  await api.call("POST /v1/sweeps", { json: badSweep, expect: [400] });
  const badJobs = smallSweep("bad jobs");
  badJobs.parameters = [{ pointer: "/task/duration_s", values: [1.0, -1.0] }];
  const invalidSweep = await api.call("POST /v1/sweeps", { json: badJobs, expect: [400] });
  if (invalidSweep.json && !invalidSweep.json.problems?.some((p) => p.job_index === 1)) {
    fail("POST /v1/sweeps (invalid job)", "no problem names job_index 1");
  }
  await api.call("POST /v1/sweeps", { body: "[1,", headers: { "Content-Type": "application/json" }, expect: [400] });
  await api.call("POST /v1/sweeps", { body: "{}", headers: { "Content-Type": "text/plain" }, expect: [415] });
  await api.call("POST /v1/sweeps", { json: smallSweep("x"), query: { colour: "blue" }, expect: [400] });
  await api.call("POST /v1/sweeps", { body: " ".repeat(maxBody + 1), headers: { "Content-Type": "application/json" }, expect: [413] });
  if (sweepAId) {
    await api.call("GET /v1/sweeps/{id}", { params: { id: sweepAId }, expect: [200] });
    await api.call("GET /v1/sweeps/{id}/summary", { params: { id: sweepAId }, expect: [200] });
    await api.call("GET /v1/sweeps/{id}/archive", { params: { id: sweepAId }, expect: [409] });
    const c = await api.call("POST /v1/sweeps/{id}/cancel", { params: { id: sweepAId }, expect: [200] });
    if (c.json && c.json.status !== "cancelled") fail("cancel queued sweep", `status ${c.json.status}`);
    await api.call("POST /v1/sweeps/{id}/cancel", { params: { id: sweepAId }, expect: [409] });
    await api.call("GET /v1/sweeps/{id}/archive", { params: { id: sweepAId }, raw: true, expect: [200] });
  }
  await api.call("GET /v1/sweeps/{id}", { params: { id: unknownId }, expect: [404] });
  await api.call("GET /v1/sweeps/{id}/summary", { params: { id: unknownId }, expect: [404] });
  await api.call("GET /v1/sweeps/{id}/archive", { params: { id: unknownId }, expect: [404] });
  await api.call("POST /v1/sweeps/{id}/cancel", { params: { id: unknownId }, expect: [404] });
  if (queuedId) {
    await api.call("GET /v1/jobs/{id}/result", { params: { id: queuedId }, expect: [409] });
    const c = await api.call("POST /v1/jobs/{id}/cancel", { params: { id: queuedId }, expect: [200] });
    if (c.json && c.json.status !== "cancelled") fail("cancel queued job", `status ${c.json.status}`);
    await api.call("POST /v1/jobs/{id}/cancel", { params: { id: queuedId }, expect: [200] });
    await api.call("GET /v1/jobs/{id}/result", { params: { id: queuedId }, expect: [409] });
    await api.call("GET /v1/jobs/{id}/archive", { params: { id: queuedId }, expect: [409] });
    await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id: queuedId, name: "result.json" }, expect: [409] });
  }
  if (slowId) {
    // Follow it until it has live progress, then cancel it while it runs.
    let sawProgress;
    const progressSeen = new Promise((r) => (sawProgress = r));
    const stream = api.events("GET /v1/jobs/{id}/events", { id: slowId }, {
      expect: [200], timeoutMs: 120000, onEvent: (name) => name === "progress" && sawProgress() });
    await Promise.race([progressSeen, delay(20000)]);
    await api.call("GET /v1/jobs/{id}", { params: { id: slowId }, expect: [200] });
    await api.call("GET /v1/jobs/{id}/result", { params: { id: slowId }, expect: [409] });
    const c = await api.call("POST /v1/jobs/{id}/cancel", { params: { id: slowId }, expect: [202] });
    if (c.json && c.json.cancel_requested !== true) fail("cancel running job", "cancel_requested is not true");
    const slowEvents = await stream;
    if (!slowEvents.some((e) => e.name === "progress")) fail("events of the slow job", "no progress event");
    const slowEnd = slowEvents.find((e) => e.name === "end");
    if (slowEnd && slowEnd.data.status !== "cancelled") fail("events of the slow job", `end says ${slowEnd.data.status}`);
    const after = await waitFinished(api, slowId);
    if (after && (after.status !== "cancelled" || after.error?.code !== "cancelled")) {
      fail("cancelled job", `status ${after.status}, error ${JSON.stringify(after.error)}`);
    }
    await api.call("GET /v1/jobs/{id}/result", { params: { id: slowId }, expect: [409] });
  }

  // The sweep that runs.
  if (sweepBId) {
    const done = await waitSweepFinished(api, sweepBId);
    if (done && done.status !== "succeeded") fail(`sweep ${sweepBId}`, `ended ${done.status}`);
    const summary = await api.call("GET /v1/sweeps/{id}/summary", { params: { id: sweepBId }, expect: [200] });
    if (summary.json && summary.json.rows.length !== 2) fail("sweep summary", `${summary.json.rows.length} rows, expected 2`);
    const csvSummary = await api.call("GET /v1/sweeps/{id}/summary", { params: { id: sweepBId }, query: { format: "csv" }, expect: [200] });
    if (csvSummary.status === 200 && !csvSummary.text.startsWith("job_index,job_id,/task/duration_s,")) {
      fail("sweep summary (csv)", `unexpected header: ${csvSummary.text.split("\n")[0]}`);
    }
    await api.call("GET /v1/sweeps/{id}/summary", { params: { id: sweepBId }, headers: { Accept: "text/csv" }, expect: [200] });
    await api.call("GET /v1/sweeps/{id}/summary", { params: { id: sweepBId }, query: { format: "xml" }, expect: [400] });
    const archiveB = await api.call("GET /v1/sweeps/{id}/archive", { params: { id: sweepBId }, raw: true, expect: [200] });
    if (archiveB.status === 200 && !(archiveB.bytes?.[0] === 0x1f && archiveB.bytes?.[1] === 0x8b)) {
      fail("GET /v1/sweeps/{id}/archive", "the body is not gzip (no 1f 8b magic)");
    }
    await api.call("POST /v1/sweeps/{id}/cancel", { params: { id: sweepBId }, expect: [409] });
    const members = await api.call("GET /v1/jobs", { query: { sweep: sweepBId }, expect: [200] });
    if (members.json && members.json.jobs.length !== 2) fail("GET /v1/jobs?sweep=", `${members.json.jobs.length} jobs, expected 2`);
    const member = members.json?.jobs?.[0];
    if (member) await api.call("GET /v1/jobs/{id}", { params: { id: member.id }, expect: [200] });
  }
  const sweeps = await api.call("GET /v1/sweeps", { query: { limit: "1" }, expect: [200] });
  if (typeof sweeps.json?.next_page_token === "string") {
    await api.call("GET /v1/sweeps", { query: { limit: "1", page_token: sweeps.json.next_page_token }, expect: [200] });
  } else if (sweeps.json) {
    fail("GET /v1/sweeps?limit=1", "no next_page_token with two sweeps stored");
  }
  await api.call("GET /v1/sweeps", { query: { schedule: "none" }, expect: [200] });
  await api.call("GET /v1/sweeps", { query: { limit: "0" }, expect: [400] });
  await api.call("GET /v1/sweeps", { query: { page_token: "forged" }, expect: [400] });
  await api.call("GET /v1/sweeps", { query: { colour: "blue" }, expect: [400] });

  // Listing with filters and pages.
  const page1 = await api.call("GET /v1/jobs", { query: { limit: "1" }, expect: [200] });
  const token = page1.json?.next_page_token;
  if (page1.json && typeof token !== "string") fail("GET /v1/jobs?limit=1", "no next_page_token with several jobs stored");
  if (typeof token === "string") await api.call("GET /v1/jobs", { query: { limit: "1", page_token: token }, expect: [200] });
  const filtered = await api.call("GET /v1/jobs", {
    query: { status: "succeeded", name: "openapi check: small job", created_after: "2000-01-01T00:00:00Z",
      created_before: "2999-01-01T00:00:00.000+01:00", sweep: "none", limit: "10" }, expect: [200] });
  if (filtered.json && filtered.json.jobs.length !== 0) fail("GET /v1/jobs (filters)", "sweep=none matched jobs without a sweep");
  const byName = await api.call("GET /v1/jobs", { query: { status: "succeeded", name: "openapi check: small job" }, expect: [200] });
  if (byName.json && !byName.json.jobs.some((j) => j.id === id)) fail("GET /v1/jobs (filters)", `job ${id} not listed by status and name`);
  await api.call("GET /v1/jobs", { query: { status: "bogus" }, expect: [400] });
  await api.call("GET /v1/jobs", { query: { limit: "0" }, expect: [400] });
  await api.call("GET /v1/jobs", { query: { created_after: "yesterday" }, expect: [400] });
  await api.call("GET /v1/jobs", { query: { page_token: "forged" }, expect: [400] });
  await api.call("GET /v1/jobs", { query: { colour: "blue" }, expect: [400] });
}

// ---------------------------------------------------------------------------------------------
// Schedules, on the main daemon's test clock (--clock-file): the scheduler reads the Unix
// seconds in the file and ticks every 100 ms.

const kClockStart = 1893456030; // 2030-01-01T00:00:30Z, a Tuesday
const isoAt = (seconds) => new Date(seconds * 1000).toISOString(); // 2030-01-01T00:05:00.000Z

class TestClock {
  constructor(file) {
    this.file = file;
  }

  // Atomically, so that the daemon never reads a half-written file (it would fall back to the
  // system clock).
  set(seconds) {
    const temporary = `${this.file}.tmp`;
    writeFileSync(temporary, `${seconds}\n`);
    renameSync(temporary, this.file);
    this.seconds = seconds;
  }
}

// Waits until the schedule has at least `count` runs; returns them (newest first).
async function waitRuns(api, id, count, timeoutMs = 10000) {
  const deadline = Date.now() + timeoutMs;
  let runs = [];
  while (Date.now() < deadline) {
    const r = await api.call("GET /v1/schedules/{id}/runs", { params: { id }, expect: [200] });
    runs = r.json?.runs ?? [];
    if (!r.json || runs.length >= count) return runs;
    await sleep(100);
  }
  fail(`schedule ${id}`, `${runs.length} run(s) after ${timeoutMs / 1000} s, expected ${count}`);
  return runs;
}

// JSON text with the keys of every object sorted, to compare documents.
function canonical(value) {
  if (Array.isArray(value)) return `[${value.map(canonical).join(",")}]`;
  if (value && typeof value === "object") {
    return `{${Object.keys(value).sort().map((k) => `${JSON.stringify(k)}:${canonical(value[k])}`).join(",")}}`;
  }
  return JSON.stringify(value);
}

function hasProblem(body, pointer, code, message) {
  return (body?.problems || []).some((p) => p.pointer === pointer && p.code === code &&
    (message === undefined || p.message === message));
}

async function scheduleScenario(api, clock) {
  const unknownId = "nosuchschedule0";
  const t0 = clock.seconds;

  // The example schedules are accepted as they are.
  const exampleDir = join(root, "schemas", "examples", "schedules");
  const exampleFiles = readdirSync(exampleDir).filter((f) => f.endsWith(".json")).sort();
  if (exampleFiles.length === 0) fail("schemas/examples/schedules", "no example schedules");
  for (const f of exampleFiles) {
    const example = JSON.parse(readFileSync(join(exampleDir, f), "utf8"));
    const r = await api.call("POST /v1/schedules", { json: example, expect: [201] });
    if (r.status !== 201 || !r.json) {
      fail(`POST /v1/schedules (${f})`, `the example was refused: ${r.text.slice(0, 300)}`);
      continue;
    }
    if (r.json.target !== ("sweep" in example ? "sweep" : "job")) fail(`POST /v1/schedules (${f})`, `target ${r.json.target}`);
    if (canonical(r.json.description) !== canonical(example)) {
      fail(`POST /v1/schedules (${f})`, "its description is not the example as posted");
    }
    if (example.cron === "0 2 * * *" && example.time_zone === "Europe/Berlin" &&
        r.json.next_fire_at !== "2030-01-01T01:00:00.000Z") {
      fail(`POST /v1/schedules (${f})`, `next_fire_at ${r.json.next_fire_at}, expected 02:00 CET = 01:00Z`);
    }
    await api.call("DELETE /v1/schedules/{id}", { params: { id: r.json.id }, expect: [204] });
  }

  // A nightly sweep in Berlin, created with an Idempotency-Key.
  const nightly = {
    schema: "dlcc.schedule/1",
    name: "openapi check: nightly sweep",
    cron: "0 2 * * *",
    time_zone: "Europe/Berlin",
    concurrency: "forbid",
    missed: "run_once",
    history_limit: 10,
    sweep: smallSweep("openapi check: scheduled sweep"),
  };
  const key = `openapi-check-schedule-${process.pid}-${Date.now()}`;
  const created = await api.call("POST /v1/schedules", { json: nightly,
    headers: { "Idempotency-Key": key, "X-Request-Id": "openapi-check-schedule" }, expect: [201] });
  const nightlyId = created.json?.id;
  if (!nightlyId) throw new Error(`POST /v1/schedules did not create the schedule: ${created.status} ${created.text.slice(0, 300)}`);
  if (created.headers.get("location") !== `/v1/schedules/${nightlyId}`) {
    fail("POST /v1/schedules", `Location ${created.headers.get("location")} is not /v1/schedules/${nightlyId}`);
  }
  const c = created.json;
  if (c.next_fire_at !== "2030-01-01T01:00:00.000Z" || c.last_slot_at !== null || c.target !== "sweep" ||
      c.paused !== false || c.created_at !== isoAt(t0)) {
    fail("POST /v1/schedules", `unexpected timing: ${JSON.stringify({ next: c.next_fire_at, last: c.last_slot_at,
      target: c.target, paused: c.paused, created: c.created_at })}`);
  }
  const replay = await api.call("POST /v1/schedules", { json: nightly, headers: { "Idempotency-Key": key }, expect: [201] });
  if (replay.json && replay.json.id !== nightlyId) fail("POST /v1/schedules (replay)", `a new schedule ${replay.json.id}`);
  if (replay.status === 201 && replay.headers.get("idempotent-replayed") !== "true") {
    fail("POST /v1/schedules (replay)", "no Idempotent-Replayed: true");
  }
  await api.call("POST /v1/schedules", { json: { ...nightly, name: "another schedule" }, headers: { "Idempotency-Key": key }, expect: [409] });

  // A job every five minutes in UTC, with the default policies.
  const every5 = {
    schema: "dlcc.schedule/1",
    name: "openapi check: every five minutes",
    cron: "*/5 * * * *",
    time_zone: "UTC",
    job: smallJob("openapi check: scheduled job"),
  };
  const five = await api.call("POST /v1/schedules", { json: every5, expect: [201] });
  const fiveId = five.json?.id;
  if (five.json && (five.json.next_fire_at !== "2030-01-01T00:05:00.000Z" || five.json.concurrency !== "forbid" ||
      five.json.missed !== "skip" || five.json.history_limit !== 30 || five.json.target !== "job")) {
    fail("POST /v1/schedules (defaults)", JSON.stringify(five.json).slice(0, 300));
  }

  // Invalid schedules: nothing is stored.
  const badCron = await api.call("POST /v1/schedules", { json: { ...every5, cron: "61 * * * *" }, expect: [400] });
  if (badCron.json && !hasProblem(badCron.json, "/cron", "bad_cron", "minute field: 61 out of range 0-59")) {
    fail("POST /v1/schedules (bad cron)", `no bad_cron problem at /cron: ${JSON.stringify(badCron.json.problems)}`);
  }
  const several = await api.call("POST /v1/schedules", {
    json: { ...every5, cron: "0 0 * *", time_zone: "Mars/Olympus", sweep: smallSweep("both") }, expect: [400] });
  if (several.json && !(hasProblem(several.json, "/cron", "bad_cron", "expected 5 fields, got 4") &&
      hasProblem(several.json, "/time_zone", "bad_time_zone") && hasProblem(several.json, "/job", "conflict"))) {
    fail("POST /v1/schedules (several problems)", JSON.stringify(several.json.problems));
  }
  const badJob = smallJob();
  badJob.task.duration_s = -1;
  const badTarget = await api.call("POST /v1/schedules", { json: { ...every5, job: badJob }, expect: [400] });
  if (badTarget.json && !badTarget.json.problems?.some((p) => p.pointer === "/job/task/duration_s")) {
    fail("POST /v1/schedules (bad job)", `no problem at /job/task/duration_s: ${JSON.stringify(badTarget.json.problems)}`);
  }
  const badSweep = smallSweep("bad jobs");
  badSweep.parameters = [{ pointer: "/task/duration_s", values: [1.0, -1.0] }];
  const badSweepTarget = await api.call("POST /v1/schedules", { json: { ...nightly, sweep: badSweep }, expect: [400] });
  if (badSweepTarget.json && !badSweepTarget.json.problems?.some((p) => p.job_index === 1 && p.pointer.startsWith("/sweep/"))) {
    fail("POST /v1/schedules (bad sweep)", `no problem of job 1 under /sweep: ${JSON.stringify(badSweepTarget.json.problems)}`);
  }
  await api.call("POST /v1/schedules", { body: "{ not json", headers: { "Content-Type": "application/json" }, expect: [400] });
  await api.call("POST /v1/schedules", { body: JSON.stringify(every5), headers: { "Content-Type": "text/plain" }, expect: [415] });
  await api.call("POST /v1/schedules", { json: every5, query: { priority: "1" }, expect: [400] });
  await api.call("POST /v1/schedules", { json: every5, query: { colour: "blue" }, expect: [400] });
  await api.call("POST /v1/schedules", { json: every5, headers: { "Idempotency-Key": "has spaces" }, expect: [400] });
  await api.call("POST /v1/schedules", { body: " ".repeat((4 << 20) + 1), headers: { "Content-Type": "application/json" }, expect: [413] });

  // Listing: the two schedules, newest first, in pages.
  const list = await api.call("GET /v1/schedules", { expect: [200] });
  if (list.json && JSON.stringify(list.json.schedules.map((s) => s.id)) !== JSON.stringify([fiveId, nightlyId])) {
    fail("GET /v1/schedules", `listed ${JSON.stringify(list.json.schedules.map((s) => s.id))}, expected [${fiveId}, ${nightlyId}]`);
  }
  const first = await api.call("GET /v1/schedules", { query: { limit: "1" }, expect: [200] });
  const token = first.json?.next_page_token;
  if (first.json && typeof token !== "string") fail("GET /v1/schedules?limit=1", "no next_page_token with two schedules");
  if (typeof token === "string") {
    const second = await api.call("GET /v1/schedules", { query: { limit: "1", page_token: token }, expect: [200] });
    if (second.json && (second.json.schedules[0]?.id !== nightlyId || second.json.next_page_token !== null)) {
      fail("GET /v1/schedules (page 2)", JSON.stringify(second.json).slice(0, 200));
    }
  }
  await api.call("GET /v1/schedules", { query: { limit: "0" }, expect: [400] });
  await api.call("GET /v1/schedules", { query: { page_token: "forged" }, expect: [400] });
  await api.call("GET /v1/schedules", { query: { colour: "blue" }, expect: [400] });

  // One schedule.
  await api.call("GET /v1/schedules/{id}", { params: { id: nightlyId }, expect: [200] });
  await api.call("GET /v1/schedules/{id}", { params: { id: unknownId }, expect: [404] });
  await api.call("GET /v1/schedules/{id}", { params: { id: "Not-An-Id" }, expect: [404] });

  // Changing: pause, refused changes, resume.
  const merge = { "Content-Type": "application/merge-patch+json" };
  const paused = await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, json: { paused: true }, headers: merge, expect: [200] });
  if (paused.json && (paused.json.paused !== true || paused.json.next_fire_at !== null)) {
    fail("PATCH /v1/schedules/{id} (pause)", `paused ${paused.json.paused}, next_fire_at ${paused.json.next_fire_at}`);
  }
  const badPatch = await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, json: { cron: "0 25 * * *" }, expect: [400] });
  if (badPatch.json && !hasProblem(badPatch.json, "/cron", "bad_cron", "hour field: 25 out of range 0-23")) {
    fail("PATCH /v1/schedules/{id} (bad cron)", JSON.stringify(badPatch.json.problems));
  }
  const fixed = await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId },
    json: { schema: "dlcc.schedule/2", colour: "blue" }, headers: merge, expect: [400] });
  if (fixed.json && !(hasProblem(fixed.json, "/schema", "not_changeable") && hasProblem(fixed.json, "/colour", "not_changeable"))) {
    fail("PATCH /v1/schedules/{id} (unknown keys)", JSON.stringify(fixed.json.problems));
  }
  await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, body: "[1]", headers: merge, expect: [400] });
  await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, body: "{ not json", headers: merge, expect: [400] });
  await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, json: { cron: null }, headers: merge, expect: [400] });
  await api.call("PATCH /v1/schedules/{id}", { params: { id: unknownId }, json: { paused: true }, headers: merge, expect: [404] });
  await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, body: JSON.stringify({ paused: false }),
    headers: { "Content-Type": "text/plain" }, expect: [415] });
  await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId }, body: " ".repeat((4 << 20) + 1), headers: merge, expect: [413] });
  const resumed = await api.call("PATCH /v1/schedules/{id}", { params: { id: nightlyId },
    json: { paused: false, history_limit: 5 }, expect: [200] });
  if (resumed.json && (resumed.json.paused !== false || resumed.json.history_limit !== 5 ||
      resumed.json.next_fire_at !== "2030-01-01T01:00:00.000Z" || resumed.json.description.history_limit !== 5)) {
    fail("PATCH /v1/schedules/{id} (resume)", JSON.stringify(resumed.json).slice(0, 300));
  }

  // Run the nightly sweep now.
  const trigger = await api.call("POST /v1/schedules/{id}/trigger", { params: { id: nightlyId }, expect: [201] });
  const run = trigger.json;
  const sweepId = run?.sweep_id;
  if (run && (run.trigger !== "manual" || run.outcome !== "started" || typeof sweepId !== "string" ||
      run.job_id !== null || run.slot_at !== isoAt(t0))) {
    fail("POST /v1/schedules/{id}/trigger", JSON.stringify(run));
  }
  await api.call("POST /v1/schedules/{id}/trigger", { params: { id: unknownId }, expect: [404] });
  if (typeof sweepId === "string") {
    const sweep = await waitSweepFinished(api, sweepId);
    if (sweep && (sweep.status !== "succeeded" || sweep.schedule_id !== nightlyId || !sweep.name.endsWith(` @ ${isoAt(t0)}`))) {
      fail(`scheduled sweep ${sweepId}`, `status ${sweep.status}, schedule_id ${sweep.schedule_id}, name "${sweep.name}"`);
    }
    const bySchedule = await api.call("GET /v1/sweeps", { query: { schedule: nightlyId }, expect: [200] });
    if (bySchedule.json && JSON.stringify(bySchedule.json.sweeps.map((s) => s.id)) !== JSON.stringify([sweepId])) {
      fail("GET /v1/sweeps?schedule=", `listed ${JSON.stringify(bySchedule.json.sweeps.map((s) => s.id))}, expected [${sweepId}]`);
    }
  }
  const runs = await api.call("GET /v1/schedules/{id}/runs", { params: { id: nightlyId }, expect: [200] });
  if (runs.json && (runs.json.runs.length !== 1 || runs.json.runs[0].sweep_id !== sweepId || runs.json.schedule_id !== nightlyId)) {
    fail("GET /v1/schedules/{id}/runs", JSON.stringify(runs.json).slice(0, 300));
  }
  await api.call("GET /v1/schedules/{id}/runs", { params: { id: nightlyId }, query: { limit: "1" }, expect: [200] });
  await api.call("GET /v1/schedules/{id}/runs", { params: { id: nightlyId }, query: { limit: "0" }, expect: [400] });
  await api.call("GET /v1/schedules/{id}/runs", { params: { id: nightlyId }, query: { colour: "blue" }, expect: [400] });
  await api.call("GET /v1/schedules/{id}/runs", { params: { id: unknownId }, expect: [404] });
  const trend = await api.call("GET /v1/schedules/{id}/trend", { params: { id: nightlyId }, expect: [200] });
  const point = trend.json?.runs?.[0];
  if (trend.json && (trend.json.runs.length !== 1 || point.status !== "finished" || point.rows.length !== 2 ||
      typeof point.headline.min_kg !== "number" || !(point.headline.min_kg <= point.headline.max_kg))) {
    fail("GET /v1/schedules/{id}/trend", JSON.stringify(trend.json).slice(0, 400));
  }
  await api.call("GET /v1/schedules/{id}/trend", { params: { id: nightlyId }, query: { colour: "blue" }, expect: [400] });
  await api.call("GET /v1/schedules/{id}/trend", { params: { id: unknownId }, expect: [404] });

  // The clock passes the 00:05 slot: the five-minute schedule fires once (trigger cron); the
  // nightly one (01:00Z) does not.
  if (fiveId) {
    clock.set(t0 - 30 + 305);
    const fired = await waitRuns(api, fiveId, 1);
    const cron = fired[0];
    if (cron && (cron.trigger !== "cron" || cron.outcome !== "started" || cron.slot_at !== "2030-01-01T00:05:00.000Z" ||
        typeof cron.job_id !== "string")) {
      fail("cron run", JSON.stringify(cron));
    }
    const after = await api.call("GET /v1/schedules/{id}", { params: { id: fiveId }, expect: [200] });
    if (after.json && (after.json.last_slot_at !== "2030-01-01T00:05:00.000Z" || after.json.next_fire_at !== "2030-01-01T00:10:00.000Z")) {
      fail("GET /v1/schedules/{id} (after a slot)", `last_slot_at ${after.json.last_slot_at}, next_fire_at ${after.json.next_fire_at}`);
    }
    if (typeof cron?.job_id === "string") {
      const job = await waitFinished(api, cron.job_id);
      if (job && job.status !== "succeeded") fail(`scheduled job ${cron.job_id}`, `ended ${job.status}`);
      const jobTrend = await api.call("GET /v1/schedules/{id}/trend", { params: { id: fiveId }, expect: [200] });
      const p = jobTrend.json?.runs?.[0];
      if (jobTrend.json && (jobTrend.json.runs.length !== 1 || p.status !== "finished" || p.rows.length !== 1 ||
          p.rows[0].status !== "succeeded" || typeof p.headline.mean_kg !== "number")) {
        fail("GET /v1/schedules/{id}/trend (job)", JSON.stringify(jobTrend.json).slice(0, 400));
      }
    }
    await sleep(300); // three more ticks: still exactly one run
    const again = await api.call("GET /v1/schedules/{id}/runs", { params: { id: fiveId }, expect: [200] });
    if (again.json && again.json.runs.length !== 1) fail("cron run", `${again.json.runs.length} runs for one slot`);
    const nightlyRuns = await api.call("GET /v1/schedules/{id}/runs", { params: { id: nightlyId }, expect: [200] });
    if (nightlyRuns.json && nightlyRuns.json.runs.length !== 1) fail("nightly schedule", "fired before its slot");

    // Deleting.
    await api.call("DELETE /v1/schedules/{id}", { params: { id: fiveId }, expect: [204] });
    await api.call("GET /v1/schedules/{id}", { params: { id: fiveId }, expect: [404] });
    await api.call("DELETE /v1/schedules/{id}", { params: { id: fiveId }, expect: [404] });
    await api.call("GET /v1/schedules/{id}/runs", { params: { id: fiveId }, expect: [404] });
  }
  await api.call("DELETE /v1/schedules/{id}", { params: { id: nightlyId }, expect: [204] });
  await api.call("DELETE /v1/schedules/{id}", { params: { id: unknownId }, expect: [404] });
  if (typeof sweepId === "string") {
    const kept = await api.call("GET /v1/sweeps", { query: { schedule: nightlyId }, expect: [200] });
    if (kept.json && kept.json.sweeps.length !== 1) fail("DELETE /v1/schedules/{id}", "the schedule's sweep was not kept");
  }
  const none = await api.call("GET /v1/schedules", { expect: [200] });
  if (none.json && none.json.schedules.length !== 0) fail("GET /v1/schedules (after deleting)", `${none.json.schedules.length} left`);
}

async function authScenario(api, tokens) {
  const bearer = (t) => ({ Authorization: `Bearer ${t}` });
  await api.call("GET /healthz", { expect: [200] });
  await api.call("GET /readyz", { expect: [200] });
  await api.call("GET /metrics", { expect: [401] });
  await api.call("GET /v1/capabilities", { expect: [401] });
  await api.call("GET /v1/capabilities", { headers: bearer("not-a-valid-token-at-all"), expect: [401] });
  const caps = await api.call("GET /v1/capabilities", { headers: bearer(tokens.read), expect: [200] });
  if (caps.json && caps.json.auth !== true) fail("GET /v1/capabilities (auth)", "auth should be true with tokens");
  await api.call("GET /v1/presets", { expect: [401] });
  await api.call("GET /v1/examples", { headers: bearer(tokens.read), expect: [200] });
  await api.call("GET /v1/examples/{name}", { params: { name: "arm2-line" }, expect: [401] });
  await api.call("GET /v1/jobs", { expect: [401] });
  await api.call("GET /v1/jobs/{id}", { params: { id: "nosuchjob0" }, expect: [401] });
  await api.call("GET /v1/jobs/{id}", { params: { id: "nosuchjob0" }, headers: bearer(tokens.read), expect: [404] });
  await api.call("GET /v1/jobs/{id}/events", { params: { id: "nosuchjob0" }, expect: [401] });
  await api.call("GET /v1/jobs/{id}/result", { params: { id: "nosuchjob0" }, expect: [401] });
  await api.call("GET /v1/jobs/{id}/files/{name}", { params: { id: "nosuchjob0", name: "result.json" }, expect: [401] });
  await api.call("GET /v1/jobs/{id}/archive", { params: { id: "nosuchjob0" }, expect: [401] });
  await api.call("POST /v1/jobs", { json: smallJob(), expect: [401] });
  await api.call("POST /v1/jobs", { json: smallJob(), headers: bearer(tokens.read), expect: [403] });
  await api.call("POST /v1/jobs/{id}/cancel", { params: { id: "nosuchjob0" }, headers: bearer(tokens.read), expect: [403] });
  await api.call("POST /v1/jobs/{id}/cancel", { params: { id: "nosuchjob0" }, headers: bearer(tokens.submit), expect: [404] });
  await api.call("POST /v1/jobs/{id}/cancel", { params: { id: "nosuchjob0" }, expect: [401] });
  await api.call("POST /v1/sweeps", { json: smallSweep("x"), expect: [401] });
  await api.call("POST /v1/sweeps", { json: smallSweep("x"), headers: bearer(tokens.read), expect: [403] });
  await api.call("GET /v1/sweeps", { expect: [401] });
  await api.call("GET /v1/sweeps", { headers: bearer(tokens.read), expect: [200] });
  await api.call("GET /v1/sweeps/{id}", { params: { id: "nosuchsweep0" }, expect: [401] });
  await api.call("GET /v1/sweeps/{id}/summary", { params: { id: "nosuchsweep0" }, expect: [401] });
  await api.call("GET /v1/sweeps/{id}/archive", { params: { id: "nosuchsweep0" }, expect: [401] });
  await api.call("POST /v1/sweeps/{id}/cancel", { params: { id: "nosuchsweep0" }, headers: bearer(tokens.read), expect: [403] });
  await api.call("POST /v1/sweeps/{id}/cancel", { params: { id: "nosuchsweep0" }, headers: bearer(tokens.submit), expect: [404] });
  const schedule = { schema: "dlcc.schedule/1", cron: "0 2 * * *", time_zone: "UTC", job: smallJob() };
  const patch = { "Content-Type": "application/merge-patch+json" };
  const none = { id: "nosuchschedule0" };
  await api.call("POST /v1/schedules", { json: schedule, expect: [401] });
  await api.call("POST /v1/schedules", { json: schedule, headers: bearer(tokens.read), expect: [403] });
  await api.call("GET /v1/schedules", { expect: [401] });
  await api.call("GET /v1/schedules", { headers: bearer(tokens.read), expect: [200] });
  await api.call("GET /v1/schedules/{id}", { params: none, expect: [401] });
  await api.call("GET /v1/schedules/{id}", { params: none, headers: bearer(tokens.read), expect: [404] });
  await api.call("PATCH /v1/schedules/{id}", { params: none, json: { paused: true }, headers: patch, expect: [401] });
  await api.call("PATCH /v1/schedules/{id}", { params: none, json: { paused: true }, headers: { ...patch, ...bearer(tokens.read) }, expect: [403] });
  await api.call("PATCH /v1/schedules/{id}", { params: none, json: { paused: true }, headers: { ...patch, ...bearer(tokens.submit) }, expect: [404] });
  await api.call("DELETE /v1/schedules/{id}", { params: none, expect: [401] });
  await api.call("DELETE /v1/schedules/{id}", { params: none, headers: bearer(tokens.read), expect: [403] });
  await api.call("DELETE /v1/schedules/{id}", { params: none, headers: bearer(tokens.submit), expect: [404] });
  await api.call("POST /v1/schedules/{id}/trigger", { params: none, expect: [401] });
  await api.call("POST /v1/schedules/{id}/trigger", { params: none, headers: bearer(tokens.read), expect: [403] });
  await api.call("POST /v1/schedules/{id}/trigger", { params: none, headers: bearer(tokens.submit), expect: [404] });
  await api.call("GET /v1/schedules/{id}/runs", { params: none, expect: [401] });
  await api.call("GET /v1/schedules/{id}/trend", { params: none, expect: [401] });
  await api.call("GET /v1/schedules/{id}/trend", { params: none, headers: bearer(tokens.read), expect: [404] });
}

// ---------------------------------------------------------------------------------------------

async function main() {
  const arg = process.argv[2];
  if (!arg || arg === "-h" || arg === "--help") {
    console.error("usage: node check_openapi.mjs PATH_TO_DLCCD");
    return 2;
  }
  const dlccd = resolve(process.cwd(), arg);
  if (!existsSync(dlccd)) {
    console.error(`check_openapi: no dlccd at ${dlccd}`);
    return 2;
  }

  const scratch = mkdtempSync(join(tmpdir(), "dlcc-openapi-"));
  const daemons = [];
  const onSignal = (signal) => {
    for (const d of daemons) d.proc.kill("SIGTERM");
    rmSync(scratch, { recursive: true, force: true });
    process.exit(signal === "SIGINT" ? 130 : 143);
  };
  process.once("SIGINT", onSignal);
  process.once("SIGTERM", onSignal);

  let ops = new Map();
  let routeCount = 0;
  try {
    const doc = loadDocument();
    const externals = lintDocument(doc);
    ops = documentOperations(doc);
    routeCount = checkRoutes(dlccd, ops, scratch) ?? 0;
    const validators = new Validators(doc, externals);
    validators.compileAll(ops);

    // The main daemon: no auth, one worker.
    const mainDir = join(scratch, "main");
    mkdirSync(mainDir, { recursive: true });
    const clock = new TestClock(join(mainDir, "clock"));
    clock.set(kClockStart);
    const main = new Daemon(dlccd, mainDir, ["--clock-file", clock.file]);
    daemons.push(main);
    const base = await main.waitForPort();
    const mainApi = new Client(doc, ops, validators, base, "");
    await mainScenario(mainApi);
    await scheduleScenario(mainApi, clock);

    // A daemon with tokens: 401 and 403.
    const authDir = join(scratch, "auth");
    const tokens = { read: `read-token-${process.pid}-0123456789`, submit: `submit-token-${process.pid}-0123456789` };
    const config = join(scratch, "auth.toml");
    writeFileSync(config, [
      "[[auth.tokens]]", 'name = "reader"', `token = "${tokens.read}"`, 'role = "read"', "",
      "[[auth.tokens]]", 'name = "submitter"', `token = "${tokens.submit}"`, 'role = "submit"', "",
    ].join("\n"));
    const auth = new Daemon(dlccd, authDir, ["--config", config]);
    daemons.push(auth);
    const authBase = await auth.waitForPort();
    await authScenario(new Client(doc, ops, validators, authBase, "[auth] "), tokens);

    for (const key of ops.keys()) {
      if (!exercised.has(key)) fail(key, "the check never called this operation");
    }
  } catch (err) {
    fail("check_openapi", err.stack || err.message);
  } finally {
    for (const d of daemons) {
      const outcome = await d.stop();
      if (outcome && outcome.code !== 0 && outcome.signal !== "SIGTERM" && outcome.code !== null) {
        fail("shutdown", `dlccd exited with ${JSON.stringify(outcome)} after SIGTERM`);
      }
    }
    if (failures.length) {
      for (const d of daemons) {
        const tail = d.log.join("").split("\n").slice(-30).join("\n");
        if (tail.trim()) console.error(`--- last lines of dlccd's log (${d.dir}):\n${tail}`);
      }
    }
    rmSync(scratch, { recursive: true, force: true });
  }

  const statuses = [...exercised.values()].reduce((n, s) => n + s.size, 0);
  if (failures.length) {
    for (const f of failures) console.error(`FAIL ${f}`);
    console.error(`check_openapi: ${failures.length} failure(s); ${responsesChecked} responses and ${eventsChecked} events checked`);
    return 1;
  }
  console.log(`check_openapi: OK: ${ops.size} operations match ${routeCount} routes; ${responsesChecked} responses ` +
    `(${statuses} operation/status pairs) and ${eventsChecked} events validated against schemas/openapi.yaml`);
  return 0;
}

process.exitCode = await main();
