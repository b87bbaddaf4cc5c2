"""Tests of dlcc_client against real dlccd daemons (and a scripted stub for retries).

Run from the repository root:

    DLCCD=build/server/dlccd python3 -m unittest discover -s clients/python/tests -v

Without DLCCD the daemon tests are skipped (the stub and offline tests still run). Each daemon
runs on a temporary data directory and a free port (``--listen 127.0.0.1:0 --port-file``) and
is stopped with SIGTERM at the end.
"""

from __future__ import annotations

import copy
import datetime as dt
import http.server
import io
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
import unittest
import uuid
from pathlib import Path
from typing import Any, Dict, List, Optional
from unittest import mock

TESTS = Path(__file__).resolve().parent
CLIENT_ROOT = TESTS.parent
REPO = CLIENT_ROOT.parent.parent
sys.path.insert(0, str(CLIENT_ROOT))

import dlcc_client  # noqa: E402
from dlcc_client import (  # noqa: E402
    Client,
    Conflict,
    ConnectionFailed,
    DlccError,
    Forbidden,
    HttpError,
    InvalidInput,
    JobFailed,
    NotFound,
    QueueFull,
    ServerError,
    Unauthorized,
    WaitTimeout,
)
from dlcc_client import client as client_module  # noqa: E402

DLCCD = os.environ.get("DLCCD")
SKIP_REASON = (
    "DLCCD is not set: set it to the path of a built daemon to run the tests against a real "
    "dlccd, e.g. DLCCD=build/server/dlccd python3 -m unittest discover -s clients/python/tests"
)
# deploy/test.sh and CI set DLCC_TEST_REQUIRE_SERVICES: there a missing DLCCD fails the run.
if os.environ.get("DLCC_TEST_REQUIRE_SERVICES", "") not in ("", "0") and not DLCCD:
    raise RuntimeError("DLCC_TEST_REQUIRE_SERVICES is set, and DLCCD is not: " + SKIP_REASON)
SWEEP_EXAMPLE = REPO / "schemas" / "examples" / "sweeps" / "planar-chain-grid.json"
PAPER_TASKS = CLIENT_ROOT / "examples" / "paper_tasks.py"

try:
    import numpy  # noqa: F401

    HAVE_NUMPY = True
except ImportError:
    HAVE_NUMPY = False

READ_TOKEN = "read-token-" + "r" * 24
SUBMIT_TOKEN = "submit-token-" + "s" * 24


