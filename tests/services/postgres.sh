#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster for tests.
#
#   tests/services/postgres.sh start DIR   initdb + start a cluster under DIR, create dlcc_test,
#                                          write DIR/env (KEY=VALUE lines, see below)
#   tests/services/postgres.sh stop DIR    stop that cluster only (pg_ctl -m fast, by its data
#                                          dir, then its PID); idempotent
#
# It installs nothing: deploy/setup-debian.sh installs postgresql. As root (CI, a fresh Debian 12
# container) the server runs as the `postgres` user through runuser, since initdb and pg_ctl refuse
# root; as any other user it runs as that user. Authentication is `trust`, the server listens on
# 127.0.0.1 only, on the first free port from 55432 on (DLCC_TEST_POSTGRES_PORT to start
# elsewhere), its unix socket is in the cluster folder, and fsync is off: never use it for data.
#
# DIR/env, written once the database exists:
#   DLCC_TEST_POSTGRES_URL=postgresql://postgres@127.0.0.1:PORT/dlcc_test
#   DLCC_TEST_POSTGRES_ADMIN_URL=postgresql://postgres@127.0.0.1:PORT/postgres
#   DLCC_TEST_POSTGRES_PORT=PORT
#   DLCC_TEST_POSTGRES_SOCKET_DIR=ROOT       (psql -h ROOT -p PORT -U postgres dlcc_test)
#   DLCC_TEST_POSTGRES_LOG=ROOT/pg.log
# The cluster lives in DIR/pg (data/, pg.log, the socket). If the postgres user cannot reach DIR
# (e.g. it is under /root, mode 700) or the socket path would pass the 107-byte limit of unix
# sockets, it lives in a fresh /tmp/dlcc-pg.XXXXXX instead, named in DIR/pg_root and removed by
# stop (its log is copied to DIR/pg.log first). Start on a DIR whose cluster runs: nothing is
# done; a stopped cluster left in DIR is thrown away and made anew.
set -euo pipefail

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
mkdir -p "$2"
dir=$(cd "$2" && pwd)

