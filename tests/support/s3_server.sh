#!/usr/bin/env bash
# A throwaway S3-compatible server on loopback for the tests: s3rver (npm). Use the access key
# S3RVER and the secret S3RVER; s3rver does not verify request signatures.
#   s3_server.sh start DIR   install s3rver (once, into SYMSCAN_S3RVER_PREFIX, default
#                            ~/.cache/symscan/s3rver-3.7.1), start it on 127.0.0.1 and a free
#                            port with its data in DIR, print its endpoint (http://127.0.0.1:PORT)
#   s3_server.sh stop DIR    stop it and remove DIR
set -euo pipefail
cmd=${1:?start|stop}
dir=${2:?server directory}
prefix=${SYMSCAN_S3RVER_PREFIX:-${XDG_CACHE_HOME:-$HOME/.cache}/symscan/s3rver-3.7.1}
case "$cmd" in
  start)
    command -v node >/dev/null || { echo "s3_server.sh: node is not installed (Debian: nodejs npm)" >&2; exit 1; }
    if [ ! -x "$prefix/node_modules/.bin/s3rver" ]; then
      mkdir -p "$prefix"
      npm install --no-audit --no-fund --silent --prefix "$prefix" s3rver@3.7.1 >/dev/null 2>"$prefix/npm.log" ||
        { cat "$prefix/npm.log" >&2; exit 1; }
    fi
    rm -rf "$dir"
    mkdir -p "$dir/data"
    port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    nohup node "$prefix/node_modules/.bin/s3rver" -d "$dir/data" -a 127.0.0.1 -p "$port" --silent >"$dir/server.log" 2>&1 &
    echo $! >"$dir/pid"
    for _ in $(seq 1 100); do
      if python3 -c "import socket,sys; s=socket.socket(); sys.exit(s.connect_ex(('127.0.0.1', $port)))"; then
        echo "http://127.0.0.1:$port"
        exit 0
      fi
      sleep 0.1
    done
    cat "$dir/server.log" >&2
    echo "s3_server.sh: s3rver did not start" >&2
    exit 1
    ;;
  stop)
    [ -f "$dir/pid" ] && kill "$(cat "$dir/pid")" 2>/dev/null || true
    rm -rf "$dir"
    ;;
  *) echo "usage: $0 start|stop DIR" >&2; exit 2 ;;
esac