class Daemon:
    """A dlccd on a temporary data directory and a free port."""

    def __init__(self, *args: str, workers: int = 2, config: Optional[str] = None) -> None:
        if not DLCCD or not os.access(DLCCD, os.X_OK):
            raise RuntimeError(f"DLCCD={DLCCD!r} is not an executable file")
        self.dir = Path(tempfile.mkdtemp(prefix="dlcc-client-test-"))
        port_file = self.dir / "port"
        command = [
            str(Path(DLCCD).resolve()),
            "--data-dir", str(self.dir / "data"),
            "--listen", "127.0.0.1:0",
            "--port-file", str(port_file),
            "--workers", str(workers),
            *args,
        ]
        if config is not None:
            config_path = self.dir / "dlccd.toml"
            config_path.write_text(config)
            command += ["--config", str(config_path)]
        self.log_path = self.dir / "dlccd.log"
        self._log = open(self.log_path, "wb")
        self.process = subprocess.Popen(
            command, stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL
        )
        deadline = time.monotonic() + 20
        while True:
            if port_file.exists() and port_file.read_text().strip():
                break
            if self.process.poll() is not None:
                self._log.close()
                raise RuntimeError(f"dlccd exited {self.process.returncode}:\n{self.log()}")
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"dlccd wrote no port file in 20 s:\n{self.log()}")
            time.sleep(0.05)
        self.port = int(port_file.read_text().strip())
        self.url = f"http://127.0.0.1:{self.port}"

    def log(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")[-4000:]
        except OSError:
            return ""

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        self._log.close()
        shutil.rmtree(self.dir, ignore_errors=True)


def quick(job: Dict[str, Any], name: Optional[str] = None) -> Dict[str, Any]:
    """The job with the given path only, 101 samples: done in milliseconds."""
    job = copy.deepcopy(job)
    job["solver"] = {"enabled": False}
    job["given_path"] = {"samples": 101}
    if name is not None:
        job["name"] = name
    return job


def slow(job: Dict[str, Any], name: Optional[str] = None) -> Dict[str, Any]:
    """biped10-line with 400 set points: runs for several seconds."""
    job = copy.deepcopy(job)
    job["discretization"] = {"set_points": 400}
    if name is not None:
        job["name"] = name
    return job


def small_sweep() -> Dict[str, Any]:
    """The shipped planar-chain grid shrunk to 2 x 1 quick jobs."""
    sweep = json.loads(SWEEP_EXAMPLE.read_text())
    sweep["parameters"][0]["range"]["count"] = 2
    sweep["parameters"][1]["values"] = [17]
    sweep["template"]["solver"] = {"enabled": False}
    sweep["template"]["given_path"]["samples"] = 101
    return sweep


def wait_for_status(client: Client, job_id: str, status: str, timeout: float = 20) -> Dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        job = client.job(job_id)
        if job["status"] == status:
            return job
        if time.monotonic() > deadline:
            raise AssertionError(f"job {job_id} is {job['status']}, not {status}, after {timeout} s")
        time.sleep(0.05)


def tar_members(path: Path) -> List[str]:
    with tarfile.open(path, "r:gz") as archive:
        return archive.getnames()


@unittest.skipUnless(DLCCD, SKIP_REASON)
class DaemonTest(unittest.TestCase):
    """Every client method against one dlccd with two workers."""

    daemon: Daemon
    client: Client
    arm2_line: Dict[str, Any]

    @classmethod
    def setUpClass(cls) -> None:
        cls.daemon = Daemon(workers=2)
        cls.client = Client(cls.daemon.url, token="", timeout=30)
        cls.arm2_line = cls.client.example("arm2-line")
        cls.tmp = Path(tempfile.mkdtemp(prefix="dlcc-client-files-"))

    @classmethod
    def tearDownClass(cls) -> None:
        cls.daemon.stop()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def submit_quick(self, name: Optional[str] = None, **kwargs: Any) -> Dict[str, Any]:
        return self.client.submit(quick(self.arm2_line, name), **kwargs)

    # -------------------------------------------------------------- discovery

    def test_health_ready_metrics(self) -> None:
        self.assertEqual(self.client.health(), {"status": "ok"})
        self.assertTrue(self.client.ready())
        self.assertIn("dlcc_", self.client.metrics())

    def test_capabilities(self) -> None:
        caps = self.client.capabilities()
        self.assertEqual(caps["api_version"], "v1")
        self.assertEqual(caps["job_schema"], "dlcc.job/1")
        self.assertFalse(caps["auth"])
        self.assertEqual(caps["workers"], 2)
        self.assertGreaterEqual(caps["limits"]["max_page_size"], 2)

    def test_presets(self) -> None:
        presets = {p["name"]: p for p in self.client.presets()}
        self.assertIn("arm2", presets)
        self.assertIn("biped10", presets)
        self.assertTrue(presets["biped10"]["has_support"])

    def test_examples(self) -> None:
        names = [e["name"] for e in self.client.examples()]
        for name in ("arm2-line", "arm2-circle", "biped10-line", "biped10-circle"):
            self.assertIn(name, names)
        job = self.client.example("biped10-circle")
        self.assertEqual(job["schema"], "dlcc.job/1")
        self.assertEqual(job["robot"], {"preset": "biped10"})
        with self.assertRaises(NotFound) as caught:
            self.client.example("no-such-example")
        self.assertEqual(caught.exception.slug, "unknown-example")

    # -------------------------------------------------------------- jobs and results

    def test_submit_wait_result_file_archive(self) -> None:
        submitted = self.submit_quick("client test: quick", priority=3, time_limit_s=120)
        self.assertEqual(submitted["status"], "queued")
        self.assertEqual(submitted["priority"], 3)
        self.assertEqual(submitted["time_limit_s"], 120)
        self.assertRegex(submitted["id"], r"^[a-z0-9]{1,64}$")

        final = self.client.wait(submitted, timeout=60)
        self.assertEqual(final["status"], "succeeded")
        self.assertEqual(final["id"], submitted["id"])
        self.assertIn("progress", final)
        self.assertEqual(self.client.job(submitted["id"])["status"], "succeeded")

        result = self.client.result(submitted["id"])
        self.assertEqual(result["schema"], "dlcc.result/1")
        given = result["given_path"]
        self.assertGreater(given["dlcc_kg"], 0)
        self.assertEqual(len(given["series"]["t_s"]), 101)
        self.assertNotIn("optimal", result)

        if HAVE_NUMPY:
            with_arrays = self.client.result(submitted, arrays=True)
            series = with_arrays["given_path"]["series"]
            self.assertEqual(series["t_s"].shape, (101,))
            self.assertEqual(series["q_rad"].shape, (101, 2))
            self.assertEqual(series["ee_m"].shape[0], 101)
        else:
            with self.assertWarns(RuntimeWarning):
                with_arrays = self.client.result(submitted, arrays=True)
            self.assertIsInstance(with_arrays["given_path"]["series"]["t_s"], list)

        csv_text = self.client.file(submitted, "given_path_series.csv")
        lines = csv_text.splitlines()
        self.assertTrue(lines[0].startswith("t_s,q_joint1_rad"), lines[0])
        self.assertEqual(len(lines), 1 + 101)
        job_json = json.loads(self.client.file(submitted, "job.json"))
        self.assertEqual(job_json["name"], "client test: quick")
        with self.assertRaises(NotFound) as caught:
            self.client.file(submitted, "optimal_trajectory.csv")
        self.assertEqual(caught.exception.slug, "unknown-file")

        # The archive, into a directory (named by the server) and to a file path.
        folder = self.tmp / "archives"
        folder.mkdir()
        saved = self.client.download_archive(submitted, folder)
        self.assertEqual(saved, folder / f"dlcc-{submitted['id']}.tar.gz")
        explicit = self.client.download_archive(submitted["id"], self.tmp / "sub" / "a.tgz")
        self.assertEqual(explicit.read_bytes(), saved.read_bytes())
        into_new_dir = self.client.download_archive(submitted, str(self.tmp / "new") + "/")
        self.assertEqual(into_new_dir, self.tmp / "new" / saved.name)
        self.assertEqual(sorted(p.name for p in folder.iterdir()), [saved.name])  # no .part
        members = tar_members(saved)
        prefix = f"dlcc-{submitted['id']}/"
        for name in ("job.json", "result.json", "given_path_series.csv", "README.txt"):
            self.assertIn(prefix + name, members)
        with tarfile.open(saved, "r:gz") as archive:
            stored = json.load(archive.extractfile(prefix + "result.json"))
        self.assertEqual(stored["given_path"]["dlcc_kg"], given["dlcc_kg"])

    def test_submit_json_text_and_file(self) -> None:
        job = quick(self.arm2_line, "client test: from text")
        from_text = self.client.submit(json.dumps(job))
        path = self.tmp / "job.json"
        path.write_text(json.dumps(job))
        from_path = self.client.submit(path)
        from_str_path = self.client.submit(str(path))
        from_bytes = self.client.submit(json.dumps(job).encode())
        for submitted in (from_text, from_path, from_str_path, from_bytes):
            self.assertEqual(submitted["name"], "client test: from text")
            self.assertEqual(self.client.wait(submitted["id"], timeout=60)["status"], "succeeded")
        with self.assertRaises(FileNotFoundError):
            self.client.submit(str(self.tmp / "missing.json"))

    def test_idempotent_resubmit_returns_the_same_job(self) -> None:
        key = "client-test-" + uuid.uuid4().hex
        first = self.submit_quick("client test: idempotent", idempotency_key=key)
        again = self.submit_quick("client test: idempotent", idempotency_key=key)
        self.assertEqual(again["id"], first["id"])
        with self.assertRaises(Conflict) as caught:
            self.submit_quick("client test: another job", idempotency_key=key)
        self.assertEqual(caught.exception.slug, "idempotency-conflict")
        self.assertIn(first["id"], caught.exception.detail)

        # idempotency_key=True: a fresh UUID each call, so two distinct jobs.
        one = self.submit_quick("client test: auto key", idempotency_key=True)
        two = self.submit_quick("client test: auto key", idempotency_key=True)
        self.assertNotEqual(one["id"], two["id"])

    def test_invalid_job_lists_every_pointer(self) -> None:
        job = quick(self.arm2_line)
        job["task"]["duration_s"] = -1
        job["given_path"]["samples"] = 1
        job["colour"] = "red"
        with self.assertRaises(InvalidInput) as caught:
            self.client.submit(job)
        error = caught.exception
        self.assertEqual(error.status, 400)
        self.assertEqual(error.slug, "invalid-job")
        self.assertEqual(error.type, "https://dlcc.dev/problems/invalid-job")
        self.assertTrue(error.title)
        self.assertTrue(error.request_id)
        self.assertEqual(
            sorted(error.pointers), ["/colour", "/given_path/samples", "/task/duration_s"]
        )
        by_pointer = {p["pointer"]: p for p in error.problems}
        self.assertEqual(by_pointer["/task/duration_s"]["code"], "out_of_range")
        self.assertEqual(by_pointer["/colour"]["code"], "unknown_key")
        text = str(error).splitlines()
        self.assertIn("  /task/duration_s: must be > 0, got -1 (out_of_range)", text)
        self.assertEqual(len(text), 1 + 3)  # the headline, then one line per problem

    def test_invalid_parameters(self) -> None:
        with self.assertRaises(InvalidInput) as caught:
            list(self.client.jobs(status="sleeping"))
        self.assertEqual(caught.exception.slug, "invalid-parameter")
        self.assertEqual(caught.exception.parameter, "status")
        with self.assertRaises(InvalidInput) as caught:
            self.submit_quick(priority=500)
        self.assertEqual(caught.exception.parameter, "priority")
        # openapi.yaml: a time_limit_s out of range is invalid-job at the pointer "", but this
        # dlccd answers invalid-parameter naming time_limit_s; accept either.
        with self.assertRaises(InvalidInput) as caught:
            self.submit_quick(time_limit_s=10 ** 9)
        error = caught.exception
        if error.slug == "invalid-job":
            self.assertEqual(error.pointers, [""])
            self.assertIn("(document)", str(error))
        else:
            self.assertEqual((error.slug, error.parameter), ("invalid-parameter", "time_limit_s"))
            self.assertIn("[parameter time_limit_s]", str(error))

    def test_not_found(self) -> None:
        for call in (
            lambda: self.client.job("jnosuchjob"),
            lambda: self.client.result("jnosuchjob"),
            lambda: self.client.cancel("jnosuchjob"),
            lambda: self.client.wait("jnosuchjob", timeout=5),
        ):
            with self.assertRaises(NotFound) as caught:
                call()
            self.assertEqual(caught.exception.status, 404)
            self.assertEqual(caught.exception.slug, "unknown-job")
            self.assertIn("jnosuchjob", caught.exception.detail)
        with self.assertRaises(NotFound) as caught:
            self.client.sweep("snosuchsweep")
        self.assertEqual(caught.exception.slug, "unknown-sweep")

    def test_cancel_a_finished_job_is_a_conflict(self) -> None:
        job = self.submit_quick("client test: cancel finished")
        self.client.wait(job, timeout=60)
        with self.assertRaises(Conflict) as caught:
            self.client.cancel(job)
        self.assertEqual(caught.exception.status, 409)
        self.assertEqual(caught.exception.slug, "already-finished")

    def test_pagination_and_filters(self) -> None:
        name = "client test: page " + uuid.uuid4().hex[:8]
        ids = [self.submit_quick(name)["id"] for _ in range(5)]
        for job_id in ids:
            self.client.wait(job_id, timeout=60)

        with mock.patch.object(self.client, "_json", wraps=self.client._json) as spy:
            listed = list(self.client.jobs(name=name, limit=2))
        self.assertEqual([j["id"] for j in listed], list(reversed(ids)))  # newest first
        pages = [c for c in spy.call_args_list if c.args[:2] == ("GET", "/v1/jobs")]
        self.assertEqual(len(pages), 3)  # 2 + 2 + 1
        self.assertIn("page_token", pages[1].kwargs["query"])

        succeeded = list(self.client.jobs(status="succeeded", name=name, limit=500))
        self.assertEqual(len(succeeded), 5)
        self.assertEqual(list(self.client.jobs(status="failed", name=name)), [])
        first_created = min(j["created_at"] for j in listed)
        self.assertEqual(list(self.client.jobs(name=name, created_before=first_created)), [])
        after = dt.datetime.strptime(first_created, "%Y-%m-%dT%H:%M:%S.%fZ").replace(
            tzinfo=dt.timezone.utc
        ) - dt.timedelta(seconds=1)
        self.assertEqual(len(list(self.client.jobs(name=name, created_after=after))), 5)
        with self.assertRaises(ValueError):
            self.client.jobs(created_after=dt.datetime(2026, 1, 1))  # naive: ambiguous

    def test_wait_by_polling(self) -> None:
        job = self.submit_quick("client test: polled")
        updates: List[Dict[str, Any]] = []
        with mock.patch.object(self.client, "_wait_events", side_effect=AssertionError("SSE")):
            final = self.client.wait(job, use_events=False, poll_s=0.05, on_progress=updates.append)
        self.assertEqual(final["status"], "succeeded")
        self.assertTrue(updates)
        self.assertEqual(updates[-1]["status"], "succeeded")

    def test_events_stream_and_progress_callback(self) -> None:
        """A full arm2-line job, followed over server-sent events (never polled)."""
        job = self.client.submit(self.arm2_line)
        updates: List[Dict[str, Any]] = []
        with mock.patch.object(self.client, "_poll_until", side_effect=AssertionError("polled")):
            final = self.client.wait(job, timeout=120, on_progress=updates.append)
        self.assertEqual(final["status"], "succeeded")
        self.assertGreaterEqual(len(updates), 1)
        self.assertTrue(all(u["id"] == job["id"] for u in updates))
        self.assertTrue(any(u.get("progress") for u in updates))
        summary = self.client.result(job)["summary"]
        self.assertGreater(summary["dlcc_optimal_kg"], summary["dlcc_given_path_kg"])

        events = list(self.client.events(job))  # a finished job: its status, then end
        self.assertEqual(events[0][0], "status")
        self.assertEqual(events[-1], ("end", {"id": job["id"], "status": "succeeded"}))

    def test_sweep(self) -> None:
        submitted = self.client.submit_sweep(small_sweep(), idempotency_key=True)
        self.assertEqual(submitted["job_count"], 2)
        self.assertRegex(submitted["id"], r"^[a-z0-9]+$")
        updates: List[Dict[str, Any]] = []
        final = self.client.wait_sweep(submitted, timeout=60, poll_s=0.1, on_progress=updates.append)
        self.assertEqual(final["status"], "succeeded")
        self.assertEqual(final["counts"]["succeeded"], 2)
        self.assertIsNotNone(final["finished_at"])
        self.assertTrue(updates)
        self.assertEqual(self.client.sweep(submitted["id"])["id"], submitted["id"])
        self.assertIn(submitted["id"], [s["id"] for s in self.client.sweeps(limit=1)])

        jobs = sorted(self.client.jobs(sweep=submitted), key=lambda j: j["sweep_index"])
        self.assertEqual([j["sweep_index"] for j in jobs], [0, 1])
        self.assertEqual(jobs[1]["sweep_values"]["/task/duration_s"], 1.2)

        summary = self.client.sweep_summary(submitted)
        self.assertEqual(summary["sweep_id"], submitted["id"])
        self.assertEqual(
            summary["parameters"],
            ["/task/duration_s", "/robot/planar_chain/links/1/motor/stall_torque_Nm"],
        )
        self.assertEqual([r["job_index"] for r in summary["rows"]], [0, 1])
        self.assertEqual([r["job_id"] for r in summary["rows"]], [j["id"] for j in jobs])
        self.assertTrue(all(r["dlcc_given_path_kg"] is not None for r in summary["rows"]))
        csv_lines = self.client.sweep_summary_csv(submitted).splitlines()
        self.assertTrue(csv_lines[0].startswith("job_index,job_id,/task/duration_s,"), csv_lines[0])
        self.assertEqual(len(csv_lines), 3)

        saved = self.client.download_sweep_archive(submitted, self.tmp)
        self.assertEqual(saved.name, f"dlcc-sweep-{submitted['id']}.tar.gz")
        members = tar_members(saved)
        prefix = f"dlcc-sweep-{submitted['id']}/"
        for name in ("sweep.json", "summary.json", "summary.csv", "README.txt"):
            self.assertIn(prefix + name, members)
        self.assertEqual(len([m for m in members if m.startswith(prefix + "jobs/")]), 2)

        with self.assertRaises(Conflict) as caught:
            self.client.cancel_sweep(submitted)
        self.assertEqual(caught.exception.slug, "already-finished")

    def test_schedule(self) -> None:
        job = quick(self.arm2_line, "nightly quick")
        created = self.client.create_schedule(
            {"schema": "dlcc.schedule/1", "name": "nightly quick", "cron": "0 2 * * *",
             "time_zone": "Europe/Berlin", "job": job}
        )
        self.assertRegex(created["id"], r"^[a-z0-9]+$")
        self.assertIsNotNone(created["next_fire_at"])
        self.assertEqual(self.client.schedule(created)["id"], created["id"])
        self.assertIn(created["id"], [s["id"] for s in self.client.schedules()])
        self.assertEqual(self.client.schedule_runs(created), [])
        self.assertTrue(self.client.pause_schedule(created)["paused"])
        self.assertFalse(self.client.resume_schedule(created)["paused"])

        run = self.client.trigger_schedule(created)
        self.assertEqual((run["trigger"], run["outcome"]), ("manual", "started"))
        finished = self.client.wait(run["job_id"], timeout=120)
        self.assertEqual(finished["status"], "succeeded")
        # The job says which schedule started it, and the jobs list filters by it.
        self.assertEqual(finished["schedule_id"], created["id"])
        self.assertEqual([j["id"] for j in self.client.jobs(schedule=created)], [run["job_id"]])
        runs = self.client.schedule_runs(created)
        self.assertEqual(len(runs), 1)
        self.assertEqual((runs[0]["job_id"], runs[0]["status"]), (run["job_id"], "succeeded"))
        trend = self.client.schedule_trend(created)
        self.assertEqual(len(trend), 1)
        self.assertIsNotNone(trend[0]["headline"]["mean_kg"])

        with self.assertRaises(InvalidInput) as caught:
            self.client.update_schedule(created, {"cron": "61 * * * *"})
        self.assertTrue(any(p["pointer"] == "/cron" for p in caught.exception.problems), caught.exception.problems)
        self.client.delete_schedule(created)
        with self.assertRaises(NotFound):
            self.client.schedule(created)
        with self.assertRaises(InvalidInput):
            self.client.create_schedule({"schema": "dlcc.schedule/1", "name": "no target", "cron": "0 2 * * *",
                                         "time_zone": "Europe/Berlin"})

    def test_invalid_sweep_names_the_job(self) -> None:
        sweep = small_sweep()
        sweep["parameters"][0]["range"] = {"start": -1, "stop": 1, "count": 2}
        with self.assertRaises(InvalidInput) as caught:
            self.client.submit_sweep(sweep)
        error = caught.exception
        self.assertEqual(error.slug, "invalid-sweep")
        self.assertEqual(error.problems[0]["job_index"], 0)
        self.assertEqual(error.problems[0]["values"]["/task/duration_s"], -1)
        self.assertEqual(error.problems[0]["pointer"], "/parameters/0/range")
        self.assertIn("  /parameters/0/range: job 0 (", str(error))

    def test_cancel_sweep(self) -> None:
        sweep = {
            "schema": "dlcc.sweep/1",
            "name": "client test: cancelled sweep",
            "parameters": [{"pointer": "/task/duration_s", "values": [1.0, 1.1, 1.2]}],
            "template": slow(self.client.example("biped10-line")),
        }
        submitted = self.client.submit_sweep(sweep)
        cancelled = self.client.cancel_sweep(submitted)
        self.assertTrue(cancelled["cancel_requested"])
        final = self.client.wait_sweep(submitted, timeout=60, poll_s=0.1)
        self.assertEqual(final["status"], "cancelled")
        self.assertEqual(final["counts"]["cancelled"], 3)
        rows = self.client.sweep_summary(submitted)["rows"]
        self.assertEqual({r["error_code"] for r in rows}, {"cancelled"})

    def test_paper_tasks_example(self) -> None:
        run = subprocess.run(
            [sys.executable, str(PAPER_TASKS), "--url", self.daemon.url],
            capture_output=True,
            text=True,
            timeout=180,
            env=dict(os.environ, DLCC_TOKEN=""),
        )
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        lines = run.stdout.splitlines()
        header = [i for i, line in enumerate(lines) if line.startswith("task ")]
        self.assertEqual(len(header), 1, run.stdout)
        self.assertIn("DLCC I kg", lines[header[0]])
        self.assertIn("agreement", lines[header[0]])
        rows = lines[header[0] + 2:]
        self.assertEqual(len(rows), 4, run.stdout)
        number = r"\d+\.\d{4}"
        for row, task in zip(rows, ["biped10-line", "biped10-circle", "arm2-line", "arm2-circle"]):
            self.assertRegex(
                row, rf"^{task}\s+{number}\s+{number}\s+{number}\s+{number}\s+\d+ of \d+ starts"
            )
        progress = [line for line in lines[: header[0]] if re.match(r"^\S+\s+running", line)]
        self.assertTrue(progress, run.stdout)


@unittest.skipUnless(DLCCD, SKIP_REASON)
class QueueFullTest(unittest.TestCase):
    """A daemon with one worker and room for one queued job."""

    @classmethod
    def setUpClass(cls) -> None:
        cls.daemon = Daemon("--max-queued", "1", workers=1)
        cls.client = Client(cls.daemon.url, token="")
        cls.slow_job = slow(cls.client.example("biped10-line"))

    @classmethod
    def tearDownClass(cls) -> None:
        cls.daemon.stop()

    def test_queue_full_cancel_and_job_failed(self) -> None:
        client = self.client
        running = client.submit(self.slow_job)
        wait_for_status(client, running["id"], "running")
        queued = client.submit(self.slow_job)
        with self.assertRaises(QueueFull) as caught:
            client.submit(self.slow_job)
        error = caught.exception
        self.assertEqual(error.status, 429)
        self.assertEqual(error.slug, "queue-full")
        self.assertIsNotNone(error.retry_after)
        self.assertGreaterEqual(error.retry_after, 1)

        with self.assertRaises(Conflict) as caught_conflict:
            client.result(running)
        self.assertEqual(caught_conflict.exception.slug, "not-finished")

        # Events, not clocks: the wait gave up at its deadline while the job still ran (it
        # runs about a minute), not at the job's end.
        with self.assertRaises(WaitTimeout) as caught_timeout:
            client.wait(running, timeout=0.5)
        self.assertIsInstance(caught_timeout.exception, TimeoutError)
        self.assertEqual(caught_timeout.exception.last["status"], "running")
        self.assertEqual(client.job(running)["status"], "running")
        with self.assertRaises(WaitTimeout):
            client.wait(running, timeout=0.3, use_events=False, poll_s=0.1)

        # A queued job's stream sends its status (dlccd: after ~0.5 s), then stays silent
        # until the job starts: the read must time out at the deadline.
        with self.assertRaises(WaitTimeout) as caught_timeout:
            client.wait(queued, timeout=1.5)
        self.assertEqual(caught_timeout.exception.last["status"], "queued")
        self.assertEqual(client.job(queued)["status"], "queued")

        cancelled = client.cancel(queued)
        self.assertEqual(cancelled["status"], "cancelled")
        self.assertEqual(client.cancel(queued)["status"], "cancelled")  # again: unchanged
        with self.assertRaises(JobFailed) as caught_failed:
            client.wait(queued, timeout=10)
        self.assertEqual(caught_failed.exception.code, "cancelled")
        self.assertEqual(caught_failed.exception.job["id"], queued["id"])

        stopping = client.cancel(running)
        self.assertTrue(stopping["cancel_requested"])
        final = client.wait(running, timeout=60, raise_on_failure=False)
        self.assertEqual(final["status"], "cancelled")
        self.assertEqual(final["error"]["code"], "cancelled")
        with self.assertRaises(Conflict) as caught_conflict:
            client.result(running)
        self.assertEqual(caught_conflict.exception.slug, "no-result")


@unittest.skipUnless(DLCCD, SKIP_REASON)
class AuthTest(unittest.TestCase):
    """A daemon with a read and a submit token (and no event streams allowed)."""

    @classmethod
    def setUpClass(cls) -> None:
        config = (
            "[limits]\n"
            "max_sse_streams = 0   # every event stream is 429: wait() must poll\n"
            "[[auth.tokens]]\n"
            f'name = "reader"\ntoken = "{READ_TOKEN}"\nrole = "read"\n'
            "[[auth.tokens]]\n"
            f'name = "submitter"\ntoken = "{SUBMIT_TOKEN}"\nrole = "submit"\n'
        )
        cls.daemon = Daemon(workers=1, config=config)

    @classmethod
    def tearDownClass(cls) -> None:
        cls.daemon.stop()

    def test_unauthorized(self) -> None:
        with mock.patch.dict(os.environ, {"DLCC_TOKEN": ""}):
            anonymous = Client(self.daemon.url)
        self.assertIsNone(anonymous.token)
        self.assertEqual(anonymous.health(), {"status": "ok"})  # public
        with self.assertRaises(Unauthorized) as caught:
            anonymous.capabilities()
        self.assertEqual(caught.exception.status, 401)
        self.assertEqual(caught.exception.headers.get("WWW-Authenticate"), 'Bearer realm="dlcc"')
        with self.assertRaises(Unauthorized):
            Client(self.daemon.url, token="not-a-token-the-daemon-knows").jobs()

    def test_forbidden(self) -> None:
        reader = Client(self.daemon.url, token=READ_TOKEN)
        self.assertTrue(reader.capabilities()["auth"])
        example = reader.example("arm2-line")
        with self.assertRaises(Forbidden) as caught:
            reader.submit(quick(example))
        self.assertEqual(caught.exception.status, 403)
        self.assertIn("submit", caught.exception.detail)

    def test_token_from_environment_and_polling_fallback(self) -> None:
        with mock.patch.dict(os.environ, {"DLCC_TOKEN": SUBMIT_TOKEN, "DLCC_URL": self.daemon.url}):
            submitter = Client()
        self.assertEqual(submitter.url, self.daemon.url)
        job = submitter.submit(quick(submitter.example("arm2-line")))
        updates: List[Dict[str, Any]] = []
        final = submitter.wait(job, timeout=60, poll_s=0.05, on_progress=updates.append)
        self.assertEqual(final["status"], "succeeded")
        self.assertTrue(updates)


class StubServer:
    """An HTTP server answering from a script, recording every request."""

    def __init__(self, answers: List[Any]) -> None:
        self.answers = list(answers)
        self.requests: List[Dict[str, Any]] = []
        stub = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:
                pass

            def answer(self) -> None:
                length = int(self.headers.get("Content-Length") or 0)
                body = self.rfile.read(length) if length else b""
                stub.requests.append(
                    {"method": self.command, "path": self.path, "headers": self.headers, "body": body}
                )
                status, headers, payload = stub.answers.pop(0) if stub.answers else (500, {}, {})
                headers = dict(headers)
                data = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
                self.send_response(status)
                content_type = "application/json" if status < 400 else "application/problem+json"
                self.send_header("Content-Type", headers.pop("Content-Type", content_type))
                for name, value in headers.items():
                    self.send_header(name, value)
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            do_GET = answer
            do_POST = answer
            do_PATCH = answer
            do_DELETE = answer

        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}"
        self.thread = threading.Thread(
            target=self.server.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True
        )
        self.thread.start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


