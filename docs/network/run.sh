#!/usr/bin/env bash
# One `train --skill affetto` session over the UDP path with an independent
# impairment proxy (udp_proxy.py, plain Python sockets) between
# `affetto-sim` and an `affetto-udp` edge, both directions:
#
#   affetto-sim :50110 ←commands─ proxy :50121 ←─ edge
#   affetto-sim ─sensors→ proxy :50120 ─→ edge :50100 (--sensor-from the proxy)
#
# usage: [TRAIN_ARGS=...] docs/network/run.sh OUT_DIR 'PROXY_JSON' [SAMPLES] [MODEL]
#   PROXY_JSON: the proxy's settings without braces, e.g.
#   '"loss": 0.05, "dup": 0.05, "blackouts": [[20, 0.3], [45, 0.3]]'
#   (blackouts: [start s, length s] after the proxy starts)
# Logs in OUT_DIR: proxy.log, sim.json (affetto-sim's counters), edge.log,
# train.log (its last lines: the session's retries, the time, the exit code).
set -u
D=$1; EXTRA=$2; SAMPLES=${3:-2}; MODEL=${4:-flow}
B=${CARGO_TARGET_DIR:-$HOME/.cache/skillmem-target}/release
HERE=$(cd "$(dirname "$0")" && pwd)
rm -rf "$D"; mkdir -p "$D"
python3 "$HERE/udp_proxy.py" "{\"pipes\": [[50120, 50100], [50121, 50110]], $EXTRA}" > "$D/proxy.log" 2>&1 &
PP=$!
"$B/skillmem-learner" affetto-sim --model "$MODEL" --robot-port 50110 --controller 127.0.0.1:50120 > "$D/sim.json" 2> "$D/sim.log" &
SP=$!
"$B/skillmem-edge" run --plant affetto-udp --affetto-model "$MODEL" --id edge-net \
  --robot 127.0.0.1:50121 --robot-listen 127.0.0.1:50100 --sensor-from 127.0.0.1:50120 \
  --listen tcp/127.0.0.1:7551 --connect tcp/127.0.0.1:7547 > "$D/edge.log" 2>&1 &
EP=$!
sleep 1
start=$(date +%s.%N)
# shellcheck disable=SC2086 # TRAIN_ARGS: more flags of train, e.g. --record DIR
"$B/skillmem-learner" train --skill affetto --samples "$SAMPLES" ${TRAIN_ARGS:-} --listen tcp/127.0.0.1:7547 > "$D/train.log" 2>&1
rc=$?
echo "$(echo "$(date +%s.%N) - $start" | bc) s" >> "$D/train.log"
echo "exit $rc" >> "$D/train.log"
kill -TERM $SP; sleep 0.5; kill $EP $PP 2>/dev/null; wait 2>/dev/null
