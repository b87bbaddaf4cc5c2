#!/usr/bin/env python3
"""Study throughput of dlccd (docs/PERFORMANCE.md, "Study throughput").

Starts a real dlccd, submits one N-job sweep of planar-arm tasks with every default on (four
starts, verification, refinement, the Ipopt cross-check cold and warm), waits for it, then
downloads every job's archive. Reports jobs per minute, where the time went per phase (summed
over the sweep from each result's `timings`, plus the store's part from /metrics and the
archive downloads), dlccd's peak resident memory and the store's size on disk.

    tests/bench/throughput_bench.py --jobs 1000                     # SQLite (the default store)
    tests/bench/throughput_bench.py --jobs 1000 --store "$DLCC_TEST_POSTGRES_URL"

The tasks: schemas/examples/sweeps/planar-chain-grid.json's 2-link arm on a support (ZMP and
jerk rows on, m = 40), its duration swept over 0.9-1.3 s and its elbow's stall torque over
15-21 N m (10 values when --jobs is a multiple of 10, else the duration alone). Standard
library only.
"""
import argparse
import json
import math
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

ROOT = pathlib.Path(__file__).resolve().parents[2]
PHASES = ["given_path_s", "starts_s", "verification_s", "refinement_s", "crosscheck_cold_s",
          "crosscheck_warm_s", "documents_s"]


def request(url, body=None, timeout=600):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method="POST" if body is not None else "GET")
    if body is not None:
        req.add_header("Content-Type", "application/json")
    with urllib.request.urlopen(req, timeout=timeout) as answer:
        return answer.read()


