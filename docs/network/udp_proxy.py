"""An independent UDP impairment proxy (plain Python sockets, none of
skillmem's code): one pipe per direction, each datagram lost, duplicated
or dropped in a blackout. Used by docs/network.md.

    python udp_proxy.py '{"pipes": [[listen, to], ...], "loss": p, "dup": p,
                          "blackouts": [[at_s, length_s], ...], "seed": n}'
"""

import json
import random
import select
import socket
import sys
import time

args = json.loads(sys.argv[1])
rng = random.Random(args.get("seed", 1))
pipes = []
for (listen, to) in args["pipes"]:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", listen)); s.setblocking(False)
    pipes.append((s, ("127.0.0.1", to)))
start = time.time()
blackouts = args.get("blackouts", [])  # [[at_s, length_s], ...]
stats = {"in": 0, "dropped": 0, "dup": 0, "blackout": 0}
end = start + args.get("run_s", 600)
while time.time() < end:
    r, _, _ = select.select([p[0] for p in pipes], [], [], 0.05)
    now = time.time() - start
    dark = any(a <= now < a + l for a, l in blackouts)
    for s, to in pipes:
        if s not in r: continue
        while True:
            try: data, _ = s.recvfrom(4096)
            except BlockingIOError: break
            stats["in"] += 1
            if dark: stats["blackout"] += 1; continue
            if rng.random() < args.get("loss", 0): stats["dropped"] += 1; continue
            n = 2 if rng.random() < args.get("dup", 0) else 1
            stats["dup"] += n - 1
            for _ in range(n): s.sendto(data, to)
    if int(now) % 10 == 0 and now - int(now) < 0.05:
        print(json.dumps({"t": round(now, 1), **stats}), flush=True)
