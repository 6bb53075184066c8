#!/usr/bin/env python3
"""An independent hostile client against a real learner and edge (issue 10).

Python and eclipse-zenoh 1.10.2, nothing of skillmem's code: the messages
are forged at the byte level from the envelope (`SK`, wire version, kind)
and bincode's fixint little-endian layout, as the review that found the
forgery did. Peer mode on loopback, as `deploy/edge-sim.toml`:

1. an edge (`skillmem-learner edge-worker`, max pacing) and a learner
   (`train --samples 4 --keep-serving --memory M`); wait for version 4 at
   the edge;
2. the review's forgery (version 2^62, beta NaN), an invented session, a
   learner that is not alive and one whose token this client declares, an
   oversized beta, another skill, a huge beta, a replay; garbage and
   truncated envelopes on every key of shared/src/keys.rs; commands with
   NaN and 1e300 theta, a NaN task, a theta of the wrong length, a DMP of
   10^6 bases; exec and predict queries with a NaN task or garbage;
3. the edge's model version is still 4, it ran nothing, its status counts
   exactly the expected refusals by reason, and `status/*` answers once per
   node;
4. the learner is stopped and `train --samples 6` resumes on M: the edge
   follows the new session to version 6, the forged 2^62 notwithstanding.

Usage: hostile_peer.py SKILLMEM_LEARNER_EXE WORK_DIR [PORT]
"""

import json
import math
import signal
import struct
import subprocess
import sys
import time

import zenoh

EXE, WORK = sys.argv[1], sys.argv[2]
PORT = int(sys.argv[3]) if len(sys.argv) > 3 else 17960
SKILL, EDGE, LEARNER = "arm2", "edge-1", "learner-1"
ROOT = f"skillmem/{SKILL}"
WIRE_VERSION = 9
KIND = {"command": 1, "report": 2, "model": 3, "exec": 4, "predict": 5}


def u64(n):
    return struct.pack("<Q", n)


def f64(x):
    return struct.pack("<d", x)


def string(s):
    return u64(len(s)) + s.encode()


def floats(xs):
    return u64(len(xs)) + b"".join(f64(x) for x in xs)


def envelope(kind, payload):
    return b"SK" + bytes([WIRE_VERSION, KIND[kind]]) + payload


def fail(why):
    print(f"hostile_peer: FAIL: {why}", file=sys.stderr)
    sys.exit(1)


class Model:
    """An ElmModel's bytes, split where the forgeries cut: skill, version,
    samples, dof, per_dof, dmp (32 bytes), input (with the lead before it),
    beta, learner, session."""

    def __init__(self, raw):
        if raw[:2] != b"SK" or raw[2] != WIRE_VERSION or raw[3] != KIND["model"]:
            fail(f"not a model envelope: {raw[:4]!r}")
        b = raw[4:]
        n = struct.unpack_from("<Q", b, 0)[0]
        self.skill = b[8 : 8 + n].decode()
        at = 8 + n
        self.version, self.samples, self.dof, self.per_dof = struct.unpack_from("<QQQQ", b, at)
        at += 32
        self.dmp = b[at : at + 32]
        at += 32
        self.session = struct.unpack_from("<Q", b, len(b) - 8)[0]
        # The learner's name ends 8 bytes before the end; its length prefix
        # is the u64 that equals the bytes up to the session.
        for k in range(1, 64):
            p = len(b) - 8 - k - 8
            if struct.unpack_from("<Q", b, p)[0] == k:
                self.learner = b[p + 8 : p + 8 + k].decode()
                end_beta = p
                break
        else:
            fail("no learner name in the model")
        # beta: a u64 count n, then n f64 ending at end_beta.
        for m in range(1, 1 << 20):
            p = end_beta - 8 * m - 8
            if p < at:
                fail("no beta in the model")
            if struct.unpack_from("<Q", b, p)[0] == m:
                self.beta = list(struct.unpack_from(f"<{m}d", b, p + 8))
                self.input = b[at:p]
                break

    def encode(self, **change):
        f = {**self.__dict__, **change}
        return envelope(
            "model",
            string(f["skill"])
            + u64(f["version"])
            + u64(f["samples"])
            + u64(f["dof"])
            + u64(f["per_dof"])
            + f["dmp"]
            + f["input"]
            + floats(f["beta"])
            + string(f["learner"])
            + u64(f["session"]),
        )


