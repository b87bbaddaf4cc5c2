#!/usr/bin/env python3
"""kill -9 at random points of the job life cycle, then restart on the same data directory.

    python3 tests/reliability/kill9_trials.py --dlccd build/server/dlccd [--trials 20] [--seed N]

Each trial restarts dlccd on the same data directory, first re-sends (with the same
Idempotency-Key) every submission of the previous trial that got no answer, then does one of

* ``burst``:     a thread submits 20-60 jobs back to back; SIGKILL 0-200 ms into the burst,
                 while requests are in flight;
* ``queued``:    submits a slow job and 5-15 quick ones, SIGKILL 0-50 ms later (most queued);
* ``running``:   submits jobs, waits until a job is running, SIGKILL 0-1.2 s later;
* ``finishing``: submits a slow job, waits until a job runs and SIGKILLs 0.6-1.2 x the slow
                 job's reference run time later, around the time a job's result is written;

(a seeded RNG picks the phase, the counts and the delays; the seed is printed). The jobs are
``arm2-line`` and ``arm2-circle`` with the given path only (101 samples, milliseconds) and the
whole ``arm2-line`` example (optimal trajectory, cross-check, refinement: 1.5-2 s on 2 cores).
``[workers] max_attempts = 100`` so that a job killed in many trials still runs to the end.

At the end (daemon restarted once more, unanswered submissions re-sent): walking every page of
GET /v1/jobs, every submission that got a 201 is listed exactly once under the id it was given,
no name (each submission has its own) appears twice, every listed job succeeded, and every
result, without its wall-clock fields, equals the result of a clean reference run of the same
job. Exit status 0 on success, 1 with the reasons otherwise.
"""

from __future__ import annotations

import argparse
import http.client
import random
import sys
import threading
import time
import uuid
from collections import Counter
from pathlib import Path
from typing import Any, Dict, List, Optional

sys.path.insert(0, str(Path(__file__).resolve().parent))
import harness  # noqa: E402
from harness import Daemon, log  # noqa: E402

KINDS = {
    "q-line": lambda: harness.quick("arm2-line", 101),
    "q-circle": lambda: harness.quick("arm2-circle", 101),
    "slow": lambda: harness.example("arm2-line"),
}
PHASES = ["burst", "queued", "running", "finishing"]
CONFIG = "[workers]\nmax_attempts = 100\n"


class Submission:
    def __init__(self, trial: int, index: int, kind: str, seed: int) -> None:
        self.kind = kind
        self.name = f"k9-{seed}-t{trial:02d}-{index:03d}-{kind}"
        self.key = uuid.uuid4().hex
        self.job = KINDS[kind]()
        self.job["name"] = self.name
        self.job_id: Optional[str] = None  # set on a 201
        self.answers: List[Any] = []


