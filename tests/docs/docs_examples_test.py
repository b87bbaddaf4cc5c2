#!/usr/bin/env python3
"""Every example in the project's Markdown is run, or says why it is not (issue 21).

The README and docs/ show commands, job descriptions and the output they give. This test reads
every fenced block of every Markdown file the repository ships (node_modules and build trees
left out) and hands each to exactly one check below:

* a **run** check executes the block as a user would, against a real dlccd on a free port with a
  temporary data directory (``localhost:8080`` in a block means that daemon), and compares what
  comes out with what the docs say: the paper table line by line, the README's result excerpt
  value by value, the invalid-job problem list, the ID a ``--wait`` submission prints alone on
  stdout, the archive's members;
* a **compare** check holds a JSON block against the file it shows (an abbreviated block, with
  ``"..."`` keys, must agree on every key it shows);
* a **where** check names the test or script that runs the block already (ctest, .ci/run, the
  build) and checks that it really contains the command shown.

A block no check claims fails the test, and so does a check whose block is gone: docs and test
cannot drift apart silently. Counts the docs state ("84 invalid") are checked against the tree.

Usage: docs_examples_test.py --dlccd build/server/dlccd --cli build/clients/cli/dlcc [-v]
Python 3 standard library only; about a minute on two cores.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tarfile
import tempfile
import unittest
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "reliability"))
import harness  # noqa: E402

SKIPPED_DIRS = {"node_modules", ".git", "out", "dlcc-data"}


@dataclass
class Block:
    file: str  # relative to the repository
    line: int  # of the opening fence
    lang: str
    text: str

    def where(self) -> str:
        return f"{self.file}:{self.line}"


def markdown_files() -> List[Path]:
    out = []
    for root, dirs, files in os.walk(REPO):
        dirs[:] = [d for d in dirs if d not in SKIPPED_DIRS and not d.startswith("build")]
        out += [Path(root) / f for f in files if f.endswith(".md")]
    return sorted(out)


def fenced_blocks(path: Path) -> List[Block]:
    blocks: List[Block] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        m = re.match(r"^(\s*)```(\w*)\s*$", lines[i])
        if not m:
            i += 1
            continue
        start, lang, body = i + 1, m.group(2), []
        i += 1
        while i < len(lines) and not re.match(r"^\s*```\s*$", lines[i]):
            body.append(lines[i])
            i += 1
        i += 1
        blocks.append(Block(str(path.relative_to(REPO)), start, lang, "\n".join(body) + "\n"))
    return blocks


def shell_statements(text: str) -> List[str]:
    """The block's statements as bash reads them: comment lines dropped, a statement continued
    over lines by a trailing backslash or an open quote joined into one. Comments after a
    statement stay (bash ignores them), and quotes inside them do not count."""
    out: List[str] = []
    pending = ""
    quote = ""  # the quote open at the end of the text so far
    for line in text.splitlines():
        if not pending and (not line.strip() or line.lstrip().startswith("#")):
            continue
        pending = f"{pending}\n{line}" if pending else line
        previous = " "
        for ch in line:
            if quote:
                if ch == quote:
                    quote = ""
            elif ch in "'\"":
                quote = ch
            elif ch == "#" and previous.isspace():
                break
            previous = ch
        if quote or pending.endswith("\\"):
            continue
        out.append(pending)
        pending = ""
    if pending:
        out.append(pending)
    return out


def loose_json(text: str) -> Any:
    """A JSON excerpt as the docs print it: ``...`` stands for left-out members or elements."""
    t = re.sub(r'"\.\.\.":\s*"[^"]*"\s*,?', "", text)  # "...": "a whole job description"
    t = re.sub(r",\s*\.\.\.", "", t)  # , ...
    t = re.sub(r"\.\.\.\s*,?", "", t)  # ... at the start of a list or an object
    t = re.sub(r",(\s*[}\]])", r"\1", t)  # the commas those leave
    return json.loads(t)


def numbers_close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 + 1e-9 * max(abs(a), abs(b))


def excerpt_differences(shown: Any, actual: Any, where: str = "") -> List[str]:
    """Where the excerpt ``shown`` says something ``actual`` does not: every key it shows must be
    there with the same value (numbers to 1e-9 relative); a list shown shorter than the actual
    one is a prefix (its ``...`` was dropped)."""
    if isinstance(shown, dict):
        if not isinstance(actual, dict):
            return [f"{where}: an object in the docs, {type(actual).__name__} in fact"]
        out: List[str] = []
        for key, value in shown.items():
            if key not in actual:
                out.append(f"{where}/{key}: shown in the docs, not in the output")
            else:
                out += excerpt_differences(value, actual[key], f"{where}/{key}")
        return out
    if isinstance(shown, list):
        if not isinstance(actual, list) or len(actual) < len(shown):
            return [f"{where}: a list of {len(shown)} in the docs, {actual!r:.80} in fact"]
        out = []
        for i, value in enumerate(shown):
            out += excerpt_differences(value, actual[i], f"{where}/{i}")
        return out
    if isinstance(shown, bool) or shown is None or isinstance(shown, str):
        return [] if shown == actual else [f"{where}: {shown!r} in the docs, {actual!r} in fact"]
    if isinstance(actual, (int, float)) and not isinstance(actual, bool):
        if numbers_close(float(shown), float(actual)):
            return []
        # a number the docs print rounded (42.34 for 42.34375691148801) matches its rounding
        decimals = len(repr(shown).split(".")[1]) if isinstance(shown, float) and "e" not in repr(shown) else None
        if decimals is not None and decimals <= 6 and round(float(actual), decimals) == shown:
            return []
    return [f"{where}: {shown!r} in the docs, {actual!r} in fact"]


# ------------------------------------------------------------------------------ the sandbox


class Sandbox:
    """A folder laid out like the repository (``schemas``, ``clients``, ``deploy``, ``build``
    linked) where blocks run, so that files they write (job.tar.gz, results/) stay in it, and
    the dlccd that ``localhost:8080`` stands for."""

    def __init__(self) -> None:
        self.dir = Path(tempfile.mkdtemp(prefix="dlcc-docs-"))
        cli = Path(os.environ["DLCC_CLI"]).resolve()
        dlccd = Path(harness.dlccd_path())
        build = self.dir / "build"
        (build / "clients" / "cli").mkdir(parents=True)
        (build / "server").mkdir(parents=True)
        (build / "clients" / "cli" / "dlcc").symlink_to(cli)
        (build / "server" / "dlccd").symlink_to(dlccd)
        for name in ("schemas", "clients", "deploy", "docs", "tests", "engine"):
            (self.dir / name).symlink_to(REPO / name)
        root = self.dir / "daemon"
        root.mkdir()
        self.daemon = harness.Daemon(root=root).start()
        self.url = f"http://127.0.0.1:{self.daemon.port}"

    def close(self) -> None:
        self.daemon.close()
        shutil.rmtree(self.dir, ignore_errors=True)

    def localize(self, command: str) -> str:
        for host in ("localhost:8080", "127.0.0.1:8080"):
            command = command.replace(host, f"127.0.0.1:{self.daemon.port}")
        return command

    def run(self, command: str, timeout: float = 300) -> subprocess.CompletedProcess:
        env = dict(os.environ, DLCC_URL=self.url, PYTHONPATH=str(REPO / "clients" / "python"))
        env.pop("DLCC_TOKEN", None)
        return subprocess.run(["bash", "-c", self.localize(command)], cwd=self.dir, env=env,
                              capture_output=True, text=True, timeout=timeout)


SANDBOX: Optional[Sandbox] = None
OUTPUTS: Dict[str, str] = {}  # what earlier run checks printed, by name


def sandbox() -> Sandbox:
    global SANDBOX
    if SANDBOX is None:
        SANDBOX = Sandbox()
    return SANDBOX


def run_ok(test: unittest.TestCase, block: Block, command: str, timeout: float = 300) -> str:
    done = sandbox().run(command, timeout)
    test.assertEqual(done.returncode, 0, f"{block.where()}: `{command}` exited {done.returncode}\n"
                                         f"stdout: {done.stdout[-2000:]}\nstderr: {done.stderr[-2000:]}")
    return done.stdout


# ------------------------------------------------------------------------------ the checks


@dataclass
class Check:
    file: str
    needle: str  # a text only this block of the file contains
    how: str  # "run", "compare" or "where": see the module's docstring
    fn: Callable[[unittest.TestCase, Block], None]
    order: int = 0  # run checks in this order (outputs feed later checks)


CHECKS: List[Check] = []


def check(file: str, needle: str, how: str, order: int = 100):
    def wrap(fn: Callable[[unittest.TestCase, Block], None]):
        CHECKS.append(Check(file, needle, how, fn, order))
        return fn
    return wrap


def file_contains(test: unittest.TestCase, block: Block, path: str, *texts: str) -> None:
    content = (REPO / path).read_text(encoding="utf-8")
    squashed = re.sub(r"\s+", " ", content)
    for text in texts:
        test.assertIn(re.sub(r"\s+", " ", text), squashed,
                      f"{block.where()} says `{text}` is run by {path}, which does not contain it")


# README.md ---------------------------------------------------------------------------------

@check("README.md", "deploy/quickstart.sh", "where", order=0)
def readme_setup(test: unittest.TestCase, block: Block) -> None:
    # The two set-up commands themselves: .ci/run runs deploy/test.sh (this very suite); the
    # quickstart's parts are checked separately: its paper table below, its dlccd everywhere.
    file_contains(test, block, ".ci/run", "deploy/test.sh")
    file_contains(test, block, "deploy/quickstart.sh", "deploy/setup-debian.sh", "deploy/build.sh",
                  "deploy/paper_table.sh", "build/server/dlccd")


@check("README.md", "biped10-line-walking       0.4173", "run", order=1)
def readme_paper_table(test: unittest.TestCase, block: Block) -> None:
    # deploy/paper_table.sh, which the quickstart prints, gives these lines exactly.
    out = run_ok(test, block, f"DLCC_PAPER_OUT={shlex.quote(str(sandbox().dir / 'out'))} deploy/paper_table.sh")
    printed = [" ".join(l.split()) for l in out.splitlines()]
    for line in block.text.strip().splitlines():
        test.assertIn(" ".join(line.split()), printed, f"{block.where()}: the paper table line "
                                                       f"`{line}` is not what deploy/paper_table.sh prints:\n{out}")


@check("README.md", '"name": "biped10 line task"', "compare")
def readme_job(test: unittest.TestCase, block: Block) -> None:
    shipped = json.loads((REPO / "schemas/examples/valid/biped10-line.json").read_text())
    test.assertEqual(json.loads(block.text), shipped,
                     f"{block.where()}: the README's job is not schemas/examples/valid/biped10-line.json")


@check("README.md", '"payload": { "com_offset_m": [0, 0, 0.03]', "compare")
def readme_ur5_excerpt(test: unittest.TestCase, block: Block) -> None:
    shipped = json.loads((REPO / "schemas/examples/valid/ur5-tray-level.json").read_text())
    test.assertEqual(excerpt_differences(loose_json("{" + block.text + "}"), shipped), [],
                     f"{block.where()}: not what schemas/examples/valid/ur5-tray-level.json says")


@check("README.md", "solve schemas/examples/valid/biped10-line.json --no-series", "run", order=2)
def readme_solve(test: unittest.TestCase, block: Block) -> None:
    OUTPUTS["solve"] = run_ok(test, block, block.text.strip())


@check("README.md", '"schema": "dlcc.result/1"', "compare", order=3)
def readme_result(test: unittest.TestCase, block: Block) -> None:
    test.assertIn("solve", OUTPUTS, "the solve block did not run first")
    diffs = excerpt_differences(loose_json(block.text), json.loads(OUTPUTS["solve"]))
    test.assertEqual(diffs, [], f"{block.where()}: the README's result excerpt is not what "
                                f"`dlcc solve` prints")


@check("README.md", '"duration_s":-1}}', "run", order=4)
def readme_invalid_job(test: unittest.TestCase, block: Block) -> None:
    done = sandbox().run(block.text.strip(), 60)
    test.assertEqual(done.returncode, 2, f"{block.where()}: an invalid job exits 2, got {done.returncode}")
    OUTPUTS["invalid"] = done.stderr


@check("README.md", '"type": "https://dlcc.dev/problems/invalid-job"', "compare", order=5)
def readme_problem(test: unittest.TestCase, block: Block) -> None:
    test.assertIn("invalid", OUTPUTS, "the invalid-job block did not run first")
    test.assertEqual(json.loads(OUTPUTS["invalid"]), json.loads(block.text),
                     f"{block.where()}: the problem document is not what `dlcc solve -` prints")


@check("README.md", "curl -s localhost:8080/v1/examples", "run", order=6)
def readme_curl(test: unittest.TestCase, block: Block) -> None:
    job_id = None
    for command in shell_statements(block.text):
        if job_id:
            command = command.replace("j3f0c...", job_id)
        timeout = 600 if "/events" in command else 30
        out = run_ok(test, block, command, timeout)
        if "--data @" in command:
            submitted = json.loads(out)
            test.assertEqual(submitted["status"], "queued", out)
            job_id = submitted["id"]
        elif command.rstrip().endswith("/v1/examples"):
            test.assertIn("biped10-line", out)
        elif "/events" in command:
            test.assertIn("event: end", out, f"{block.where()}: the event stream ended without its end event")
        elif command.rstrip().endswith("/result"):
            test.assertIn("summary", json.loads(out))
        elif "/archive" in command:
            with tarfile.open(sandbox().dir / "job.tar.gz") as archive:
                names = {Path(n).name for n in archive.getnames()}
            test.assertTrue({"job.json", "result.json"} <= names, names)
        elif "/cancel" in command:
            # The job has ended by now: a clear answer, at once, not a 10 s hang.
            answer = json.loads(out)
            test.assertTrue("status" in answer or "title" in answer, out)
        elif "/v1/jobs?" in command:
            test.assertIn(job_id, [j["id"] for j in json.loads(out)["jobs"]])
    test.assertIsNotNone(job_id, "the curl block submits no job")


@check("README.md", "# 1. The dlcc CLI", "run", order=7)
def readme_clients(test: unittest.TestCase, block: Block) -> None:
    job_id = sweep_id = None
    for command in shell_statements(block.text):
        if re.search(r"\bID\b", command):
            test.assertTrue(job_id and sweep_id if "sweep" in command else job_id, command)
            command = re.sub(r"\bID\b", sweep_id if "sweep" in command else job_id, command)
        out = run_ok(test, block, command, 900)
        if re.search(r"dlcc (sweep )?submit .* --wait", command):
            # stdout holds the id and the final status only; progress went to stderr
            first = out.split()[0] if out.split() else ""
            test.assertRegex(first, r"^[js][0-9a-z]+$", f"{block.where()}: `{command}` printed {out!r}")
            test.assertNotRegex(out, r"(?m)^\s*(start|LP|phase)\b", f"progress on stdout: {out!r}")
            if "sweep" in command:
                sweep_id = first
            else:
                job_id = first
        if "sweep summary" in command:
            test.assertGreaterEqual(len(out.splitlines()), 13, f"a 12-job sweep's table: {out}")
        if "paper_tasks.py" in command:
            test.assertIn("biped10", out)
        if "from dlcc_client import" in command:
            test.assertIn("headline", out)


# docs/JOB_FORMAT.md ------------------------------------------------------------------------

@check("docs/JOB_FORMAT.md", '"name": "paper line task"', "run")
def job_format_job(test: unittest.TestCase, block: Block) -> None:
    # The job in the format's introduction is accepted and solves (its given path, quickly).
    job = json.loads(block.text)
    job["solver"] = {"enabled": False}
    path = sandbox().dir / "job-format-example.json"
    path.write_text(json.dumps(job))
    out = json.loads(run_ok(test, block, f"build/clients/cli/dlcc solve {path} --no-series"))
    test.assertGreater(out["given_path"]["dlcc_kg"], 0)


# docs/SWEEPS_AND_SCHEDULES.md --------------------------------------------------------------

@check("docs/SWEEPS_AND_SCHEDULES.md", '"combine": "product"', "compare")
def sweeps_sweep(test: unittest.TestCase, block: Block) -> None:
    shipped = json.loads((REPO / "schemas/examples/sweeps/planar-chain-grid.json").read_text())
    shown = loose_json(block.text)
    shown.get("template", {}).pop("...", None)
    test.assertEqual(excerpt_differences(shown, shipped), [],
                     f"{block.where()}: not schemas/examples/sweeps/planar-chain-grid.json")


@check("docs/SWEEPS_AND_SCHEDULES.md", '"schema": "dlcc.schedule/1"', "compare")
def sweeps_schedule(test: unittest.TestCase, block: Block) -> None:
    shipped = json.loads((REPO / "schemas/examples/schedules/nightly-biped-durations.json").read_text())
    test.assertEqual(excerpt_differences(loose_json(block.text), shipped), [],
                     f"{block.where()}: not schemas/examples/schedules/nightly-biped-durations.json")


# docs/OPERATIONS.md ------------------------------------------------------------------------

@check("docs/OPERATIONS.md", '".backup /backup/dlcc.sqlite3"', "run", order=20)
def operations_backup(test: unittest.TestCase, block: Block) -> None:
    # The backup, on the sandbox daemon's live data directory (jobs in it by now).
    box = sandbox()
    backup = box.dir / "backup"
    backup.mkdir()
    data = box.daemon.data_dir
    test.assertTrue((data / "dlcc.sqlite3").exists(), f"no dlcc.sqlite3 in {data}")
    for command in shell_statements(block.text):
        run_ok(test, block, command.replace("/var/lib/dlcc", str(data)).replace("/backup/", f"{backup}/"))
    import sqlite3
    with sqlite3.connect(backup / "dlcc.sqlite3") as db:
        jobs = db.execute("select count(*) from jobs").fetchone()[0]
    test.assertGreater(jobs, 0, "the backup holds no jobs")
    test.assertTrue((backup / "results").is_dir())


# docs/RELIABILITY.md -----------------------------------------------------------------------

def ran_by(file: str, needle: str, path: str, *texts: str) -> None:
    """The block with ``needle`` in ``file`` is run by ``path``, which contains ``texts``."""
    check(file, needle, "where")(lambda test, block: file_contains(test, block, path, *texts))


ran_by("docs/RELIABILITY.md", "deploy/sanitizers.sh            # asan", ".ci/run", "deploy/sanitizers.sh")
ran_by("docs/RELIABILITY.md", "-DDLCC_BUILD_FUZZERS=ON", "deploy/sanitizers.sh", "-DDLCC_BUILD_FUZZERS=ON",
       "fuzz_job_decoder", "tests/fuzz/run.sh")
ran_by("docs/RELIABILITY.md", "-DDLCC_SANITIZE_THREAD=ON", "deploy/sanitizers.sh", "-DDLCC_SANITIZE_THREAD=ON")
ran_by("docs/RELIABILITY.md", "kill9_trials.py --dlccd", "tests/reliability/CMakeLists.txt", "kill9_trials.py",
       "--trials 20", "load_test.py", "--jobs 10000 --clients 16", "faults_test.py")


# docs/PERFORMANCE.md: benchmark commands, run by hand (they take minutes to hours); the test
# checks that the build made every program they name, so the commands at least start.

def benchmark_programs(test: unittest.TestCase, block: Block) -> None:
    build = Path(os.environ["DLCC_CLI"]).resolve().parents[2]
    for program in re.findall(r"build/(\S+)", block.text):
        test.assertTrue((build / program).exists(), f"{block.where()}: {program} is not built")
    for script in re.findall(r"^(tests/\S+\.py)", block.text, re.M):
        test.assertTrue(os.access(REPO / script, os.X_OK), f"{block.where()}: {script}")


for needle in ("build/tests/engine_bench", "build/tests/ilp_bench\n", "build/tests/robustness_corpus 11",
               "tests/bench/throughput_bench.py --jobs 1000", "ur5-tray-level.json --out"):
    check("docs/PERFORMANCE.md", needle, "where")(benchmark_programs)


# clients/python/README.md ------------------------------------------------------------------

@check("clients/python/README.md", "pip install --no-build-isolation", "where")
def python_install(test: unittest.TestCase, block: Block) -> None:
    # Installing changes the machine's Python; the checks below import the client from the
    # source tree (PYTHONPATH), and the package metadata pip reads must be there.
    test.assertTrue((REPO / "clients/python/pyproject.toml").exists())


@check("clients/python/README.md", "export PYTHONPATH=$PWD/clients/python", "run")
def python_path(test: unittest.TestCase, block: Block) -> None:
    run_ok(test, block, block.text.strip() + " && python3 -c 'import dlcc_client'")


@check("clients/python/README.md", "from dlcc_client import Client, InvalidInput, JobFailed", "run", order=8)
def python_example(test: unittest.TestCase, block: Block) -> None:
    path = sandbox().dir / "python_example.py"
    path.write_text(sandbox().localize(block.text))
    out = run_ok(test, block, f"python3 {path}", 600)
    test.assertTrue(list((sandbox().dir / "results").glob("dlcc-*.tar.gz")), "no archive in results/")
    test.assertRegex(out, r"\d+\.\d+ \d+\.\d+\s*$", out)


@check("clients/python/README.md", "paper_tasks.py --url http://127.0.0.1:8080", "run", order=9)
def python_paper_tasks(test: unittest.TestCase, block: Block) -> None:
    out = run_ok(test, block, block.text.strip(), 900)
    test.assertIn("biped10", out)


@check("clients/python/README.md", "400 invalid-job: the job description is invalid", "run")
def python_error_text(test: unittest.TestCase, block: Block) -> None:
    # The error as the client prints it, for a job with those two mistakes.
    script = (
        "import dlcc_client\n"
        "c = dlcc_client.Client()\n"
        "job = c.example('arm2-line'); job['task']['duration_s'] = -1; job['given_path'] = {'samples': 1}\n"
        "try:\n    c.submit(job)\nexcept dlcc_client.InvalidInput as e:\n    print(e)\n")
    path = sandbox().dir / "python_error.py"
    path.write_text(script)
    out = run_ok(test, block, f"python3 {path}")
    shown = [l.strip() for l in block.text.strip().splitlines()]
    got = [l.strip() for l in out.strip().splitlines()]
    test.assertEqual(len(got), len(shown), out)
    # "..." in the docs stands for text left out, "[request ...]" for the request's own id
    pattern = re.escape(re.sub(r"\[request [^\]]*\]", "[request ...]", shown[0])).replace(re.escape("..."), ".*")
    test.assertRegex(got[0], f"^{pattern}$")
    test.assertEqual(got[1:], shown[1:])


ran_by("clients/python/README.md", "python3 -m unittest discover -s clients/python/tests", "tests/CMakeLists.txt",
       "-m unittest discover -s ${PROJECT_SOURCE_DIR}/clients/python/tests")


# clients/dashboard/README.md ---------------------------------------------------------------

@check("clients/dashboard/README.md", "node build.mjs --out DIR --check", "where")
def dashboard_build(test: unittest.TestCase, block: Block) -> None:
    # The build runs build.mjs (the top-level CMakeLists.txt); --check is the drift check it offers.
    file_contains(test, block, "CMakeLists.txt", "${NODE} build.mjs --out ${DLCC_DASHBOARD_DIST}")
    file_contains(test, block, "clients/dashboard/build.mjs", "--check")


ran_by("clients/dashboard/README.md", '<script id="dlcc-data"', "clients/dashboard/src/report.html",
       '<script id="dlcc-data" type="application/json">@DLCC_DATA@</script>')
ran_by("clients/dashboard/README.md", "node test/dashboard.test.mjs", "tests/CMakeLists.txt",
       "clients/dashboard/test/dashboard.test.mjs")


# ------------------------------------------------------------------------------ the test


class DocsExamples(unittest.TestCase):
    def test_every_block_is_claimed_by_exactly_one_check(self) -> None:
        blocks = [b for f in markdown_files() for b in fenced_blocks(f)]
        self.assertGreater(len(blocks), 30, "found almost no Markdown blocks: wrong folder?")
        claimed = {id(c): 0 for c in CHECKS}
        for b in blocks:
            owners = [c for c in CHECKS if c.file == b.file and c.needle in b.text]
            self.assertEqual(len(owners), 1, f"{b.where()} ({b.lang or 'plain'} block starting "
                                             f"{b.text[:60]!r}) is claimed by {len(owners)} checks: "
                                             "add a check to tests/docs/docs_examples_test.py")
            claimed[id(owners[0])] += 1
        for c in CHECKS:
            self.assertEqual(claimed[id(c)], 1, f"the check for `{c.needle}` in {c.file} finds "
                                                f"{claimed[id(c)]} blocks: the docs changed")

    def test_every_block_runs_or_matches(self) -> None:
        blocks = [b for f in markdown_files() for b in fenced_blocks(f)]
        for c in sorted(CHECKS, key=lambda c: c.order):
            for b in blocks:
                if c.file == b.file and c.needle in b.text:
                    with self.subTest(block=b.where(), how=c.how):
                        c.fn(self, b)

    def test_the_example_that_spells_out_every_solver_key_does(self) -> None:
        # docs/JOB_FORMAT.md: "arm2-line-solver-options.json spells out every key" of `solver`
        # and `discretization`: each key of those tables is in the example.
        text = (REPO / "docs/JOB_FORMAT.md").read_text(encoding="utf-8")
        self.assertIn("`schemas/examples/valid/arm2-line-solver-options.json` spells out every key", text)
        example = json.loads((REPO / "schemas/examples/valid/arm2-line-solver-options.json").read_text())
        for section in ("discretization", "solver"):
            body = text[text.index(f"## `{section}`"):]
            body = body[:body.index("\n## ", 5)]
            keys = re.findall(r"^\| `([a-z_]+)` \|", body, re.M)
            self.assertTrue(keys, section)
            missing = [k for k in keys if k not in example.get(section, {})]
            self.assertEqual(missing, [], f"keys of `{section}` in JOB_FORMAT.md that the example leaves out")

    def test_counts_the_docs_state_are_the_tree_s(self) -> None:
        invalid = len(list((REPO / "schemas/examples/invalid").glob("*.json")))
        for f in markdown_files():
            text = f.read_text(encoding="utf-8")
            for m in re.finditer(r"(\d+) invalid (?:ones|examples|jobs)", text):
                self.assertEqual(int(m.group(1)), invalid,
                                 f"{f.relative_to(REPO)} says {m.group(0)!r}; schemas/examples/invalid has {invalid}")


def tearDownModule() -> None:
    if SANDBOX is not None:
        SANDBOX.close()


if __name__ == "__main__":
    argv = harness.take_binary_args(sys.argv)
    if not os.environ.get("DLCC_CLI"):
        raise SystemExit("pass --cli PATH (build/clients/cli/dlcc)")
    unittest.main(argv=argv)
