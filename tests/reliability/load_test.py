#!/usr/bin/env python3
"""Load: many job submissions from concurrent clients on loopback while the workers run.

    python3 tests/reliability/load_test.py --dlccd build/server/dlccd [--jobs 10000] [--clients 16]

``--clients`` threads (16) share ``--jobs`` submissions (10,000) of a cheap job (arm2-line, the
given path only at 11 samples: about 2 ms of solver time, 24 kB of results), each with its own
Idempotency-Key and name, over one kept-alive connection per thread (a new one after an error,
re-sending the same key). Every 100th submission is sent twice with the same key: the second
answer must be a 201 ``Idempotent-Replayed: true`` with the same id. ``--max-queued`` is set above
the job count so no submission is refused for a full queue; the workers run meanwhile and jobs may
still be queued at the end (that is fine).

Then: walking every page of GET /v1/jobs (500 a page), ids are unique, their number equals the
number of accepted submissions and the set of ids equals the set acknowledged (names too), 0
answers were 5xx (by the client's count and by dlcc_http_requests_total in /metrics) and every
answer was a 201. Throughput and latency percentiles are printed for the record, never asserted.
Exit status 0 on success, 1 otherwise.
"""

from __future__ import annotations

import argparse
import http.client
import json
import sys
import threading
import time
import uuid
from collections import Counter
from pathlib import Path
from typing import Dict, List, Tuple

sys.path.insert(0, str(Path(__file__).resolve().parent))
import harness  # noqa: E402
from harness import Daemon, log  # noqa: E402


