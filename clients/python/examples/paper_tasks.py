#!/usr/bin/env python3
"""The paper's two tasks (a straight line and a half circle) on both presets, through dlccd.

Fetches the shipped examples biped10-line, biped10-circle, arm2-line and arm2-circle from the
daemon, submits them all, follows them (one progress line per update) and prints a table:

    task            DLCC I kg  torque-only kg  DLCC II kg  refined kg  agreement

DLCC I is the payload on the given path (given_path.dlcc_kg), torque-only the same with the
torque-speed constraint alone (given_path.torque_only_dlcc_kg), DLCC II the payload on the
optimal trajectory (optimal.dlcc_kg), refined the continuous-time refinement of it
(refined.dlcc_kg), agreement the verdict of the solver's starts (summary.agreement).

Usage: python3 examples/paper_tasks.py [--url URL] [--token TOKEN] [--timeout S]
(URL defaults to $DLCC_URL or http://127.0.0.1:8080, TOKEN to $DLCC_TOKEN.)
Exits 0 when every job succeeded, 1 when one did not, 2 when the daemon cannot be used.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, List, Optional

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from dlcc_client import Client, DlccError, JobFailed  # noqa: E402

TASKS = ["biped10-line", "biped10-circle", "arm2-line", "arm2-circle"]

_print_lock = threading.Lock()


def say(text: str) -> None:
    with _print_lock:
        print(text, flush=True)


def progress_line(task: str, update: Dict[str, Any]) -> str:
    """One line for an update: a progress event, a status event (a job) or a polled job."""
    status = update.get("status", "?")
    progress = update.get("progress") or {}
    parts = [f"{task:<15} {status:<10}"]
    if progress:
        parts.append(f"phase {progress.get('phase', '?'):<12}")
        parts.append(f"{float(progress.get('elapsed_s') or 0.0):6.2f} s")
        starts = progress.get("starts") or []
        best = [s["dlcc_kg"] for s in starts if s.get("dlcc_kg") is not None]
        if starts:
            iterations = sum(int(s.get("iteration") or 0) for s in starts)
            parts.append(f"{len(starts)} starts, {iterations} LPs")
        if best:
            parts.append(f"best {max(best):.4f} kg")
        refinement = progress.get("refinement") or {}
        if refinement.get("dlcc_kg") is not None:
            parts.append(f"refined {refinement['dlcc_kg']:.4f} kg")
    return "  ".join(parts)


def dig(document: Optional[Dict[str, Any]], *keys: str) -> Any:
    value: Any = document
    for key in keys:
        if not isinstance(value, dict):
            return None
        value = value.get(key)
    return value


def kg(value: Any) -> str:
    return f"{value:.4f}" if isinstance(value, (int, float)) else "-"


def run_task(client: Client, task: str, timeout: Optional[float]) -> Dict[str, Any]:
    """Submit one example, follow it, return its row of the table."""
    job = client.submit(client.example(task), idempotency_key=True)
    say(f"{task:<15} submitted  {job['id']}")
    try:
        final = client.wait(
            job, timeout=timeout, on_progress=lambda update: say(progress_line(task, update))
        )
    except JobFailed as failed:
        code = failed.code or failed.status
        say(f"{task:<15} {failed.status}: {failed.error.get('message', '')}")
        return {"task": task, "ok": False, "agreement": f"({failed.status}: {code})"}
    result = client.result(final)
    return {
        "task": task,
        "ok": True,
        "dlcc_i": dig(result, "given_path", "dlcc_kg"),
        "torque_only": dig(result, "given_path", "torque_only_dlcc_kg"),
        "dlcc_ii": dig(result, "optimal", "dlcc_kg"),
        "refined": dig(result, "refined", "dlcc_kg"),
        "agreement": dig(result, "summary", "agreement") or "-",
    }


def table(rows: List[Dict[str, Any]]) -> str:
    header = (
        f"{'task':<15} {'DLCC I kg':>10} {'torque-only kg':>15} {'DLCC II kg':>11} "
        f"{'refined kg':>11}  agreement"
    )
    lines = [header, "-" * len(header)]
    for row in rows:
        lines.append(
            f"{row['task']:<15} {kg(row.get('dlcc_i')):>10} {kg(row.get('torque_only')):>15} "
            f"{kg(row.get('dlcc_ii')):>11} {kg(row.get('refined')):>11}  {row['agreement']}"
        )
    return "\n".join(lines)


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--url", default=None, help="dlccd base URL (default $DLCC_URL or http://127.0.0.1:8080)")
    parser.add_argument("--token", default=None, help="bearer token (default $DLCC_TOKEN)")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds to wait per job (default 600)")
    args = parser.parse_args(argv)

    client = Client(args.url, token=args.token)
    try:
        with ThreadPoolExecutor(max_workers=len(TASKS)) as pool:
            futures = [pool.submit(run_task, client, task, args.timeout) for task in TASKS]
            rows = [future.result() for future in futures]
    except DlccError as error:
        print(f"paper_tasks: {error}", file=sys.stderr)
        return 2
    print()
    print(table(rows))
    return 0 if all(row["ok"] for row in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
