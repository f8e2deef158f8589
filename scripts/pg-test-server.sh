#!/usr/bin/env bash
# A throw-away PostgreSQL server for the tests: its own cluster in DIR, listening on 127.0.0.1
# (a free port) and a Unix socket in DIR, nothing else on the machine touched.
#
#   scripts/pg-test-server.sh start DIR   creates the cluster on first use, starts it, prints
#                                         the lines to `eval` (BISECTOR_TEST_PG, PGPASSFILE, ...)
#   scripts/pg-test-server.sh stop DIR    stops it (the cluster stays: start again on the same port)
#   scripts/pg-test-server.sh destroy DIR stops it and removes DIR
#
# The role "bisector" logs in over TCP with a random password that only DIR/pgpass holds (mode
# 0600, given to libpq as PGPASSFILE): no password on any command line. Runs the server as the
# "postgres" user when started as root (PostgreSQL refuses to run as root).
set -euo pipefail
cmd=${1:?usage: pg-test-server.sh start|stop|destroy DIR}
dir=${2:?usage: pg-test-server.sh start|stop|destroy DIR}
bin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1 || true)
if [ -z "$bin" ] || [ ! -x "$bin/initdb" ]; then
  echo "pg-test-server: no PostgreSQL server installed (Debian: apt-get install postgresql)" >&2
  exit 3
fi
as_owner() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}
data=$dir/data

case "$cmd" in
  start)
    mkdir -p "$dir"
    chmod 0700 "$dir"
    [ "$(id -u)" -eq 0 ] && chown postgres "$dir"
    if [ ! -s "$data/PG_VERSION" ]; then
      pw=$(head -c 18 /dev/urandom | base64 | tr -d '/+=')
      umask 077
      printf '%s\n' "$pw" >"$dir/pw"
      [ "$(id -u)" -eq 0 ] && chown postgres "$dir/pw"
      as_owner "$bin/initdb" -D "$data" -U bisector --pwfile="$dir/pw" -E UTF8 \
        --auth-local=trust --auth-host=scram-sha-256 >"$dir/initdb.log" 2>&1 ||
        { cat "$dir/initdb.log" >&2; exit 1; }
      port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
      echo "$port" >"$dir/port"
      printf '127.0.0.1:%s:*:bisector:%s\n' "$port" "$pw" >"$dir/pgpass"
      chmod 0600 "$dir/pgpass"
      rm -f "$dir/pw"
    fi
    port=$(cat "$dir/port")
    if ! as_owner "$bin/pg_ctl" -D "$data" status >/dev/null 2>&1; then
      as_owner "$bin/pg_ctl" -D "$data" -l "$dir/server.log" -w -t 60 \
        -o "-h 127.0.0.1 -p $port -k $dir -c fsync=off -c max_connections=60" start >/dev/null ||
        { tail -20 "$dir/server.log" >&2; exit 1; }
    fi
    # The test database (once).
    if ! as_owner "$bin/psql" -h "$dir" -p "$port" -U bisector -d postgres -tAc \
        "SELECT 1 FROM pg_database WHERE datname='bisector_test'" | grep -q 1; then
      as_owner "$bin/createdb" -h "$dir" -p "$port" -U bisector bisector_test
    fi
    echo "export BISECTOR_TEST_PG='postgresql://bisector@127.0.0.1:$port/bisector_test'"
    echo "export PGPASSFILE='$dir/pgpass'"
    echo "export BISECTOR_TEST_PG_CTL='bash $(cd "$(dirname "$0")" && pwd)/pg-test-server.sh'"
    echo "export BISECTOR_TEST_PG_DIR='$dir'"
    ;;
  stop)
    [ -s "$data/postmaster.pid" ] && as_owner "$bin/pg_ctl" -D "$data" -m fast -w -t 60 stop >/dev/null
    exit 0
    ;;
  destroy)
    [ -s "$data/postmaster.pid" ] && as_owner "$bin/pg_ctl" -D "$data" -m immediate -w -t 60 stop >/dev/null || true
    rm -rf "$dir"
    ;;
  *)
    echo "pg-test-server: unknown command $cmd" >&2
    exit 2
    ;;
esac
