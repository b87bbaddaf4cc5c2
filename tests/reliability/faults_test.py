#!/usr/bin/env python3
"""Fault injection and security checks of dlccd over real HTTP (unittest, standard library only).

    python3 tests/reliability/faults_test.py --dlccd build/server/dlccd [-v] [-k NAME]

Each class starts its own dlccd (127.0.0.1 port 0, temporary data directory) and kills it by
PID at the end. Cases: slow-loris connections; clients disconnecting mid-stream from the event
stream and mid-download of an archive; SQLite busy/locked by other processes; a full disk for
the result files (a small tmpfs mounted on data_dir/results: needs root and mount(2), else the
case is skipped with the reason); a solver running past its time limit; authentication on every
route, path traversal, archive member names, and the limits on every input.

A test marked ``expectedFailure`` documents a daemon defect found by this suite (see its
comment: what is wrong and how to reproduce it); it turns into an "unexpected success" once the
daemon is fixed, and the marker should then be removed.
"""

from __future__ import annotations

import gzip
import http.client
import io
import json
import os
import socket
import sqlite3
import struct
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
import harness  # noqa: E402
from harness import Answer, Daemon, request  # noqa: E402

# Deadlines here end a test whose event never comes (a hang); none is a claim about speed, so
# each is far above the daemon's own timers (4 s request timeout, 15 s keep-alive).
HANG_GUARD_S = 120

READ_TOKEN = "rel-read-" + uuid.uuid4().hex
SUBMIT_TOKEN = "rel-submit-" + uuid.uuid4().hex
ADMIN_TOKEN = "rel-admin-" + uuid.uuid4().hex
WRONG_TOKEN = "rel-wrong-" + uuid.uuid4().hex


def slow_job(set_points: int = 400) -> Dict[str, Any]:
    """biped10-line with a long optimal-trajectory study: runs for many seconds on 2 cores."""
    job = harness.example("biped10-line")
    job["discretization"] = {"set_points": set_points}
    return job


def wait_status(port: int, job_id: str, statuses: tuple, timeout: float,
                token: Optional[str] = None) -> Dict[str, Any]:
    deadline = time.monotonic() + timeout
    while True:
        job = harness.get_json(port, f"/v1/jobs/{job_id}", token=token)
        if job["status"] in statuses:
            return job
        if time.monotonic() > deadline:
            raise AssertionError(f"job {job_id} is {job['status']} after {timeout} s, not {statuses}")
        time.sleep(0.05)


def reset_close(sock: socket.socket) -> None:
    """Closes with RST (SO_LINGER 0): the peer sees the connection reset, not a clean FIN."""
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    except OSError:
        pass
    sock.close()


