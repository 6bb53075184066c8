"""An independent Foxglove WebSocket client (Python `websockets`, none of
skillmem's or Foxglove's code) against `skillmem-learner view` during
`train --config deploy/learner.toml` with one edge.

It offers the `foxglove.sdk.v1` subprotocol, takes the server info and the
channel advertisements (each with a JSON Schema), subscribes to every
channel and checks that messages on the records', the progress' and the
model versions' channels arrive and parse as JSON. It also prints the
edge's loop timing (period error p99, overruns) over the viewed window, for
the comparison with a run without a viewer (docs/view.md): with
`--no-view` it runs the same session without the view and the client and
prints the same line.

    python view_client.py EXE REPO WORKDIR [PORT] [--no-view]
"""

import json
import os
import struct
import subprocess
import sys
import time

from websockets.sync.client import connect

NO_VIEW = "--no-view" in sys.argv
ARGS = [a for a in sys.argv[1:] if a != "--no-view"]
EXE, REPO, WORK = ARGS[0], ARGS[1], ARGS[2]
PORT = int(ARGS[3]) if len(ARGS) > 3 else 17900
ZENOH, EDGE_PORT, WS = PORT, PORT + 1, PORT + 2
os.makedirs(WORK, exist_ok=True)
procs = []


def start(args, name, env=None):
    log = open(os.path.join(WORK, name + ".log"), "w")
    p = subprocess.Popen([EXE] + args, cwd=WORK, stdout=log, stderr=subprocess.STDOUT,
                         env=dict(os.environ, **(env or {})))
    procs.append(p)
    return p


def fail(why):
    for p in procs:
        p.kill()
    for name in ("train", "edge", "view"):
        path = os.path.join(WORK, name + ".log")
        if os.path.exists(path):
            print(f"--- {name}.log", file=sys.stderr)
            print(open(path).read()[-3000:], file=sys.stderr)
    sys.exit(f"view_client: {why}")


train = start(
    ["train", "--config", os.path.join(REPO, "deploy/learner.toml"),
     "--listen", f"tcp/127.0.0.1:{ZENOH}", "--samples", "6", "--memory", "memory"],
    "train",
)
edge = start(
    ["edge-worker", "--id", "edge-1", "--pacing", "realtime",
     "--listen", f"tcp/127.0.0.1:{EDGE_PORT}", "--connect", f"tcp/127.0.0.1:{ZENOH}"],
    "edge",
    {"RUST_LOG": "skillmem_edge=info"},
)


def edge_timing():
    """The edge's loop over its whole run (its last log line), after SIGTERM."""
    edge.terminate()
    edge.wait(timeout=20)
    for line in open(os.path.join(WORK, "edge.log")):
        if "loop timing at exit: " in line:
            text = line.split("loop timing at exit: ", 1)[1]
            t = json.loads(text[: text.index("}") + 1])
            return (f"edge-1 loop, whole run: period error p50 {t['period_error_p50_us']} us, "
                    f"p99 {t['period_error_p99_us']} us, max {t['period_error_max_us']} us, "
                    f"tick p99 {t['tick_p99_us']} us, overruns {t['overruns']} in {t['ticks']} ticks")
    fail("no loop timing in the edge's log")


if NO_VIEW:
    rc = train.wait(timeout=300)
    if rc != 0:
        fail(f"train exited {rc}")
    print(f"view_client (no view): {edge_timing()}")
    sys.exit(0)

view = start(["view", "--connect", f"tcp/127.0.0.1:{ZENOH}", "--ws", f"127.0.0.1:{WS}"], "view")

ws = None
deadline = time.time() + 30
while ws is None:
    try:
        ws = connect(f"ws://127.0.0.1:{WS}", subprotocols=["foxglove.sdk.v1"], open_timeout=2,
                     ping_interval=None)
    except OSError:
        if time.time() > deadline:
            fail("no WebSocket server within 30 s")
        time.sleep(0.2)
if ws.subprotocol != "foxglove.sdk.v1":
    fail(f"subprotocol {ws.subprotocol!r}")

channels, info, subscribed = {}, None, {}
counts, timing = {}, []
next_sub = 1
deadline = time.time() + 120
WANT = {"/edge-1/q", "/edge-1/q_ref", "/learner/rollout", "/learner/task", "/learner/model"}
while time.time() < deadline:
    try:
        msg = ws.recv(timeout=1)
    except TimeoutError:
        if train.poll() is not None:
            break
        continue
    if isinstance(msg, str):
        op = json.loads(msg)
        if op["op"] == "serverInfo":
            info = op
        elif op["op"] == "advertise":
            subs = []
            for ch in op["channels"]:
                if ch["encoding"] != "json" or ch["schemaEncoding"] != "jsonschema":
                    fail(f"channel {ch['topic']}: {ch['encoding']}, {ch['schemaEncoding']}")
                schema = json.loads(ch["schema"])
                if schema.get("type") != "object":
                    fail(f"channel {ch['topic']}: schema {schema}")
                channels[ch["id"]] = ch["topic"]
                subs.append({"id": next_sub, "channelId": ch["id"]})
                subscribed[next_sub] = ch["topic"]
                next_sub += 1
            ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
    else:
        if msg[0] != 0x01:
            continue
        sub_id, _ts = struct.unpack_from("<IQ", msg, 1)
        topic = subscribed.get(sub_id)
        body = json.loads(msg[13:])
        counts[topic] = counts.get(topic, 0) + 1
        if topic == "/edge-1/timing":
            timing.append(body)
    if WANT <= {t for t, n in counts.items() if n > 0} and train.poll() is not None:
        break

rc = train.wait(timeout=120)
ws.close()
view.terminate()
view.wait(timeout=10)
loop = edge_timing()
if info is None:
    fail("no serverInfo")
missing = WANT - set(counts)
if missing:
    fail(f"no message on {sorted(missing)}; got {counts}; advertised {sorted(channels.values())}")
if rc != 0:
    fail(f"train exited {rc}")
print(f"view_client: server {info['name']!r}, {len(channels)} channels advertised; messages: {dict(sorted(counts.items()))}")
if timing:
    first, last = timing[0], timing[-1]
    print(f"view_client: edge-1 loop over the window: period error p99 {last['period_error_p99_us']} us, "
          f"max {last['period_error_max_us']} us, overruns {last['overruns'] - first['overruns']} "
          f"in {last['ticks'] - first['ticks']} ticks")
print(f"view_client: {loop}")
print("view_client: ok")
