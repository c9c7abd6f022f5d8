#!/usr/bin/env bash
# Latency of a slider move and a bounded loopback load test against a running `flexarm serve`
# (docs/performance.md records the results). Builds the release binary and the client, starts
# the server on a free loopback port, runs crates/flexarm-serve/examples/loadtest.rs, stops
# the server. Usage: bench/serve/run.sh [MOVES] [REQUESTS] [CLIENTS]   (500 10000 8)
set -euo pipefail
cd "$(dirname "$0")/../.."
# One build for both (two would rebuild the library: their features differ).
cargo build --release -p flexarm-cli -p flexarm-serve --bins --example loadtest
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
target=${CARGO_TARGET_DIR:-target}
"$target/release/flexarm" serve --port "$port" 2>/dev/null &
server=$!
trap 'kill "$server" 2>/dev/null; wait "$server" 2>/dev/null || true' EXIT
for _ in $(seq 100); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then break; fi
    sleep 0.1
done
printf 'machine: %s, %s cores, load average %s\n' "$(uname -m)" "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)"
printf 'versions: %s; %s\n' "$(rustc --version)" "$("$target/release/flexarm" --version)"
FLEXARM_SERVE_PID=$server "$target/release/examples/loadtest" "http://127.0.0.1:$port" "${1:-500}" "${2:-10000}" "${3:-8}"