UNAVAILABLE = (
    503,
    {"Retry-After": "0"},
    {"type": "https://dlcc.dev/problems/shutting-down", "title": "shutting down", "status": 503},
)


class RetryTest(unittest.TestCase):
    """Retries, headers and connection errors against a scripted stub server."""

    def stub(self, answers: List[Any]) -> StubServer:
        server = StubServer(answers)
        self.addCleanup(server.close)
        return server

    def test_headers(self) -> None:
        server = self.stub([(200, {}, {"status": "ok"}), (200, {}, {"status": "ok"})])
        Client(server.url, token="secret-token-1234567890").health()
        Client(server.url, token="", request_id_prefix="nightly").health()
        self.assertEqual(server.requests[1]["headers"]["X-Request-Id"], "nightly-1")
        self.assertNotIn("Authorization", server.requests[1]["headers"])
        headers = server.requests[0]["headers"]
        self.assertEqual(headers["User-Agent"], f"dlcc-client/{dlcc_client.__version__}")
        self.assertEqual(headers["Authorization"], "Bearer secret-token-1234567890")
        self.assertIn("application/json", headers["Accept"])

    def test_get_is_retried_on_503(self) -> None:
        server = self.stub([UNAVAILABLE, UNAVAILABLE, (200, {}, {"status": "ok"})])
        self.assertEqual(Client(server.url, backoff_s=0.01).health(), {"status": "ok"})
        self.assertEqual(len(server.requests), 3)

    def test_get_gives_up_after_three_tries(self) -> None:
        server = self.stub([UNAVAILABLE] * 4)
        with self.assertRaises(ServerError) as caught:
            Client(server.url, backoff_s=0.01).health()
        self.assertEqual(caught.exception.status, 503)
        self.assertEqual(caught.exception.slug, "shutting-down")
        self.assertEqual(len(server.requests), 3)

    def test_submit_is_retried_only_with_an_idempotency_key(self) -> None:
        created = (201, {}, {"id": "jabc", "status": "queued"})
        server = self.stub([UNAVAILABLE, UNAVAILABLE, created])
        client = Client(server.url, backoff_s=0.01)
        with self.assertRaises(ServerError):
            client.submit({"schema": "dlcc.job/1"})
        self.assertEqual(len(server.requests), 1)

        self.assertEqual(client.submit({"schema": "dlcc.job/1"}, idempotency_key=True)["id"], "jabc")
        retried = server.requests[1:]
        self.assertEqual(len(retried), 2)
        keys = {r["headers"]["Idempotency-Key"] for r in retried}
        self.assertEqual(len(keys), 1)
        uuid.UUID(keys.pop())  # a UUID4
        self.assertEqual(retried[0]["headers"]["Content-Type"], "application/json")
        self.assertEqual(json.loads(retried[0]["body"]), {"schema": "dlcc.job/1"})

    def test_queue_full_carries_retry_after(self) -> None:
        server = self.stub(
            [(429, {"Retry-After": "7"}, {"type": "https://dlcc.dev/problems/queue-full", "title": "full", "status": 429})]
        )
        with self.assertRaises(QueueFull) as caught:
            Client(server.url).submit({"schema": "dlcc.job/1"}, idempotency_key="k1")
        self.assertEqual(caught.exception.retry_after, 7)
        self.assertEqual(len(server.requests), 1)  # 429 is not retried

    def test_helpers_take_any_method(self) -> None:
        """What a new route (e.g. PATCH /v1/schedules/{id}) is built from."""
        server = self.stub([UNAVAILABLE, (200, {}, {"id": "x1", "paused": True}), (204, {}, b"")])
        client = Client(server.url, backoff_s=0.01)
        with self.assertRaises(ServerError):  # not retried: PATCH is not idempotent by default
            client._json("PATCH", client_module._path("v1", "things", "x1"), body={"paused": True},
                         content_type="application/merge-patch+json")
        patched = client._json("PATCH", "/v1/things/x1", body={"paused": True},
                               content_type="application/merge-patch+json")
        self.assertEqual(patched, {"id": "x1", "paused": True})
        self.assertEqual(client._json("DELETE", "/v1/things/x1"), {})
        self.assertEqual([r["method"] for r in server.requests], ["PATCH", "PATCH", "DELETE"])
        self.assertEqual(server.requests[1]["headers"]["Content-Type"], "application/merge-patch+json")
        self.assertEqual(json.loads(server.requests[1]["body"]), {"paused": True})

    def test_non_json_error_body(self) -> None:
        server = self.stub([(502, {"Content-Type": "text/html"}, b"<html>bad gateway</html>")])
        with self.assertRaises(ServerError) as caught:
            Client(server.url).health()
        self.assertEqual(caught.exception.status, 502)
        self.assertIn("bad gateway", caught.exception.title)

    def test_connection_failed(self) -> None:
        with socket.socket() as sock:
            sock.bind(("127.0.0.1", 0))
            port = sock.getsockname()[1]
        client = Client(f"http://127.0.0.1:{port}", backoff_s=0.01, retries=3)
        pauses: List[int] = []
        client._backoff = lambda attempt, retry_after: pauses.append(attempt)  # count, no sleep
        with self.assertRaises(ConnectionFailed) as caught:
            client.health()
        self.assertIsInstance(caught.exception, DlccError)
        self.assertIn(str(port), str(caught.exception))
        self.assertEqual(pauses, [1, 2], "three tries in all, two pauses between them")


