openapi: 3.1.0
info:
  title: dlccd HTTP API
  version: "1"
  summary: Submit DLCC jobs to the dlcc job server, follow them and fetch their results.
  description: |
    `dlccd` is the dlcc job server: it keeps a durable queue of jobs (SQLite in its data
    directory), runs them on a pool of worker threads and keeps every result on disk. A job is a
    JSON document in the format of `schemas/job.schema.json` (docs/JOB_FORMAT.md); its result is
    a JSON document in the format of `schemas/result.schema.json` plus CSV files.

    **Typical use**

    1. `GET /v1/examples/arm2-line` to get a job that works, edit it.
    2. `POST /v1/jobs` with the job as `application/json`. The answer (201) is the job, `queued`,
       with its `id` and links; an invalid job is answered 400 with every problem found, each
       with the JSON pointer of the offending value.
    3. Follow it: `GET /v1/jobs/{id}/events` (server-sent events, ends with an `end` event) or
       poll `GET /v1/jobs/{id}` until `status` is `succeeded`, `failed` or `cancelled`.
    4. `GET /v1/jobs/{id}/result` (the result document), `GET /v1/jobs/{id}/files/{name}` (one
       result file, e.g. `given_path_series.csv`) or `GET /v1/jobs/{id}/archive` (all of them as
       a tar.gz).

    **Sweeps** (`schemas/sweep.schema.json`) run one job template over a grid of parameter
    values: `POST /v1/sweeps` validates every generated job before storing any, then queues them
    all; `GET /v1/sweeps/{id}` counts them by status, `GET /v1/sweeps/{id}/summary` tabulates
    their DLCCs (JSON or CSV) and `GET /v1/sweeps/{id}/archive` bundles their results. Each job of
    a sweep is an ordinary job (`GET /v1/jobs?sweep={id}`).

    **Schedules** (`schemas/schedule.schema.json`) start a sweep or a single job whenever a cron
    expression fires in an IANA time zone (`"cron": "0 2 * * *", "time_zone": "Europe/Berlin"`:
    every night at 02:00 Berlin time, DST included). `POST /v1/schedules` validates the schedule
    and its target whole; each cron slot is then handled exactly once, across restarts and
    crashes, by its concurrency policy (`forbid` skips a slot while the previous run is
    unfinished, `allow`, `replace` cancels it) and, for slots missed while the daemon was down,
    its missed-run policy (`skip` or `run_once`). `PATCH /v1/schedules/{id}` changes, pauses or
    resumes it, `POST /v1/schedules/{id}/trigger` runs it now, `GET /v1/schedules/{id}/runs`
    lists what each slot did and `GET /v1/schedules/{id}/trend` the headline DLCCs of its runs
    over time. The sweeps a schedule started carry its `schedule_id`
    (`GET /v1/sweeps?schedule={id}`).

    **Job life cycle.** `queued` -> `running` -> `succeeded` | `failed` | `cancelled`. A job whose
    daemon stops while it runs is put back to `queued` and runs again on the next start, at most
    `max_attempts` times in all (then it fails with error code `interrupted`). A queued job can be
    cancelled at once; a running one stops at its solver's next check.

    **Errors** are RFC 9457 problem documents (`application/problem+json`, schema `Problem`):
    `type` is a URI `https://dlcc.dev/problems/<slug>` to switch on, `title` a sentence for
    people, `detail` the specifics, `status` the HTTP status. Problems about the request carry
    `request_id`, the same value as the `X-Request-Id` response header: quote it when you report
    a problem, the daemon logs it.

    **Request ids.** Send `X-Request-Id` (1 to 64 printable ASCII characters) to have your own id
    echoed and logged; otherwise the daemon makes one.

    **Times** are RFC 3339 in UTC with milliseconds (`2026-12-16T14:03:07.250Z`). Query
    parameters must be percent-encoded: a literal `+` in `created_after=...+01:00` reads as a
    space; write `%2B01:00` or use `Z`.

    **Authentication** is described under the `bearerAuth` security scheme. Each operation names
    the role it needs in `x-dlcc-role` (`public`: no token needed at all).

    **Limits** of this server (body size, queue length, page size, time limits, event streams)
    are listed by `GET /v1/capabilities`.
servers:
  - url: http://127.0.0.1:8080
    description: dlccd with its default `--listen 127.0.0.1:8080`
tags:
  - name: health
    description: Liveness and readiness probes and Prometheus metrics.
  - name: discovery
    description: What this server supports, its robot presets and its example jobs.
  - name: jobs
    description: Submitting, listing, following and cancelling jobs.
  - name: results
    description: The result document and files of a succeeded job.
  - name: sweeps
    description: Many jobs from one template and a grid of parameter values.
  - name: schedules
    description: Sweeps and jobs started by a cron expression in an IANA time zone.

