"""An independent reader (the `mcap` package from PyPI) checks `demo --record`.

usage: check_demo_mcap.py DEMO.mcap SUMMARY.json

Each edge's rollouts (summary.json's `edges[].rollouts`, counted by the
learner) must be on that edge's four signal channels, and every training
task on /learner/task with the edge that learnt it.
"""
import collections
import json
import sys

from mcap.reader import make_reader

path, summary_path = sys.argv[1], sys.argv[2]
summary = json.load(open(summary_path))
counts = collections.Counter()
learnt = []
with open(path, "rb") as f:
    for schema, channel, message in make_reader(f).iter_messages():
        assert schema.encoding == "jsonschema", schema.encoding
        data = json.loads(message.data)
        if channel.topic == "/learner/task":
            learnt.append(data["edge"])
        else:
            counts[channel.topic] += 1
for edge in summary["edges"]:
    for signal in ("q_ref", "q", "u_ffwd", "u_fb"):
        topic = f"/{edge['id']}/{signal}"
        assert counts[topic] == edge["rollouts"], (topic, counts[topic], edge)
assert len(counts) == 4 * len(summary["edges"]), counts
assert sorted(learnt) == sorted(t["edge"] for t in summary["tasks"]), learnt
print(f"{path}: {sum(counts.values()) // 4} rollouts over {len(summary['edges'])} edges, {len(learnt)} tasks")