pgbin=${PGBIN:-/usr/lib/postgresql/15/bin}
if [ ! -x "$pgbin/initdb" ]; then
  # Another major version, if 15 is not there (newest first).
  for b in $(printf "%s\n" /usr/lib/postgresql/*/bin | sort -t/ -k5 -rn); do
    if [ -x "$b/initdb" ]; then pgbin=$b; break; fi
  done
fi

if [ "$(id -u)" -eq 0 ]; then
  pguser=postgres
  as_pg() { runuser -u postgres -- "$@"; }
else
  pguser=$(id -un)
  as_pg() { "$@"; }
fi

# The folder that holds data/, pg.log and the socket.
root_of() {
  if [ -f "$dir/pg_root" ]; then cat "$dir/pg_root"; else echo "$dir/pg"; fi
}

running() {  # $1: data dir
  local pid
  [ -f "$1/postmaster.pid" ] || return 1
  pid=$(head -n 1 "$1/postmaster.pid")
  # A killed postmaster that nobody reaped yet is a zombie, which pg_ctl status takes for alive.
  [ -n "$pid" ] && [ -r "/proc/$pid/stat" ] && [ "$(awk '{print $3}' "/proc/$pid/stat")" != Z ] \
    && as_pg "$pgbin/pg_ctl" -D "$1" status >/dev/null 2>&1
}

port_busy() {  # something accepts TCP connections on 127.0.0.1:$1
  (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null
}

start() {
  [ -x "$pgbin/initdb" ] || { echo "postgres.sh: no initdb under /usr/lib/postgresql/*/bin; run deploy/setup-debian.sh" >&2; exit 1; }
  if [ "$(id -u)" -eq 0 ] && ! id postgres >/dev/null 2>&1; then
    echo "postgres.sh: no postgres user; run deploy/setup-debian.sh (package postgresql)" >&2; exit 1
  fi
  local root
  root=$(root_of)
  if running "$root/data"; then
    echo "postgres.sh: the cluster in $root is already running"; return 0
  fi
  # Throw away a stopped cluster left here (and a fallback folder of an earlier run).
  if [ -f "$dir/pg_root" ]; then rm -rf "$(cat "$dir/pg_root")"; rm -f "$dir/pg_root"; fi
  rm -rf "$dir/pg" "$dir/env"
  root=$dir/pg
  mkdir -p "$root"
  [ "$(id -u)" -eq 0 ] && chown "$pguser:" "$root"
  chmod 700 "$root"
  # ".s.PGSQL.NNNNN.lock" is 21 bytes; sun_path holds 107 characters.
  if ! as_pg test -w "$root" 2>/dev/null || [ $(( ${#root} + 22 )) -gt 107 ]; then
    rmdir "$root"
    root=$(mktemp -d /tmp/dlcc-pg.XXXXXX)
    [ "$(id -u)" -eq 0 ] && chown "$pguser:" "$root"
    echo "$root" > "$dir/pg_root"
  fi
  as_pg "$pgbin/initdb" -D "$root/data" -U postgres -A trust -E UTF8 --no-sync >"$root/initdb.log" 2>&1 \
    || { cat "$root/initdb.log" >&2; exit 1; }

  local port=${DLCC_TEST_POSTGRES_PORT:-55432} last=$(( ${DLCC_TEST_POSTGRES_PORT:-55432} + 100 )) ok=0
  as_pg touch "$root/pg.log"
  while [ "$port" -lt "$last" ]; do
    if port_busy "$port"; then port=$((port + 1)); continue; fi
    local before
    before=$(wc -l < "$root/pg.log")
    if as_pg "$pgbin/pg_ctl" -D "$root/data" -l "$root/pg.log" -w -t 60 \
         -o "-p $port -k $root -c listen_addresses=127.0.0.1 -c fsync=off -c full_page_writes=off -c synchronous_commit=off" \
         start >"$root/pg_ctl.log" 2>&1; then
      ok=1; break
    fi
    # Another process took the port between the check and the bind: try the next one.
    if tail -n +"$((before + 1))" "$root/pg.log" | grep -qiE 'could not bind|already in use'; then
      port=$((port + 1)); continue
    fi
    cat "$root/pg_ctl.log" "$root/pg.log" >&2; exit 1
  done
  [ "$ok" -eq 1 ] || { echo "postgres.sh: no free port in ${DLCC_TEST_POSTGRES_PORT:-55432}..$last" >&2; exit 1; }

  "$pgbin/psql" -X -q -h "$root" -p "$port" -U postgres -d postgres -v ON_ERROR_STOP=1 \
    -c "CREATE DATABASE dlcc_test" >/dev/null
  cat > "$dir/env.tmp" <<ENV
DLCC_TEST_POSTGRES_URL=postgresql://postgres@127.0.0.1:$port/dlcc_test
DLCC_TEST_POSTGRES_ADMIN_URL=postgresql://postgres@127.0.0.1:$port/postgres
DLCC_TEST_POSTGRES_PORT=$port
DLCC_TEST_POSTGRES_SOCKET_DIR=$root
DLCC_TEST_POSTGRES_LOG=$root/pg.log
ENV
  mv "$dir/env.tmp" "$dir/env"
  echo "postgres.sh: PostgreSQL $("$pgbin/postgres" -V | awk '{print $3}') on 127.0.0.1:$port, data in $root/data"
}

stop() {
  local root data pid
  root=$(root_of)
  data=$root/data
  rm -f "$dir/env"
  if [ -f "$data/postmaster.pid" ]; then
    pid=$(head -n 1 "$data/postmaster.pid")
    if running "$data"; then
      as_pg "$pgbin/pg_ctl" -D "$data" -m fast -w -t 60 stop >/dev/null 2>&1 || true
    fi
    # pg_ctl failed or the pid file is stale: the PID, if it is still this cluster's postmaster.
    if [ -n "$pid" ] && [ -d "/proc/$pid" ] && tr '\0' ' ' < "/proc/$pid/cmdline" 2>/dev/null | grep -qF -- "$data"; then
      kill -INT "$pid" 2>/dev/null || true
      for _ in $(seq 50); do [ -d "/proc/$pid" ] || break; sleep 0.2; done
      kill -KILL "$pid" 2>/dev/null || true
    fi
  fi
  if [ -f "$dir/pg_root" ]; then
    cp "$root/pg.log" "$dir/pg.log" 2>/dev/null || true
    rm -rf "$root"
    rm -f "$dir/pg_root"
  fi
  echo "postgres.sh: stopped (if it was running) the cluster in $root"
}

case $cmd in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