def command(seq, task, theta, dof, per_dof, dmp, values=None):
    values = theta if values is None else values
    return envelope(
        "command",
        u64(0xBAD) + u64(seq) + floats(task) + u64(dof) + u64(per_dof) + floats(values) + dmp,
    )


def put(session, key, payload):
    # Block, not zenoh's default Drop: behind an 8 MiB model the next puts
    # would be dropped on the sender's side, never reaching the edge.
    session.put(key, payload, congestion_control=zenoh.CongestionControl.BLOCK)


def open_session(listen, connect):
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{p}" for p in listen]))
    conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{p}" for p in connect]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


def replies(session, key, payload=None, timeout=2.0):
    out = []
    for r in session.get(key, payload=payload, timeout=timeout):
        if r.ok is not None:
            out.append((str(r.ok.key_expr), r.ok.payload.to_bytes()))
        else:
            out.append((None, r.err.payload.to_bytes()))
    return out


def status(session, node):
    for key, body in replies(session, f"{ROOT}/status/{node}"):
        if key is not None:
            return json.loads(body)
    return None


def wait_for(session, node, what, ready, timeout=60.0):
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        last = status(session, node)
        if last is not None and ready(last):
            return last
        time.sleep(0.2)
    fail(f"{node} did not reach {what} in {timeout:.0f} s; last status: {last}")


