"""Shared support of the reliability tests (standard library only).

A real dlccd on 127.0.0.1 port 0 (``--port-file``) with its own temporary data directory, as in
tests/server/daemon_process.h: start, kill with any signal (by its PID only), restart on the same
data directory, clean up. Plus a small raw HTTP client (http.client, one connection per call or a
kept-alive one per thread), paging through ``GET /v1/jobs``, and the example jobs.

The daemon binary comes from ``--dlccd PATH`` on the command line, else the ``DLCCD`` environment
variable; the CLI from ``--cli PATH`` or ``DLCC_CLI`` (optional). ctest passes
``$<TARGET_FILE:dlccd>`` and ``$<TARGET_FILE:dlcc>`` (tests/reliability/CMakeLists.txt).
"""

from __future__ import annotations

import copy
import http.client
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Tuple

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
EXAMPLES = REPO / "schemas" / "examples" / "valid"


def take_binary_args(argv: List[str]) -> List[str]:
    """Removes ``--dlccd PATH`` and ``--cli PATH`` from argv (into DLCCD / DLCC_CLI) and returns
    the rest, so unittest.main and argparse see only their own arguments."""
    rest: List[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        for flag, env in (("--dlccd", "DLCCD"), ("--cli", "DLCC_CLI")):
            if arg == flag and i + 1 < len(argv):
                os.environ[env] = argv[i + 1]
                i += 1
                break
            if arg.startswith(flag + "="):
                os.environ[env] = arg.split("=", 1)[1]
                break
        else:
            rest.append(arg)
        i += 1
    return rest


def dlccd_path() -> str:
    path = os.environ.get("DLCCD", "")
    if not path or not os.access(path, os.X_OK):
        raise SystemExit(
            f"dlccd not found (DLCCD={path!r}): pass --dlccd PATH or set DLCCD, "
            "e.g. --dlccd build/server/dlccd"
        )
    return str(Path(path).resolve())


# ---------------------------------------------------------------------------------------- HTTP


class Answer:
    """One HTTP answer: status, headers (lower-case names), body bytes."""

    def __init__(self, status: int, headers: Dict[str, str], body: bytes) -> None:
        self.status = status
        self.headers = headers
        self.body = body

    def json(self) -> Any:
        return json.loads(self.body.decode("utf-8"))

    def is_problem(self) -> bool:
        return self.headers.get("content-type", "").startswith("application/problem+json")

    def problem_type(self) -> str:
        try:
            return str(self.json().get("type", ""))
        except (ValueError, AttributeError):
            return ""

    def __repr__(self) -> str:
        return f"Answer({self.status}, {self.body[:300]!r})"


def request(
    port: int,
    method: str,
    path: str,
    body: Optional[bytes] = None,
    headers: Optional[Dict[str, str]] = None,
    timeout: float = 30.0,
    connection: Optional[http.client.HTTPConnection] = None,
) -> Answer:
    """One request; a new connection unless one is given (kept alive by the caller)."""
    own = connection is None
    conn = connection or http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        conn.request(method, path, body=body, headers=headers or {})
        response = conn.getresponse()
        data = response.read()
        return Answer(response.status, {k.lower(): v for k, v in response.getheaders()}, data)
    finally:
        if own:
            conn.close()


def get_json(port: int, path: str, token: Optional[str] = None, timeout: float = 30.0) -> Any:
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    answer = request(port, "GET", path, headers=headers, timeout=timeout)
    if answer.status != 200:
        raise AssertionError(f"GET {path}: {answer.status} {answer.body[:500]!r}")
    return answer.json()


def submit(
    port: int,
    job: Dict[str, Any],
    key: Optional[str] = None,
    query: str = "",
    token: Optional[str] = None,
    timeout: float = 30.0,
    connection: Optional[http.client.HTTPConnection] = None,
) -> Answer:
    headers = {"Content-Type": "application/json"}
    if key is not None:
        headers["Idempotency-Key"] = key
    if token:
        headers["Authorization"] = f"Bearer {token}"
    return request(port, "POST", "/v1/jobs" + query, json.dumps(job).encode(), headers, timeout,
                   connection)


def all_jobs(port: int, page_size: int = 100, token: Optional[str] = None) -> List[Dict[str, Any]]:
    """Every job, walking every page of GET /v1/jobs (next_page_token until null)."""
    jobs: List[Dict[str, Any]] = []
    token_q = ""
    pages = 0
    while True:
        page = get_json(port, f"/v1/jobs?limit={page_size}{token_q}", token=token, timeout=60)
        jobs.extend(page["jobs"])
        pages += 1
        nxt = page.get("next_page_token")
        if not nxt:
            return jobs
        if pages > 1_000_000:
            raise AssertionError("GET /v1/jobs never ends")
        token_q = "&page_token=" + nxt


def wait_all_finished(port: int, ids: Iterable[str], timeout: float) -> Dict[str, Dict[str, Any]]:
    """Polls GET /v1/jobs/{id} for each id until finished; returns the final jobs."""
    deadline = time.monotonic() + timeout
    done: Dict[str, Dict[str, Any]] = {}
    pending = list(ids)
    while pending:
        still = []
        for job_id in pending:
            job = get_json(port, f"/v1/jobs/{job_id}")
            if job["status"] in ("succeeded", "failed", "cancelled"):
                done[job_id] = job
            else:
                still.append(job_id)
        pending = still
        if pending:
            if time.monotonic() > deadline:
                raise AssertionError(f"{len(pending)} jobs unfinished after {timeout} s, e.g. "
                                     f"{pending[:5]}")
            time.sleep(0.2)
    return done


def metrics_5xx(port: int, token: Optional[str] = None) -> Dict[str, float]:
    """dlcc_http_requests_total samples with a 5xx status label, from GET /metrics."""
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    text = request(port, "GET", "/metrics", headers=headers).body.decode()
    out: Dict[str, float] = {}
    for line in text.splitlines():
        if line.startswith("dlcc_http_requests_total{") and 'status="5' in line:
            labels, value = line.rsplit(" ", 1)
            if float(value) > 0:
                out[labels] = float(value)
    return out


# ------------------------------------------------------------------------------------ results


def without_wall_clock(value: Any) -> Any:
    """The result without what depends on the wall clock, as WithoutWallClock in
    tests/server/daemon_process.h: ``timings``, ``elapsed_s``, and a ``time_s`` that is a solve
    time (beside ``iterations``, ``steps`` or ``rhs_evaluations``; elsewhere it is a time on the
    trajectory and kept). Found by comparing two clean runs of arm2-line: these are the only keys
    that differ."""
    if isinstance(value, dict):
        out = {}
        for key, child in value.items():
            if key in ("timings", "elapsed_s"):
                continue
            if key == "time_s" and any(k in value for k in ("iterations", "steps",
                                                             "rhs_evaluations")):
                continue
            out[key] = without_wall_clock(child)
        return out
    if isinstance(value, list):
        return [without_wall_clock(v) for v in value]
    return value


def first_difference(a: Any, b: Any, where: str = "") -> Optional[str]:
    if type(a) is not type(b):
        return f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a or key not in b:
                return f"{where}/{key}: only in one"
            d = first_difference(a[key], b[key], f"{where}/{key}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{where}: length {len(a)} vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{where}/{i}")
            if d:
                return d
        return None
    return None if a == b else f"{where}: {a!r} vs {b!r}"


def example(name: str) -> Dict[str, Any]:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


def quick(name: str = "arm2-line", samples: int = 101, label: Optional[str] = None) -> Dict[str, Any]:
    """An example with the given path only (no optimal trajectory): 5-10 ms of solver time for
    arm2 at 101 samples on this machine, about 90 ms at 2001."""
    job = copy.deepcopy(example(name))
    job["solver"] = {"enabled": False}
    job["given_path"] = {"samples": samples}
    if label is not None:
        job["name"] = label
    return job


# ------------------------------------------------------------------------------------- daemon


class Daemon:
    """A dlccd on its own temporary folder (data dir ``<root>/data``) and a free port.

    ``start()`` may be called again after ``kill()``: same data directory, new port and log.
    ``close()`` kills the process (by its PID) and removes the folder."""

    def __init__(self, *args: str, workers: int = 2, config: Optional[str] = None,
                 root: Optional[Path] = None, data_dir: Optional[Path] = None,
                 listen: str = "127.0.0.1:0") -> None:
        self.listen = listen
        self.binary = dlccd_path()
        self.root = Path(root) if root else Path(tempfile.mkdtemp(prefix="dlcc-rel-"))
        self.data_dir = Path(data_dir) if data_dir else self.root / "data"
        self.args = list(args)
        self.workers = workers
        self.config_path: Optional[Path] = None
        if config is not None:
            self.config_path = self.root / "dlccd.toml"
            self.config_path.write_text(config)
        self.process: Optional[subprocess.Popen] = None
        self.port = 0
        self.starts = 0
        self.log_path = self.root / "dlccd-0.log"

    def command(self) -> List[str]:
        cmd = [self.binary, "--data-dir", str(self.data_dir), "--listen", self.listen,
               "--port-file", str(self.root / "port"), "--workers", str(self.workers),
               "--log-file", str(self.log_path)]
        if self.config_path is not None:
            cmd += ["--config", str(self.config_path)]
        return cmd + self.args

    def start(self, timeout: float = 30.0, preexec_fn: Any = None) -> "Daemon":
        port_file = self.root / "port"
        if port_file.exists():
            port_file.unlink()
        self.starts += 1
        self.log_path = self.root / f"dlccd-{self.starts}.log"
        with open(self.root / f"stderr-{self.starts}.txt", "wb") as stderr:
            self.process = subprocess.Popen(self.command(), stdin=subprocess.DEVNULL,
                                            stdout=subprocess.DEVNULL, stderr=stderr,
                                            preexec_fn=preexec_fn)
        deadline = time.monotonic() + timeout
        while True:
            if port_file.exists():
                text = port_file.read_text().strip()
                if text.isdigit() and int(text) > 0:
                    self.port = int(text)
                    return self
            if self.process.poll() is not None:
                raise RuntimeError(f"dlccd exited {self.process.returncode}:\n{self.log()}")
            if time.monotonic() > deadline:
                self.kill()
                raise RuntimeError(f"dlccd wrote no port file in {timeout} s:\n{self.log()}")
            time.sleep(0.02)

    @property
    def pid(self) -> int:
        return self.process.pid if self.process else -1

    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def kill(self, sig: int = signal.SIGKILL, timeout: float = 30.0) -> Optional[int]:
        """Sends ``sig`` to this daemon's PID and waits for it; returns the exit code."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            os.kill(self.process.pid, sig)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.kill(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=10)
        code = self.process.returncode
        self.process = None
        return code

    def stop(self) -> Optional[int]:
        return self.kill(signal.SIGTERM)

    def log(self, tail: int = 6000) -> str:
        text = ""
        for path in sorted(self.root.glob("dlccd-*.log")) + sorted(self.root.glob("stderr-*.txt")):
            try:
                text += f"--- {path.name}\n" + path.read_text(errors="replace")[-tail:]
            except OSError:
                pass
        return text[-tail:]

    def close(self) -> None:
        try:
            self.kill()
        finally:
            shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> "Daemon":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def percentile(sorted_values: List[float], p: float) -> float:
    if not sorted_values:
        return float("nan")
    k = min(len(sorted_values) - 1, max(0, int(round(p / 100.0 * (len(sorted_values) - 1)))))
    return sorted_values[k]


def log(*parts: Any) -> None:
    print(*parts, flush=True)
    sys.stdout.flush()