def raw_get(port: int, path: str, headers: str = "") -> socket.socket:
    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
    sock.sendall(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{headers}\r\n".encode())
    return sock


class DaemonCase(unittest.TestCase):
    """A daemon per class; subclasses set ARGS / CONFIG / WORKERS."""

    ARGS: tuple = ()
    CONFIG: Optional[str] = None
    WORKERS = 2
    daemon: Daemon
    port: int

    @classmethod
    def setUpClass(cls) -> None:
        cls.daemon = Daemon(*cls.ARGS, workers=cls.WORKERS, config=cls.CONFIG)
        try:
            cls.daemon.start()
        except Exception:
            cls.daemon.close()
            raise
        cls.port = cls.daemon.port

    @classmethod
    def tearDownClass(cls) -> None:
        cls.daemon.close()

    def assertServing(self, token: Optional[str] = None) -> None:
        self.assertTrue(self.daemon.alive(), "dlccd died:\n" + self.daemon.log())
        answer = request(self.port, "GET", "/healthz", timeout=30)
        self.assertEqual(answer.status, 200, answer)

    def assertNo5xx(self, token: Optional[str] = None) -> None:
        self.assertEqual(harness.metrics_5xx(self.port, token=token), {},
                         "5xx answers counted in /metrics")


# ----------------------------------------------------------------------------- bodiless POST


def read_answer(sock: socket.socket) -> tuple:
    """One HTTP answer on a raw socket: (status, body), by its Content-Length."""
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = sock.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    length = 0
    for line in lines[1:]:
        name, _, value = line.partition(":")
        if name.strip().lower() == "content-length":
            length = int(value.strip())
    while len(body) < length:
        chunk = sock.recv(65536)
        if not chunk:
            break
        body += chunk
    return int(lines[0].split()[1]), body[:length]


class BodilessPostTest(DaemonCase):
    """`curl -X POST .../cancel` sends neither Content-Length nor a body (the README's cancel
    command). That is an empty body (RFC 9112 section 6.3): the route answers at once, and the
    kept-alive connection serves the next request. (It used to wait for a body until the read
    timeout and answer 400 "the request is malformed".)"""

    WORKERS = 1

    def test_cancel_and_trigger_without_content_length(self) -> None:
        job_id = harness.submit(self.port, slow_job()).json()["id"]
        wait_status(self.port, job_id, ("running",), HANG_GUARD_S)
        sock = socket.create_connection(("127.0.0.1", self.port), timeout=HANG_GUARD_S)
        try:
            sock.sendall(f"POST /v1/jobs/{job_id}/cancel HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode())
            status, body = read_answer(sock)
            self.assertIn(status, (200, 202), body)
            # The same connection, next request: nothing was left waiting for a body.
            sock.sendall(b"POST /v1/schedules/nosuchsched/trigger HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            status, body = read_answer(sock)
            self.assertEqual(status, 404, body)
            self.assertEqual(json.loads(body)["type"], "https://dlcc.dev/problems/unknown-schedule")
            sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            self.assertEqual(read_answer(sock)[0], 200)
        finally:
            sock.close()
        self.assertEqual(wait_status(self.port, job_id, ("cancelled",), HANG_GUARD_S)["status"], "cancelled")
        self.assertServing()
        self.assertNo5xx()


# ----------------------------------------------------------------------------- (a) slow loris


class SlowLorisTest(DaemonCase):
    """50 connections that send part of a request, then trickle or stop."""

    CONFIG = "[server]\nread_timeout_s = 2\nkeep_alive_timeout_s = 1\nrequest_timeout_s = 4\n"
    READ_TIMEOUT = 2
    REQUEST_TIMEOUT = 4
    WORKERS = 1
    SOCKETS = 50

    def open_partial(self) -> List[socket.socket]:
        socks = []
        for _ in range(self.SOCKETS):
            s = socket.create_connection(("127.0.0.1", self.port), timeout=10)
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            socks.append(s)
        return socks

    def test_idle_partial_requests_are_dropped(self) -> None:
        socks = self.open_partial()
        try:
            # Every one is closed by the daemon (recv gives b"" or a reset) within a generous
            # bound: read_timeout_s, plus the queueing of 50 connections on the HTTP threads.
            deadline = time.monotonic() + 120
            open_ = list(socks)
            while open_ and time.monotonic() < deadline:
                still = []
                for s in open_:
                    s.settimeout(0.01)
                    try:
                        if s.recv(4096) == b"":
                            continue
                        continue  # an answer (400/408): dropped too
                    except socket.timeout:
                        still.append(s)
                    except OSError:
                        continue
                open_ = still
                time.sleep(0.2)
            self.assertEqual(len(open_), 0, f"{len(open_)} idle partial requests still open")
            self.assertServing()
            self.assertNo5xx()
        finally:
            for s in socks:
                s.close()

    # Was a defect (slow loris): each connection held one of the http_threads (16) from accept
    # until it was complete or read_timeout_s passed, and further connections waited behind
    # them: 50 connections sending a partial header, then one byte every 0.5 s, kept GET /healthz
    # waiting 18-30 s with read_timeout_s = 2, and a client that kept trickling was never
    # dropped. Now a reader thread holds connections until their request is whole
    # (server/http_front.h) and drops any that is not within request_timeout_s of its first
    # byte. Checked here: /healthz answers at once while 50 connections trickle, and every one
    # of them is closed by the daemon soon after request_timeout_s although it keeps sending.
    def test_healthz_served_while_loris_connections_trickle(self) -> None:
        socks = self.open_partial()
        stop = threading.Event()

        def trickle() -> None:
            while not stop.is_set():
                for s in socks:
                    try:
                        s.send(b"a")
                    except OSError:
                        pass
                stop.wait(0.5)

        thread = threading.Thread(target=trickle)
        thread.start()
        try:
            time.sleep(0.5)
            # Served at all while the connections trickle (the time is printed, not asserted;
            # the socket timeout only ends a hung request).
            started = time.monotonic()
            answer = request(self.port, "GET", "/healthz", timeout=HANG_GUARD_S)
            self.assertEqual(answer.status, 200)
            print(f"  /healthz in {time.monotonic() - started:.3f} s while {len(socks)} "
                  "connections trickle", file=sys.stderr)
            # The trickling connections: each dropped by the daemon after request_timeout_s
            # (4 s); waited for as an event, the deadline only ends a daemon that never drops.
            deadline = started + HANG_GUARD_S
            open_ = list(socks)
            while open_ and time.monotonic() < deadline:
                still = []
                for s in open_:
                    try:
                        if s.recv(4096, socket.MSG_DONTWAIT) == b"":
                            continue
                        continue  # an answer: dropped too
                    except BlockingIOError:
                        still.append(s)
                    except OSError:
                        continue
                open_ = still
                time.sleep(0.2)
            self.assertEqual(len(open_), 0,
                             f"{len(open_)} trickling connections still open "
                             f"{HANG_GUARD_S} s after they began")
            self.assertServing()
        finally:
            stop.set()
            thread.join()
            for s in socks:
                s.close()


# ----------------------------------------------------------- (b) disconnect mid-stream / download


class DisconnectTest(DaemonCase):
    """Clients that vanish in the middle of an event stream or an archive download."""

    CONFIG = "[limits]\nmax_sse_streams = 2\n"
    WORKERS = 1

    @classmethod
    def setUpClass(cls) -> None:
        super().setUpClass()
        # A succeeded job with a sizeable archive (2001 samples: about 1.4 MB of results).
        answer = harness.submit(cls.port, harness.quick("arm2-line", 2001))
        assert answer.status == 201, answer
        cls.done_id = answer.json()["id"]
        wait_status(cls.port, cls.done_id, ("succeeded",), 60)
        # The only worker busy for long, and a job queued behind it whose stream stays open.
        cls.long_id = harness.submit(cls.port, slow_job(400)).json()["id"]
        cls.queued_id = harness.submit(cls.port, harness.quick("arm2-line", 11)).json()["id"]

    @classmethod
    def tearDownClass(cls) -> None:
        for job_id in (cls.long_id, cls.queued_id):
            try:
                request(cls.port, "POST", f"/v1/jobs/{job_id}/cancel", b"")
            except OSError:
                pass
        super().tearDownClass()

    def open_streams(self) -> int:
        text = request(self.port, "GET", "/metrics").body.decode()
        for line in text.splitlines():
            if line.startswith("dlcc_event_streams_open") or line.startswith("dlcc_sse_streams"):
                return int(float(line.split()[-1]))
        return -1

    def try_stream(self) -> tuple:
        sock = raw_get(self.port, f"/v1/jobs/{self.queued_id}/events",
                       "Accept: text/event-stream\r\n")
        data = sock.recv(4096)
        return sock, data.split(b"\r\n", 1)[0]

    def open_two(self, within: float) -> List[socket.socket]:
        """max_sse_streams (2) streams, retrying 429s for at most `within` seconds."""
        started = time.monotonic()
        socks: List[socket.socket] = []
        while len(socks) < 2:
            sock, status = self.try_stream()
            if b" 200 " in status:
                socks.append(sock)
                continue
            sock.close()
            self.assertIn(b" 429 ", status)
            if time.monotonic() - started > within:
                for s in socks:
                    s.close()
                self.fail(f"stream slots not given back within {within} s")
            time.sleep(0.5)
        return socks

    def test_event_stream_disconnects(self) -> None:
        # Fill every slot (max_sse_streams = 2), vanish (one client closes, one resets), and
        # the slots come back: the daemon sees a disconnect at its next write at the latest
        # (a keep-alive comment every 15 s). Waited for as an event; the deadline only ends a
        # daemon that never gives them back.
        socks = self.open_two(HANG_GUARD_S)
        third = request(self.port, "GET", f"/v1/jobs/{self.queued_id}/events", timeout=10)
        self.assertEqual(third.status, 429, third)
        self.assertEqual(third.problem_type(), "https://dlcc.dev/problems/too-many-streams")
        self.assertIn("retry-after", third.headers)
        socks[0].close()
        reset_close(socks[1])
        started = time.monotonic()
        reopened = self.open_two(HANG_GUARD_S)
        print(f"  stream slots back {time.monotonic() - started:.1f} s after the clients left",
              file=sys.stderr)
        for sock in reopened:
            reset_close(sock)
        self.assertServing()
        self.assertNo5xx()

    def test_archive_download_disconnects(self) -> None:
        for i in range(8):
            sock = raw_get(self.port, f"/v1/jobs/{self.done_id}/archive")
            got = b""
            while len(got) < 2048:
                chunk = sock.recv(1024)
                if not chunk:
                    break
                got += chunk
            self.assertIn(b" 200 ", got.split(b"\r\n", 1)[0], got[:200])
            if i % 2:
                reset_close(sock)
            else:
                sock.close()
        whole = request(self.port, "GET", f"/v1/jobs/{self.done_id}/archive", timeout=60)
        self.assertEqual(whole.status, 200, whole)
        with tarfile.open(fileobj=io.BytesIO(whole.body), mode="r:gz") as archive:
            self.assertIn("result.json", [Path(n).name for n in archive.getnames()])
        self.assertServing()
        self.assertNo5xx()


# -------------------------------------------------------------------- (c) SQLite busy / locked

HOLDER = r"""
import random, select, sqlite3, sys, time
db, seconds, mode, seed = sys.argv[1], float(sys.argv[2]), sys.argv[3], int(sys.argv[4])
rng = random.Random(seed)
conn = sqlite3.connect(db, timeout=30, isolation_level=None)
conn.execute("CREATE TABLE IF NOT EXISTS reliability_probe (n INTEGER)")
end = time.monotonic() + seconds
if mode == "hold":
    conn.execute("BEGIN EXCLUSIVE")
    conn.execute("INSERT INTO reliability_probe VALUES (1)")
    print("locked", flush=True)
    # Held for `seconds`, or until the test closes this process's stdin (select sees EOF).
    select.select([sys.stdin], [], [], seconds)
    conn.execute("COMMIT")
else:  # contend: many short write transactions
    print("locked", flush=True)
    while time.monotonic() < end:
        conn.execute("BEGIN IMMEDIATE")
        conn.execute("INSERT INTO reliability_probe VALUES (2)")
        time.sleep(rng.uniform(0.0, 0.3))
        conn.execute("COMMIT")
        time.sleep(rng.uniform(0.0, 0.05))
"""


class SqliteLockedTest(DaemonCase):
    """Other processes hold the database's write lock while clients submit."""

    WORKERS = 1

    def setUp(self) -> None:
        # One daemon for the class: each test counts only the 5xx answers of its own requests.
        self.before_5xx = harness.metrics_5xx(self.port)

    def new_5xx(self) -> Dict[str, float]:
        now = harness.metrics_5xx(self.port)
        return {k: v - self.before_5xx.get(k, 0) for k, v in now.items()
                if v > self.before_5xx.get(k, 0)}

    def assertNo5xx(self, token: Optional[str] = None) -> None:
        self.assertEqual(self.new_5xx(), {}, "5xx answers counted in /metrics")

    def hold(self, seconds: float, mode: str = "hold", seed: int = 0) -> subprocess.Popen:
        proc = subprocess.Popen(
            [sys.executable, "-c", HOLDER, str(self.daemon.data_dir / "dlcc.sqlite3"),
             str(seconds), mode, str(seed)],
            stdin=subprocess.PIPE if mode == "hold" else subprocess.DEVNULL,
            stdout=subprocess.PIPE, text=True)
        line = proc.stdout.readline()
        proc.stdout.close()
        assert line.strip() == "locked", line
        return proc

    @staticmethod
    def release(holder: subprocess.Popen) -> None:
        """Lets a "hold" holder commit now (it sees its stdin close) and waits for it."""
        holder.stdin.close()
        holder.wait(timeout=60)

    def submit_during(self, seconds: float, threads: int = 6,
                      stop: Optional[threading.Event] = None,
                      on_answer=None) -> tuple:
        """Clients submit (each with an Idempotency-Key) until `seconds` have passed or `stop`
        is set; `on_answer(answer)` sees every answer as it comes."""
        acked: Dict[str, str] = {}
        answers: List[Answer] = []
        lock = threading.Lock()
        end = time.monotonic() + seconds

        def client(c: int) -> None:
            n = 0
            while time.monotonic() < end and not (stop is not None and stop.is_set()):
                key = f"lock-{uuid.uuid4().hex}"
                job = harness.quick("arm2-line", 11, label=key)
                try:
                    answer = harness.submit(self.port, job, key=key, timeout=60)
                except (OSError, http.client.HTTPException) as error:
                    answer = Answer(0, {}, repr(error).encode())
                with lock:
                    answers.append(answer)
                    if answer.status == 201:
                        acked[key] = answer.json()["id"]
                if on_answer is not None:
                    on_answer(answer)
                n += 1
                time.sleep(0.05)

        pool = [threading.Thread(target=client, args=(c,)) for c in range(threads)]
        for t in pool:
            t.start()
        for t in pool:
            t.join()
        return acked, answers

    def check(self, acked: Dict[str, str], answers: List[Answer]) -> None:
        statuses: Dict[int, int] = {}
        for a in answers:
            statuses[a.status] = statuses.get(a.status, 0) + 1
        print(f"  answers while locked: {statuses}", file=sys.stderr)
        for a in answers:
            if a.status == 201:
                continue
            self.assertIn(a.status, (429, 503), f"answer while the database was locked: {a}")
            self.assertTrue(a.is_problem(), a)
            self.assertIn("retry-after", a.headers, a)
        self.assertGreater(statuses.get(201, 0), 0)
        listed = {j["id"]: j for j in harness.all_jobs(self.port, page_size=200)}
        lost = [k for k, i in acked.items() if i not in listed]
        self.assertEqual(lost, [], "acknowledged jobs lost")
        names = [j.get("name") for j in listed.values()]
        self.assertEqual(len(names), len(set(names)), "a submission stored twice")
        self.assertServing()

    def test_write_lock_held_briefly(self) -> None:
        holder = self.hold(3.0)
        acked, answers = self.submit_during(3.5)
        self.release(holder)  # it has committed already, after its 3 s
        self.check(acked, answers)
        self.assertNo5xx()

    def test_several_writer_processes(self) -> None:
        holders = [self.hold(6.0, "contend", seed) for seed in range(4)]
        acked, answers = self.submit_during(6.0, threads=8)
        for h in holders:
            h.wait(timeout=60)
        self.check(acked, answers)
        harness.wait_all_finished(self.port, acked.values(), timeout=120)
        self.assertNo5xx()

    # Was a defect (SQLite locked): when another process held the database's write lock for
    # longer than the store's busy timeout (10 s, jobs/store/sqlite_job_store.h), POST /v1/jobs
    # answered 500 `internal` ("database is locked"). Now SQLITE_BUSY/SQLITE_LOCKED are
    # StoreBusy and every route answers 503 `store-busy` with Retry-After. Reproduce:
    # `sqlite3 DATA/dlcc.sqlite3 'BEGIN EXCLUSIVE; SELECT 1;' ` kept open (or this test's HOLDER)
    # while `curl -XPOST -H 'Content-Type: application/json' --data @job.json
    # 127.0.0.1:PORT/v1/jobs`.
    # Events, not clocks: the lock is held until a submission has been refused (SQLite counts its
    # busy timeout in requested sleeps, which a loaded machine stretches, so a lock held for a
    # fixed 13 s was once released before any submission had waited 10 s), then released; the
    # clients go on until a submission succeeds after the release.
    def test_write_lock_held_past_busy_timeout(self) -> None:
        holder = self.hold(300.0)
        refused, released, stop = threading.Event(), threading.Event(), threading.Event()

        def on_answer(answer: Answer) -> None:
            if answer.status == 503:
                refused.set()
            elif answer.status == 201 and released.is_set():
                stop.set()

        outcome: List[tuple] = []
        clients = threading.Thread(target=lambda: outcome.append(
            self.submit_during(240.0, threads=3, stop=stop, on_answer=on_answer)))
        clients.start()
        # Deadlines that only end a failing test: the busy timeout is 10 s.
        was_refused = refused.wait(timeout=120)
        self.release(holder)
        released.set()
        clients.join(timeout=180)
        stop.set()
        self.assertTrue(was_refused, "no submission was refused while the write lock was held")
        self.assertFalse(clients.is_alive(), "the clients did not finish after the release")
        acked, answers = outcome[0]
        try:
            self.check(acked, answers)
            busy = [a for a in answers if a.status == 503]
            self.assertGreater(len(busy), 0, "no submission waited past the busy timeout")
            for a in busy:
                self.assertTrue(a.json()["type"].endswith("/store-busy"), a)
        finally:
            self.assertServing()
        # 503s, counted; never a 500.
        new = self.new_5xx()
        self.assertEqual([k for k in new if 'status="503"' not in k], [], new)


# ------------------------------------------------------------------------- (d) a full disk


def can_mount_tmpfs() -> Optional[str]:
    """None when a tmpfs can be mounted here, else why not."""
    if os.geteuid() != 0:
        return "not root: cannot mount a small tmpfs on data_dir/results"
    probe = Path(tempfile.mkdtemp(prefix="dlcc-mount-probe-"))
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(probe)],
                           capture_output=True, text=True)
        if r.returncode != 0:
            return f"mount -t tmpfs is not permitted here: {r.stderr.strip()}"
        subprocess.run(["umount", str(probe)], check=False)
        return None
    except FileNotFoundError:
        return "no mount(8) here"
    finally:
        probe.rmdir()


MOUNT_PROBLEM = can_mount_tmpfs()
# deploy/test.sh and CI set DLCC_TEST_REQUIRE_SERVICES: there a missing tmpfs fails the test.
SERVICES_REQUIRED = os.environ.get("DLCC_TEST_REQUIRE_SERVICES", "") not in ("", "0")


@unittest.skipIf(MOUNT_PROBLEM is not None and not SERVICES_REQUIRED, MOUNT_PROBLEM or "")
class DiskFullTest(unittest.TestCase):
    """data_dir/results is a 1 MiB tmpfs: a result that does not fit must fail the job."""

    @classmethod
    def setUpClass(cls) -> None:
        if MOUNT_PROBLEM is not None:
            raise AssertionError("DLCC_TEST_REQUIRE_SERVICES is set, and a tmpfs cannot be "
                                 f"mounted for the full-disk test: {MOUNT_PROBLEM}")
        cls.daemon = Daemon(workers=1)
        cls.results = cls.daemon.data_dir / "results"
        cls.results.mkdir(parents=True)
        subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(cls.results)],
                       check=True)
        try:
            cls.daemon.start()
        except Exception:
            cls.tearDownClass()
            raise
        cls.port = cls.daemon.port

    @classmethod
    def tearDownClass(cls) -> None:
        cls.daemon.kill()
        subprocess.run(["umount", str(cls.results)], check=False)
        if os.path.ismount(cls.results):
            subprocess.run(["umount", "-l", str(cls.results)], check=False)
        cls.daemon.close()

    def run_job(self, job: Dict[str, Any]) -> Dict[str, Any]:
        answer = harness.submit(self.port, job)
        self.assertEqual(answer.status, 201, answer)
        return wait_status(self.port, answer.json()["id"], ("succeeded", "failed"), 60)

    def fill(self) -> Path:
        filler = self.results / "filler"
        with open(filler, "wb") as f:
            try:
                while True:
                    f.write(b"\0" * 65536)
                    f.flush()
            except OSError:
                pass
        return filler

    def test_result_too_big_fails_cleanly_then_jobs_succeed(self) -> None:
        # 2001 samples: about 1.4 MB of result files, more than the 1 MiB tmpfs holds.
        big = self.run_job(harness.quick("arm2-line", 2001))
        self.assertEqual(big["status"], "failed", big)
        self.assertEqual(big["error"]["code"], "storage", big["error"])
        self.assertTrue(big["error"]["message"], big["error"])
        print(f"  full disk: {big['error']}", file=sys.stderr)
        self.assertEqual(request(self.port, "GET", "/healthz").status, 200)
        # Nothing of the failed attempt is left taking the space: a small result fits.
        small = self.run_job(harness.quick("arm2-line", 11))
        self.assertEqual(small["status"], "succeeded", small)
        # Completely full: a small result fails too; freed again: it succeeds.
        filler = self.fill()
        try:
            full = self.run_job(harness.quick("arm2-circle", 11))
            self.assertEqual(full["status"], "failed", full)
            self.assertEqual(full["error"]["code"], "storage", full["error"])
            archive = request(self.port, "GET", f"/v1/jobs/{small['id']}/archive", timeout=60)
            self.assertIn(archive.status, (200, 507), archive)
            if archive.status == 507:
                self.assertEqual(archive.problem_type(),
                                 "https://dlcc.dev/problems/insufficient-storage")
        finally:
            filler.unlink()
        again = self.run_job(harness.quick("arm2-circle", 11))
        self.assertEqual(again["status"], "succeeded", again)
        result = request(self.port, "GET", f"/v1/jobs/{again['id']}/result")
        self.assertEqual(result.status, 200)
        # 507 insufficient-storage for the archive is the documented answer; nothing else.
        five = {k: v for k, v in harness.metrics_5xx(self.port).items() if 'status="507"' not in k}
        self.assertEqual(five, {})
        self.assertTrue(self.daemon.alive())


