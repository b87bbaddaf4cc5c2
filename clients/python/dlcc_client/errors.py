"""Exceptions raised by :class:`dlcc_client.Client`.

Every exception derives from :class:`DlccError`::

    DlccError
    +-- ConnectionFailed        the daemon could not be reached (refused, reset, timed out)
    +-- HttpError               the daemon answered 4xx/5xx with a problem document (RFC 9457)
    |   +-- InvalidInput        400 invalid-job, invalid-sweep, invalid-parameter, bad-request
    |   +-- Unauthorized        401 no token, or one the daemon does not know
    |   +-- Forbidden           403 the token's role is too low for the route
    |   +-- NotFound            404 unknown job, sweep, file, example or route
    |   +-- Conflict            409 already-finished, not-finished, no-result, idempotency-conflict
    |   +-- PayloadTooLarge     413 the body is over limits.max_body_bytes
    |   +-- TooManyRequests     429 (with .retry_after)
    |   |   +-- QueueFull       429 queue-full: the queue holds limits.max_queued jobs
    |   +-- ServerError         5xx internal, not-ready, shutting-down, insufficient-storage
    +-- JobFailed               wait() saw the job end failed or cancelled
    +-- WaitTimeout             wait()/wait_sweep() ran out of time (also a TimeoutError)

Statuses without a class of their own (405, 415, ...) raise :class:`HttpError` itself.
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional

__all__ = [
    "DlccError",
    "ConnectionFailed",
    "HttpError",
    "InvalidInput",
    "Unauthorized",
    "Forbidden",
    "NotFound",
    "Conflict",
    "PayloadTooLarge",
    "TooManyRequests",
    "QueueFull",
    "ServerError",
    "JobFailed",
    "WaitTimeout",
    "error_for_status",
]

_PROBLEM_PREFIX = "https://dlcc.dev/problems/"


class DlccError(Exception):
    """Base class of every error of this package."""


class ConnectionFailed(DlccError):
    """The request did not get an HTTP answer: connection refused or reset, DNS failure, timeout.

    ``url`` is the URL that was requested, ``reason`` the underlying exception.
    """

    def __init__(self, url: str, reason: BaseException) -> None:
        self.url = url
        self.reason = reason
        super().__init__(f"cannot reach dlccd at {url}: {reason}")


class HttpError(DlccError):
    """The daemon answered with an error status and (normally) a problem document.

    Attributes: ``status`` (the HTTP status), ``problem`` (the parsed ``application/problem+json``
    body as a dict; ``{}`` if the body was not JSON), ``type`` (the problem's type URI),
    ``slug`` (its last part, e.g. ``"queue-full"``), ``title``, ``detail``, ``parameter`` (for
    ``invalid-parameter``), ``problems`` (a list of dicts with ``pointer``, ``code`` and
    ``message``, plus ``job_index`` and ``values`` for a generated job of a sweep),
    ``request_id`` (from the problem or the ``X-Request-Id`` header: quote it when reporting),
    ``retry_after`` (seconds from ``Retry-After``, or None), ``headers`` and ``method``/``url``
    of the request.
    """

    def __init__(
        self,
        status: int,
        problem: Optional[Mapping[str, Any]] = None,
        *,
        headers: Optional[Mapping[str, str]] = None,
        method: str = "",
        url: str = "",
    ) -> None:
        self.status = int(status)
        self.problem: Dict[str, Any] = dict(problem or {})
        self.headers: Dict[str, str] = dict(headers or {})
        self.method = method
        self.url = url
        p = self.problem
        self.type: str = str(p.get("type") or "about:blank")
        self.title: str = str(p.get("title") or "")
        self.detail: str = str(p.get("detail") or "")
        self.parameter: Optional[str] = p.get("parameter")
        raw_problems = p.get("problems")
        self.problems: List[Dict[str, Any]] = (
            [dict(x) for x in raw_problems if isinstance(x, Mapping)]
            if isinstance(raw_problems, list)
            else []
        )
        self.request_id: Optional[str] = p.get("request_id") or _header(
            self.headers, "X-Request-Id"
        )
        self.retry_after: Optional[float] = _parse_retry_after(
            _header(self.headers, "Retry-After")
        )
        super().__init__(self._message())

    @property
    def slug(self) -> str:
        """The problem type without its ``https://dlcc.dev/problems/`` prefix."""
        if self.type.startswith(_PROBLEM_PREFIX):
            return self.type[len(_PROBLEM_PREFIX):]
        return self.type

    def _message(self) -> str:
        head = f"{self.status} {self.slug}"
        if self.title:
            head += f": {self.title}"
        if self.detail:
            head += f" ({self.detail})"
        if self.parameter:
            head += f" [parameter {self.parameter}]"
        if self.request_id:
            head += f" [request {self.request_id}]"
        lines = [head]
        for problem in self.problems:
            lines.append("  " + format_problem(problem))
        return "\n".join(lines)


def format_problem(problem: Mapping[str, Any]) -> str:
    """One problem as ``/task/duration_s: must be > 0, got -1 (out_of_range)``."""
    pointer = problem.get("pointer")
    where = pointer if pointer else "(document)"
    message = problem.get("message", "")
    code = problem.get("code")
    text = f"{where}: {message}"
    if code:
        text += f" ({code})"
    return text


class InvalidInput(HttpError):
    """400: the job or sweep is invalid (``problems`` lists every problem with its pointer), a
    query parameter or header is invalid (``parameter`` names it), or the request is malformed.

    ``str()`` shows one problem a line::

        400 invalid-job: the job description is invalid (3 problem(s); ...) [request r1-2]
          /task/duration_s: must be > 0, got -1 (out_of_range)
          /given_path/samples: must be >= 11, got 1 (out_of_range)
    """

    @property
    def pointers(self) -> List[str]:
        """The JSON pointers of ``problems``, in order."""
        return [str(p.get("pointer", "")) for p in self.problems]


class Unauthorized(HttpError):
    """401: authentication is on and no token, or an unknown one, was sent."""


class Forbidden(HttpError):
    """403: the token's role is below the role the route needs."""


class NotFound(HttpError):
    """404: no such job, sweep, file, example (or a route this server does not have)."""


class Conflict(HttpError):
    """409: ``already-finished``, ``not-finished``, ``no-result`` or ``idempotency-conflict``."""


class PayloadTooLarge(HttpError):
    """413: the body is larger than ``limits.max_body_bytes``."""


class TooManyRequests(HttpError):
    """429; ``retry_after`` says how many seconds to wait (``too-many-streams``, ...)."""


class QueueFull(TooManyRequests):
    """429 ``queue-full``: the queue holds ``limits.max_queued`` jobs; retry after
    ``retry_after`` seconds."""


class ServerError(HttpError):
    """5xx: an internal error, the daemon is not ready or shutting down (503), or it cannot
    write (507)."""


class JobFailed(DlccError):
    """A waited-for job ended ``failed`` or ``cancelled``.

    ``job`` is the final job dict, ``error`` its ``error`` dict (``code``, ``message`` and, for
    ``unsolvable``/``invalid``, ``problems``), ``code`` and ``job_id`` shortcuts.
    """

    def __init__(self, job: Mapping[str, Any]) -> None:
        self.job: Dict[str, Any] = dict(job)
        error = self.job.get("error")
        self.error: Dict[str, Any] = dict(error) if isinstance(error, Mapping) else {}
        self.job_id: str = str(self.job.get("id", ""))
        self.status: str = str(self.job.get("status", ""))
        self.code: Optional[str] = self.error.get("code")
        message = f"job {self.job_id} {self.status}"
        if self.code:
            message += f" ({self.code})"
        if self.error.get("message"):
            message += f": {self.error['message']}"
        problems = self.error.get("problems")
        if isinstance(problems, list):
            for problem in problems:
                if isinstance(problem, Mapping):
                    message += "\n  " + format_problem(problem)
        super().__init__(message)


class WaitTimeout(DlccError, TimeoutError):
    """``wait``/``wait_sweep`` gave up after its ``timeout``; ``last`` is the last job or sweep
    dict seen (None if none was fetched)."""

    def __init__(self, message: str, last: Optional[Mapping[str, Any]] = None) -> None:
        self.last: Optional[Dict[str, Any]] = dict(last) if last is not None else None
        super().__init__(message)


_BY_STATUS = {
    400: InvalidInput,
    401: Unauthorized,
    403: Forbidden,
    404: NotFound,
    409: Conflict,
    413: PayloadTooLarge,
}


def error_for_status(
    status: int,
    problem: Optional[Mapping[str, Any]] = None,
    *,
    headers: Optional[Mapping[str, str]] = None,
    method: str = "",
    url: str = "",
) -> HttpError:
    """The :class:`HttpError` subclass for an HTTP status and problem document."""
    cls: type = _BY_STATUS.get(status, HttpError)
    if status == 429:
        slug = str((problem or {}).get("type", ""))
        cls = QueueFull if slug in ("", _PROBLEM_PREFIX + "queue-full") else TooManyRequests
    elif 500 <= status <= 599:
        cls = ServerError
    return cls(status, problem, headers=headers, method=method, url=url)


def _header(headers: Mapping[str, str], name: str) -> Optional[str]:
    lower = name.lower()
    for key, value in headers.items():
        if key.lower() == lower:
            return value
    return None


def _parse_retry_after(value: Optional[str]) -> Optional[float]:
    """Seconds from a ``Retry-After`` header (delta-seconds or an HTTP date)."""
    if value is None:
        return None
    value = value.strip()
    try:
        return max(0.0, float(value))
    except ValueError:
        pass
    try:
        import email.utils
        import time

        when = email.utils.parsedate_to_datetime(value)
        return max(0.0, when.timestamp() - time.time())
    except (TypeError, ValueError, OverflowError):
        return None
