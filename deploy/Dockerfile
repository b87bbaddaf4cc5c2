# dlccd, the dlcc job server, in a container. Build from the repository's root:
#   docker build -f deploy/Dockerfile -t dlcc .
#
# dlccd listens on 0.0.0.0:8080 here, and it refuses any address but loopback without bearer
# tokens, so the container needs a configuration with [[auth.tokens]] (see
# deploy/dlccd.example.toml) mounted at /etc/dlcc/dlccd.toml; without it dlccd exits 2 with
# "File could not be opened for reading". dlccd runs as uid 10001 (user dlcc), which must be able
# to read that file (mode 644, or 640 with group 10001). Jobs and results live in the volume
# /var/lib/dlcc. The listen address and the health check both use port 8080: publish it with -p.
#   docker run -d --name dlccd -p 8080:8080 \
#     -v "$PWD/dlccd.toml:/etc/dlcc/dlccd.toml:ro" -v dlcc-data:/var/lib/dlcc dlcc
#   curl -H "Authorization: Bearer SECRET" http://127.0.0.1:8080/v1/jobs
# `docker stop` sends SIGTERM: running jobs go back to the queue and dlccd exits 0
# (docs/OPERATIONS.md); it may take up to a slow LP or CVODES step, hence --stop-timeout 60 or
# stop_grace_period: 60s. Other flags (dlccd --help) go after the image name and replace CMD, so
# repeat --config there: `docker run ... dlcc --config /etc/dlcc/dlccd.toml --workers 4`.
# The image holds dlccd and the dlcc command-line client (/usr/local/bin), nothing else: no
# Slurm client commands and no PostgreSQL server.

# ---- build stage: the project's own set-up and build scripts, as on a developer's machine ----
FROM debian:12 AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
WORKDIR /src
# setup-debian.sh alone first, so that the package layer is reused while only the sources change.
# It also installs the test tools (Chromium, PostgreSQL, Slurm, GoogleTest): build stage only.
COPY deploy/setup-debian.sh deploy/setup-debian.sh
RUN deploy/setup-debian.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# The dashboard's npm packages are installed by build.sh (npm ci): the build needs the npm registry.
RUN DLCC_BUILD_DIR=/src/build \
    DLCC_CMAKE_ARGS="-DDLCC_BUILD_TESTS=OFF -DDLCC_BUILD_BENCHMARKS=OFF" \
    deploy/build.sh \
 && install -D -m 755 build/server/dlccd /out/usr/local/bin/dlccd \
 && install -D -m 755 build/clients/cli/dlcc /out/usr/local/bin/dlcc \
 && strip --strip-unneeded /out/usr/local/bin/dlccd /out/usr/local/bin/dlcc
# The Debian packages of the shared libraries the two programs load (ldd, then dpkg -S on the
# path, its /usr-merged twin or its symlink target): the runtime stage installs exactly these.
RUN for bin in /out/usr/local/bin/*; do ldd "$bin"; done | awk '/=> \//{print $3}' | sort -u \
  | while read -r lib; do \
      found=""; \
      for f in "$lib" "$(readlink -f "$lib")"; do \
        for c in "$f" "/usr${f#/usr}" "${f#/usr}"; do \
          p=$(dpkg-query -S "$c" 2>/dev/null | head -n 1 | cut -d: -f1) || true; \
          if [ -n "$p" ]; then found=$p; break 2; fi; \
        done; \
      done; \
      if [ -z "$found" ]; then echo "no package owns $lib" >&2; exit 1; fi; \
      echo "$found"; \
    done | sort -u > /out/runtime-packages.txt \
 && cat /out/runtime-packages.txt

# ---- runtime stage: the libraries, curl for the health check, tzdata for schedules, tini ----
FROM debian:12-slim
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
# hadolint ignore=DL3008
RUN apt-get update -qq \
 && xargs -a /tmp/runtime-packages.txt \
      apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends curl tzdata tini \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt
COPY --from=build /out/usr/local/bin/ /usr/local/bin/
# Fails the image build if a library is still missing.
RUN ! ldd /usr/local/bin/dlccd /usr/local/bin/dlcc | grep "not found" \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/dlcc --shell /usr/sbin/nologin dlcc \
 && install -d -o dlcc -g dlcc -m 750 /var/lib/dlcc \
 && install -d -m 755 /etc/dlcc
USER dlcc:dlcc
WORKDIR /var/lib/dlcc
VOLUME ["/var/lib/dlcc"]
EXPOSE 8080
# /healthz needs no token. The start period covers schema migrations on a large database.
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
  CMD ["curl", "-fsS", "-o", "/dev/null", "http://127.0.0.1:8080/healthz"]
STOPSIGNAL SIGTERM
# tini as PID 1 reaps any child processes; dlccd handles SIGTERM itself.
ENTRYPOINT ["/usr/bin/tini", "--", "/usr/local/bin/dlccd", "--listen", "0.0.0.0:8080", "--data-dir", "/var/lib/dlcc"]
CMD ["--config", "/etc/dlcc/dlccd.toml"]