# -------------------------------------------------------------------- (e) past the time limit


class TimeLimitTest(DaemonCase):
    WORKERS = 1

    def test_solver_past_time_limit_fails_and_frees_the_worker(self) -> None:
        answer = harness.submit(self.port, slow_job(1000), query="?time_limit_s=1")
        self.assertEqual(answer.status, 201, answer)
        job_id = answer.json()["id"]
        self.assertEqual(answer.json()["time_limit_s"], 1.0)
        job = wait_status(self.port, job_id, ("succeeded", "failed", "cancelled"), 90)
        self.assertEqual(job["status"], "failed", job)
        self.assertEqual(job["error"]["code"], "time_limit", job["error"])
        # The only worker is free again: a quick job runs to the end.
        quick_id = harness.submit(self.port, harness.quick("arm2-line", 11)).json()["id"]
        self.assertEqual(wait_status(self.port, quick_id, ("succeeded", "failed"), 60)["status"],
                         "succeeded")
        self.assertNo5xx()


# ------------------------------------------------------------------------------ (f) security

TOKENS_CONFIG = f"""
[limits]
max_body_bytes = 65536
max_set_points = 100
max_starts = 4
max_sweep_jobs = 10
max_page_size = 50

[[auth.tokens]]
name = "reader"
token = "{READ_TOKEN}"
role = "read"

[[auth.tokens]]
name = "submitter"
token = "{SUBMIT_TOKEN}"
role = "submit"

[[auth.tokens]]
name = "admin"
token = "{ADMIN_TOKEN}"
role = "admin"
"""