def sweep_description(jobs, set_points):
    sweep = json.loads((ROOT / "schemas/examples/sweeps/planar-chain-grid.json").read_text())
    template = sweep["template"]
    template["discretization"] = {"set_points": set_points}
    sweep["name"] = f"throughput: {jobs} planar-arm jobs"
    torque = "/robot/planar_chain/links/1/motor/stall_torque_Nm"
    if jobs % 10 == 0 and jobs >= 20:
        sweep["parameters"] = [
            {"pointer": "/task/duration_s", "range": {"start": 0.9, "stop": 1.3, "count": jobs // 10}},
            {"pointer": torque, "range": {"start": 15, "stop": 21, "count": 10}}]
    else:
        sweep["parameters"] = [{"pointer": "/task/duration_s",
                                "range": {"start": 0.9, "stop": 1.3, "count": jobs}}]
    return sweep


def metric(text, name):
    for line in text.splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return math.nan


def peak_rss_mb(pid):
    try:
        for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return math.nan


def folder_bytes(path):
    return sum(f.stat().st_size for f in pathlib.Path(path).rglob("*") if f.is_file())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=1000, help="jobs in the sweep (default 1000)")
    parser.add_argument("--set-points", type=int, default=40, help="Euler intervals m (default 40)")
    parser.add_argument("--workers", type=int, default=0, help="dlccd --workers (default 0: one per core)")
    parser.add_argument("--store", default="", help="dlccd --store URL (default: SQLite in the data dir)")
    parser.add_argument("--crosscheck", default="process", choices=["process", "in_process"],
                        help="dlccd --crosscheck (default process)")
    parser.add_argument("--build", default=str(ROOT / "build"), help="the build folder")
    parser.add_argument("--keep", action="store_true", help="keep the data folder and print where")
    args = parser.parse_args()
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")

    work = pathlib.Path(tempfile.mkdtemp(prefix="dlcc-throughput-"))
    port_file = work / "port"
    command = [str(pathlib.Path(args.build) / "server/dlccd"), "--data-dir", str(work / "data"),
               "--listen", "127.0.0.1:0", "--port-file", str(port_file), "--workers", str(args.workers),
               "--max-queued", str(max(10000, 2 * args.jobs)), "--log-level", "warn",
               "--log-file", str(work / "dlccd.log"), "--crosscheck", args.crosscheck]
    if args.store:
        command += ["--store", args.store]
    daemon = subprocess.Popen(command)
    try:
        for _ in range(200):
            if port_file.exists() and port_file.read_text().strip():
                break
            if daemon.poll() is not None:
                sys.exit(f"dlccd exited with {daemon.returncode}; see {work / 'dlccd.log'}")
            time.sleep(0.05)
        url = f"http://127.0.0.1:{port_file.read_text().strip()}"
        began = time.monotonic()
        sweep = json.loads(request(url + "/v1/sweeps", sweep_description(args.jobs, args.set_points)))
        sweep_id = sweep["id"]
        last_report = began
        while True:
            state = json.loads(request(f"{url}/v1/sweeps/{sweep_id}"))
            if state["status"] not in ("queued", "running"):
                break
            if time.monotonic() - last_report > 30:
                last_report = time.monotonic()
                print(f"  {time.monotonic() - began:7.1f} s: {state['counts']}", file=sys.stderr, flush=True)
            time.sleep(0.5)
        wall = time.monotonic() - began
        summary = json.loads(request(f"{url}/v1/sweeps/{sweep_id}/summary"))
        rows = summary["rows"]
        metrics = request(url + "/metrics").decode()
        # Every job's archive, downloaded and checked.
        archive_began = time.monotonic()
        archives, archive_bytes = 0, 0
        for row in rows:
            if row["status"] != "succeeded":
                continue
            body = request(f"{url}/v1/jobs/{row['job_id']}/archive")
            if body[:2] == b"\x1f\x8b":
                archives += 1
                archive_bytes += len(body)
        archive_s = time.monotonic() - archive_began
        rss = peak_rss_mb(daemon.pid)
        store_mb = folder_bytes(work / "data") / 1e6
    finally:
        daemon.terminate()
        daemon.wait(timeout=60)

    succeeded = sum(1 for r in rows if r["status"] == "succeeded")
    totals = {p: 0.0 for p in PHASES}
    run_s = []
    for r in rows:
        for p in PHASES:
            if isinstance(r.get("timings"), dict):
                totals[p] += r["timings"].get(p, 0.0)
        if r.get("run_s") is not None:
            run_s.append(r["run_s"])
    run_s.sort()
    store_s = metric(metrics, "dlcc_result_store_seconds_total")
    # The verdict reads "4 of 4 starts agree on ..." when every start agrees.
    agree = sum(1 for r in rows if isinstance(r.get("agreement"), str)
                and re.match(r"^(\d+) of \1 starts agree", r["agreement"]))
    print(f"store: {args.store.split('@')[-1] if args.store else 'SQLite'}, workers: {args.workers or os.cpu_count()}, "
          f"m = {args.set_points}, cross-check: {args.crosscheck}")
    print(f"jobs: {len(rows)} submitted, {succeeded} succeeded, {archives} archives downloaded "
          f"({archive_bytes / 1e6:.1f} MB)")
    print(f"wall: {wall:.1f} s for the sweep, {60.0 * len(rows) / wall:.1f} jobs per minute "
          f"({wall / 60.0:.1f} min; 1,000 jobs at this rate: {1000.0 * wall / len(rows) / 60.0:.1f} min)")
    if run_s:
        print(f"run_s per job: median {run_s[len(run_s) // 2]:.3f} s, max {run_s[-1]:.3f} s")
    print(f"starts agreeing on every job: {agree} of {len(rows)}")
    print("phase seconds summed over the sweep (per job in brackets):")
    for p in PHASES:
        print(f"  {p:18s} {totals[p]:9.1f}  ({totals[p] / max(1, len(rows)):.3f})")
    print(f"  {'store (/metrics)':18s} {store_s:9.1f}  ({store_s / max(1, succeeded):.3f})")
    print(f"  {'archive download':18s} {archive_s:9.1f}  ({archive_s / max(1, archives):.3f})")
    print(f"dlccd peak RSS: {rss:.0f} MB; data folder on disk: {store_mb:.1f} MB"
          + (" (files; the database is PostgreSQL's)" if args.store else " (database and files)"))
    if args.keep:
        print(f"kept: {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)
    return 0 if succeeded == len(rows) == args.jobs and archives == succeeded else 1


if __name__ == "__main__":
    sys.exit(main())