class OfflineTest(unittest.TestCase):
    """Pieces that need no server."""

    def test_error_classes(self) -> None:
        problem = {
            "type": "https://dlcc.dev/problems/invalid-sweep",
            "title": "the sweep is invalid; nothing was stored",
            "status": 400,
            "request_id": "r-1",
            "problems": [
                {"pointer": "/parameters/0/range", "code": "out_of_range", "message": "job 0 ({}): must be > 0, got -1", "job_index": 0, "values": {}},
                {"pointer": "", "code": "not_json", "message": "the job is not JSON"},
            ],
        }
        error = dlcc_client.errors.error_for_status(400, problem)
        self.assertIsInstance(error, InvalidInput)
        self.assertIsInstance(error, HttpError)
        self.assertEqual(error.request_id, "r-1")
        self.assertEqual(
            str(error).splitlines()[1:],
            [
                "  /parameters/0/range: job 0 ({}): must be > 0, got -1 (out_of_range)",
                "  (document): the job is not JSON (not_json)",
            ],
        )
        classes = {401: Unauthorized, 403: Forbidden, 404: NotFound, 409: Conflict, 413: dlcc_client.PayloadTooLarge, 429: QueueFull, 500: ServerError, 507: ServerError}
        for status, cls in classes.items():
            self.assertIs(type(dlcc_client.errors.error_for_status(status, {})), cls)
        self.assertIs(type(dlcc_client.errors.error_for_status(415, {})), HttpError)
        streams = dlcc_client.errors.error_for_status(429, {"type": "https://dlcc.dev/problems/too-many-streams"})
        self.assertIs(type(streams), dlcc_client.TooManyRequests)
        failed = JobFailed({"id": "j1", "status": "failed", "error": {"code": "unsolvable", "message": "no"}})
        self.assertEqual((failed.code, failed.job_id), ("unsolvable", "j1"))

    def test_sse_parser(self) -> None:
        stream = io.BytesIO(
            b": keep-alive\n\nevent: status\ndata: {\"a\": 1}\n\n"
            b"event: progress\r\ndata:{\"b\":\r\ndata: 2}\r\n\r\n"
            b"data: plain\n\nevent: end\ndata: {}\n\nevent: cut"
        )
        reader = client_module._SseReader(stream)
        self.assertEqual(reader.next_event(), ("status", '{"a": 1}'))
        self.assertEqual(reader.next_event(), ("progress", '{"b":\n2}'))
        self.assertEqual(reader.next_event(), ("message", "plain"))
        self.assertEqual(reader.next_event(), ("end", "{}"))
        self.assertIsNone(reader.next_event())

    def test_document_and_query_helpers(self) -> None:
        self.assertEqual(client_module._document_bytes({"a": 1}), b'{"a": 1}')
        self.assertEqual(client_module._document_bytes('  {"a": 1}'), b'  {"a": 1}')
        with self.assertRaises(ValueError):
            client_module._document_bytes({"x": float("nan")})
        with self.assertRaises(TypeError):
            client_module._document_bytes(42)  # type: ignore[arg-type]
        when = dt.datetime(2026, 12, 16, 15, 3, 7, 250000, tzinfo=dt.timezone(dt.timedelta(hours=1)))
        self.assertEqual(client_module._timestamp(when), "2026-12-16T14:03:07.250Z")
        client = Client("127.0.0.1:9/")
        self.assertEqual(client.url, "http://127.0.0.1:9")
        self.assertEqual(
            client._url("/v1/jobs", {"created_after": "2026-12-16T08:00:00+01:00", "limit": 2, "name": None}),
            "http://127.0.0.1:9/v1/jobs?created_after=2026-12-16T08%3A00%3A00%2B01%3A00&limit=2",
        )
        self.assertEqual(client_module._path("v1", "jobs", "a/b"), "/v1/jobs/a%2Fb")
        self.assertEqual(client_module._id({"id": "j1"}), "j1")

    def test_numeric_grids(self) -> None:
        grid = client_module._is_numeric_grid
        self.assertTrue(grid([1, 2.5]))
        self.assertTrue(grid([[1, 2], [3, 4]]))
        self.assertTrue(grid([]))
        self.assertFalse(grid([[1, 2], [3]]))
        self.assertFalse(grid([True, False]))
        self.assertFalse(grid(["a"]))
        self.assertFalse(grid(0.5))


if __name__ == "__main__":
    unittest.main()