paths:
  /:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: getDashboard
      tags: [health]
      summary: The web dashboard
      description: |
        The dashboard (clients/dashboard): one self-contained HTML page, no network needed beyond
        this server. Its API calls send the bearer token the user types in, so the page itself
        needs no token.
      x-dlcc-role: public
      security: []
      responses:
        "200":
          description: The page.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            text/html:
              schema:
                type: string
        "500":
          $ref: "#/components/responses/Internal"

  /openapi.yaml:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: getOpenApi
      tags: [health]
      summary: This document
      description: |
        The OpenAPI 3.1 description of this server's API, the document this text is part of,
        as YAML (compiled into dlccd, so it always describes the daemon that serves it). Needs no
        token even when authentication is on.
      x-dlcc-role: public
      security: []
      responses:
        "200":
          description: The document.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/yaml:
              schema:
                type: string
        "500":
          $ref: "#/components/responses/Internal"

  /healthz:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: getHealth
      tags: [health]
      summary: Liveness probe
      description: |
        Answers 200 `{"status": "ok"}` while the process serves HTTP at all. It does not look at
        the job store; use `GET /readyz` to know whether jobs can be submitted. Needs no token
        even when authentication is on.
      x-dlcc-role: public
      security: []
      responses:
        "200":
          description: The process is alive.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Health"
        "500":
          $ref: "#/components/responses/Internal"

  /readyz:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: getReadiness
      tags: [health]
      summary: Readiness probe
      description: |
        Answers 200 `{"status": "ready"}` when the daemon accepts jobs and its job store answers;
        503 `not-ready` while it starts or shuts down (with `Retry-After`) or when the store fails
        (the `detail` says why). Point a load balancer's health check here. Needs no token even
        when authentication is on.
      x-dlcc-role: public
      security: []
      responses:
        "200":
          description: The daemon accepts jobs and its store answers.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Ready"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          description: |
            `not-ready`: the daemon is starting or shutting down (then with `Retry-After`), or
            the job store does not answer (`detail` carries the store's error). Try again later.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Retry-After:
              $ref: "#/components/headers/RetryAfterOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/not-ready
                      status:
                        const: 503

  /metrics:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: getMetrics
      tags: [health]
      summary: Prometheus metrics
      description: |
        The daemon's metrics in the Prometheus text exposition format 0.0.4: jobs by status
        (`dlcc_jobs{status=...}`), queue depth, workers and their utilisation, ILP iterations,
        stored result bytes, data directory bytes, open event streams, uptime, job durations
        (`dlcc_job_seconds` histogram), job attempts by outcome and HTTP requests by method, route
        template and status with their latency. Scrape it with the `read` role's token.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The metrics, one sample a line.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            text/plain; version=0.0.4:
              schema:
                type: string
                description: Prometheus text exposition format, version 0.0.4.
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/capabilities:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: getCapabilities
      tags: [discovery]
      summary: What this server supports and its limits
      description: |
        The API and document versions this server speaks, the solvers it was built with, its
        worker count, whether authentication is on, and every limit it enforces on submissions
        (`limits`). Read it before submitting large jobs: a job over `max_set_points` or
        `max_starts`, a body over `max_body_bytes` or a `time_limit_s` over `max_time_limit_s` is
        refused.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The capabilities and limits.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Capabilities"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/presets:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: listPresets
      tags: [discovery]
      summary: The robot presets a job can name
      description: |
        Every robot preset a job can use as `"robot": {"preset": NAME}`, with its active joints
        (the order of `ik_seed_rad`, joint paths and every joint series), its number of bodies,
        whether it stands on a support (only then is the `zmp` constraint allowed) and whether a
        URDF of it ships with dlcc.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The presets.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/PresetList"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/examples:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    get:
      operationId: listExamples
      tags: [discovery]
      summary: The example jobs that ship with the server
      description: |
        The valid example jobs of `schemas/examples/valid`, each with its `name`, its `title`
        (the job's own `name`, empty when it has none) and the `href` to fetch it. Start from one
        of these when writing a job.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The examples.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/ExampleList"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/examples/{name}:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - name: name
        in: path
        required: true
        description: An example's `name` from `GET /v1/examples`, e.g. `arm2-line`.
        schema:
          $ref: "#/components/schemas/FileName"
    get:
      operationId: getExample
      tags: [discovery]
      summary: One example job
      description: |
        The example job itself, as shipped: a job document you can `POST /v1/jobs` unchanged or
        edit first. 404 `unknown-example` for a name that is not in `GET /v1/examples`.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The example job.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "./job.schema.json"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          description: |
            `unknown-example`: there is no example of that name (`detail` repeats it);
            `unknown-route` when the name has characters outside `A-Za-z0-9._-`.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/unknown-example
                          - https://dlcc.dev/problems/unknown-route
                      status:
                        const: 404
        "500":
          $ref: "#/components/responses/Internal"

  /v1/jobs:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    post:
      operationId: submitJob
      tags: [jobs]
      summary: Submit a job
      description: |
        Validates the job completely (JSON, nesting depth, every key and value, the cross-field
        rules, reachability of the path's ends, the server's limits) and queues it. 201 with the
        job (`status` `queued`) and its `Location`; 400 `invalid-job` lists every problem, each
        with a JSON pointer into your document, so fix them all at once.

        Send `Content-Type: application/json` (415 otherwise). Higher `priority` runs first;
        `time_limit_s` bounds the wall-clock time of one attempt (the job then fails with error
        code `time_limit`).

        **Retries.** Send an `Idempotency-Key` to make retries safe: the same key with the same
        job answers 201 with the original job and `Idempotent-Replayed: true` instead of queueing
        it again; the same key with a different job is 409 `idempotency-conflict`.

        When the queue holds `limits.max_queued` jobs the answer is 429 `queue-full` with
        `Retry-After`; while the daemon shuts down it is 503 `shutting-down`.
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      parameters:
        - $ref: "#/components/parameters/Priority"
        - $ref: "#/components/parameters/TimeLimit"
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        description: |
          The job, at most `limits.max_body_bytes` (4 MiB by default) and
          `limits.max_nesting` (64) levels deep. `Content-Type` must begin with
          `application/json` (a `charset` parameter is fine).
        content:
          application/json:
            schema:
              $ref: "./job.schema.json"
      responses:
        "201":
          description: |
            The job is queued (or, with `Idempotent-Replayed: true`, the job this
            `Idempotency-Key` created before, in its current state). Follow `Location` or
            `links.events`.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Location:
              description: The job's URL, `/v1/jobs/{id}`.
              required: true
              schema:
                type: string
                pattern: "^/v1/jobs/[a-z0-9]{1,64}$"
            Idempotent-Replayed:
              $ref: "#/components/headers/IdempotentReplayed"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/JobBrief"
        "400":
          description: |
            `invalid-job`: the job is not valid; `problems` lists every problem with its JSON
            pointer, code and message. `invalid-parameter`: a query parameter (`priority`,
            `time_limit_s`, also out of range) or the `Idempotency-Key` is invalid or unknown;
            `parameter` names it. `bad-request`: the HTTP request itself
            is malformed.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/invalid-job
                          - https://dlcc.dev/problems/invalid-parameter
                          - https://dlcc.dev/problems/bad-request
                      status:
                        const: 400
                      problems:
                        type: array
                        items:
                          $ref: "#/components/schemas/JobProblem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "409":
          description: |
            `idempotency-conflict`: this `Idempotency-Key` was used before with a different job;
            `detail` names the original job. Use a new key for a new job.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/idempotency-conflict
                      status:
                        const: 409
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          $ref: "#/components/responses/UnsupportedMediaType"
        "429":
          $ref: "#/components/responses/QueueFull"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Unavailable"
    get:
      operationId: listJobs
      tags: [jobs]
      summary: List jobs, newest first
      description: |
        The jobs that match every filter given, newest first, `limit` at a time (50 by
        default). When `next_page_token` is not null, pass it as `page_token` (with the same
        filters) for the next page; null means this is the last page. The listed jobs carry no
        `progress`: get one job for that. An unknown parameter is 400 `invalid-parameter`, so a
        misspelt filter never silently matches everything.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      parameters:
        - name: status
          in: query
          required: false
          description: Only jobs with this status.
          schema:
            $ref: "#/components/schemas/JobStatus"
        - name: name
          in: query
          required: false
          description: Only jobs whose `name` is exactly this.
          schema:
            type: string
        - name: sweep
          in: query
          required: false
          description: Only jobs of this sweep (`sweep_id`). Jobs submitted one by one have none.
          schema:
            type: string
        - name: schedule
          in: query
          required: false
          description: Only jobs a schedule started (`schedule_id`), directly or through the sweep it fired.
          schema:
            type: string
        - name: created_after
          in: query
          required: false
          description: |
            Only jobs created at or after this RFC 3339 date-time with a zone, e.g.
            `2026-12-16T08:00:00Z` (percent-encode a `+` offset as `%2B`).
          schema:
            type: string
            format: date-time
        - name: created_before
          in: query
          required: false
          description: Only jobs created strictly before this RFC 3339 date-time with a zone.
          schema:
            type: string
            format: date-time
        - $ref: "#/components/parameters/Limit"
        - $ref: "#/components/parameters/PageToken"
      responses:
        "200":
          description: One page of jobs.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/JobList"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/jobs/{id}:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJob
      tags: [jobs]
      summary: One job with its progress
      description: |
        The job's state and its `progress`: while it runs, live (phase, and per start the ILP's
        latest iteration); afterwards the last snapshot; null before it first ran. Poll this, or
        better follow `GET /v1/jobs/{id}/events`, until `status` is `succeeded`, `failed` (see
        `error`) or `cancelled`.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The job.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/JobDetail"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownJob"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/jobs/{id}/events:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: streamJobEvents
      tags: [jobs]
      summary: Follow a job as server-sent events
      description: |
        A `text/event-stream` (HTML server-sent events) that follows the job until it finishes.
        Each event is `event: NAME` and one `data:` line of JSON (the schemas are under
        `x-dlcc-events` of the 200 response):

        * `status` (`JobDetail`): sent first unless the job is already running with live
          progress, and again at every change of `status`;
        * `progress` (`ProgressEvent`): the running job's live progress changed;
        * `end` (`EndEvent`): the job has finished; the server then closes the stream.

        Lines starting with `:` are keep-alive comments (every 15 s of silence); ignore them. A
        stream may also end without `end` when the daemon shuts down or the job is removed:
        then `GET /v1/jobs/{id}` and reconnect if it still runs. At most
        `limits.max_sse_streams` streams are open at once (429 `too-many-streams` beyond).
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The event stream; it ends after the `end` event.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Cache-Control:
              description: Always `no-store`.
              required: true
              schema:
                type: string
                const: no-store
          content:
            text/event-stream:
              schema:
                type: string
                description: "Server-sent events: `event: NAME` then `data: JSON`, separated by a blank line."
              x-dlcc-events:
                status:
                  $ref: "#/components/schemas/JobDetail"
                progress:
                  $ref: "#/components/schemas/ProgressEvent"
                end:
                  $ref: "#/components/schemas/EndEvent"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownJob"
        "429":
          description: "`too-many-streams`: `limits.max_sse_streams` streams are open; retry after `Retry-After` seconds or poll `GET /v1/jobs/{id}`."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Retry-After:
              $ref: "#/components/headers/RetryAfter"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/too-many-streams
                      status:
                        const: 429
        "500":
          $ref: "#/components/responses/Internal"

  /v1/jobs/{id}/result:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobResult
      tags: [results]
      summary: The result document of a succeeded job
      description: |
        The job's `result.json`: the DLCC on the given path with its certificate, the checks,
        the sampled series and, when the job computed it, the optimal trajectory, its
        verification, refinement and cross-check (`schemas/result.schema.json`). Only a
        `succeeded` job has one: 409 `not-finished` while it is queued or running (wait for it),
        409 `no-result` when it failed or was cancelled (see the job's `error`).
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The result document.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "./result.schema.json"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownJob"
        "409":
          $ref: "#/components/responses/NotSucceeded"
        "500":
          description: "`missing-result`: the job succeeded but its stored result file is gone (the data directory was tampered with); `internal`: an unexpected error."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/missing-result
                          - https://dlcc.dev/problems/internal
                      status:
                        const: 500

  /v1/jobs/{id}/files/{name}:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/JobId"
      - name: name
        in: path
        required: true
        description: |
          A result file of the job: `job.json` (the job as stored, canonical), `result.json`,
          `given_path_series.csv` and, when the job computed the optimal trajectory,
          `optimal_trajectory.csv` and `optimal_history.csv`. Names starting with `.` are never
          served.
        schema:
          $ref: "#/components/schemas/FileName"
    get:
      operationId: getJobFile
      tags: [results]
      summary: One result file of a succeeded job
      description: |
        One file of the job's result directory. The content type follows the name: `.csv` is
        `text/csv` (a header line, then one row per sample), `.json` is `application/json`,
        anything else `application/octet-stream`. 404 `unknown-file` when the job has no file of
        that name; 409 as for `GET /v1/jobs/{id}/result` when the job has not succeeded.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The file.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            text/csv:
              schema:
                type: string
                description: Comma-separated values with a header line.
            application/json:
              schema:
                description: "`job.json` (a job document) or `result.json` (a result document)."
            application/octet-stream: {}
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          description: |
            `unknown-job`: there is no such job; `unknown-file`: the job has no result file of
            that name (`detail` repeats it); `unknown-route`: the id or name has characters the
            route does not accept.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/unknown-job
                          - https://dlcc.dev/problems/unknown-file
                          - https://dlcc.dev/problems/unknown-route
                      status:
                        const: 404
        "409":
          $ref: "#/components/responses/NotSucceeded"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/jobs/{id}/archive:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/JobId"
    get:
      operationId: getJobArchive
      tags: [results]
      summary: All result files of a succeeded job as a tar.gz
      description: |
        A gzip-compressed tar of the job's result files in a folder `dlcc-<id>/`, with a
        `README.txt` that says what each file is. Built on the first request and kept beside the
        result, so later downloads are plain file reads. 409 as for
        `GET /v1/jobs/{id}/result` when the job has not succeeded; 507 when the archive cannot
        be written (the data directory is full).
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The archive.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Content-Disposition:
              description: '`attachment; filename="dlcc-<id>.tar.gz"`'
              required: true
              schema:
                type: string
                pattern: '^attachment; filename="dlcc-[a-z0-9]{1,64}\.tar\.gz"$'
          content:
            application/gzip: {}
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownJob"
        "409":
          $ref: "#/components/responses/NotSucceeded"
        "500":
          description: "`missing-archive`: the archive was written but cannot be read; `internal`: an unexpected error."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/missing-archive
                          - https://dlcc.dev/problems/internal
                      status:
                        const: 500
        "507":
          description: "`insufficient-storage`: the archive could not be written; `detail` carries the reason. Free space in the data directory, or fetch the files one by one."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/insufficient-storage
                      status:
                        const: 507

  /v1/jobs/{id}/cancel:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/JobId"
    post:
      operationId: cancelJob
      tags: [jobs]
      summary: Cancel a job
      description: |
        Cancels a queued job at once (200, `status` `cancelled`) or asks a running one to stop
        (202, `status` still `running`, `cancel_requested` true; it becomes `cancelled` at the
        solver's next check: follow the events or poll the job). Cancelling a cancelled job
        again is 200 with the job unchanged. A job that has already `succeeded` or `failed`
        cannot be cancelled: 409 `already-finished`.

        Send no body, with `Content-Length: 0` (`curl -X POST` without `-d ''` sends no length:
        the server then waits for a body until its read timeout and answers 400).
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The job is cancelled (now, or it already was).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/JobDetail"
                  - type: object
                    properties:
                      status:
                        const: cancelled
        "202":
          description: The job is running; it has been asked to stop and will end `cancelled`.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/JobDetail"
                  - type: object
                    properties:
                      status:
                        const: running
                      cancel_requested:
                        const: true
        "400":
          $ref: "#/components/responses/MalformedRequest"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownJob"
        "409":
          description: "`already-finished`: the job has succeeded or failed; `detail` says which."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/already-finished
                      status:
                        const: 409
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          $ref: "#/components/responses/UnsupportedMediaType"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/StoreBusy"

  /v1/sweeps:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    post:
      operationId: submitSweep
      tags: [sweeps]
      summary: Submit a sweep of jobs
      description: |
        Expands the sweep (a job `template` and `parameters`, each a JSON pointer into the
        template with `values` or a numeric `range`, combined as a full grid, `product`, or
        element-wise, `zip`) and validates every generated job exactly as `POST /v1/jobs` would.
        Only when all are valid are the sweep and all its jobs stored, in one transaction: 201
        with the sweep, `queued`. Otherwise nothing is stored and 400 `invalid-sweep` lists the
        problems; a problem of a generated job names its `job_index` and parameter `values`, and
        its `pointer` points into the sweep (at the swept value that caused it, else into
        `/template`). At most 20 failing jobs are listed in full. A sweep may generate at most
        `limits.max_sweep_jobs` jobs of `GET /v1/capabilities` (1000 by default; over it:
        `too_many_jobs`).

        Each job is named `<sweep name> #<index>` (the template's name when the sweep has
        none). `priority` and `time_limit_s` apply to every job; the jobs of concurrent sweeps
        share the workers fairly. `Idempotency-Key`, 415, 429 and 503 work as for
        `POST /v1/jobs`; the sweep needs room for all its jobs in the queue.
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      parameters:
        - $ref: "#/components/parameters/Priority"
        - $ref: "#/components/parameters/TimeLimit"
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        description: |
          The sweep (`schema` `"dlcc.sweep/1"`), with the same size and nesting limits as a
          job. `Content-Type` must begin with `application/json`.
        content:
          application/json:
            schema:
              $ref: "./sweep.schema.json"
      responses:
        "201":
          description: |
            The sweep and all its jobs are queued (or, with `Idempotent-Replayed: true`, the
            sweep this `Idempotency-Key` created before, in its current state).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Location:
              description: The sweep's URL, `/v1/sweeps/{id}`.
              required: true
              schema:
                type: string
                pattern: "^/v1/sweeps/[a-z0-9]{1,64}$"
            Idempotent-Replayed:
              $ref: "#/components/headers/IdempotentReplayed"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Sweep"
        "400":
          description: |
            `invalid-sweep`: the sweep or one of its generated jobs is invalid; nothing was
            stored; `problems` lists them. `invalid-parameter`: a query parameter or the
            `Idempotency-Key` is invalid or unknown. `bad-request`: the HTTP request is
            malformed.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/invalid-sweep
                          - https://dlcc.dev/problems/invalid-parameter
                          - https://dlcc.dev/problems/bad-request
                      status:
                        const: 400
                      problems:
                        type: array
                        items:
                          $ref: "#/components/schemas/SweepProblem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "409":
          description: |
            `idempotency-conflict`: this `Idempotency-Key` was used before with a different
            sweep; `detail` names the original sweep.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/idempotency-conflict
                      status:
                        const: 409
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          $ref: "#/components/responses/UnsupportedMediaType"
        "429":
          $ref: "#/components/responses/QueueFull"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/Unavailable"
    get:
      operationId: listSweeps
      tags: [sweeps]
      summary: List sweeps, newest first
      description: |
        The sweeps, newest first, `limit` at a time (50 by default), each with its jobs counted
        by status. Page with `next_page_token` as for `GET /v1/jobs`. An unknown parameter is
        400 `invalid-parameter`.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      parameters:
        - name: schedule
          in: query
          required: false
          description: |
            Only the sweeps this schedule started (their `schedule_id`: at its cron slots or by
            `POST /v1/schedules/{id}/trigger`; a job target's jobs are not sweeps and are found
            through `GET /v1/schedules/{id}/runs`). The sweeps stay listed after the schedule is
            deleted. An id that no schedule ever had matches nothing (not 404).
          schema:
            type: string
        - $ref: "#/components/parameters/Limit"
        - $ref: "#/components/parameters/PageToken"
      responses:
        "200":
          description: One page of sweeps.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SweepList"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/sweeps/{id}:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/SweepId"
    get:
      operationId: getSweep
      tags: [sweeps]
      summary: One sweep, its jobs counted by status
      description: |
        The sweep with its jobs counted by status and `progress` (finished of total). Its
        `status` follows from its jobs: `queued` while all are queued, `running` until all have
        finished, then `succeeded` (all succeeded), `cancelled` (it was cancelled) or `failed`
        (some did not succeed). List its jobs with `links.jobs`.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The sweep.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Sweep"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSweep"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/sweeps/{id}/cancel:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/SweepId"
    post:
      operationId: cancelSweep
      tags: [sweeps]
      summary: Cancel every unfinished job of a sweep
      description: |
        Cancels the sweep's queued jobs at once and asks its running ones to stop; finished
        jobs keep their results. 200 when the sweep has finished by then (no job was running),
        202 when running jobs are still stopping (follow `GET /v1/sweeps/{id}`). A sweep whose
        jobs have all finished cannot be cancelled: 409 `already-finished`. Send no body, with
        `Content-Length: 0`.
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The sweep has finished (every job that had not finished is cancelled).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Sweep"
                  - type: object
                    required: [finished_at]
                    properties:
                      cancel_requested:
                        const: true
                      finished_at:
                        $ref: "#/components/schemas/Timestamp"
        "202":
          description: Some of its jobs are running and stop at their solver's next check.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Sweep"
                  - type: object
                    properties:
                      cancel_requested:
                        const: true
                      finished_at:
                        type: "null"
        "400":
          $ref: "#/components/responses/MalformedRequest"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSweep"
        "409":
          description: "`already-finished`: every job of the sweep has finished; `detail` gives the sweep's status."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/already-finished
                      status:
                        const: 409
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          $ref: "#/components/responses/UnsupportedMediaType"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/StoreBusy"

  /v1/sweeps/{id}/summary:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/SweepId"
    get:
      operationId: getSweepSummary
      tags: [sweeps]
      summary: The sweep's results as one table
      description: |
        One row per job, in `job_index` order: its id, parameter values, status, DLCC on the
        given path, optimal and refined DLCC, headline DLCC, agreement verdict, run time and
        error code (null where a job has not got that far). Available at any time; rows of
        unfinished jobs carry nulls. JSON by default; CSV with `format=csv` or, without
        `format`, an `Accept` header naming `text/csv` (one column per parameter pointer, after
        `job_index,job_id`).
      x-dlcc-role: read
      security:
        - bearerAuth: []
      parameters:
        - name: format
          in: query
          required: false
          description: "`json` (default) or `csv`. Any other parameter is 400."
          schema:
            type: string
            enum: [json, csv]
            default: json
      responses:
        "200":
          description: The table.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/SweepSummary"
            text/csv:
              schema:
                type: string
                description: "Header `job_index,job_id,<pointer>...,status,dlcc_given_path_kg,given_path_status,dlcc_optimal_kg,dlcc_refined_kg,headline_dlcc_kg,headline_kind,refined_verified,agreement,run_s,given_path_s,starts_s,verification_s,refinement_s,crosscheck_cold_s,crosscheck_warm_s,documents_s,error_code` (the phase times of `timings`, s, empty where a phase did not run), then one line per job."
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSweep"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/sweeps/{id}/archive:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/SweepId"
    get:
      operationId: getSweepArchive
      tags: [sweeps]
      summary: A finished sweep's results as one tar.gz
      description: |
        A gzip-compressed tar in a folder `dlcc-sweep-<id>/`: `sweep.json` (the sweep as
        submitted), `summary.json` and `summary.csv` (as `GET /v1/sweeps/{id}/summary`),
        `jobs/<index>-<job id>.tar.gz` (each succeeded job's own archive) and a `README.txt`.
        Built on the first request once every job has finished, then kept. 409 `not-finished`
        while jobs are queued or running; 507 when it cannot be written.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The archive.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Content-Disposition:
              description: '`attachment; filename="dlcc-sweep-<id>.tar.gz"`'
              required: true
              schema:
                type: string
                pattern: '^attachment; filename="dlcc-sweep-[a-z0-9]{1,64}\.tar\.gz"$'
          content:
            application/gzip: {}
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSweep"
        "409":
          description: "`not-finished`: some of its jobs are queued or running; `detail` gives the sweep's status. Wait, or cancel it."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/not-finished
                      status:
                        const: 409
        "500":
          description: "`missing-archive`: the archive was written but cannot be read; `internal`: an unexpected error."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/missing-archive
                          - https://dlcc.dev/problems/internal
                      status:
                        const: 500
        "507":
          description: "`insufficient-storage`: the archive could not be written; `detail` carries the reason."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/insufficient-storage
                      status:
                        const: 507

  /v1/schedules:
    parameters:
      - $ref: "#/components/parameters/RequestId"
    post:
      operationId: createSchedule
      tags: [schedules]
      summary: Create a schedule
      description: |
        Validates the schedule (`schemas/schedule.schema.json`, `schema` `"dlcc.schedule/1"`)
        completely and stores it: its own keys and its target, exactly one of `sweep` (expanded,
        every generated job validated as by `POST /v1/sweeps`) or `job` (validated as by
        `POST /v1/jobs`), both against this server's limits. 201 with the schedule, its
        `next_fire_at` and its `Location`. Nothing is queued now: the first run starts at the
        first cron slot after this moment (earlier slots never fire), or at once with
        `POST /v1/schedules/{id}/trigger`.

        Otherwise nothing is stored and 400 `invalid-schedule` lists every problem with its JSON
        pointer into the schedule: a bad cron expression at `/cron` (code `bad_cron`, the message
        names the field: `minute field: 61 out of range 0-59`), an unknown time zone at
        `/time_zone` (`bad_time_zone`), both or neither of `sweep` and `job` (`conflict` at
        `/job`, `required` at `/sweep`), and the target's own problems under `/sweep` or `/job`
        (a generated job's with its `job_index` and `values`).

        Send `Content-Type: application/json` (415 otherwise). `priority` and `time_limit_s`
        are not parameters of this route (400 `invalid-parameter`): the jobs a schedule starts
        have priority 0 and the default time limit (`limits.default_time_limit_s`).

        **Retries.** The same `Idempotency-Key` with the same schedule answers 201 with the
        stored schedule (in its current state) and `Idempotent-Replayed: true`; with a different
        schedule it is 409 `idempotency-conflict`. The body is compared with the schedule as it
        is stored now, so after a `PATCH` a retry of the original body is a conflict too.

        Times of schedules (`created_at`, `updated_at`, slots and runs) are read from the
        scheduler's clock: the system clock, or the Unix seconds in the file of dlccd's
        `--clock-file` (tests).
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      parameters:
        - $ref: "#/components/parameters/IdempotencyKey"
      requestBody:
        required: true
        description: |
          The schedule, with the same size and nesting limits as a job
          (`limits.max_body_bytes`, `limits.max_nesting`). `Content-Type` must begin with
          `application/json`.
        content:
          application/json:
            schema:
              $ref: "./schedule.schema.json"
      responses:
        "201":
          description: |
            The schedule is stored (or, with `Idempotent-Replayed: true`, the schedule this
            `Idempotency-Key` created before, in its current state).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
            Location:
              description: The schedule's URL, `/v1/schedules/{id}`.
              required: true
              schema:
                type: string
                pattern: "^/v1/schedules/[a-z0-9]{1,64}$"
            Idempotent-Replayed:
              $ref: "#/components/headers/IdempotentReplayed"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Schedule"
        "400":
          description: |
            `invalid-schedule`: the schedule or its target is invalid (or the body is not JSON,
            code `not_json`, or nested over `limits.max_nesting`, `too_deep`); nothing was
            stored; `problems` lists every problem. `invalid-parameter`: a query parameter
            (any, `priority` and `time_limit_s` included) or the `Idempotency-Key` is invalid;
            `parameter` names it. `bad-request`: the HTTP request is malformed.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/invalid-schedule
                          - https://dlcc.dev/problems/invalid-parameter
                          - https://dlcc.dev/problems/bad-request
                      status:
                        const: 400
                      problems:
                        type: array
                        items:
                          $ref: "#/components/schemas/SweepProblem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "409":
          description: |
            `idempotency-conflict`: this `Idempotency-Key` was used before with a different
            schedule (or the schedule it created has been changed since); `detail` names the
            original schedule.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/idempotency-conflict
                      status:
                        const: 409
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          $ref: "#/components/responses/UnsupportedMediaType"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/StoreBusy"
    get:
      operationId: listSchedules
      tags: [schedules]
      summary: List schedules, newest first
      description: |
        Every schedule, paused ones included, newest (last created) first, `limit` at a time (50
        by default), each as `GET /v1/schedules/{id}` shows it. Page with `next_page_token` as
        for `GET /v1/jobs`. An unknown parameter is 400 `invalid-parameter`.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      parameters:
        - $ref: "#/components/parameters/Limit"
        - $ref: "#/components/parameters/PageToken"
      responses:
        "200":
          description: One page of schedules.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/ScheduleList"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/schedules/{id}:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/ScheduleId"
    get:
      operationId: getSchedule
      tags: [schedules]
      summary: One schedule and when it fires next
      description: |
        The schedule: its policies, the document as it stands (`description`, with every
        `PATCH` merged in), `next_fire_at` (the next cron slot, as a UTC instant; null while
        paused or when the expression matches nothing within five years) and `last_slot_at`
        (the latest cron slot handled, whether it started a run, was skipped or was missed;
        manual triggers do not count). Its runs are at `links.runs`, their results over time at
        `links.trend`.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The schedule.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Schedule"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSchedule"
        "500":
          $ref: "#/components/responses/Internal"
    patch:
      operationId: updateSchedule
      tags: [schedules]
      summary: Change, pause or resume a schedule
      description: |
        Changes the schedule with a JSON merge patch (RFC 7386) of its top-level keys: each key
        given replaces the stored value, `null` removes it (back to its default; removing `cron`
        or `time_zone` is a problem, code `required`). Only `name`, `cron`, `time_zone`,
        `concurrency`, `missed`, `history_limit`, `paused`, `sweep` and `job` may be given; any
        other key (`schema` too) is a problem with code `not_changeable` at its pointer. A
        `sweep` or `job` replaces the target whole (it is not merged into the stored one), and
        a new `sweep` removes `job` and vice versa. `{"paused": true}` pauses,
        `{"paused": false}` resumes.

        The merged document is validated as a whole, as by `POST /v1/schedules`: on any problem
        400 `invalid-schedule` lists them and nothing changes. A new `cron` or `time_zone`, or a
        resume, restarts the slot count from now: the slots the old timing or the pause would
        have had never fire, and `last_slot_at` becomes null. Runs already started are not
        touched. 200 with the schedule as it now stands.

        `Content-Type` must be `application/merge-patch+json` or `application/json` (415
        otherwise; checked before the id, so an unknown id with another type is 415 too).
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      requestBody:
        required: true
        description: A JSON object, the merge patch; at most `limits.max_body_bytes` and `limits.max_nesting` levels deep.
        content:
          application/merge-patch+json:
            schema:
              $ref: "#/components/schemas/SchedulePatch"
          application/json:
            schema:
              $ref: "#/components/schemas/SchedulePatch"
      responses:
        "200":
          description: The schedule, changed.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Schedule"
        "400":
          description: |
            `invalid-schedule`: the patch is not JSON (`not_json`), not an object (`type`),
            nested too deep (`too_deep`), names a key that cannot change (`not_changeable`), or
            the merged schedule is invalid; nothing changed; `problems` lists every problem with
            its pointer. `bad-request`: the HTTP request is malformed.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestIdOptional"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        enum:
                          - https://dlcc.dev/problems/invalid-schedule
                          - https://dlcc.dev/problems/bad-request
                      status:
                        const: 400
                      problems:
                        type: array
                        items:
                          $ref: "#/components/schemas/SweepProblem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSchedule"
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          description: "`unsupported-media-type`: the patch was not sent as `application/merge-patch+json` or `application/json`; `detail` says what `Content-Type` arrived."
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/unsupported-media-type
                      status:
                        const: 415
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/StoreBusy"
    delete:
      operationId: deleteSchedule
      tags: [schedules]
      summary: Delete a schedule
      description: |
        Deletes the schedule and its run history; it starts nothing more. The sweeps and jobs it
        started stay until retention removes them and are not cancelled (cancel them with
        `POST /v1/sweeps/{id}/cancel` or `POST /v1/jobs/{id}/cancel`); its sweeps keep their
        `schedule_id`. 204 without a body; 404 `unknown-schedule` for an unknown or already
        deleted schedule. To stop it for a while instead, `PATCH` it with `{"paused": true}`.
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      responses:
        "204":
          description: The schedule is deleted.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSchedule"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/StoreBusy"

  /v1/schedules/{id}/trigger:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/ScheduleId"
    post:
      operationId: triggerSchedule
      tags: [schedules]
      summary: Run a schedule now
      description: |
        Starts a run now ("run now"), whatever the policies say: also while the schedule is
        paused and while its previous run is unfinished (`concurrency` only governs cron slots;
        nothing is cancelled). The target is prepared as at a cron slot (a sweep is named
        `<its name, else the schedule's> @ <time>` and carries the schedule's `schedule_id`)
        and the run is recorded with `trigger` `manual` and `slot_at` = `fired_at` = now; it
        does not change `last_slot_at` or `next_fire_at`. 201 with the run and the `sweep_id`
        or `job_id` it started; 200 with `outcome` `invalid` when the target no longer passes
        this server's limits (e.g. they were lowered since it was stored; `detail` lists the
        problems), nothing started.

        Manual runs are keyed by their instant on the scheduler's clock (milliseconds); a second
        trigger at the same instant takes the next free millisecond. A run started by a trigger
        (or a slot) when the queue has no room for its jobs is recorded as `skipped` with the
        reason in `detail`. Send no body, with `Content-Length: 0`.
      x-dlcc-role: submit
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The run was recorded but started nothing (`outcome` `invalid`; `detail` lists the problems).
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/ScheduleRun"
                  - type: object
                    properties:
                      trigger:
                        const: manual
                      outcome:
                        const: invalid
        "201":
          description: The run started a sweep or a job.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/ScheduleRun"
                  - type: object
                    properties:
                      trigger:
                        const: manual
                      outcome:
                        const: started
        "400":
          $ref: "#/components/responses/MalformedRequest"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSchedule"
        "409":
          description: |
            `not-triggered`: the schedule was deleted meanwhile, or its stored document no longer
            decodes (e.g. its time zone has gone from the host); no `detail`.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/problem+json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Problem"
                  - type: object
                    properties:
                      type:
                        const: https://dlcc.dev/problems/not-triggered
                      status:
                        const: 409
        "413":
          $ref: "#/components/responses/BodyTooLarge"
        "415":
          $ref: "#/components/responses/UnsupportedMediaType"
        "500":
          $ref: "#/components/responses/Internal"
        "503":
          $ref: "#/components/responses/StoreBusy"

  /v1/schedules/{id}/runs:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/ScheduleId"
    get:
      operationId: listScheduleRuns
      tags: [schedules]
      summary: The schedule's runs, newest first
      description: |
        One record per slot handled and per manual trigger, newest first, at most `limit` (100
        by default) of the `history_limit` the schedule keeps: when it was due (`slot_at`) and
        handled (`fired_at`), why (`trigger`: `cron`, `missed` after downtime, `manual`), what
        happened (`outcome`: `started`, `skipped` by `forbid`, `missed` by the `skip` policy,
        `invalid`) with a `detail`, and the `sweep_id` or `job_id` it started. Follow those for
        the run's status and results; `GET /v1/sweeps?schedule={id}` lists the sweeps.
      x-dlcc-role: read
      security:
        - bearerAuth: []
      parameters:
        - name: limit
          in: query
          required: false
          description: At most this many runs, 1 to 10000 (default 100). Any other parameter is 400.
          schema:
            type: integer
            minimum: 1
            maximum: 10000
            default: 100
      responses:
        "200":
          description: The runs.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/ScheduleRunList"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSchedule"
        "500":
          $ref: "#/components/responses/Internal"

  /v1/schedules/{id}/trend:
    parameters:
      - $ref: "#/components/parameters/RequestId"
      - $ref: "#/components/parameters/ScheduleId"
    get:
      operationId: getScheduleTrend
      tags: [schedules]
      summary: The schedule's results over time
      description: |
        Every run the history keeps, oldest first, with the headline numbers of what it started:
        per job its DLCC on the given path (I), optimal (II) and refined, and its headline DLCC
        (`rows`, one per job of the sweep, or one for a job), and over the jobs the minimum,
        maximum and mean headline DLCC (`headline`; nulls until some job has one). `status` is
        `finished` once the sweep or job has finished, `unfinished` before; null when the run
        started nothing or its sweep or job no longer exists. Plot `headline` over `slot_at` to
        see a nightly sweep's results drift. Takes no parameters (400 otherwise).
      x-dlcc-role: read
      security:
        - bearerAuth: []
      responses:
        "200":
          description: The trend.
          headers:
            X-Request-Id:
              $ref: "#/components/headers/XRequestId"
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/ScheduleTrend"
        "400":
          $ref: "#/components/responses/InvalidParameter"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "403":
          $ref: "#/components/responses/Forbidden"
        "404":
          $ref: "#/components/responses/UnknownSchedule"
        "500":
          $ref: "#/components/responses/Internal"

components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        `Authorization: Bearer <token>`, with a token from the daemon's configuration
        (`[[auth.tokens]]` entries, each with a `name`, a `token` of at least 16 characters and a
        `role`). Roles are ordered, each including the ones before it: **read** < **submit** <
        **admin**.

        * `read`: every `GET` route (metrics, capabilities, presets, examples, jobs, events,
          results, sweeps, schedules and their runs and trends);
        * `submit`: also every `POST`, `PATCH` and `DELETE` route: submitting and cancelling
          jobs and sweeps; creating, changing, triggering and deleting schedules;
        * `admin`: everything (no route of v1 needs more than `submit` yet).

        Each operation names the role it needs in `x-dlcc-role`; `public` routes (`/`, `/healthz`,
        `/readyz`, `/openapi.yaml`) never need a token. A missing or unknown token is 401 `unauthorized` (with
        `WWW-Authenticate: Bearer realm="dlcc"`), a token whose role is too low 403 `forbidden`.

        With no tokens configured, authentication is off and no route needs a token; the daemon
        then refuses to listen on anything but a loopback address. `GET /v1/capabilities` says
        whether it is on (`auth`).

  parameters:
    RequestId:
      name: X-Request-Id
      in: header
      required: false
      description: |
        Your id for this request, 1 to 64 printable ASCII characters (no spaces); echoed in the
        `X-Request-Id` response header and `request_id` of problems, and logged. Anything else is
        replaced by an id the daemon makes.
      schema:
        type: string
        pattern: "^[!-~]{1,64}$"
    JobId:
      name: id
      in: path
      required: true
      description: The job's `id`, as `POST /v1/jobs` or `GET /v1/jobs` gave it.
      schema:
        $ref: "#/components/schemas/JobId"
    SweepId:
      name: id
      in: path
      required: true
      description: The sweep's `id`, as `POST /v1/sweeps` or `GET /v1/sweeps` gave it.
      schema:
        $ref: "#/components/schemas/JobId"
    ScheduleId:
      name: id
      in: path
      required: true
      description: The schedule's `id`, as `POST /v1/schedules` or `GET /v1/schedules` gave it.
      schema:
        $ref: "#/components/schemas/JobId"
    Priority:
      name: priority
      in: query
      required: false
      description: Higher runs first; jobs of equal priority run in submission order (the jobs of concurrent sweeps take turns).
      schema:
        type: integer
        minimum: -100
        maximum: 100
        default: 0
    TimeLimit:
      name: time_limit_s
      in: query
      required: false
      description: |
        Wall-clock limit of one attempt of a job, s; > 0 and at most `limits.max_time_limit_s`
        of `GET /v1/capabilities` (86400 by default). Default `limits.default_time_limit_s`
        (3600 by default). Not a number: 400 `invalid-parameter`; out of range: 400
        `invalid-job` (`invalid-sweep`) with code `out_of_range` at the pointer `""`.
      schema:
        type: number
        exclusiveMinimum: 0
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: |
        1 to 200 printable ASCII characters (no spaces) naming this submission, e.g. a UUID.
        Retrying with the same key and body returns what the first submission created instead
        of creating it again; the same key with another body is 409.
      schema:
        type: string
        pattern: "^[!-~]{1,200}$"
    Limit:
      name: limit
      in: query
      required: false
      description: |
        Items per page, 1 to `limits.max_page_size` of `GET /v1/capabilities` (500 by
        default). Default 50 (or `max_page_size` if smaller).
      schema:
        type: integer
        minimum: 1
        maximum: 10000
        default: 50
    PageToken:
      name: page_token
      in: query
      required: false
      description: The `next_page_token` of the previous page (same filters); opaque. A token this server did not give out is 400.
      schema:
        type: string

  headers:
    XRequestId:
      description: The request's id (yours from `X-Request-Id`, or one the daemon made); the log lines of this request carry it.
      required: true
      schema:
        type: string
        pattern: "^[!-~]{1,64}$"
    XRequestIdOptional:
      description: The request's id; absent when the HTTP layer refused the request before it was routed (`bad-request`, `body-too-large`).
      required: false
      schema:
        type: string
        pattern: "^[!-~]{1,64}$"
    RetryAfter:
      description: Seconds to wait before trying again.
      required: true
      schema:
        type: integer
        minimum: 1
    RetryAfterOptional:
      description: Seconds to wait before trying again, when the daemon knows.
      required: false
      schema:
        type: integer
        minimum: 1

    IdempotentReplayed:
      description: "`true` when this answers an earlier submission with the same `Idempotency-Key`; absent otherwise."
      required: false
      schema:
        type: string
        const: "true"

  responses:
    Unauthorized:
      description: |
        `unauthorized`: authentication is on and the request has no `Authorization: Bearer`
        token, or one the daemon does not know (`title` says which). Send a valid token.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
        WWW-Authenticate:
          description: '`Bearer realm="dlcc"`'
          required: true
          schema:
            type: string
            const: Bearer realm="dlcc"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/unauthorized
                  status:
                    const: 401
    Forbidden:
      description: "`forbidden`: the token's role is below the role this route needs (`detail` names both). Use a token with that role."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/forbidden
                  status:
                    const: 403
    InvalidParameter:
      description: "`invalid-parameter`: a query parameter is invalid or unknown; `parameter` names it and `detail` says what it must be."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                required: [parameter]
                properties:
                  type:
                    const: https://dlcc.dev/problems/invalid-parameter
                  status:
                    const: 400
    UnsupportedMediaType:
      description: "`unsupported-media-type`: the body was not sent as `application/json`; `detail` says what `Content-Type` arrived. `unsupported-content-encoding`: the request has a `Content-Encoding` (other than `identity`); request bodies are never inflated (a small compressed body could inflate to gigabytes), so send them uncompressed. `parameter` is `Content-Encoding`; answered before the body is read, and the connection is closed."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    enum:
                      - https://dlcc.dev/problems/unsupported-media-type
                      - https://dlcc.dev/problems/unsupported-content-encoding
                  status:
                    const: 415
    QueueFull:
      description: "`queue-full`: the queue has no room (`limits.max_queued` jobs at most); retry after `Retry-After` seconds."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/queue-full
                  status:
                    const: 429
    StoreBusy:
      description: "`store-busy`: the job store's database stayed locked (SQLite busy or locked: another process holds its write lock) for its whole busy timeout (10 s); nothing was changed. Retry after `Retry-After` seconds."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/store-busy
                  status:
                    const: 503
    Unavailable:
      description: "`shutting-down`: the daemon is stopping; `store-busy`: the job store's database stayed locked for its whole busy timeout and nothing was stored. Either way retry after `Retry-After` seconds."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    enum:
                      - https://dlcc.dev/problems/shutting-down
                      - https://dlcc.dev/problems/store-busy
                  status:
                    const: 503
    ShuttingDown:
      description: "`shutting-down`: the daemon is stopping; retry after `Retry-After` seconds (against the next instance)."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/shutting-down
                  status:
                    const: 503
    UnknownSweep:
      description: "`unknown-sweep`: there is no sweep with this id (`detail` repeats it); `unknown-route` when the id has characters outside `a-z0-9`."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    enum:
                      - https://dlcc.dev/problems/unknown-sweep
                      - https://dlcc.dev/problems/unknown-route
                  status:
                    const: 404
    UnknownSchedule:
      description: "`unknown-schedule`: there is no schedule with this id (`detail` repeats it; deleted schedules are gone); `unknown-route` when the id has characters outside `a-z0-9`."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    enum:
                      - https://dlcc.dev/problems/unknown-schedule
                      - https://dlcc.dev/problems/unknown-route
                  status:
                    const: 404
    UnknownJob:
      description: "`unknown-job`: there is no job with this id (`detail` repeats it); `unknown-route` when the id has characters outside `a-z0-9`."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    enum:
                      - https://dlcc.dev/problems/unknown-job
                      - https://dlcc.dev/problems/unknown-route
                  status:
                    const: 404
    NotSucceeded:
      description: |
        The job has no result: `not-finished` while it is queued or running (wait for it, e.g.
        with `GET /v1/jobs/{id}/events`), `no-result` when it failed or was cancelled (its
        `error` says why). `detail` gives its status.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestId"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    enum:
                      - https://dlcc.dev/problems/not-finished
                      - https://dlcc.dev/problems/no-result
                  status:
                    const: 409
    MalformedRequest:
      description: "`bad-request`: the HTTP request is malformed (e.g. a `POST` without `Content-Length`); answered by the HTTP layer, without `request_id`."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestIdOptional"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/bad-request
                  status:
                    const: 400
    BodyTooLarge:
      description: "`body-too-large`: the body exceeds `limits.max_body_bytes` of `GET /v1/capabilities`; answered by the HTTP layer, without `request_id`."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestIdOptional"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/body-too-large
                  status:
                    const: 413
    Internal:
      description: "`internal`: an unexpected error; it is logged with the request id. Report it with `request_id` (or the `X-Request-Id` header)."
      headers:
        X-Request-Id:
          $ref: "#/components/headers/XRequestIdOptional"
      content:
        application/problem+json:
          schema:
            allOf:
              - $ref: "#/components/schemas/Problem"
              - type: object
                properties:
                  type:
                    const: https://dlcc.dev/problems/internal
                  status:
                    const: 500

  schemas:
    Problem:
      title: Problem document (RFC 9457)
      description: |
        An error. Switch on `type`; show `title` and `detail` to people. The slugs after
        `https://dlcc.dev/problems/`:
        `bad-request` (400, malformed HTTP), `invalid-parameter`, `invalid-job`,
        `invalid-sweep`, `invalid-schedule` (400), `unauthorized` (401), `forbidden` (403),
        `unknown-route`, `unknown-example`, `unknown-job`, `unknown-file`, `unknown-sweep`,
        `unknown-schedule` (404), `method-not-allowed` (405, with an `Allow` header),
        `idempotency-conflict`, `already-finished`, `not-finished`, `no-result`,
        `not-triggered` (409),
        `body-too-large` (413), `unsupported-media-type`, `unsupported-content-encoding` (415),
        `queue-full`, `too-many-streams` (429), `internal`, `missing-result`,
        `missing-archive` (500), `not-ready`, `shutting-down`, `store-busy` (503),
        `insufficient-storage` (507).
      type: object
      additionalProperties: false
      required: [type, title, status]
      properties:
        type:
          description: What went wrong, as a URI to switch on.
          type: string
          format: uri
          enum:
            - https://dlcc.dev/problems/bad-request
            - https://dlcc.dev/problems/invalid-parameter
            - https://dlcc.dev/problems/invalid-job
            - https://dlcc.dev/problems/invalid-sweep
            - https://dlcc.dev/problems/invalid-schedule
            - https://dlcc.dev/problems/unauthorized
            - https://dlcc.dev/problems/forbidden
            - https://dlcc.dev/problems/unknown-route
            - https://dlcc.dev/problems/unknown-example
            - https://dlcc.dev/problems/unknown-job
            - https://dlcc.dev/problems/unknown-file
            - https://dlcc.dev/problems/unknown-sweep
            - https://dlcc.dev/problems/unknown-schedule
            - https://dlcc.dev/problems/method-not-allowed
            - https://dlcc.dev/problems/idempotency-conflict
            - https://dlcc.dev/problems/already-finished
            - https://dlcc.dev/problems/not-finished
            - https://dlcc.dev/problems/no-result
            - https://dlcc.dev/problems/not-triggered
            - https://dlcc.dev/problems/body-too-large
            - https://dlcc.dev/problems/unsupported-media-type
            - https://dlcc.dev/problems/unsupported-content-encoding
            - https://dlcc.dev/problems/queue-full
            - https://dlcc.dev/problems/too-many-streams
            - https://dlcc.dev/problems/internal
            - https://dlcc.dev/problems/missing-result
            - https://dlcc.dev/problems/missing-archive
            - https://dlcc.dev/problems/not-ready
            - https://dlcc.dev/problems/shutting-down
            - https://dlcc.dev/problems/store-busy
            - https://dlcc.dev/problems/insufficient-storage
        title:
          description: A short sentence for people; the same for every occurrence of the type.
          type: string
          minLength: 1
        status:
          description: The HTTP status of the response.
          type: integer
          minimum: 400
          maximum: 599
        detail:
          description: The specifics of this occurrence (the value that was refused, the job's status, ...).
          type: string
        parameter:
          description: For `invalid-parameter`, the query parameter or header at fault; for `unsupported-content-encoding`, `Content-Encoding`.
          type: string
        problems:
          description: For `invalid-job`, `invalid-sweep` and `invalid-schedule`, every problem found.
          type: array
          minItems: 1
          items:
            $ref: "#/components/schemas/SweepProblem"
        request_id:
          description: The request's id, as in the `X-Request-Id` response header. Absent when the HTTP layer answered before routing.
          type: string
          minLength: 1

    JobProblem:
      title: One problem of a job description
      description: One problem found in a submitted job (docs/JOB_FORMAT.md, "Problems").
      type: object
      additionalProperties: false
      required: [pointer, code, message]
      properties:
        pointer:
          description: RFC 6901 JSON pointer to the offending value in the submitted job (for a missing key, where it belongs; `""` for the whole document or a query parameter).
          type: string
          pattern: "^(/.*)?$"
        code:
          description: |
            The kind of problem: the codes of docs/JOB_FORMAT.md, plus `too_deep` (nesting over
            `limits.max_nesting`), `over_limit` (over `limits.max_set_points` or
            `limits.max_starts`) and `invalid_model` (a robot model that cannot be built).
          type: string
          enum:
            - not_json
            - too_deep
            - type
            - required
            - unknown_key
            - out_of_range
            - enum
            - size
            - size_mismatch
            - order
            - exclusive
            - unknown_joint
            - invalid_urdf
            - invalid_model
            - no_support
            - unreachable
            - over_limit
        message:
          description: The rule and the value, e.g. "must be > 0, got -1.2".
          type: string
          minLength: 1

    SweepProblem:
      title: One problem of a sweep
      description: |
        A problem of a sweep (`invalid-sweep`) or, without `job_index`, of a job. A problem of a
        generated job carries its `job_index` and parameter `values`, its `message` starts with
        `job N ({values}):`, and its `pointer` points into the sweep. Codes beyond those of jobs:
        `conflict` (both or neither of `values`/`range`, `step`/`count`), `bad_pointer` (a
        pointer whose parent the template lacks), `duplicate` (a pointer swept twice),
        `length_mismatch` (`zip` of unequal lengths), `too_many` (a range of over 100000 values),
        `too_many_jobs` (more jobs than the server allows in one sweep), `more_invalid_jobs`
        (more than 20 generated jobs are invalid; the first 20 are listed). Codes of schedules
        (`invalid-schedule`; pointers into the schedule, a target's problems under `/sweep` or
        `/job`): `bad_cron` (at `/cron`; the message names the field), `bad_time_zone` (at
        `/time_zone`), `conflict` and `required` (both or neither of `sweep` and `job`),
        `not_changeable` (a `PATCH` key that cannot change).
      type: object
      additionalProperties: false
      required: [pointer, code, message]
      dependentRequired:
        job_index: [values]
        values: [job_index]
      properties:
        pointer:
          description: RFC 6901 JSON pointer into the submitted document or `PATCH` body (`""` for the whole document or a query parameter).
          type: string
          pattern: "^(/.*)?$"
        code:
          description: The kind of problem (those of `JobProblem` and the sweep and schedule codes above).
          type: string
          enum:
            - not_json
            - too_deep
            - type
            - required
            - unknown_key
            - out_of_range
            - enum
            - size
            - size_mismatch
            - order
            - exclusive
            - unknown_joint
            - invalid_urdf
            - invalid_model
            - no_support
            - unreachable
            - over_limit
            - conflict
            - bad_pointer
            - duplicate
            - length_mismatch
            - too_many
            - too_many_jobs
            - more_invalid_jobs
            - bad_cron
            - bad_time_zone
            - not_changeable
        message:
          description: The rule and the value.
          type: string
          minLength: 1
        job_index:
          description: The generated job at fault, from 0 (the order of the sweep's jobs).
          type: integer
          minimum: 0
        values:
          description: "That job's parameter values, `{pointer: value}`."
          type: object

    JobId:
      description: A job id, e.g. `jd7c56029960d22e76249f859`.
      type: string
      pattern: "^[a-z0-9]{1,64}$"

    FileName:
      description: A file or example name.
      type: string
      pattern: "^[A-Za-z0-9._-]{1,100}$"

    JobStatus:
      description: |
        `queued`: waiting for a worker; `running`: a worker solves it; `succeeded`: the result is
        available; `failed`: see the job's `error`; `cancelled`: stopped on request.
      type: string
      enum: [queued, running, succeeded, failed, cancelled]

    Timestamp:
      description: RFC 3339 date-time in UTC with milliseconds, e.g. `2026-12-16T14:03:07.250Z`.
      type: string
      format: date-time
      pattern: "^\\d{4}-\\d{2}-\\d{2}T\\d{2}:\\d{2}:\\d{2}\\.\\d{3}Z$"

    Job:
      title: Job
      description: |
        A job as the server keeps it. `POST /v1/jobs` and `GET /v1/jobs` show it without
        `progress` (`JobBrief`); `GET /v1/jobs/{id}`, the cancel route and the `status` event
        with it (`JobDetail`).
      type: object
      additionalProperties: false
      required:
        - id
        - name
        - status
        - sweep_id
        - schedule_id
        - priority
        - attempts
        - max_attempts
        - instance
        - time_limit_s
        - cancel_requested
        - created_at
        - started_at
        - finished_at
        - error
        - links
      properties:
        id:
          $ref: "#/components/schemas/JobId"
        name:
          description: "The job's `name` (`<sweep name> #<index>` for a sweep's job); empty when the job has none."
          type: string
        status:
          $ref: "#/components/schemas/JobStatus"
        sweep_id:
          description: The sweep the job belongs to; null for a job submitted on its own.
          anyOf:
            - $ref: "#/components/schemas/JobId"
            - type: "null"
        schedule_id:
          description: The schedule that started the job, directly or through the sweep it fired; null for a job submitted by hand.
          anyOf:
            - type: string
            - type: "null"
        sweep_index:
          description: Its position in its sweep, from 0; only for a sweep's job.
          type: integer
          minimum: 0
        sweep_values:
          description: "Its sweep parameters' values, `{pointer: value}`; only for a sweep's job (null if unreadable)."
          type: [object, "null"]
        priority:
          description: Higher runs first (the `priority` it was submitted with).
          type: integer
          minimum: -100
          maximum: 100
        attempts:
          description: How many times a worker has started it (0 while it first waits).
          type: integer
          minimum: 0
        instance:
          description: "The dlccd instance that claimed it last (`host:pid:tag`); null until one has. With several instances on one PostgreSQL store, the one that runs or ran it."
          type: [string, "null"]
        max_attempts:
          description: How many attempts it gets at most when the daemon stops while it runs.
          type: integer
          minimum: 1
        time_limit_s:
          description: Wall-clock limit of one attempt, s.
          type: number
          exclusiveMinimum: 0
        cancel_requested:
          description: A cancel was asked for while it ran; it stops at its solver's next check.
          type: boolean
        created_at:
          $ref: "#/components/schemas/Timestamp"
        started_at:
          description: When its current (last) attempt started; null before the first. RFC 3339, UTC.
          anyOf:
            - $ref: "#/components/schemas/Timestamp"
            - type: "null"
        finished_at:
          description: When it finished (succeeded, failed or was cancelled); null before. RFC 3339, UTC.
          anyOf:
            - $ref: "#/components/schemas/Timestamp"
            - type: "null"
        run_s:
          description: Run time of the last attempt, s; null while it runs. Present only once it has started.
          type: [number, "null"]
          minimum: 0
        error:
          description: Why it failed or was cancelled; null otherwise.
          anyOf:
            - $ref: "#/components/schemas/JobError"
            - type: "null"
        summary:
          description: "The headline numbers of the result (the result document's `summary`) and, as `timings`, its phase times (the result's `timings`, s); present once it has succeeded."
          $ref: "./result.schema.json#/properties/summary"
        links:
          $ref: "#/components/schemas/JobLinks"
        progress:
          description: How far it got; null before it first ran. Only in `JobDetail`.
          anyOf:
            - $ref: "#/components/schemas/Progress"
            - type: "null"
      allOf:
        - description: "`run_s` exactly when it has started."
          if:
            properties:
              started_at:
                type: string
            required: [started_at]
          then:
            required: [run_s]
          else:
            not:
              required: [run_s]
        - description: "`sweep_index` and `sweep_values` exactly for a sweep's job."
          if:
            properties:
              sweep_id:
                type: string
            required: [sweep_id]
          then:
            required: [sweep_index, sweep_values]
          else:
            not:
              anyOf:
                - required: [sweep_index]
                - required: [sweep_values]

    JobBrief:
      title: Job without progress
      description: A job as `POST /v1/jobs` and `GET /v1/jobs` show it, without `progress`.
      allOf:
        - $ref: "#/components/schemas/Job"
        - type: object
          properties:
            progress: false

    JobDetail:
      title: Job with progress
      description: A job as `GET /v1/jobs/{id}` shows it, with `progress` (null before it first ran).
      allOf:
        - $ref: "#/components/schemas/Job"
        - type: object
          required: [progress]

    JobLinks:
      description: Where to go next, relative to the server.
      type: object
      additionalProperties: false
      required: [self, events, result, archive, cancel]
      properties:
        self:
          description: "`GET` the job."
          type: string
          format: uri-reference
          pattern: "^/v1/jobs/[a-z0-9]{1,64}$"
        events:
          description: "`GET` its event stream."
          type: string
          format: uri-reference
          pattern: "^/v1/jobs/[a-z0-9]{1,64}/events$"
        result:
          description: "`GET` its result once it has succeeded."
          type: string
          format: uri-reference
          pattern: "^/v1/jobs/[a-z0-9]{1,64}/result$"
        archive:
          description: "`GET` its result files as a tar.gz once it has succeeded."
          type: string
          format: uri-reference
          pattern: "^/v1/jobs/[a-z0-9]{1,64}/archive$"
        cancel:
          description: "`POST` to cancel it."
          type: string
          format: uri-reference
          pattern: "^/v1/jobs/[a-z0-9]{1,64}/cancel$"

    JobError:
      description: |
        Why a job failed or was cancelled. `code`: `cancelled` (on request), `time_limit` (ran
        longer than its `time_limit_s`), `unsolvable` (the task cannot be solved, e.g. the path
        leaves the reach; see `problems`), `invalid` (a stored job this version no longer reads),
        `interrupted` (the daemon stopped while it ran, on its last attempt), `storage` (the
        result could not be written), `internal` (the solver failed; report it), `unknown` (an
        unreadable stored error; `message` is its text).
      type: object
      additionalProperties: false
      required: [code, message]
      properties:
        code:
          description: The kind of failure (see above).
          type: string
          enum: [cancelled, time_limit, unsolvable, invalid, interrupted, storage, internal, unknown]
        message:
          description: What happened, for people.
          type: string
        problems:
          description: For `unsolvable` and `invalid`, the problems found.
          type: array
          items:
            $ref: "#/components/schemas/JobProblem"

    Progress:
      title: Progress of a job
      description: |
        How far a job has got: live while it runs, the last snapshot once it has stopped (then
        `phase` is its final status). `starts` has one entry per start of the optimal-trajectory
        study (empty when the job does not compute it), in the order of the job's
        `solver.starts`.
      type: object
      additionalProperties: false
      required: [phase, attempt, elapsed_s, starts, refinement]
      properties:
        phase:
          description: |
            `queued` (about to start), `given_path` (DLCC on the given path), `starts` (the ILP
            from each start), `verification` (integrating the optimum), `refinement` (the ILP on
            the continuous model), `crosscheck` (Ipopt), `seeded_start` (one more ILP start from
            Ipopt's cold optimum when that beat every start; verification, refinement and
            crosscheck follow again if it became the best), `mesh_study`; after it stopped, the
            final status `succeeded`, `failed` or `cancelled`.
          type: string
          enum:
            - queued
            - given_path
            - starts
            - verification
            - refinement
            - crosscheck
            - unknown
            - succeeded
            - failed
            - cancelled
        attempt:
          description: The attempt this progress belongs to (the job's `attempts` then).
          type: integer
          minimum: 1
        elapsed_s:
          description: Wall time since the attempt started, s, as of the last update.
          type: number
          minimum: 0
        starts:
          description: One entry per start, in order.
          type: array
          items:
            $ref: "#/components/schemas/StartProgress"
        refinement:
          description: The refinement ILP's latest iteration; null before it starts (or when the job has none).
          anyOf:
            - $ref: "#/components/schemas/IterationProgress"
            - type: "null"

    IterationFields:
      description: The fields of one ILP's latest iteration; the numbers are null before its first LP.
      type: object
      required: [iteration, dlcc_kg, step, defect, trust_radius, lp_status, accepted]
      properties:
        iteration:
          description: LPs solved so far.
          type: integer
          minimum: 0
        dlcc_kg:
          description: The payload of the latest iterate, kg.
          type: [number, "null"]
        step:
          description: Scaled step of the latest iteration; no unit.
          type: [number, "null"]
        defect:
          description: Euler defect (continuous-model defect for the refinement) of the latest iterate; rad and rad/s.
          type: [number, "null"]
        trust_radius:
          description: Trust-region radius; no unit.
          type: [number, "null"]
        lp_status:
          description: How the latest LP ended; null before the first.
          enum: [optimal, infeasible, unbounded, iteration_limit, numerical_failure, null]
        accepted:
          description: Whether the latest step was accepted on the nonlinear model.
          type: [boolean, "null"]

    IterationProgress:
      description: The latest iteration of one ILP (the refinement's).
      type: object
      allOf:
        - $ref: "#/components/schemas/IterationFields"
      unevaluatedProperties: false

    StartProgress:
      description: The latest iteration of one start of the optimal-trajectory study.
      type: object
      allOf:
        - $ref: "#/components/schemas/IterationFields"
        - type: object
          required: [index, label]
          properties:
            index:
              description: Position of the start in `solver.starts`, from 0.
              type: integer
              minimum: 0
            label:
              description: The start's label.
              type: string
              minLength: 1
      unevaluatedProperties: false

    ProgressEvent:
      title: progress event
      description: "`data` of a `progress` event: the running job's live progress."
      type: object
      additionalProperties: false
      required: [id, status, progress]
      properties:
        id:
          $ref: "#/components/schemas/JobId"
        status:
          description: Always `running`.
          const: running
        progress:
          $ref: "#/components/schemas/Progress"

    EndEvent:
      title: end event
      description: "`data` of the `end` event: the job has finished with this status; the stream ends."
      type: object
      additionalProperties: false
      required: [id, status]
      properties:
        id:
          $ref: "#/components/schemas/JobId"
        status:
          description: The final status.
          enum: [succeeded, failed, cancelled]

    JobList:
      title: A page of jobs
      type: object
      additionalProperties: false
      required: [jobs, next_page_token]
      properties:
        jobs:
          description: The jobs of this page, newest first.
          type: array
          items:
            $ref: "#/components/schemas/JobBrief"
        next_page_token:
          description: Pass as `page_token` for the next page; null on the last page.
          type: [string, "null"]
          minLength: 1

    Health:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          description: Always `ok`.
          const: ok

    Ready:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          description: Always `ready`.
          const: ready

    Capabilities:
      title: Capabilities and limits
      type: object
      additionalProperties: false
      required:
        - api_version
        - job_schema
        - result_schema
        - lp_backends
        - discrete_models
        - nlp_crosscheck
        - integrator
        - store
        - executor
        - workers
        - auth
        - limits
      properties:
        api_version:
          description: The API version, `v1`.
          const: v1
        job_schema:
          description: The job format it reads (`schema` of a job).
          const: dlcc.job/1
        result_schema:
          description: The result format it writes (`schema` of a result).
          const: dlcc.result/1
        lp_backends:
          description: LP backends a job may name in `solver.lp`.
          type: array
          minItems: 1
          items:
            enum: [clp, glpk]
        discrete_models:
          description: "Dynamics models of the optimal trajectory: `euler` (the paper's explicit Euler) and `continuous` (CVODES, the refinement)."
          type: array
          items:
            enum: [euler, continuous]
        nlp_crosscheck:
          description: The Ipopt cross-check.
          type: object
          additionalProperties: false
          required: [ipopt, linear_solver, serialised]
          properties:
            ipopt:
              description: Whether Ipopt is built in.
              type: boolean
            linear_solver:
              description: Ipopt's linear solver.
              type: string
            serialised:
              description: Whether Ipopt solves run one at a time across the process.
              type: boolean
        integrator:
          description: The ODE integrator of verification and refinement.
          type: object
          additionalProperties: false
          required: [sundials, methods]
          properties:
            sundials:
              description: The SUNDIALS package.
              type: string
            methods:
              description: Methods a job may name in `verification.method`.
              type: array
              items:
                enum: [bdf, adams]
        store:
          description: "The job store this daemon was configured with: `sqlite` or `postgresql`."
          enum: [sqlite, postgresql]
        executor:
          description: "Where the starts of a job run: `local` (the workers of this process) or `slurm` (a Slurm cluster)."
          enum: [local, slurm]
        workers:
          description: Worker threads.
          type: integer
          minimum: 0
        auth:
          description: Whether routes need a bearer token.
          type: boolean
        limits:
          description: What this server accepts.
          type: object
          additionalProperties: false
          required:
            - max_body_bytes
            - max_queued
            - max_set_points
            - max_starts
            - max_sweep_jobs
            - max_nesting
            - max_sse_streams
            - max_page_size
            - default_time_limit_s
            - max_time_limit_s
          properties:
            max_body_bytes:
              description: Largest request body, bytes.
              type: integer
              minimum: 1
            max_queued:
              description: Most queued jobs; beyond, submissions are 429.
              type: integer
              minimum: 1
            max_set_points:
              description: Largest `discretization.set_points`.
              type: integer
              minimum: 2
            max_starts:
              description: Most `solver.starts`.
              type: integer
              minimum: 1
            max_sweep_jobs:
              description: Most jobs one sweep may generate; beyond, the sweep is 400 `too_many_jobs`.
              type: integer
              minimum: 1
            max_nesting:
              description: Deepest JSON nesting of a job.
              type: integer
              minimum: 1
            max_sse_streams:
              description: Most event streams open at once.
              type: integer
              minimum: 0
            max_page_size:
              description: Largest `limit` of `GET /v1/jobs`.
              type: integer
              minimum: 1
            default_time_limit_s:
              description: "`time_limit_s` of a job submitted without one, s."
              type: number
              exclusiveMinimum: 0
            max_time_limit_s:
              description: Largest `time_limit_s`, s.
              type: number
              exclusiveMinimum: 0

    PresetList:
      type: object
      additionalProperties: false
      required: [presets]
      properties:
        presets:
          description: Every preset.
          type: array
          items:
            $ref: "#/components/schemas/Preset"

    Preset:
      description: A robot preset.
      type: object
      additionalProperties: false
      required: [name, model, dof, active_joints, bodies, has_support, urdf]
      properties:
        name:
          description: The name a job uses in `robot.preset`.
          type: string
          minLength: 1
        model:
          description: The model's own name (`robot.name` of results).
          type: string
        dof:
          description: Number of active joints.
          type: integer
          minimum: 1
        active_joints:
          description: The active joints, in the order of every joint vector and series.
          type: array
          minItems: 1
          items:
            type: string
        bodies:
          description: Number of rigid bodies in the model.
          type: integer
          minimum: 1
        has_support:
          description: Whether it stands on a support (a foot); only then may a job ask for the `zmp` constraint.
          type: boolean
        urdf:
          description: Whether a URDF of this preset ships with dlcc.
          type: boolean

    ExampleList:
      type: object
      additionalProperties: false
      required: [examples]
      properties:
        examples:
          description: Every example job.
          type: array
          items:
            $ref: "#/components/schemas/Example"

    Example:
      description: An example job.
      type: object
      additionalProperties: false
      required: [name, title, href]
      properties:
        name:
          $ref: "#/components/schemas/FileName"
        title:
          description: The job's `name`; empty when it has none.
          type: string
        href:
          description: Where to `GET` it.
          type: string
          format: uri-reference
          pattern: "^/v1/examples/[A-Za-z0-9._-]{1,100}$"

    Sweep:
      title: Sweep
      description: A sweep and its jobs counted by status.
      type: object
      additionalProperties: false
      required:
        - id
        - name
        - status
        - job_count
        - counts
        - progress
        - cancel_requested
        - schedule_id
        - created_at
        - finished_at
        - links
      properties:
        id:
          $ref: "#/components/schemas/JobId"
        name:
          description: The sweep's `name`; empty when it has none.
          type: string
        status:
          description: |
            From its jobs: `queued` (all queued), `running` (some not finished), `succeeded`
            (all succeeded), `cancelled` (finished after a cancel), `failed` (finished, some did
            not succeed).
          $ref: "#/components/schemas/JobStatus"
        job_count:
          description: How many jobs it generated.
          type: integer
          minimum: 1
        counts:
          description: |
            Its jobs by status, all five statuses.
          type: object
          propertyNames:
            $ref: "#/components/schemas/JobStatus"
          additionalProperties:
            type: integer
            minimum: 0
        progress:
          description: How many of its jobs have finished.
          type: object
          additionalProperties: false
          required: [finished, total, fraction]
          properties:
            finished:
              description: Jobs that have finished (succeeded, failed or cancelled).
              type: integer
              minimum: 0
            total:
              description: All its jobs (`job_count`).
              type: integer
              minimum: 1
            fraction:
              description: finished / total, 0 to 1.
              type: number
              minimum: 0
              maximum: 1
        cancel_requested:
          description: It was cancelled.
          type: boolean
        schedule_id:
          description: The schedule that submitted it; null when submitted by hand.
          type: [string, "null"]
        created_at:
          $ref: "#/components/schemas/Timestamp"
        finished_at:
          description: When its last job finished, once all have; null before.
          anyOf:
            - $ref: "#/components/schemas/Timestamp"
            - type: "null"
        links:
          $ref: "#/components/schemas/SweepLinks"

    SweepLinks:
      description: Where to go next, relative to the server.
      type: object
      additionalProperties: false
      required: [self, jobs, summary, archive, cancel]
      properties:
        self:
          description: "`GET` the sweep."
          type: string
          format: uri-reference
          pattern: "^/v1/sweeps/[a-z0-9]{1,64}$"
        jobs:
          description: "`GET` its jobs (`GET /v1/jobs?sweep={id}`)."
          type: string
          format: uri-reference
          pattern: "^/v1/jobs\\?sweep=[a-z0-9]{1,64}$"
        summary:
          description: "`GET` its results as a table."
          type: string
          format: uri-reference
          pattern: "^/v1/sweeps/[a-z0-9]{1,64}/summary$"
        archive:
          description: "`GET` its results as a tar.gz once it has finished."
          type: string
          format: uri-reference
          pattern: "^/v1/sweeps/[a-z0-9]{1,64}/archive$"
        cancel:
          description: "`POST` to cancel it."
          type: string
          format: uri-reference
          pattern: "^/v1/sweeps/[a-z0-9]{1,64}/cancel$"

    SweepList:
      title: A page of sweeps
      type: object
      additionalProperties: false
      required: [sweeps, next_page_token]
      properties:
        sweeps:
          description: The sweeps of this page, newest first.
          type: array
          items:
            $ref: "#/components/schemas/Sweep"
        next_page_token:
          description: Pass as `page_token` for the next page; null on the last page.
          type: [string, "null"]
          minLength: 1

    SweepSummary:
      title: A sweep's results as a table
      type: object
      additionalProperties: false
      required: [sweep_id, name, parameters, rows, status]
      properties:
        sweep_id:
          $ref: "#/components/schemas/JobId"
        name:
          description: The sweep's `name`.
          type: string
        parameters:
          description: The swept JSON pointers, in the sweep's order (the keys of each row's `values`).
          type: array
          items:
            type: string
        rows:
          description: One row per job, in `job_index` order.
          type: array
          items:
            $ref: "#/components/schemas/SweepRow"
        status:
          description: The sweep's status (as in `Sweep`).
          $ref: "#/components/schemas/JobStatus"

    SweepRow:
      description: One job of a sweep and its headline numbers; null where the job has not got that far (or did not compute it).
      type: object
      additionalProperties: false
      required:
        - job_index
        - job_id
        - values
        - status
        - dlcc_given_path_kg
        - given_path_status
        - dlcc_optimal_kg
        - dlcc_refined_kg
        - headline_dlcc_kg
        - headline_kind
        - refined_verified
        - agreement
        - run_s
        - timings
        - error_code
      properties:
        job_index:
          description: Its position in the sweep, from 0.
          type: integer
          minimum: 0
        job_id:
          $ref: "#/components/schemas/JobId"
        values:
          description: "Its parameter values, `{pointer: value}`."
          type: object
        status:
          $ref: "#/components/schemas/JobStatus"
        dlcc_given_path_kg:
          description: DLCC on the given path (DLCC I), kg.
          type: [number, "null"]
        given_path_status:
          description: |
            Why DLCC I is what it is: `ok`; `infeasible_without_payload` (0 kg: the path breaks a
            limit even unloaded, so the 0 is not a capacity); `path_failed` (the path cannot be
            followed). Null where the job has not got that far.
          anyOf:
            - type: string
              enum: [ok, infeasible_without_payload, path_failed]
            - type: "null"
        dlcc_optimal_kg:
          description: DLCC of the optimal trajectory (DLCC II), kg.
          type: [number, "null"]
        dlcc_refined_kg:
          description: DLCC of the refined (continuous-time) optimum, kg.
          type: [number, "null"]
        headline_dlcc_kg:
          description: The result's headline DLCC, kg, always a verified value (see headline_kind).
          type: [number, "null"]
        headline_kind:
          description: "Which number the headline is: given_path (DLCC I on the job's own path), refined (the refined optimum, verified in continuous time) or optimal_euler (the Euler optimum, verified); null for a job without a result."
          type: [string, "null"]
        refined_verified:
          description: Whether the refined optimum is verified in continuous time; null when there is none.
          type: [boolean, "null"]
        agreement:
          description: The starts' agreement verdict.
          type: [string, "null"]
        run_s:
          description: Its run time, s.
          type: [number, "null"]
          minimum: 0
        timings:
          description: "Where its run time went: the result document's `timings` (given_path_s, starts_s, verification_s, refinement_s, crosscheck_cold_s, crosscheck_warm_s, documents_s, total_s, ...; s); null for a job without a result."
          type: [object, "null"]
          additionalProperties:
            type: number
            minimum: 0
        error_code:
          description: Its error's `code` when it failed or was cancelled.
          anyOf:
            - $ref: "#/components/schemas/JobError/properties/code"
            - type: "null"

    Schedule:
      title: Schedule
      description: |
        A schedule as the server keeps it: the policies of its document (defaults filled in),
        when it fires next and the document itself. Times are on the scheduler's clock.
      type: object
      additionalProperties: false
      required:
        - id
        - name
        - cron
        - time_zone
        - concurrency
        - missed
        - history_limit
        - paused
        - target
        - next_fire_at
        - last_slot_at
        - created_at
        - updated_at
        - description
        - links
      properties:
        id:
          $ref: "#/components/schemas/JobId"
        name:
          description: The schedule's `name`; empty when it has none.
          type: string
          maxLength: 200
        cron:
          description: The cron expression as given (five fields, read on the wall clock of `time_zone`).
          type: string
          minLength: 1
        time_zone:
          description: The IANA time zone of `cron`, e.g. `Europe/Berlin`.
          type: string
          minLength: 1
        concurrency:
          description: "`forbid`, `allow` or `replace`: what a cron slot does while the previous run is unfinished (default `forbid`)."
          $ref: "./schedule.schema.json#/properties/concurrency"
        missed:
          description: "`skip` or `run_once`: what happens to slots missed while the daemon was down (default `skip`)."
          $ref: "./schedule.schema.json#/properties/missed"
        history_limit:
          description: How many runs the history keeps (default 30).
          type: integer
          minimum: 1
          maximum: 10000
        paused:
          description: Paused schedules fire no cron slot (manual triggers still run).
          type: boolean
        target:
          description: What a run starts, `sweep` or `job` (the key present in `description`).
          type: string
          enum: [sweep, job]
        next_fire_at:
          description: |
            The next cron slot, as a UTC instant: the first after the later of the last slot
            handled and the moment the schedule was created (or its timing changed, or it was
            resumed). Null while paused, when the expression matches nothing within five years
            (`0 0 30 2 *`), or when the stored document no longer decodes (e.g. its time zone
            has gone from the host).
          anyOf:
            - $ref: "#/components/schemas/Timestamp"
            - type: "null"
        last_slot_at:
          description: The latest cron slot handled (a run started, skipped or missed); null before the first and after a change of timing or a resume. Manual triggers do not count.
          anyOf:
            - $ref: "#/components/schemas/Timestamp"
            - type: "null"
        created_at:
          $ref: "#/components/schemas/Timestamp"
        updated_at:
          description: When it was last changed by a `PATCH` (its creation time before).
          $ref: "#/components/schemas/Timestamp"
        description:
          description: The schedule document as it stands (as submitted, with every `PATCH` merged in).
          $ref: "./schedule.schema.json"
        links:
          $ref: "#/components/schemas/ScheduleLinks"
      allOf:
        - description: A paused schedule has no next slot.
          if:
            properties:
              paused:
                const: true
            required: [paused]
          then:
            properties:
              next_fire_at:
                type: "null"
        - description: "`target` names the key of `description` that holds it."
          if:
            properties:
              target:
                const: sweep
            required: [target]
          then:
            properties:
              description:
                type: object
                required: [sweep]
          else:
            properties:
              description:
                type: object
                required: [job]

    ScheduleLinks:
      description: Where to go next, relative to the server.
      type: object
      additionalProperties: false
      required: [self, runs, trend, trigger]
      properties:
        self:
          description: "`GET`, `PATCH` or `DELETE` the schedule."
          type: string
          format: uri-reference
          pattern: "^/v1/schedules/[a-z0-9]{1,64}$"
        runs:
          description: "`GET` its runs."
          type: string
          format: uri-reference
          pattern: "^/v1/schedules/[a-z0-9]{1,64}/runs$"
        trend:
          description: "`GET` its results over time."
          type: string
          format: uri-reference
          pattern: "^/v1/schedules/[a-z0-9]{1,64}/trend$"
        trigger:
          description: "`POST` to run it now."
          type: string
          format: uri-reference
          pattern: "^/v1/schedules/[a-z0-9]{1,64}/trigger$"

    ScheduleList:
      title: A page of schedules
      type: object
      additionalProperties: false
      required: [schedules, next_page_token]
      properties:
        schedules:
          description: The schedules of this page, newest first.
          type: array
          items:
            $ref: "#/components/schemas/Schedule"
        next_page_token:
          description: Pass as `page_token` for the next page; null on the last page.
          type: [string, "null"]
          minLength: 1

    SchedulePatch:
      title: A merge patch of a schedule
      description: |
        The keys to change, each with its new value (as in `schemas/schedule.schema.json`) or
        null to remove it. Any other key is refused (`not_changeable`).
      type: object
      additionalProperties: false
      properties:
        name:
          description: A new name; null removes it.
          anyOf:
            - $ref: "./schedule.schema.json#/properties/name"
            - type: "null"
        cron:
          description: A new cron expression (the slot count restarts from now).
          anyOf:
            - $ref: "./schedule.schema.json#/properties/cron"
            - type: "null"
        time_zone:
          description: A new time zone (the slot count restarts from now).
          anyOf:
            - $ref: "./schedule.schema.json#/properties/time_zone"
            - type: "null"
        concurrency:
          description: "A new concurrency policy; null: back to `forbid`."
          anyOf:
            - $ref: "./schedule.schema.json#/properties/concurrency"
            - type: "null"
        missed:
          description: "A new missed-run policy; null: back to `skip`."
          anyOf:
            - $ref: "./schedule.schema.json#/properties/missed"
            - type: "null"
        history_limit:
          description: "A new history limit (older runs are dropped at the next run); null: back to 30."
          anyOf:
            - $ref: "./schedule.schema.json#/properties/history_limit"
            - type: "null"
        paused:
          description: "true pauses, false resumes (counting slots from now); null: not paused."
          anyOf:
            - $ref: "./schedule.schema.json#/properties/paused"
            - type: "null"
        sweep:
          description: A new sweep target, replacing the stored target whole (a `job` is removed).
          anyOf:
            - $ref: "./sweep.schema.json"
            - type: "null"
        job:
          description: A new job target, replacing the stored target whole (a `sweep` is removed).
          anyOf:
            - $ref: "./job.schema.json"
            - type: "null"

    ScheduleRun:
      title: One run of a schedule
      description: |
        One cron slot handled or one manual trigger, and what came of it. Exactly the runs with
        `outcome` `started` name the sweep or the job they started.
      type: object
      additionalProperties: false
      required: [slot_at, fired_at, trigger, outcome, detail, sweep_id, job_id, status]
      properties:
        slot_at:
          description: The cron slot it handles (for a manual trigger, the moment of the trigger).
          $ref: "#/components/schemas/Timestamp"
        fired_at:
          description: When the scheduler handled it (a cron slot within the tick after it; a missed slot once the daemon ran again).
          $ref: "#/components/schemas/Timestamp"
        trigger:
          description: |
            `cron`: a slot, handled on time (within 60 s); `missed`: the latest slot that passed
            while the daemon was down, handled by the missed-run policy; `manual`:
            `POST /v1/schedules/{id}/trigger`.
          type: string
          enum: [cron, missed, manual]
        outcome:
          description: |
            `started`: its sweep or job was stored and queued; `skipped`: `forbid` and the
            previous run had not finished; `missed`: a missed slot under the `skip` policy;
            `invalid`: the target no longer passes this server's limits, nothing started.
          type: string
          enum: [started, skipped, missed, invalid]
        detail:
          description: |
            Why, for `skipped` and `missed`, and for a `started` run under `allow` or `replace`
            what happened to the unfinished previous one (else empty); for `invalid` the list of
            problems.
          anyOf:
            - type: string
            - type: array
              minItems: 1
              items:
                $ref: "#/components/schemas/SweepProblem"
        sweep_id:
          description: The sweep it started (a sweep target); null otherwise.
          anyOf:
            - $ref: "#/components/schemas/JobId"
            - type: "null"
        job_id:
          description: The job it started (a job target); null otherwise.
          anyOf:
            - $ref: "#/components/schemas/JobId"
            - type: "null"
        status:
          description: |
            What became of what it started, now: its job's status (`queued`, `running`,
            `succeeded`, `failed`, `cancelled`) or its sweep's (the same words, as in
            `GET /v1/sweeps/{id}`). `outcome` stays what the scheduler did (`started`); this
            follows the job or sweep to its end. Null when the run started nothing, or what it
            started is gone (retention).
          anyOf:
            - type: string
              enum: [queued, running, succeeded, failed, cancelled]
            - type: "null"
      allOf:
        - description: A started run names exactly one of its sweep and its job; any other names neither.
          if:
            properties:
              outcome:
                const: started
            required: [outcome]
          then:
            oneOf:
              - type: object
                properties:
                  sweep_id:
                    type: string
                  job_id:
                    type: "null"
              - type: object
                properties:
                  sweep_id:
                    type: "null"
                  job_id:
                    type: string
          else:
            properties:
              sweep_id:
                type: "null"
              job_id:
                type: "null"
        - description: The problems of an invalid run; a sentence (or nothing) otherwise.
          if:
            properties:
              outcome:
                const: invalid
            required: [outcome]
          then:
            properties:
              detail:
                type: array
          else:
            properties:
              detail:
                type: string
        - description: Skipped and missed runs say why.
          if:
            properties:
              outcome:
                enum: [skipped, missed]
            required: [outcome]
          then:
            properties:
              detail:
                type: string
                minLength: 1
        - description: Only a missed slot can be recorded as missed; a manual trigger always starts its target (or finds it invalid).
          if:
            properties:
              outcome:
                const: missed
            required: [outcome]
          then:
            properties:
              trigger:
                const: missed
        - if:
            properties:
              trigger:
                const: manual
            required: [trigger]
          then:
            properties:
              outcome:
                enum: [started, invalid]

    ScheduleRunList:
      title: A schedule's runs
      type: object
      additionalProperties: false
      required: [schedule_id, runs]
      properties:
        schedule_id:
          $ref: "#/components/schemas/JobId"
        runs:
          description: The runs, newest first (by `fired_at`, then `slot_at`).
          type: array
          items:
            $ref: "#/components/schemas/ScheduleRun"

    ScheduleTrend:
      title: A schedule's results over time
      type: object
      additionalProperties: false
      required: [schedule_id, runs]
      properties:
        schedule_id:
          $ref: "#/components/schemas/JobId"
        runs:
          description: Every run the history keeps, oldest first.
          type: array
          items:
            $ref: "#/components/schemas/ScheduleTrendRun"

    ScheduleTrendRun:
      description: One run and the headline numbers of what it started.
      type: object
      additionalProperties: false
      required: [slot_at, fired_at, trigger, outcome, sweep_id, job_id, status, rows, headline]
      properties:
        slot_at:
          description: The slot (as in `ScheduleRun`).
          $ref: "#/components/schemas/Timestamp"
        fired_at:
          description: When it was handled.
          $ref: "#/components/schemas/Timestamp"
        trigger:
          $ref: "#/components/schemas/ScheduleRun/properties/trigger"
        outcome:
          $ref: "#/components/schemas/ScheduleRun/properties/outcome"
        sweep_id:
          $ref: "#/components/schemas/ScheduleRun/properties/sweep_id"
        job_id:
          $ref: "#/components/schemas/ScheduleRun/properties/job_id"
        status:
          description: "`finished` once its sweep or job has finished (whatever the outcome), `unfinished` before; null when it started nothing or its sweep or job no longer exists."
          type: [string, "null"]
          enum: [finished, unfinished, null]
        rows:
          description: One row per job of its sweep (in `job_index` order), or one for its job; empty when `status` is null.
          type: array
          items:
            $ref: "#/components/schemas/ScheduleTrendRow"
        headline:
          description: Minimum, maximum and mean of the rows' `headline_dlcc_kg`, over the rows that have one; all null when none has.
          type: object
          additionalProperties: false
          required: [min_kg, max_kg, mean_kg]
          properties:
            min_kg:
              description: The smallest headline DLCC, kg.
              type: [number, "null"]
            max_kg:
              description: The largest headline DLCC, kg.
              type: [number, "null"]
            mean_kg:
              description: The mean headline DLCC, kg.
              type: [number, "null"]
      allOf:
        - description: A run that names nothing has no status and no rows.
          if:
            properties:
              sweep_id:
                type: "null"
              job_id:
                type: "null"
          then:
            properties:
              status:
                type: "null"
        - if:
            properties:
              status:
                type: "null"
          then:
            properties:
              rows:
                type: array
                maxItems: 0

    ScheduleTrendRow:
      description: One job of a run and its headline numbers; null where the job has not got that far (or did not compute it).
      type: object
      additionalProperties: false
      required:
        - job_index
        - values
        - status
        - dlcc_given_path_kg
        - dlcc_optimal_kg
        - dlcc_refined_kg
        - headline_dlcc_kg
      properties:
        job_index:
          description: Its position in the sweep, from 0 (0 for a job target).
          type: integer
          minimum: 0
        values:
          description: "Its parameter values, `{pointer: value}` (`{}` for a job target)."
          type: object
        status:
          $ref: "#/components/schemas/JobStatus"
        dlcc_given_path_kg:
          $ref: "#/components/schemas/SweepRow/properties/dlcc_given_path_kg"
        dlcc_optimal_kg:
          $ref: "#/components/schemas/SweepRow/properties/dlcc_optimal_kg"
        dlcc_refined_kg:
          $ref: "#/components/schemas/SweepRow/properties/dlcc_refined_kg"
        headline_dlcc_kg:
          $ref: "#/components/schemas/SweepRow/properties/headline_dlcc_kg"