class Run:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.rng = random.Random(args.seed)
        self.daemon = Daemon(workers=args.workers, config=CONFIG)
        self.submissions: List[Submission] = []
        self.unanswered: List[Submission] = []
        self.errors: List[str] = []
        self.lock = threading.Lock()
        self.reference: Dict[str, Any] = {}
        self.reference_run_s = 2.0
        self.kills = Counter()

    # -------------------------------------------------------------------- submitting

    def new(self, trial: int, kind: str) -> Submission:
        s = Submission(trial, len(self.submissions), kind, self.args.seed)
        self.submissions.append(s)
        return s

    def send(self, s: Submission, conn: Optional[http.client.HTTPConnection] = None) -> bool:
        """Submits; True on 201. A connection error leaves the submission unanswered."""
        try:
            answer = harness.submit(self.daemon.port, s.job, key=s.key, timeout=30,
                                    connection=conn)
        except (OSError, http.client.HTTPException) as error:
            with self.lock:
                s.answers.append(repr(error))
                self.unanswered.append(s)
            return False
        with self.lock:
            s.answers.append(answer.status)
            if answer.status == 201:
                job_id = answer.json()["id"]
                if s.job_id is not None and s.job_id != job_id:
                    self.errors.append(f"{s.name}: acknowledged as {s.job_id}, replayed as {job_id}")
                s.job_id = job_id
                return True
            if answer.status >= 500:
                self.errors.append(f"{s.name}: {answer.status} {answer.body[:300]!r}")
            else:
                self.errors.append(f"{s.name}: unexpected {answer.status} {answer.body[:300]!r}")
            return False

    def resend_unanswered(self) -> None:
        with self.lock:
            pending, self.unanswered = self.unanswered, []
        for s in pending:
            self.send(s)

    def any_running(self) -> bool:
        page = harness.get_json(self.daemon.port, "/v1/jobs?status=running&limit=1")
        return bool(page["jobs"])

    def wait_running(self, timeout: float = 30.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.any_running():
                return True
            time.sleep(0.01)
        return False

    # -------------------------------------------------------------------- reference

    def make_reference(self) -> None:
        """A clean daemon runs each kind once (the slow one twice, to show the comparison is
        deterministic) and keeps the results without their wall-clock fields."""
        with Daemon(workers=self.args.workers) as clean:
            clean.start()
            ids = {}
            for kind in list(KINDS) + ["slow-2"]:
                job = KINDS[kind.split("-2")[0]]()
                answer = harness.submit(clean.port, job)
                assert answer.status == 201, answer
                ids[kind] = answer.json()["id"]
            final = harness.wait_all_finished(clean.port, ids.values(), timeout=120)
            for kind, job_id in ids.items():
                assert final[job_id]["status"] == "succeeded", final[job_id]
                result = harness.without_wall_clock(
                    harness.get_json(clean.port, f"/v1/jobs/{job_id}/result"))
                result.pop("job_name", None)
                self.reference[kind] = result
            self.reference_run_s = float(final[ids["slow"]]["run_s"])
            diff = harness.first_difference(self.reference["slow"], self.reference.pop("slow-2"))
            if diff:
                raise SystemExit(f"two clean runs of arm2-line differ beyond timings: {diff}")
        log(f"reference: {len(self.reference)} kinds; the slow job ran {self.reference_run_s:.2f} s"
            " (two clean runs identical without wall-clock fields)")

    # -------------------------------------------------------------------- trials

    def trial(self, t: int, phase: str) -> None:
        self.daemon.start()
        self.resend_unanswered()
        rng = self.rng
        if phase == "burst":
            batch = [self.new(t, rng.choice(["q-line", "q-circle", "q-line", "slow"]))
                     for _ in range(rng.randint(20, 60))]

            def burst() -> None:
                conn = http.client.HTTPConnection("127.0.0.1", self.daemon.port, timeout=30)
                try:
                    for i, s in enumerate(batch):
                        if not self.send(s, conn):
                            # The daemon is gone: the rest were never sent.
                            with self.lock:
                                for rest in batch[i + 1:]:
                                    self.unanswered.append(rest)
                            return
                finally:
                    conn.close()

            thread = threading.Thread(target=burst)
            thread.start()
            time.sleep(rng.uniform(0.0, 0.2))
            self.kill(phase)
            thread.join(timeout=60)
        elif phase == "queued":
            batch = [self.new(t, "slow")] + [self.new(t, rng.choice(["q-line", "q-circle"]))
                                             for _ in range(rng.randint(5, 15))]
            for s in batch:
                self.send(s)
            time.sleep(rng.uniform(0.0, 0.05))
            self.kill(phase)
        elif phase == "running":
            batch = [self.new(t, "slow")] + [self.new(t, "q-line") for _ in range(rng.randint(1, 4))]
            for s in batch:
                self.send(s)
            if not self.wait_running():
                self.errors.append(f"trial {t}: no job started running within 30 s")
            time.sleep(rng.uniform(0.0, 1.2))
            self.kill(phase)
        else:  # finishing
            s = self.new(t, "slow")
            self.send(s)
            if not self.wait_running():
                self.errors.append(f"trial {t}: no job started running within 30 s")
            time.sleep(self.reference_run_s * rng.uniform(0.6, 1.2))
            self.kill(phase)

    def kill(self, phase: str) -> None:
        self.kills[phase] += 1
        self.daemon.kill()

    # -------------------------------------------------------------------- checks

    def verify(self) -> None:
        self.daemon.start()
        for _ in range(3):
            self.resend_unanswered()
        if self.unanswered:
            self.errors.append(f"{len(self.unanswered)} submissions never answered after restart")
        acked = [s for s in self.submissions if s.job_id]
        log(f"verifying: {len(self.submissions)} submissions, {len(acked)} acknowledged")
        harness.wait_all_finished(self.daemon.port, [s.job_id for s in acked],
                                  timeout=self.args.finish_timeout)
        listed = harness.all_jobs(self.daemon.port, page_size=37)
        ids = Counter(j["id"] for j in listed)
        dup_ids = [i for i, n in ids.items() if n > 1]
        if dup_ids:
            self.errors.append(f"ids listed more than once: {dup_ids[:10]}")
        names = Counter(j.get("name") for j in listed)
        dup_names = [n for n, c in names.items() if c > 1]
        if dup_names:
            self.errors.append(f"submissions stored more than once: {dup_names[:10]}")
        by_id = {j["id"]: j for j in listed}
        lost = [s.name for s in acked if s.job_id not in by_id]
        if lost:
            self.errors.append(f"acknowledged jobs lost: {lost[:10]}")
        ours = {s.name: s for s in self.submissions}
        for job in listed:
            s = ours.get(job.get("name"))
            if s is None:
                self.errors.append(f"job {job['id']} was never submitted: {job.get('name')!r}")
                continue
            if s.job_id and s.job_id != job["id"]:
                self.errors.append(f"{s.name}: acknowledged as {s.job_id}, stored as {job['id']}")
        # Listed jobs carry no progress: fetch each finished job (un-acknowledged ones too).
        final = harness.wait_all_finished(self.daemon.port, by_id.keys(), timeout=120)
        attempts = Counter()
        for job_id, job in final.items():
            attempts[job.get("attempts")] += 1
            if job["status"] != "succeeded":
                self.errors.append(f"job {job_id} ({job.get('name')}) {job['status']}: "
                                   f"{job.get('error')}")
                continue
            s = ours.get(job.get("name"))
            if s is None:
                continue
            result = harness.without_wall_clock(
                harness.get_json(self.daemon.port, f"/v1/jobs/{job_id}/result"))
            if result.pop("job_name", None) != s.name:
                self.errors.append(f"{job_id}: result's job_name is not {s.name}")
            diff = harness.first_difference(self.reference[s.kind], result)
            if diff:
                self.errors.append(f"{job_id} ({s.name}) differs from the reference: {diff}")
        unacked_stored = sum(1 for s in self.submissions
                             if any(not isinstance(a, int) for a in s.answers) and s.name in names)
        log(f"listed {len(listed)} jobs ({len(ids)} distinct ids), acknowledged {len(acked)}, "
            f"lost {len(lost)}, duplicated {len(dup_ids) + len(dup_names)}; "
            f"submissions that lost their answer at least once: "
            f"{sum(1 for s in self.submissions if any(not isinstance(a, int) for a in s.answers))}"
            f" ({unacked_stored} stored); attempts per job {dict(sorted(attempts.items()))}")

    def run(self) -> int:
        started = time.monotonic()
        log(f"kill9_trials: seed {self.args.seed}, {self.args.trials} trials, "
            f"{self.args.workers} workers, dlccd {self.daemon.binary}")
        try:
            self.make_reference()
            phases = [PHASES[i % len(PHASES)] for i in range(self.args.trials)]
            self.rng.shuffle(phases)
            for t, phase in enumerate(phases):
                t0 = time.monotonic()
                self.trial(t, phase)
                log(f"trial {t + 1:2d}/{self.args.trials} {phase:9s} killed after "
                    f"{time.monotonic() - t0:5.2f} s; {len(self.submissions)} submitted, "
                    f"{len(self.unanswered)} unanswered")
            self.verify()
        except Exception as error:  # report with the daemon's log
            self.errors.append(f"{type(error).__name__}: {error}")
        finally:
            elapsed = time.monotonic() - started
            if self.errors:
                log(self.daemon.log())
            self.daemon.close()
        log(f"kills by phase: {dict(self.kills)}; {elapsed:.1f} s in all; seed {self.args.seed}")
        if self.errors:
            log(f"FAILED ({len(self.errors)} problems):")
            for e in self.errors[:50]:
                log("  " + e)
            return 1
        log(f"PASSED: {self.args.trials} kill -9 trials, 0 lost, 0 duplicated, "
            "every result identical to the reference")
        return 0


def main(argv: List[str]) -> int:
    rest = harness.take_binary_args(argv)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=None, help="default: from the clock")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--finish-timeout", type=float, default=240.0)
    args = parser.parse_args(rest)
    if args.seed is None:
        args.seed = int(time.time() * 1000) % 1_000_000
    harness.dlccd_path()
    return Run(args).run()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
