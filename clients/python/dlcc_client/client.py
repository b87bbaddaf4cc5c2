"""The dlccd HTTP API v1 client (schemas/openapi.yaml), standard library only.

Every method maps to one route and returns the decoded JSON as plain dicts and lists; errors
are the exceptions of :mod:`dlcc_client.errors`. See the package README for a tour.

Adding a route takes one short method on top of the private helpers:
``_json(method, path, ...)`` for one JSON answer, ``_paginate(path, key, query)`` for a listing
with ``next_page_token``, ``_submit(path, document, ...)`` for a POST of a document with
``Idempotency-Key``/``priority``/``time_limit_s``, ``_text``/``_download`` for CSV and archives,
and ``_poll_until`` for waiting on anything that has a status. Any method works (``PATCH`` with
``content_type="application/merge-patch+json"``, ``DELETE``); only GET and HEAD are retried
unless ``retry=True``. Paths are built with ``_path("v1", "schedules", id)``, which
percent-encodes every segment.
"""

from __future__ import annotations

import datetime as _dt
import http.client
import itertools
import json
import os
import re
import time
import urllib.error
import urllib.parse
import urllib.request
import uuid
import warnings
from pathlib import Path
from typing import (
    Any,
    Callable,
    Dict,
    Iterator,
    List,
    Mapping,
    Optional,
    Tuple,
    Union,
)

from ._version import __version__
from .errors import (
    ConnectionFailed,
    DlccError,
    HttpError,
    JobFailed,
    NotFound,
    TooManyRequests,
    WaitTimeout,
    error_for_status,
)

__all__ = [
    "Client",
    "DEFAULT_URL",
    "TERMINAL_STATUSES",
    "ARRAY_SECTIONS",
    "JobRef",
    "Document",
]

DEFAULT_URL = "http://127.0.0.1:8080"
TERMINAL_STATUSES = frozenset({"succeeded", "failed", "cancelled"})
FAILED_STATUSES = frozenset({"failed", "cancelled"})

#: The parts of a result that ``result(id, arrays=True)`` converts to numpy arrays: every
#: value of these objects that is a rectangular list (of lists) of numbers.
ARRAY_SECTIONS: Tuple[Tuple[str, str], ...] = (
    ("given_path", "series"),
    ("optimal", "trajectory"),
    ("refined", "trajectory"),
)

#: A job or sweep: its id, or a dict with an ``"id"`` (what ``submit`` returned, say).
JobRef = Union[str, Mapping[str, Any]]
#: A job or sweep document: a dict, JSON text (str or bytes), or the path of a .json file.
Document = Union[Mapping[str, Any], str, bytes, bytearray, "os.PathLike[str]"]

_JSON = "application/json"
_CHUNK = 64 * 1024
_SSE_IDLE_S = 45.0  # the daemon sends a keep-alive comment after 15 s of silence
_SAFE_FILENAME = re.compile(r"^[A-Za-z0-9._-]{1,200}$")
_DISPOSITION_NAME = re.compile(r'filename="?([^";]+)"?')

# Errors that mean "no (complete) HTTP answer": refused, reset, timed out, truncated.
_NETWORK_ERRORS = (OSError, http.client.HTTPException)


