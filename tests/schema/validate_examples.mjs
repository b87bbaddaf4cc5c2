// Checks schemas/job.schema.json, result.schema.json, sweep.schema.json and schedule.schema.json
// against the examples.
//
//   node tests/schema/validate_examples.mjs                    # the examples
//   node tests/schema/validate_examples.mjs --result a.json b.json   # also result documents
//
// * every schemas/examples/valid/*.json must pass the job schema;
// * every schemas/examples/invalid/NN-short-name.json must be a wrapper
//   {"description", "schema_detects", "expect": [{"pointer", "code"}], "job"};
//   schema_detects true: ajv must reject the job with, for each expected problem, an error at that
//   pointer whose keyword maps to that code; schema_detects false: the job must pass the schema
//   (only the C++ decoder can see the problem);
// * every schemas/examples/sweeps/*.json must pass the sweep schema and every
//   schemas/examples/schedules/*.json the schedule schema;
// * every property in every schema has a description.
// Prints one line per check and ends with "N passed, M failed"; exits 1 on any failure.
//
// ajv points at the object for `required` and `additionalProperties`; the decoder points at the
// key, so those errors are mapped to instancePath + "/" + the (escaped) key.

import Ajv2020 from "ajv/dist/2020.js";
import addFormats from "ajv-formats";
import { readFileSync, readdirSync } from "node:fs";
import { dirname, join, resolve, basename } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "..", "..");
const schemaDir = join(root, "schemas");
const validDir = join(schemaDir, "examples", "valid");
const invalidDir = join(schemaDir, "examples", "invalid");

// The problem codes of docs/JOB_FORMAT.md.
const kCodes = new Set([
  "not_json", "type", "required", "unknown_key", "out_of_range", "enum", "size", "size_mismatch",
  "order", "exclusive", "unknown_joint", "invalid_urdf", "no_support", "unreachable", "not_physical",
  "over_limit", "unsupported", "inconsistent",
]);

// ajv keyword -> the decoder's code for the same problem.
const kKeywordCode = {
  type: "type",
  required: "required",
  additionalProperties: "unknown_key",
  minimum: "out_of_range",
  maximum: "out_of_range",
  exclusiveMinimum: "out_of_range",
  exclusiveMaximum: "out_of_range",
  enum: "enum",
  const: "enum",
  minItems: "size",
  maxItems: "size",
  minLength: "size",
  maxLength: "size",
  minProperties: "size",
  maxProperties: "size",
  uniqueItems: "order",
  oneOf: "exclusive",
  not: "exclusive",
};
// A count above the engine's own limit (the schema's maximum) is the decoder's `over_limit`,
// which names the limit that applies (the server's may be lower).
const kAlsoCode = { maximum: "over_limit", maxItems: "over_limit" };