def train(samples):
    return subprocess.Popen(
        [EXE, "train", "--skill", SKILL, "--samples", str(samples), "--seed", "1",
         "--min-edges", "1", "--wait-s", "30", "--keep-serving",
         "--listen", f"tcp/127.0.0.1:{PORT}", "--connect", f"tcp/127.0.0.1:{PORT + 1}",
         "--memory", f"{WORK}/memory"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )


def stop(p):
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def main():
    edge = subprocess.Popen(
        [EXE, "edge-worker", "--id", EDGE, "--pacing", "max",
         "--listen", f"tcp/127.0.0.1:{PORT + 1}", "--connect", f"tcp/127.0.0.1:{PORT}"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    time.sleep(0.5)
    learner = train(4)
    try:
        attack(learner)
    finally:
        stop(learner)
        stop(edge)


def attack(learner):
    z = open_session([PORT + 9], [PORT, PORT + 1])
    # The intruder's token first, long before its model: the edge must know
    # it is alive, or that model counts as learner_not_alive.
    token = z.liveliness().declare_token(f"{ROOT}/alive/learner/intruder")
    before = wait_for(z, EDGE, "model version 4", lambda s: s["model_version"] == 4)
    wait_for(z, LEARNER, "serving", lambda s: s["model_version"] == 4)
    latest = [b for k, b in replies(z, f"{ROOT}/model/latest") if k is not None]
    if not latest:
        fail("no model/latest reply")
    m = Model(latest[0])
    if (m.skill, m.version, m.learner) != (SKILL, 4, LEARNER):
        fail(f"parsed the model wrong: {m.skill} v{m.version} from {m.learner}")
    if m.encode() != latest[0]:
        fail("the model does not re-encode to its own bytes")
    print(f"hostile_peer: model v{m.version}, {len(m.beta)} beta values, session {m.session}")

    big = 1 << 62
    forged = [
        m.encode(version=big, beta=[math.nan] + m.beta[1:]),  # the review's: not_finite
        m.encode(version=big, session=m.session ^ 0xDEADBEEF),  # session
        m.encode(version=big, learner="nobody"),  # learner_not_alive
        m.encode(version=big, learner="intruder", session=7),  # session (its token is alive)
        m.encode(version=big, beta=[0.0] * (1 << 20)),  # shape
        m.encode(version=big, skill="affetto"),  # skill
        m.encode(version=5, beta=[1e12] * len(m.beta)),  # magnitude
        m.encode(),  # stale
    ]
    for b in forged:
        put(z, f"{ROOT}/model", b)

    good = m.encode()
    # Each key's own kind in the envelope whose length prefix claims 2^63
    # bytes, so that the decoder gets as far as the length.
    keys = [
        (f"{ROOT}/edge/{EDGE}/cmd", 1), (f"{ROOT}/edge/{EDGE}/record", 2),
        (f"{ROOT}/edge/{EDGE}/telemetry", 7), (f"{ROOT}/edge/ghost/record", 2),
        (f"{ROOT}/model", 3), (f"{ROOT}/model/latest", 3), (f"{ROOT}/predict", 5),
        (f"{ROOT}/status/{EDGE}", 0),
    ]
    for k, kind in keys:
        claims_huge = b"SK" + bytes([WIRE_VERSION, kind]) + b"\xff" * 7 + b"\x7f"
        for g in [b"garbage", b"", good[: len(good) // 2], claims_huge]:
            put(z, k, g)

    dof, per = m.dof, m.per_dof
    zero = [0.0] * (dof * per)
    bad_theta = lambda v: [v] + zero[1:]
    cmd_key = f"{ROOT}/edge/{EDGE}/cmd"
    huge_dmp = u64(1_000_000) + m.dmp[8:]
    for payload in [
        command(1, [0.5, 1.0], bad_theta(math.nan), dof, per, m.dmp),  # not_finite
        command(2, [0.5, 1.0], bad_theta(1e300), dof, per, m.dmp),  # magnitude
        command(3, [math.nan, 1.0], zero, dof, per, m.dmp),  # not_finite
        command(4, [0.5, 1.0], zero, dof, per, m.dmp, values=[0.0]),  # undecodable
        command(5, [0.5, 1.0], zero, dof, per, huge_dmp),  # shape
    ]:
        put(z, cmd_key, payload)
    exec_key = f"{ROOT}/edge/{EDGE}/exec"
    nan_task = envelope("exec", floats([math.nan, 0.0]))
    for payload in [nan_task, b"garbage"]:
        if any(k is not None for k, _ in replies(z, exec_key, payload)):
            fail("the edge ran a hostile exec")
    for payload in [envelope("predict", floats([math.nan, 0.0])), envelope("predict", floats([0.5] * 5)), b"garbage"]:
        if any(k is not None for k, _ in replies(z, f"{ROOT}/predict", payload)):
            fail("the learner answered a hostile prediction")

    expected = {
        # 4 garbage on model and on cmd, a theta of the wrong length, an exec of garbage
        "undecodable": 10,
        "not_finite": 3, "session": 2, "learner_not_alive": 1, "shape": 2,
        "skill": 1, "magnitude": 2, "stale": 1,
    }
    delta = lambda s: {k: n - before["rejected"].get(k, 0) for k, n in s["rejected"].items()}
    wait_for(
        z, EDGE, f"rejected >= {expected}",
        lambda s: all(delta(s).get(k, 0) >= n for k, n in expected.items()),
        timeout=20.0,
    )
    time.sleep(0.5)
    s = status(z, EDGE)
    print(f"hostile_peer: the edge refused {s['rejected']}")
    if {k: n for k, n in delta(s).items() if n} != expected:
        fail(f"the edge's refusals are not exactly {expected}: {delta(s)}")
    if s["model_version"] != 4:
        fail(f"the edge took a forged model: version {s['model_version']}")
    if s["rollouts"] != before["rollouts"] or s["faults"] != 0:
        fail(f"the edge ran something: {before['rollouts']} -> {s['rollouts']} rollouts, {s['faults']} faults")
    nodes = sorted(k for k, _ in replies(z, f"{ROOT}/status/*") if k is not None)
    if nodes != [f"{ROOT}/status/{EDGE}", f"{ROOT}/status/{LEARNER}"]:
        fail(f"status/* did not answer once per node: {nodes}")

    # The real learner goes on: stopped, then resumed on its memory — a new
    # session that the edge follows, the forged 2^62 notwithstanding.
    stop(learner)
    resumed = train(6)
    try:
        s = wait_for(z, EDGE, "the resumed learner's version 6", lambda s: s["model_version"] == 6)
        ls = wait_for(z, LEARNER, "version 6", lambda s: s["model_version"] == 6)
        if s["model_session"] != ls["session"] or s["model_session"] == m.session:
            fail(f"the edge follows session {s['model_session']}, the learner's is {ls['session']}")
        print(f"hostile_peer: the edge follows the resumed learner to version 6 (session {ls['session']}); ok")
    finally:
        stop(resumed)
    token.undeclare()
    z.close()


if __name__ == "__main__":
    main()