class Client:
    """A client of one dlccd.

    ``url``: the daemon's base URL (default: the ``DLCC_URL`` environment variable, else
    ``http://127.0.0.1:8080``). ``token``: the bearer token (default: ``DLCC_TOKEN``; none when
    empty). ``timeout``: seconds for connecting and for each socket read. ``retries``: tries of
    an idempotent request (GETs always; ``POST /v1/jobs`` and ``/v1/sweeps`` when an
    ``Idempotency-Key`` is sent) on connection errors and 503, with exponential backoff from
    ``backoff_s`` (or the ``Retry-After`` of a 503, at most ``max_backoff_s``).
    ``request_id_prefix``: when set, every request sends ``X-Request-Id: <prefix>-<n>`` so the
    daemon's log lines can be matched to it.
    """

    def __init__(
        self,
        url: Optional[str] = None,
        token: Optional[str] = None,
        timeout: float = 30.0,
        *,
        retries: int = 3,
        backoff_s: float = 0.5,
        max_backoff_s: float = 10.0,
        request_id_prefix: Optional[str] = None,
    ) -> None:
        if url is None:
            url = os.environ.get("DLCC_URL") or DEFAULT_URL
        if token is None:
            token = os.environ.get("DLCC_TOKEN") or None
        url = url.strip()
        if "://" not in url:
            url = "http://" + url
        self.url: str = url.rstrip("/")
        self.token: Optional[str] = token or None
        self.timeout: float = float(timeout)
        self.retries: int = max(1, int(retries))
        self.backoff_s: float = float(backoff_s)
        self.max_backoff_s: float = float(max_backoff_s)
        self.request_id_prefix = request_id_prefix
        self.user_agent: str = f"dlcc-client/{__version__}"
        self._request_numbers = itertools.count(1)
        self._opener = urllib.request.build_opener()

    def __repr__(self) -> str:
        auth = ", token=***" if self.token else ""
        return f"Client(url={self.url!r}{auth})"

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Nothing to release (every request has its own connection); for ``with`` blocks."""

    # ------------------------------------------------------------------ health and discovery

    def health(self) -> Dict[str, Any]:
        """``GET /healthz``: ``{"status": "ok"}`` while the process serves HTTP."""
        return self._json("GET", "/healthz")

    def ready(self) -> bool:
        """``GET /readyz``: True when the daemon accepts jobs, False on 503 ``not-ready``."""
        try:
            self._json("GET", "/readyz", retry=False)
        except HttpError as error:
            if error.status == 503:
                return False
            raise
        return True

    def metrics(self) -> str:
        """``GET /metrics``: the Prometheus text exposition (``read`` role)."""
        return self._text("GET", "/metrics")

    def capabilities(self) -> Dict[str, Any]:
        """``GET /v1/capabilities``: versions, solvers, workers, ``auth`` and ``limits``."""
        return self._json("GET", "/v1/capabilities")

    def presets(self) -> List[Dict[str, Any]]:
        """``GET /v1/presets``: the list of robot presets (``name``, ``active_joints``, ...)."""
        return list(self._json("GET", "/v1/presets").get("presets", []))

    def examples(self) -> List[Dict[str, Any]]:
        """``GET /v1/examples``: the list of example jobs (``name``, ``title``, ``href``)."""
        return list(self._json("GET", "/v1/examples").get("examples", []))

    def example(self, name: str) -> Dict[str, Any]:
        """``GET /v1/examples/{name}``: the example job document, ready to ``submit``."""
        return self._json("GET", _path("v1", "examples", name))

    # ------------------------------------------------------------------ jobs

    def submit(
        self,
        job: Document,
        *,
        idempotency_key: Union[str, bool, None] = None,
        priority: Optional[int] = None,
        time_limit_s: Optional[float] = None,
    ) -> Dict[str, Any]:
        """``POST /v1/jobs``: validate and queue a job; returns the job (``status`` queued).

        ``job`` is a dict, JSON text, or the path of a ``.json`` file. ``idempotency_key``
        makes the submission safe to retry (the same key and job answer the original job, a
        different job :class:`Conflict`); ``True`` generates a UUID4 key. Only with a key is the
        request retried on connection errors and 503. Raises :class:`InvalidInput` with every
        problem of an invalid job, :class:`QueueFull` when the queue is full.
        """
        return self._submit("/v1/jobs", job, idempotency_key, priority, time_limit_s)

    def job(self, id: JobRef) -> Dict[str, Any]:
        """``GET /v1/jobs/{id}``: the job with its ``progress``."""
        return self._json("GET", _path("v1", "jobs", _id(id)))

    def jobs(
        self,
        status: Optional[str] = None,
        name: Optional[str] = None,
        sweep: Optional[JobRef] = None,
        created_after: Union[str, _dt.datetime, None] = None,
        created_before: Union[str, _dt.datetime, None] = None,
        limit: Optional[int] = None,
        schedule: Optional[JobRef] = None,
    ) -> Iterator[Dict[str, Any]]:
        """``GET /v1/jobs``: every job matching all the filters given, newest first
        (``schedule``: only the jobs that schedule started, each with its ``schedule_id``).

        Returns an iterator that fetches page after page (``limit`` jobs a page, the server's
        default 50 when None) following ``next_page_token``; the first page is fetched at once so
        a bad filter raises :class:`InvalidInput` here. ``created_after``/``created_before`` are
        RFC 3339 strings or timezone-aware datetimes. Take a bounded number with
        ``itertools.islice``. Listed jobs carry no ``progress``.
        """
        query = {
            "status": status,
            "name": name,
            "sweep": _id(sweep) if sweep is not None else None,
            "schedule": _id(schedule) if schedule is not None else None,
            "created_after": _timestamp(created_after),
            "created_before": _timestamp(created_before),
            "limit": limit,
        }
        return self._paginate("/v1/jobs", "jobs", query)

    def cancel(self, id: JobRef) -> Dict[str, Any]:
        """``POST /v1/jobs/{id}/cancel``: a queued job is cancelled at once (``status``
        cancelled), a running one asked to stop (``status`` running, ``cancel_requested``).
        Raises :class:`Conflict` (``already-finished``) for a job that succeeded or failed."""
        return self._json("POST", _path("v1", "jobs", _id(id), "cancel"), body=b"", retry=False)

    def wait(
        self,
        id: JobRef,
        *,
        timeout: Optional[float] = None,
        poll_s: float = 0.5,
        on_progress: Optional[Callable[[Dict[str, Any]], Any]] = None,
        raise_on_failure: bool = True,
        use_events: bool = True,
    ) -> Dict[str, Any]:
        """Wait until the job has finished and return the final job (``GET /v1/jobs/{id}``).

        Follows the job's server-sent events (``GET /v1/jobs/{id}/events``) and falls back to
        polling ``GET /v1/jobs/{id}`` every ``poll_s`` seconds when the stream is unavailable
        (429 ``too-many-streams``, a server without the route, a proxy that breaks streams) or
        when ``use_events`` is False. ``on_progress`` is called with a dict for every update:
        the ``data`` of each ``progress`` event (``id``, ``status``, ``progress``) and of each
        ``status`` event (the whole job); when polling, the job whenever its status or progress
        changed. Raises :class:`JobFailed` when the job ends ``failed`` or ``cancelled`` (unless
        ``raise_on_failure`` is False) and :class:`WaitTimeout` after ``timeout`` seconds.
        """
        job_id = _id(id)
        deadline = None if timeout is None else time.monotonic() + float(timeout)
        final: Optional[Dict[str, Any]] = None
        if use_events:
            final = self._wait_events(job_id, deadline, on_progress)
        if final is None:
            final = self._poll_until(
                lambda: self.job(job_id),
                _job_finished,
                deadline=deadline,
                poll_s=poll_s,
                on_change=on_progress,
                change_key=lambda job: (job.get("status"), _dumps(job.get("progress"))),
                what=f"job {job_id}",
            )
        if raise_on_failure and final.get("status") in FAILED_STATUSES:
            raise JobFailed(final)
        return final

    def events(self, id: JobRef) -> Iterator[Tuple[str, Any]]:
        """``GET /v1/jobs/{id}/events``: the raw event stream as ``(event, data)`` pairs, data
        decoded from JSON, until the server closes it (after ``end``). Keep-alive comments are
        skipped. Prefer :meth:`wait`, which reconnects and falls back to polling."""
        response = self._open_stream(_path("v1", "jobs", _id(id), "events"), self.timeout)
        try:
            reader = _SseReader(response)
            while True:
                event = reader.next_event()
                if event is None:
                    return
                yield event[0], _loads_or_text(event[1])
        finally:
            response.close()

    # ------------------------------------------------------------------ results

    def result(self, id: JobRef, *, arrays: bool = False) -> Dict[str, Any]:
        """``GET /v1/jobs/{id}/result``: the result document of a succeeded job.

        With ``arrays=True`` and numpy importable, the sampled series are numpy arrays: in
        ``result["given_path"]["series"]``, ``result["optimal"]["trajectory"]`` and
        ``result["refined"]["trajectory"]`` (where present), every value that is a rectangular
        list of numbers or list of lists of numbers (``t_s``, ``q_rad``, ``tau_Nm``, ``ee_m``,
        ``zmp_x_m``, ...) becomes a float64 array: 1-D for per-sample numbers, 2-D (samples x
        joints, or x coordinates) for per-sample rows. Scalars (``zmp_lower_m`` of a
        trajectory) and everything else stay as they are. Without numpy a RuntimeWarning is
        issued and the plain lists are returned. Raises :class:`Conflict` (``not-finished``,
        ``no-result``) when the job has not succeeded.
        """
        result = self._json("GET", _path("v1", "jobs", _id(id), "result"))
        if arrays:
            result = _series_to_arrays(result)
        return result

    def file(self, id: JobRef, name: str) -> str:
        """``GET /v1/jobs/{id}/files/{name}``: one result file as text, e.g.
        ``given_path_series.csv``, ``optimal_trajectory.csv``, ``optimal_history.csv``,
        ``job.json``, ``result.json``. :class:`NotFound` (``unknown-file``) when absent."""
        return self._text("GET", _path("v1", "jobs", _id(id), "files", name), accept="*/*")

    def download_archive(self, id: JobRef, path: Union[str, "os.PathLike[str]"]) -> Path:
        """``GET /v1/jobs/{id}/archive``: save the tar.gz of every result file.

        ``path`` is the file to write, or a directory (an existing one, or a path ending in
        ``/``, created) to write ``dlcc-<id>.tar.gz`` into. Streams to a temporary file beside it and renames it into
        place, so ``path`` never holds a partial archive. Returns the written path."""
        job_id = _id(id)
        return self._download(
            _path("v1", "jobs", job_id, "archive"), path, f"dlcc-{job_id}.tar.gz"
        )

    # ------------------------------------------------------------------ sweeps

    def submit_sweep(
        self,
        sweep: Document,
        *,
        idempotency_key: Union[str, bool, None] = None,
        priority: Optional[int] = None,
        time_limit_s: Optional[float] = None,
    ) -> Dict[str, Any]:
        """``POST /v1/sweeps``: validate every generated job and queue them all; returns the
        sweep. Arguments as for :meth:`submit`; an invalid sweep raises :class:`InvalidInput`
        whose problems carry ``job_index`` and ``values`` for a generated job."""
        return self._submit("/v1/sweeps", sweep, idempotency_key, priority, time_limit_s)

    def sweep(self, id: JobRef) -> Dict[str, Any]:
        """``GET /v1/sweeps/{id}``: the sweep with its jobs counted by status and progress."""
        return self._json("GET", _path("v1", "sweeps", _id(id)))

    def sweeps(
        self, schedule: Optional[JobRef] = None, limit: Optional[int] = None
    ) -> Iterator[Dict[str, Any]]:
        """``GET /v1/sweeps``: every sweep, newest first, paged like :meth:`jobs`
        (``schedule``: only those a schedule submitted)."""
        query = {"schedule": _id(schedule) if schedule is not None else None, "limit": limit}
        return self._paginate("/v1/sweeps", "sweeps", query)

    def wait_sweep(
        self,
        id: JobRef,
        timeout: Optional[float] = None,
        poll_s: float = 1.0,
        on_progress: Optional[Callable[[Dict[str, Any]], Any]] = None,
    ) -> Dict[str, Any]:
        """Poll ``GET /v1/sweeps/{id}`` until every job of the sweep has finished; returns the
        sweep. ``on_progress(sweep)`` is called whenever its status or counts change. It does
        not raise when jobs failed: look at ``status`` (succeeded, failed, cancelled) and
        ``counts``. Raises :class:`WaitTimeout` after ``timeout`` seconds."""
        sweep_id = _id(id)
        return self._poll_until(
            lambda: self.sweep(sweep_id),
            _sweep_finished,
            deadline=None if timeout is None else time.monotonic() + float(timeout),
            poll_s=poll_s,
            on_change=on_progress,
            change_key=lambda s: (s.get("status"), _dumps(s.get("counts"))),
            what=f"sweep {sweep_id}",
        )

    def sweep_summary(self, id: JobRef) -> Dict[str, Any]:
        """``GET /v1/sweeps/{id}/summary``: one row per job (values, status, DLCCs, ...)."""
        return self._json("GET", _path("v1", "sweeps", _id(id), "summary"), query={"format": "json"})

    def sweep_summary_csv(self, id: JobRef) -> str:
        """``GET /v1/sweeps/{id}/summary?format=csv``: the same table as CSV text."""
        return self._text(
            "GET",
            _path("v1", "sweeps", _id(id), "summary"),
            query={"format": "csv"},
            accept="text/csv",
        )

    def download_sweep_archive(self, id: JobRef, path: Union[str, "os.PathLike[str]"]) -> Path:
        """``GET /v1/sweeps/{id}/archive``: save the finished sweep's tar.gz (summary, every
        job's archive) to ``path`` (a file, or a directory for ``dlcc-sweep-<id>.tar.gz``),
        atomically as :meth:`download_archive`. :class:`Conflict` while jobs are unfinished."""
        sweep_id = _id(id)
        return self._download(
            _path("v1", "sweeps", sweep_id, "archive"), path, f"dlcc-sweep-{sweep_id}.tar.gz"
        )

    def cancel_sweep(self, id: JobRef) -> Dict[str, Any]:
        """``POST /v1/sweeps/{id}/cancel``: cancel every unfinished job of the sweep; returns
        the sweep. :class:`Conflict` (``already-finished``) when all its jobs had finished."""
        return self._json(
            "POST", _path("v1", "sweeps", _id(id), "cancel"), body=b"", retry=False
        )

    # ------------------------------------------------------------------ schedules

    def create_schedule(self, schedule: Document) -> Dict[str, Any]:
        """``POST /v1/schedules``: store a schedule (``dlcc.schedule/1``: a cron expression in
        an IANA time zone and a sweep or a job to submit at each slot); returns it with
        ``next_fire_at``. An invalid schedule raises :class:`InvalidInput` with pointers."""
        return self._json("POST", "/v1/schedules", body=_document_bytes(schedule), retry=False)

    def schedule(self, id: JobRef) -> Dict[str, Any]:
        """``GET /v1/schedules/{id}``: the schedule, its next slot and its last run."""
        return self._json("GET", _path("v1", "schedules", _id(id)))

    def schedules(self, limit: Optional[int] = None) -> Iterator[Dict[str, Any]]:
        """``GET /v1/schedules``: every schedule, paged like :meth:`jobs`."""
        return self._paginate("/v1/schedules", "schedules", {"limit": limit})

    def update_schedule(self, id: JobRef, changes: Mapping[str, Any]) -> Dict[str, Any]:
        """``PATCH /v1/schedules/{id}`` (JSON merge patch): e.g. ``{"paused": True}`` or a new
        ``cron``; returns the schedule."""
        return self._json(
            "PATCH",
            _path("v1", "schedules", _id(id)),
            body=dict(changes),
            retry=False,
            content_type="application/merge-patch+json",
        )

    def pause_schedule(self, id: JobRef) -> Dict[str, Any]:
        """Stop a schedule from firing (its runs so far stay); returns it."""
        return self.update_schedule(id, {"paused": True})

    def resume_schedule(self, id: JobRef) -> Dict[str, Any]:
        """Let a paused schedule fire again from its next slot; returns it."""
        return self.update_schedule(id, {"paused": False})

    def trigger_schedule(self, id: JobRef) -> Dict[str, Any]:
        """``POST /v1/schedules/{id}/trigger``: run it now; returns the run (``outcome``, the
        ``sweep_id`` or ``job_id`` it started, and their ``status``)."""
        return self._json("POST", _path("v1", "schedules", _id(id), "trigger"), body=b"", retry=False)

    def schedule_runs(self, id: JobRef, limit: Optional[int] = None) -> List[Dict[str, Any]]:
        """``GET /v1/schedules/{id}/runs``: its runs, newest first, each with what it started and
        that job's or sweep's ``status`` now."""
        return self._json("GET", _path("v1", "schedules", _id(id), "runs"), query={"limit": limit})["runs"]

    def schedule_trend(self, id: JobRef) -> List[Dict[str, Any]]:
        """``GET /v1/schedules/{id}/trend``: its runs oldest first, each with its jobs' headline
        DLCCs and their min, max and mean: how a nightly study moves over time."""
        return self._json("GET", _path("v1", "schedules", _id(id), "trend"))["runs"]

    def delete_schedule(self, id: JobRef) -> None:
        """``DELETE /v1/schedules/{id}``: remove the schedule; the jobs and sweeps it started stay."""
        self._json("DELETE", _path("v1", "schedules", _id(id)), retry=False)

    # ------------------------------------------------------------------ building blocks

    def _submit(
        self,
        path: str,
        document: Document,
        idempotency_key: Union[str, bool, None],
        priority: Optional[int],
        time_limit_s: Optional[float],
    ) -> Dict[str, Any]:
        body = _document_bytes(document)
        headers: Dict[str, str] = {}
        if idempotency_key is True:
            idempotency_key = str(uuid.uuid4())
        if idempotency_key:
            headers["Idempotency-Key"] = str(idempotency_key)
        query = {"priority": priority, "time_limit_s": time_limit_s}
        return self._json(
            "POST", path, query=query, body=body, headers=headers, retry="Idempotency-Key" in headers
        )

    def _paginate(
        self, path: str, key: str, query: Optional[Mapping[str, Any]] = None
    ) -> Iterator[Dict[str, Any]]:
        """Fetch the first page now; the iterator fetches the next ones as it goes."""
        params = dict(query or {})
        first = self._json("GET", path, query=params)
        return self._pages(path, key, params, first)

    def _pages(
        self, path: str, key: str, params: Dict[str, Any], page: Dict[str, Any]
    ) -> Iterator[Dict[str, Any]]:
        seen = set()
        while True:
            for item in page.get(key) or []:
                yield item
            token = page.get("next_page_token")
            if not token:
                return
            if token in seen:
                raise DlccError(f"GET {path} gave the page token {token!r} twice")
            seen.add(token)
            page = self._json("GET", path, query=dict(params, page_token=token))

    def _poll_until(
        self,
        fetch: Callable[[], Dict[str, Any]],
        done: Callable[[Dict[str, Any]], bool],
        *,
        deadline: Optional[float],
        poll_s: float,
        on_change: Optional[Callable[[Dict[str, Any]], Any]],
        change_key: Callable[[Dict[str, Any]], Any],
        what: str,
    ) -> Dict[str, Any]:
        """Call ``fetch`` every ``poll_s`` s until ``done``; ``on_change`` when ``change_key``
        of the fetched value changes."""
        last_key: Any = object()
        current: Optional[Dict[str, Any]] = None
        while True:
            current = fetch()
            key = change_key(current)
            if on_change is not None and key != last_key:
                on_change(current)
            last_key = key
            if done(current):
                return current
            pause = max(0.01, float(poll_s))
            if deadline is not None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise WaitTimeout(f"{what} has not finished in time", current)
                pause = min(pause, remaining)
            time.sleep(pause)

    def _wait_events(
        self,
        job_id: str,
        deadline: Optional[float],
        on_progress: Optional[Callable[[Dict[str, Any]], Any]],
    ) -> Optional[Dict[str, Any]]:
        """Follow the event stream until the job ends; None means "poll instead"."""
        path = _path("v1", "jobs", job_id, "events")
        idle = max(self.timeout, _SSE_IDLE_S)
        fruitless = 0  # connections in a row that brought no event
        last: Optional[Dict[str, Any]] = None
        while True:
            read_timeout = _remaining(deadline, idle, last, f"job {job_id}")
            try:
                response = self._open_stream(path, read_timeout)
            except NotFound as error:
                if error.slug == "unknown-job":
                    raise
                return None  # a server without event streams
            except (TooManyRequests, ConnectionFailed):
                return None
            except HttpError as error:
                if error.status in (405, 406, 501) or error.status >= 500:
                    return None
                raise
            content_type = response.headers.get("Content-Type", "")
            if not content_type.startswith("text/event-stream"):
                response.close()
                return None
            got_event = False
            ended = False
            try:
                reader = _SseReader(response)
                while True:
                    _set_read_timeout(response, _remaining(deadline, idle, last, f"job {job_id}"))
                    try:
                        event = reader.next_event()
                    except _NETWORK_ERRORS as error:
                        if isinstance(error, WaitTimeout):
                            raise
                        if deadline is not None and time.monotonic() >= deadline:
                            raise WaitTimeout(f"job {job_id} has not finished in time", last) from None
                        break  # broken stream: check the job, reconnect
                    if event is None:
                        break  # the server closed the stream
                    got_event = True
                    name, data_text = event
                    if name == "end":
                        ended = True
                        break
                    if name not in ("progress", "status"):
                        continue
                    data = _loads_or_text(data_text)
                    if not isinstance(data, dict):
                        continue
                    if name == "status":
                        last = data
                    if on_progress is not None:
                        on_progress(data)
            finally:
                response.close()
            try:
                job = self.job(job_id)
            except ConnectionFailed:
                if ended:
                    raise
                job = last or {}
            if job.get("status") in TERMINAL_STATUSES:
                return job
            last = job or last
            fruitless = 0 if got_event else fruitless + 1
            if fruitless >= 3:
                return None
            _remaining(deadline, idle, last, f"job {job_id}")  # raises once out of time
            time.sleep(min(0.2 * (fruitless + 1), 1.0))

    # ------------------------------------------------------------------ HTTP

    def _json(
        self,
        method: str,
        path: str,
        *,
        query: Optional[Mapping[str, Any]] = None,
        body: Any = None,
        headers: Optional[Mapping[str, str]] = None,
        retry: Optional[bool] = None,
        content_type: str = _JSON,
    ) -> Any:
        """Send a request with a JSON (or empty) body; decode the JSON answer. ``body`` may be
        bytes or any JSON value (serialised here); ``content_type`` e.g.
        ``application/merge-patch+json`` for a PATCH."""
        if body is not None and not isinstance(body, (bytes, bytearray)):
            body = _document_bytes(body) if isinstance(body, Mapping) else json.dumps(body).encode()
        raw = self._request(
            method,
            path,
            query=query,
            body=body,
            headers=headers,
            accept=_JSON,
            retry=retry,
            handler=_read,
            content_type=content_type,
        )
        if not raw:
            return {}
        try:
            return json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as error:
            raise DlccError(f"{method} {path}: the answer is not JSON: {error}") from None

    def _text(
        self,
        method: str,
        path: str,
        *,
        query: Optional[Mapping[str, Any]] = None,
        accept: str = "*/*",
    ) -> str:
        raw = self._request(method, path, query=query, accept=accept, handler=_read)
        return raw.decode("utf-8")

    def _download(
        self, path: str, dest: Union[str, "os.PathLike[str]"], default_name: str
    ) -> Path:
        dest_path = Path(dest)
        if str(dest).endswith(("/", os.sep)):
            dest_path.mkdir(parents=True, exist_ok=True)  # "out/" names a directory

        def save(response: http.client.HTTPResponse) -> Path:
            target = dest_path
            if dest_path.is_dir():
                target = dest_path / _attachment_name(response, default_name)
            target.parent.mkdir(parents=True, exist_ok=True)
            temp = target.parent / f".{target.name}.{uuid.uuid4().hex[:12]}.part"
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            try:
                written = 0
                with os.fdopen(fd, "wb") as out:
                    while True:
                        chunk = _read(response, _CHUNK)
                        if not chunk:
                            break
                        out.write(chunk)
                        written += len(chunk)
                    out.flush()
                    os.fsync(out.fileno())
                expected = response.headers.get("Content-Length")
                if expected is not None and expected.isdigit() and int(expected) != written:
                    raise _StreamBroken(
                        http.client.IncompleteRead(b"", int(expected) - written)
                    )
                os.replace(temp, target)
            except BaseException:
                try:
                    os.unlink(temp)
                except FileNotFoundError:
                    pass
                raise
            return target

        return self._request("GET", path, accept="application/gzip, */*", handler=save)

    def _open_stream(self, path: str, read_timeout: float) -> http.client.HTTPResponse:
        """Open a response that the caller reads and closes (event streams)."""
        return self._request(
            "GET",
            path,
            accept="text/event-stream",
            retry=False,
            handler=None,
            timeout=read_timeout,
        )

    def _request(
        self,
        method: str,
        path: str,
        *,
        query: Optional[Mapping[str, Any]] = None,
        body: Optional[bytes] = None,
        headers: Optional[Mapping[str, str]] = None,
        accept: str = _JSON,
        retry: Optional[bool] = None,
        handler: Optional[Callable[[http.client.HTTPResponse], Any]] = None,
        timeout: Optional[float] = None,
        content_type: str = _JSON,
    ) -> Any:
        """The one place that talks HTTP.

        Sends the request and returns ``handler(response)`` (the open response itself when
        ``handler`` is None: the caller closes it). A 4xx/5xx answer raises the matching
        :class:`HttpError`; no answer raises :class:`ConnectionFailed`. With ``retry`` (default:
        for GET and HEAD) connection errors, including ones while ``handler`` reads the body,
        and 503 are retried ``self.retries`` times in all with exponential backoff.
        """
        if retry is None:
            retry = method in ("GET", "HEAD")
        url = self._url(path, query)
        attempts = self.retries if retry else 1
        attempt = 0
        while True:
            attempt += 1
            request = urllib.request.Request(url, data=body, method=method)
            request.add_header("User-Agent", self.user_agent)
            request.add_header("Accept", accept)
            if body is not None:
                request.add_header("Content-Type", content_type)
            if self.token:
                # Unredirected: never sent on to another host by a redirect.
                request.add_unredirected_header("Authorization", f"Bearer {self.token}")
            if self.request_id_prefix:
                request.add_header(
                    "X-Request-Id", f"{self.request_id_prefix}-{next(self._request_numbers)}"
                )
            for name, value in (headers or {}).items():
                request.add_header(name, value)
            try:
                response = self._opener.open(request, timeout=timeout or self.timeout)
            except urllib.error.HTTPError as http_error:
                error = _http_error(http_error, method, url)
                if retry and error.status == 503 and attempt < attempts:
                    self._backoff(attempt, error.retry_after)
                    continue
                raise error from None
            except _NETWORK_ERRORS as network_error:
                if retry and attempt < attempts:
                    self._backoff(attempt, None)
                    continue
                raise ConnectionFailed(url, _reason(network_error)) from network_error
            if handler is None:
                return response
            try:
                with response:
                    return handler(response)
            except _StreamBroken as broken:
                if retry and attempt < attempts:
                    self._backoff(attempt, None)
                    continue
                raise ConnectionFailed(url, broken.reason) from broken.reason

    def _url(self, path: str, query: Optional[Mapping[str, Any]] = None) -> str:
        url = self.url + path
        params = []
        for key, value in (query or {}).items():
            if value is None:
                continue
            if isinstance(value, bool):
                value = "true" if value else "false"
            params.append((key, str(value)))
        if params:
            url += ("&" if "?" in url else "?") + urllib.parse.urlencode(params)
        return url

    def _backoff(self, attempt: int, retry_after: Optional[float]) -> None:
        pause = self.backoff_s * (2 ** (attempt - 1))
        if retry_after is not None:
            pause = max(pause, retry_after)
        time.sleep(min(pause, self.max_backoff_s))


# ---------------------------------------------------------------------- helpers


class _StreamBroken(Exception):
    """The connection broke while a body was read (retried like a connection error)."""

    def __init__(self, reason: BaseException) -> None:
        super().__init__(str(reason))
        self.reason = reason


def _read(response: Any, size: Optional[int] = None) -> bytes:
    """``response.read(size)`` (all of it when None), network errors as ``_StreamBroken``."""
    try:
        return response.read() if size is None else response.read(size)
    except _NETWORK_ERRORS as error:
        raise _StreamBroken(error) from error


class _SseReader:
    """Server-sent events (HTML Living Standard, 9.2) from a byte stream, one at a time."""

    def __init__(self, response: Any) -> None:
        self._response = response

    def next_event(self) -> Optional[Tuple[str, str]]:
        """The next ``(event name, data)``; None at the end of the stream. An event without an
        ``event:`` field is ``message``; ``data:`` lines are joined with newlines; comments
        (``:`` lines) and ``id:``/``retry:`` fields are skipped."""
        name = ""
        data: List[str] = []
        while True:
            raw = self._response.readline()
            if not raw:
                return None  # an unfinished event at the end of the stream is dropped
            line = raw.decode("utf-8", errors="replace").rstrip("\r\n")
            if not line:
                if data or name:
                    return (name or "message", "\n".join(data))
                continue
            if line.startswith(":"):
                continue
            field, _, value = line.partition(":")
            if value.startswith(" "):
                value = value[1:]
            if field == "event":
                name = value
            elif field == "data":
                data.append(value)


def _path(*segments: str) -> str:
    """``/seg/seg/...`` with every segment percent-encoded."""
    return "".join("/" + urllib.parse.quote(str(s), safe="") for s in segments)


def _id(ref: Optional[JobRef]) -> str:
    if isinstance(ref, Mapping):
        ref = ref.get("id")
    if not isinstance(ref, str) or not ref:
        raise ValueError(f"expected an id or a dict with an 'id', got {ref!r}")
    return ref


def _timestamp(value: Union[str, _dt.datetime, None]) -> Optional[str]:
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, _dt.datetime):
        if value.tzinfo is None:
            raise ValueError("a datetime filter needs a time zone (e.g. tzinfo=timezone.utc)")
        utc = value.astimezone(_dt.timezone.utc)
        return utc.strftime("%Y-%m-%dT%H:%M:%S.") + f"{utc.microsecond // 1000:03d}Z"
    raise TypeError(f"expected an RFC 3339 string or a datetime, got {value!r}")


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _document_bytes(document: Document) -> bytes:
    """The body for a job or sweep: a dict is serialised, JSON text sent as it is, a path read."""
    if isinstance(document, Mapping):
        return json.dumps(
            document, ensure_ascii=False, allow_nan=False, default=_json_default
        ).encode("utf-8")
    if isinstance(document, (bytes, bytearray)):
        return bytes(document)
    if isinstance(document, str) and document.lstrip()[:1] in ("{", "["):
        return document.encode("utf-8")
    if isinstance(document, (str, os.PathLike)):
        return Path(document).read_bytes()
    raise TypeError(
        f"expected a dict, JSON text or the path of a .json file, got {type(document).__name__}"
    )


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=str)


def _loads_or_text(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def _job_finished(job: Mapping[str, Any]) -> bool:
    return job.get("status") in TERMINAL_STATUSES


def _sweep_finished(sweep: Mapping[str, Any]) -> bool:
    if sweep.get("finished_at"):
        return True
    progress = sweep.get("progress") or {}
    total = progress.get("total")
    return (
        sweep.get("status") in TERMINAL_STATUSES
        and total is not None
        and progress.get("finished", -1) >= total
    )


def _remaining(
    deadline: Optional[float], cap: float, last: Optional[Mapping[str, Any]], what: str
) -> float:
    """Seconds to the deadline, at most ``cap``; WaitTimeout once it has passed."""
    if deadline is None:
        return cap
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        raise WaitTimeout(f"{what} has not finished in time", last)
    return min(cap, remaining)


def _set_read_timeout(response: Any, seconds: float) -> None:
    """Change the socket timeout of an open response (best effort: private attributes)."""
    try:
        response.fp.raw._sock.settimeout(seconds)
    except (AttributeError, OSError):
        pass


def _http_error(error: urllib.error.HTTPError, method: str, url: str) -> HttpError:
    headers = dict(error.headers.items()) if error.headers is not None else {}
    try:
        raw = error.read()
    except _NETWORK_ERRORS:
        raw = b""
    finally:
        error.close()
    problem: Dict[str, Any] = {}
    if raw:
        try:
            parsed = json.loads(raw.decode("utf-8"))
            if isinstance(parsed, dict):
                problem = parsed
        except (UnicodeDecodeError, ValueError):
            problem = {"title": raw[:200].decode("utf-8", errors="replace").strip()}
    if not problem.get("title"):
        problem.setdefault("title", error.reason if isinstance(error.reason, str) else "")
    return error_for_status(error.code, problem, headers=headers, method=method, url=url)


def _reason(error: BaseException) -> BaseException:
    if isinstance(error, urllib.error.URLError) and isinstance(error.reason, BaseException):
        return error.reason
    return error


def _attachment_name(response: Any, default: str) -> str:
    disposition = response.headers.get("Content-Disposition") or ""
    match = _DISPOSITION_NAME.search(disposition)
    if match:
        name = os.path.basename(match.group(1).strip())
        if _SAFE_FILENAME.match(name) and not name.startswith("."):
            return name
    return default


def _is_numeric_grid(value: Any) -> bool:
    """A list of numbers, or a list of equally long lists of numbers (bools excluded)."""
    if not isinstance(value, list):
        return False

    def number(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if all(number(x) for x in value):
        return True
    if all(isinstance(row, list) for row in value):
        width = len(value[0])
        return all(len(row) == width and all(number(x) for x in row) for row in value)
    return False


def _series_to_arrays(result: Dict[str, Any]) -> Dict[str, Any]:
    try:
        import numpy  # noqa: F401  (optional)
    except ImportError:
        warnings.warn(
            "result(arrays=True) needs numpy, which is not installed; the series stay lists",
            RuntimeWarning,
            stacklevel=3,
        )
        return result
    for section, key in ARRAY_SECTIONS:
        part = result.get(section)
        if not isinstance(part, dict):
            continue
        series = part.get(key)
        if not isinstance(series, dict):
            continue
        for name, value in list(series.items()):
            if _is_numeric_grid(value):
                series[name] = numpy.asarray(value, dtype=float)
    return result