let passed = 0;
let failed = 0;
function report(ok, label, detail = "") {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? "PASS" : "FAIL"} ${label}${detail ? ": " + detail : ""}`);
}

function readJson(path) {
  return JSON.parse(readFileSync(path, "utf8"));
}

const escapeToken = (s) => String(s).replace(/~/g, "~0").replace(/\//g, "~1");

// The pointer the decoder would use for an ajv error.
function pointerOf(e) {
  if (e.keyword === "required") return `${e.instancePath}/${escapeToken(e.params.missingProperty)}`;
  if (e.keyword === "additionalProperties") {
    return `${e.instancePath}/${escapeToken(e.params.additionalProperty)}`;
  }
  return e.instancePath;
}

function describeErrors(errors) {
  return (errors || [])
    .map((e) => `${pointerOf(e) || '""'} ${e.keyword}(${kKeywordCode[e.keyword] ?? "?"})`)
    .join("; ");
}

// Every subschema under "properties" carries a description (with its unit).
function missingDescriptions(node, path, out) {
  if (Array.isArray(node)) {
    node.forEach((x, i) => missingDescriptions(x, `${path}/${i}`, out));
  } else if (node && typeof node === "object") {
    for (const [k, v] of Object.entries(node)) {
      if (k === "properties" && v && typeof v === "object" && !Array.isArray(v)) {
        for (const [name, sub] of Object.entries(v)) {
          if (typeof sub !== "object" || typeof sub.description !== "string" || !sub.description) {
            out.push(`${path}/properties/${name}`);
          }
        }
      }
      missingDescriptions(v, `${path}/${escapeToken(k)}`, out);
    }
  }
  return out;
}

const ajv = new Ajv2020({ allErrors: true, strict: true });
addFormats(ajv);

let validateJob;
let validateResult;
let validateSweep;
let validateSchedule;
for (const [file, set] of [
  ["job.schema.json", (v) => (validateJob = v)],
  ["result.schema.json", (v) => (validateResult = v)],
  ["sweep.schema.json", (v) => (validateSweep = v)],  // after the job schema it refers to
  ["schedule.schema.json", (v) => (validateSchedule = v)],  // after the job and sweep schemas
]) {
  try {
    const schema = readJson(join(schemaDir, file));
    set(ajv.compile(schema));
    report(true, `compile ${file}`);
    const missing = missingDescriptions(schema, "", []);
    report(missing.length === 0, `descriptions ${file}`,
      missing.length ? `no description at ${missing.join(", ")}` : "");
  } catch (err) {
    report(false, `compile ${file}`, err.message);
  }
}

const jsonFiles = (dir) =>
  readdirSync(dir).filter((f) => f.endsWith(".json")).sort();

if (validateJob) {
  for (const f of jsonFiles(validDir)) {
    const label = `valid/${f}`;
    let job;
    try {
      job = readJson(join(validDir, f));
    } catch (err) {
      report(false, label, `not JSON: ${err.message}`);
      continue;
    }
    const ok = validateJob(job);
    report(ok, label, ok ? "" : describeErrors(validateJob.errors));
  }

  const kWrapperKeys = ["description", "schema_detects", "expect", "job"];
  for (const f of jsonFiles(invalidDir)) {
    const label = `invalid/${f}`;
    let w;
    try {
      w = readJson(join(invalidDir, f));
    } catch (err) {
      report(false, label, `not JSON: ${err.message}`);
      continue;
    }
    const wrapperProblems = [];
    if (!/^\d{2}-[a-z0-9]+(-[a-z0-9]+)*\.json$/.test(f)) {
      wrapperProblems.push("name is not NN-short-name.json");
    }
    if (!w || typeof w !== "object" || Array.isArray(w)) {
      wrapperProblems.push("not an object");
    } else {
      for (const k of Object.keys(w)) {
        if (!kWrapperKeys.includes(k)) wrapperProblems.push(`unknown key ${k}`);
      }
      for (const k of kWrapperKeys) if (!(k in w)) wrapperProblems.push(`missing ${k}`);
      if (typeof w.description !== "string" || !w.description) {
        wrapperProblems.push("description must be a non-empty string");
      }
      if (typeof w.schema_detects !== "boolean") wrapperProblems.push("schema_detects must be a boolean");
      if (!Array.isArray(w.expect) || w.expect.length === 0) {
        wrapperProblems.push("expect must be a non-empty array");
      } else {
        w.expect.forEach((e, i) => {
          if (!e || typeof e !== "object" || Array.isArray(e)) {
            wrapperProblems.push(`expect[${i}] must be an object`);
            return;
          }
          for (const k of Object.keys(e)) {
            if (k !== "pointer" && k !== "code") wrapperProblems.push(`expect[${i}] unknown key ${k}`);
          }
          if (typeof e.pointer !== "string" || !(e.pointer === "" || e.pointer.startsWith("/"))) {
            wrapperProblems.push(`expect[${i}].pointer must be an RFC 6901 pointer`);
          }
          if (!kCodes.has(e.code)) wrapperProblems.push(`expect[${i}].code ${e.code} is not a known code`);
        });
      }
    }
    if (wrapperProblems.length) {
      report(false, label, `wrapper: ${wrapperProblems.join("; ")}`);
      continue;
    }

    const ok = validateJob(w.job);
    const errors = validateJob.errors || [];
    if (!w.schema_detects) {
      report(ok, label, ok ? "schema-valid, decoder-only" :
        `schema_detects is false but the schema rejects it: ${describeErrors(errors)}`);
      continue;
    }
    if (ok) {
      report(false, label, "schema_detects is true but the schema accepts the job");
      continue;
    }
    const missing = w.expect.filter(
      (x) => !errors.some((e) => pointerOf(e) === x.pointer && (kKeywordCode[e.keyword] === x.code || kAlsoCode[e.keyword] === x.code)));
    report(missing.length === 0, label,
      missing.length
        ? `no ajv error for ${missing.map((x) => `${x.pointer || '""'} ${x.code}`).join(", ")}; ajv: ${describeErrors(errors)}`
        : `rejected at ${w.expect.map((x) => `${x.pointer} ${x.code}`).join(", ")}`);
  }
}

// Optional: --result FILE... validates result documents.
const argv = process.argv.slice(2);
const at = argv.indexOf("--result");
if (at >= 0) {
  const files = argv.slice(at + 1);
  if (files.length === 0) report(false, "--result", "no files given");
  for (const f of files) {
    const label = `result ${basename(f)}`;
    if (!validateResult) {
      report(false, label, "result schema did not compile");
      continue;
    }
    let doc;
    try {
      doc = readJson(resolve(process.cwd(), f));
    } catch (err) {
      report(false, label, `cannot read JSON: ${err.message}`);
      continue;
    }
    const ok = validateResult(doc);
    report(ok, label, ok ? "" : describeErrors(validateResult.errors));
  }
}

// Sweeps: every schemas/examples/sweeps/*.json passes the sweep schema.
const sweepDir = join(schemaDir, "examples", "sweeps");
for (const f of jsonFiles(sweepDir)) {
  const label = `sweeps/${f}`;
  if (!validateSweep) {
    report(false, label, "sweep schema did not compile");
    continue;
  }
  const ok = validateSweep(readJson(join(sweepDir, f)));
  report(ok, label, ok ? "" : describeErrors(validateSweep.errors));
}

// Schedules: every schemas/examples/schedules/*.json passes the schedule schema.
const scheduleDir = join(schemaDir, "examples", "schedules");
const scheduleFiles = jsonFiles(scheduleDir);
report(scheduleFiles.length > 0, "schedules/", scheduleFiles.length ? "" : "no example schedules");
for (const f of scheduleFiles) {
  const label = `schedules/${f}`;
  if (!validateSchedule) {
    report(false, label, "schedule schema did not compile");
    continue;
  }
  let schedule;
  try {
    schedule = readJson(join(scheduleDir, f));
  } catch (err) {
    report(false, label, `not JSON: ${err.message}`);
    continue;
  }
  const ok = validateSchedule(schedule);
  report(ok, label, ok ? "" : describeErrors(validateSchedule.errors));
}

console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
