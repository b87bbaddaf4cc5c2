"""dlcc-client: a Python client of dlccd, the dlcc job server (HTTP API v1).

    from dlcc_client import Client
    client = Client("http://127.0.0.1:8080")
    job = client.submit(client.example("arm2-line"))
    client.wait(job)
    print(client.result(job)["summary"])

Standard library only; numpy is used by ``result(id, arrays=True)`` when it is installed.
"""

from ._version import __version__
from .client import ARRAY_SECTIONS, DEFAULT_URL, TERMINAL_STATUSES, Client
from .errors import (
    Conflict,
    ConnectionFailed,
    DlccError,
    Forbidden,
    HttpError,
    InvalidInput,
    JobFailed,
    NotFound,
    PayloadTooLarge,
    QueueFull,
    ServerError,
    TooManyRequests,
    Unauthorized,
    WaitTimeout,
    format_problem,
)

__all__ = [
    "__version__",
    "Client",
    "DEFAULT_URL",
    "TERMINAL_STATUSES",
    "ARRAY_SECTIONS",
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
    "format_problem",
]