def routes() -> List[tuple]:
    # In a scratch folder: `dlccd --print-routes` opens (creates) ./dlcc-data/dlcc.sqlite3
    # before it prints, so it would leave a database in the working directory.
    with tempfile.TemporaryDirectory(prefix="dlcc-rel-routes-") as cwd:
        out = subprocess.run([harness.dlccd_path(), "--print-routes"], capture_output=True,
                             text=True, check=True, cwd=cwd).stdout
    return [tuple(line.split()) for line in out.splitlines() if line.strip()]


class SecurityTest(DaemonCase):
    CONFIG = TOKENS_CONFIG
    ARGS = ("--log-level", "debug")
    WORKERS = 1

    @classmethod
    def setUpClass(cls) -> None:
        super().setUpClass()
        answer = harness.submit(cls.port, harness.quick("arm2-line", 11), token=SUBMIT_TOKEN)
        assert answer.status == 201, answer
        cls.job_id = answer.json()["id"]
        wait_status(cls.port, cls.job_id, ("succeeded",), 60, token=READ_TOKEN)

    def call(self, method: str, path: str, token: Optional[str]) -> Answer:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        body = None
        if method in ("POST", "PATCH"):
            body = b"{}"
            headers["Content-Type"] = ("application/merge-patch+json" if method == "PATCH"
                                       else "application/json")
        return request(self.port, method, path, body, headers)

    def concrete(self, path: str) -> str:
        path = path.replace("/v1/jobs/{id}", f"/v1/jobs/{self.job_id}")
        return (path.replace("{id}", "x0000000000000000000000")
                .replace("{name}", "result.json" if "/files/" in path else "arm2-line"))

    def test_every_route_needs_its_role(self) -> None:
        table = routes()
        self.assertGreater(len(table), 20)
        checked = 0
        for method, path, role in table:
            url = self.concrete(path)
            with self.subTest(route=f"{method} {path}"):
                if role == "public":
                    self.assertNotIn(self.call(method, url, None).status, (401, 403))
                    continue
                none = self.call(method, url, None)
                self.assertEqual(none.status, 401, none)
                self.assertTrue(none.is_problem())
                self.assertIn("www-authenticate", none.headers)
                self.assertEqual(self.call(method, url, WRONG_TOKEN).status, 401)
                read = self.call(method, url, READ_TOKEN)
                if role == "read":
                    self.assertNotIn(read.status, (401, 403), read)
                else:
                    self.assertEqual(read.status, 403, read)
                    self.assertTrue(read.is_problem())
                for token in (SUBMIT_TOKEN, ADMIN_TOKEN) if role in ("read", "submit") else (
                        ADMIN_TOKEN,):
                    self.assertNotIn(self.call(method, url, token).status, (401, 403))
                checked += 1
        self.assertGreater(checked, 20)
        # Malformed Authorization headers.
        for header in ("Bearer", "Bearer ", "Basic " + READ_TOKEN, READ_TOKEN,
                       "Bearer " + READ_TOKEN + "x", "bearer  " + READ_TOKEN):
            a = request(self.port, "GET", "/v1/jobs", headers={"Authorization": header})
            self.assertEqual(a.status, 401, (header, a))

    def test_path_traversal(self) -> None:
        sid = self.job_id
        attempts = [
            "/v1/jobs/../../etc/passwd", "/v1/jobs/..%2F..%2Fetc%2Fpasswd",
            "/v1/jobs/%2e%2e/%2e%2e/dlcc.sqlite3", "/v1/jobs/%2E%2E%2F%2E%2E%2Fdlcc.sqlite3",
            "/v1/jobs/..%252F..%252Fdlcc.sqlite3", "/v1/jobs/%2Fetc%2Fpasswd",
            "/v1/jobs/..\\..\\dlcc.sqlite3", "/v1/jobs/" + sid + "%00", "/v1/jobs/.",
            "/v1/jobs/" + sid + "/files/../../dlcc.sqlite3",
            "/v1/jobs/" + sid + "/files/..%2F..%2Fdlcc.sqlite3",
            "/v1/jobs/" + sid + "/files/%2e%2e%2f%2e%2e%2fdlcc.sqlite3",
            "/v1/jobs/" + sid + "/files/%2e%2e",
            "/v1/jobs/" + sid + "/files/..",
            "/v1/jobs/" + sid + "/files/.",
            "/v1/jobs/" + sid + "/files/..%5c..%5cdlcc.sqlite3",
            "/v1/jobs/" + sid + "/files/%252e%252e%252fdlcc.sqlite3",
            "/v1/jobs/" + sid + "/files/%2Fetc%2Fpasswd",
            "/v1/jobs/" + sid + "/files/result.json%00.csv",
            "/v1/jobs/" + sid + "/files/result.json%2F..%2F..%2F..%2Fdlcc.sqlite3",
            "/v1/jobs/" + sid + "/files/.incoming",
            "/v1/jobs/" + sid + "/files/archive.tar.gz/../result.json",
            "/v1/jobs/..%2F" + sid + "/result",
            "/v1/jobs/" + sid + "%2F..%2F..%2Fx/archive",
            "/v1/sweeps/..%2F..%2Fdlcc.sqlite3/archive",
            "/v1/sweeps/%2e%2e%2fsweeps/summary",
            "/v1/examples/..%2F..%2F..%2Fetc%2Fpasswd",
            "/v1/schedules/..%2Fx/runs",
            "/../../../etc/passwd", "/v1/../../etc/passwd",
        ]
        for path in attempts:
            with self.subTest(path=path):
                a = request(self.port, "GET", path,
                            headers={"Authorization": f"Bearer {READ_TOKEN}"})
                self.assertIn(a.status, (400, 404), a)
                self.assertNotIn(b"SQLite format 3", a.body)
                self.assertNotIn(b"root:", a.body)
        ok = request(self.port, "GET", f"/v1/jobs/{sid}/files/result.json",
                     headers={"Authorization": f"Bearer {READ_TOKEN}"})
        self.assertEqual(ok.status, 200)
        self.assertNo5xx(READ_TOKEN)

    def check_members(self, body: bytes) -> List[str]:
        with tarfile.open(fileobj=io.BytesIO(body), mode="r:gz") as archive:
            members = archive.getmembers()
        self.assertTrue(members)
        tops = set()
        for m in members:
            name = m.name
            self.assertFalse(name.startswith("/"), name)
            self.assertNotIn("..", Path(name).parts, name)
            self.assertNotIn("\\", name)
            self.assertTrue(m.isfile() or m.isdir(), f"{name}: type {m.type!r}")
            self.assertFalse(m.issym() or m.islnk() or m.isdev(), name)
            self.assertEqual(m.mode & 0o7000, 0, f"{name}: setuid/setgid/sticky")
            tops.add(Path(name).parts[0])
        self.assertEqual(len(tops), 1, f"members not inside one folder: {sorted(tops)}")
        return [m.name for m in members]

    def test_archive_members_stay_inside_one_folder(self) -> None:
        a = request(self.port, "GET", f"/v1/jobs/{self.job_id}/archive",
                    headers={"Authorization": f"Bearer {READ_TOKEN}"}, timeout=60)
        self.assertEqual(a.status, 200, a)
        names = self.check_members(a.body)
        self.assertTrue(any(n.endswith("/result.json") for n in names), names)
        # A sweep's archive (summary plus every job's archive), members likewise.
        sweep = json.loads((harness.REPO / "schemas/examples/sweeps/planar-chain-grid.json")
                           .read_text())
        sweep["parameters"][0]["range"]["count"] = 2
        sweep["parameters"][1]["values"] = [17]
        sweep["template"]["solver"] = {"enabled": False}
        sweep["template"]["given_path"]["samples"] = 11
        s = request(self.port, "POST", "/v1/sweeps", json.dumps(sweep).encode(),
                    {"Content-Type": "application/json",
                     "Authorization": f"Bearer {SUBMIT_TOKEN}"})
        self.assertEqual(s.status, 201, s)
        sid = s.json()["id"]
        deadline = time.monotonic() + 60
        while harness.get_json(self.port, f"/v1/sweeps/{sid}", READ_TOKEN)["status"] not in (
                "succeeded", "failed", "cancelled"):
            self.assertLess(time.monotonic(), deadline, "sweep unfinished after 60 s")
            time.sleep(0.1)
        a = request(self.port, "GET", f"/v1/sweeps/{sid}/archive",
                    headers={"Authorization": f"Bearer {READ_TOKEN}"}, timeout=60)
        self.assertEqual(a.status, 200, a)
        self.check_members(a.body)

    def post(self, body: bytes, path: str = "/v1/jobs", headers: Optional[Dict] = None,
             token: str = SUBMIT_TOKEN) -> Answer:
        h = {"Content-Type": "application/json", "Authorization": f"Bearer {token}"}
        h.update(headers or {})
        return request(self.port, "POST", path, body, h, timeout=60)

    def test_input_limits(self) -> None:
        job = harness.quick("arm2-line", 11)
        auth = {"Authorization": f"Bearer {READ_TOKEN}"}

        def expect(answer: Answer, statuses: tuple, label: str) -> None:
            self.assertIn(answer.status, statuses, f"{label}: {answer}")
            self.assertTrue(answer.is_problem(), f"{label}: not a problem document: {answer}")

        cases = []
        # Body (max_body_bytes = 64 KiB here), nesting, every size the limits table names.
        cases.append(("body over max_body_bytes",
                      self.post(b" " * 70000 + json.dumps(job).encode()), (413,)))
        cases.append(("nesting 65 deep", self.post(b"[" * 65 + b"]" * 65), (400,)))
        deep = dict(job, name="deep")
        deep["robot"] = {"preset": "arm2", "x": json.loads("[" * 100 + "]" * 100)}
        cases.append(("nesting inside a value", self.post(json.dumps(deep).encode()), (400,)))
        sp = harness.example("arm2-line")
        sp["discretization"] = {"set_points": 101}
        cases.append(("set_points over max", self.post(json.dumps(sp).encode()), (400,)))
        st = harness.example("arm2-line")
        st["solver"] = {"starts": 5}
        cases.append(("starts over max", self.post(json.dumps(st).encode()), (400,)))
        cases.append(("samples huge", self.post(json.dumps(
            dict(job, given_path={"samples": 10 ** 12})).encode()), (400,)))
        cases.append(("name over 200 chars", self.post(json.dumps(
            dict(job, name="n" * 201)).encode()), (400,)))
        wp = dict(job)
        wp["task"] = dict(job["task"], path={"type": "waypoints",
                                             "points_m": [[0.1 + i * 1e-4, 0.1] for i in range(101)]})
        cases.append(("101 waypoints", self.post(json.dumps(wp).encode()), (400,)))
        sweep = json.loads((harness.REPO / "schemas/examples/sweeps/planar-chain-grid.json")
                           .read_text())
        sweep["parameters"][0]["range"]["count"] = 11
        sweep["parameters"][1]["values"] = [17]
        cases.append(("sweep over max_sweep_jobs",
                      self.post(json.dumps(sweep).encode(), "/v1/sweeps"), (400,)))
        cases.append(("time_limit_s over max", self.post(json.dumps(job).encode(),
                                                         "/v1/jobs?time_limit_s=1e9"), (400,)))
        cases.append(("time_limit_s negative", self.post(json.dumps(job).encode(),
                                                         "/v1/jobs?time_limit_s=-1"), (400,)))
        cases.append(("priority huge", self.post(json.dumps(job).encode(),
                                                 "/v1/jobs?priority=99999999999999999999"), (400,)))
        cases.append(("Idempotency-Key 201 chars", self.post(json.dumps(job).encode(),
                                                             headers={"Idempotency-Key": "k" * 201}),
                      (400,)))
        cases.append(("wrong content type", self.post(json.dumps(job).encode(),
                                                      headers={"Content-Type": "text/plain"}),
                      (415,)))
        cases.append(("page size over max", request(
            self.port, "GET", "/v1/jobs?limit=51", headers=auth), (400,)))
        cases.append(("page size 0", request(self.port, "GET", "/v1/jobs?limit=0",
                                             headers=auth), (400,)))
        cases.append(("bad page token", request(self.port, "GET", "/v1/jobs?page_token=%ff%00",
                                                headers=auth), (400,)))
        cases.append(("header 100 kB", request(self.port, "GET", "/v1/jobs",
                                               headers=dict(auth, **{"X-Big": "a" * 100000})),
                      (400, 431)))
        cases.append(("URL 100 kB", request(self.port, "GET", "/v1/jobs/" + "a" * 100000,
                                            headers=auth), (400, 404, 414)))
        cases.append(("query 20 kB", request(self.port, "GET", "/v1/jobs?name=" + "a" * 20000,
                                             headers=auth), (400, 414)))
        cases.append(("id 1000 chars", request(self.port, "GET", "/v1/jobs/" + "a" * 1000,
                                               headers=auth), (400, 404)))
        for label, answer, statuses in cases:
            with self.subTest(label):
                expect(answer, statuses, label)
        # 2000 header lines: refused or served, never a 5xx.
        many = request(self.port, "GET", "/healthz",
                       headers={f"X-H{i}": "a" for i in range(2000)})
        self.assertLess(many.status, 500)
        self.assertServing()
        self.assertNo5xx(READ_TOKEN)

    # Was a defect (decompression bomb): cpp-httplib (built with zlib) inflated a request body
    # sent with `Content-Encoding: gzip` without any limit, max_body_bytes applying to the
    # compressed bytes only: a 20 kB gzip inflating to 20 MB (64 KiB limit here) was accepted
    # with 201. Now any Content-Encoding but identity is refused with 415 before the body is
    # read (server/http_api.cc, RefuseBeforeBody), naming the header. Reproduce: `python3 -c
    # "import gzip,sys; sys.stdout.buffer.write(gzip.compress(open('job.json','rb').read() +
    # b' ' * 20_000_000))" > bomb.gz; curl -XPOST -H 'Content-Type: application/json' -H
    # 'Content-Encoding: gzip' --data-binary @bomb.gz 127.0.0.1:PORT/v1/jobs` (415).
    def test_gzip_body_is_bounded_after_inflating(self) -> None:
        job = harness.quick("arm2-line", 11)
        bomb = gzip.compress(json.dumps(job).encode() + b" " * (20 * 1024 * 1024))
        self.assertLess(len(bomb), 65536)
        a = self.post(bomb, headers={"Content-Encoding": "gzip"})
        self.assertTrue(self.daemon.alive())
        self.assertIn(a.status, (400, 413, 415), a)
        self.assertTrue(a.is_problem(), a)
        self.assertEqual(a.json().get("parameter"), "Content-Encoding", a)
        # Every encoding cpp-httplib knows (gzip, deflate, br), and one it does not.
        small = gzip.compress(json.dumps(job).encode())
        for encoding in ("deflate", "br", "x-unknown"):
            with self.subTest(encoding):
                b = self.post(small, headers={"Content-Encoding": encoding})
                self.assertEqual(b.status, 415, b)
        # A Content-Length over max_body_bytes is refused before the body is read, and the
        # client reads the answer (no reset) although it sent 1 MB the daemon never read.
        c = self.post(b" " * (1 << 20) + json.dumps(job).encode())
        self.assertEqual(c.status, 413, c)
        self.assertTrue(c.is_problem(), c)
        self.assertServing()

    def test_no_secret_in_logs(self) -> None:
        for token in (READ_TOKEN, SUBMIT_TOKEN, WRONG_TOKEN, ADMIN_TOKEN):
            request(self.port, "GET", "/v1/jobs?limit=1",
                    headers={"Authorization": f"Bearer {token}"})
        time.sleep(0.3)
        text = "".join(p.read_text(errors="replace") for p in self.daemon.root.glob("*.log"))
        text += "".join(p.read_text(errors="replace") for p in self.daemon.root.glob("stderr-*"))
        self.assertIn("GET /v1/jobs", text, "the debug log has no request lines")
        for token in (READ_TOKEN, SUBMIT_TOKEN, ADMIN_TOKEN):
            self.assertNotIn(token, text, "a configured token appears in the log")
        for token in (READ_TOKEN, SUBMIT_TOKEN, ADMIN_TOKEN, WRONG_TOKEN):
            self.assertNotIn(token[10:], text, "a bearer token appears in the log")

    def test_metrics_need_a_token_and_no_5xx(self) -> None:
        self.assertEqual(request(self.port, "GET", "/metrics").status, 401)
        self.assertNo5xx(READ_TOKEN)