def main(argv: List[str]) -> int:
    rest = harness.take_binary_args(argv)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=10000)
    parser.add_argument("--clients", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--time-limit", type=float, default=600.0,
                        help="give up (fail) when submitting takes longer than this")
    args = parser.parse_args(rest)
    harness.dlccd_path()

    template = harness.quick("arm2-line", 11)
    run_tag = uuid.uuid4().hex[:8]
    errors: List[str] = []
    lock = threading.Lock()
    statuses: Counter = Counter()
    accepted: Dict[str, str] = {}  # name -> id
    latencies: List[float] = []
    replays = Counter()
    network_errors = Counter()
    deadline = time.monotonic() + args.time_limit

    daemon = Daemon("--max-queued", str(args.jobs + 1000), "--http-threads",
                    str(args.clients + 8), workers=args.workers)
    try:
        daemon.start()
        port = daemon.port

        def client(c: int) -> None:
            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            mine = range(c, args.jobs, args.clients)
            local_lat: List[float] = []
            for i in mine:
                name = f"load-{run_tag}-{i:05d}"
                job = dict(template, name=name)
                body = json.dumps(job).encode()
                key = f"{run_tag}-{i}"
                sends = 2 if i % 100 == 0 else 1
                for attempt in range(sends):
                    answer = None
                    for tries in range(5):
                        if time.monotonic() > deadline:
                            with lock:
                                errors.append(f"client {c}: time limit reached")
                            return
                        t0 = time.perf_counter()
                        try:
                            conn.request("POST", "/v1/jobs", body=body, headers={
                                "Content-Type": "application/json", "Idempotency-Key": key})
                            r = conn.getresponse()
                            data = r.read()
                            answer = harness.Answer(
                                r.status, {k.lower(): v for k, v in r.getheaders()}, data)
                            local_lat.append(time.perf_counter() - t0)
                            break
                        except (OSError, http.client.HTTPException) as error:
                            with lock:
                                network_errors[type(error).__name__] += 1
                            conn.close()
                            conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
                    if answer is None:
                        with lock:
                            errors.append(f"{name}: no answer after 5 tries")
                        continue
                    with lock:
                        statuses[answer.status] += 1
                        if answer.status != 201:
                            errors.append(f"{name}: {answer.status} {answer.body[:200]!r}")
                            continue
                        job_id = answer.json()["id"]
                        if attempt == 0 and answer.headers.get("idempotent-replayed") != "true":
                            if name in accepted:
                                errors.append(f"{name} accepted twice")
                            accepted[name] = job_id
                        elif attempt == 0:
                            # Replayed on first send: only after a lost answer and a retry.
                            accepted.setdefault(name, job_id)
                        else:
                            replays["replayed" if answer.headers.get("idempotent-replayed") ==
                                    "true" else "not-replayed"] += 1
                            if accepted.get(name) != job_id:
                                errors.append(f"{name}: replay answered {job_id}, "
                                              f"not {accepted.get(name)}")
            conn.close()
            with lock:
                latencies.extend(local_lat)

        log(f"load_test: {args.jobs} submissions from {args.clients} clients, "
            f"{args.workers} workers, dlccd {daemon.binary}")
        started = time.perf_counter()
        threads = [threading.Thread(target=client, args=(c,)) for c in range(args.clients)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        elapsed = time.perf_counter() - started
        requests = sum(statuses.values())
        lat = sorted(latencies)
        log(f"{requests} requests in {elapsed:.1f} s: {requests / elapsed:.0f} requests/s; "
            f"latency p50 {harness.percentile(lat, 50) * 1000:.1f} ms, "
            f"p90 {harness.percentile(lat, 90) * 1000:.1f} ms, "
            f"p99 {harness.percentile(lat, 99) * 1000:.1f} ms, "
            f"max {lat[-1] * 1000 if lat else float('nan'):.1f} ms")
        log(f"answers by status: {dict(statuses)}; replays: {dict(replays)}; "
            f"network errors (retried): {dict(network_errors)}")

        counts = harness.get_json(port, "/v1/jobs?status=queued&limit=1")
        listed = harness.all_jobs(port, page_size=500)
        ids = Counter(j["id"] for j in listed)
        duplicated = sum(n - 1 for n in ids.values() if n > 1)
        names = Counter(j.get("name") for j in listed)
        dup_names = [n for n, k in names.items() if k > 1]
        lost = set(accepted.values()) - set(ids)
        extra = set(ids) - set(accepted.values())
        by_status = Counter(j["status"] for j in listed)
        five = harness.metrics_5xx(port)
        client_5xx = sum(n for s, n in statuses.items() if s >= 500)
        log(f"stored: {len(listed)} listed, {len(ids)} distinct ids, accepted {len(accepted)}; "
            f"lost {len(lost)}, extra {len(extra)}, duplicated {duplicated + len(dup_names)}; "
            f"by status now {dict(by_status)}; 5xx: client {client_5xx}, metrics {five or 0}")
        del counts
        if duplicated or dup_names:
            errors.append(f"duplicated ids {duplicated}, names {dup_names[:5]}")
        if lost:
            errors.append(f"{len(lost)} accepted jobs not listed, e.g. {sorted(lost)[:5]}")
        if extra:
            errors.append(f"{len(extra)} listed jobs never acknowledged, e.g. {sorted(extra)[:5]}")
        if len(ids) != len(accepted) or len(accepted) != args.jobs:
            errors.append(f"{len(ids)} stored, {len(accepted)} accepted, {args.jobs} submitted")
        if client_5xx or five:
            errors.append(f"5xx answers: client {client_5xx}, metrics {five}")
        if replays["not-replayed"]:
            errors.append(f"{replays['not-replayed']} repeated keys not answered as replays")
        if not daemon.alive():
            errors.append("dlccd is gone")
    except Exception as error:
        errors.append(f"{type(error).__name__}: {error}")
    finally:
        if errors:
            log(daemon.log())
        daemon.close()
    if errors:
        log(f"FAILED ({len(errors)} problems):")
        for e in errors[:30]:
            log("  " + e)
        return 1
    log(f"PASSED: {args.jobs} jobs accepted and stored exactly once, 0 lost, 0 5xx")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