class ListenWithoutTokensTest(unittest.TestCase):
    def test_refuses_non_loopback_without_tokens(self) -> None:
        with tempfile.TemporaryDirectory(prefix="dlcc-rel-listen-") as tmp:
            r = subprocess.run([harness.dlccd_path(), "--data-dir", f"{tmp}/data", "--listen",
                                "0.0.0.0:0", "--port-file", f"{tmp}/port"],
                               capture_output=True, text=True, timeout=30)
            self.assertNotEqual(r.returncode, 0)
            self.assertFalse(Path(f"{tmp}/port").exists())
            self.assertRegex(r.stderr + r.stdout, "(?i)token|loopback")

    def test_non_loopback_with_tokens_starts(self) -> None:
        config = f'[[auth.tokens]]\nname = "r"\ntoken = "{READ_TOKEN}"\nrole = "read"\n'
        with Daemon(config=config, workers=1, listen="0.0.0.0:0") as d:
            d.start()
            self.assertEqual(request(d.port, "GET", "/v1/jobs").status, 401)
            self.assertEqual(request(d.port, "GET", "/healthz").status, 200)


class QueueLimitTest(DaemonCase):
    ARGS = ("--max-queued", "3")
    WORKERS = 1

    def test_queue_full_is_429_with_retry_after(self) -> None:
        harness.submit(self.port, slow_job(400))  # keeps the only worker busy
        time.sleep(0.5)
        answers = [harness.submit(self.port, harness.quick("arm2-line", 11)) for _ in range(6)]
        statuses = [a.status for a in answers]
        self.assertIn(429, statuses, statuses)
        self.assertEqual(statuses.count(201), 3, statuses)
        refused = [a for a in answers if a.status == 429][0]
        self.assertEqual(refused.problem_type(), "https://dlcc.dev/problems/queue-full")
        self.assertIn("retry-after", refused.headers)
        self.assertNo5xx()


if __name__ == "__main__":
    rest = harness.take_binary_args(sys.argv[1:])
    harness.dlccd_path()
    unittest.main(argv=[sys.argv[0]] + rest)
