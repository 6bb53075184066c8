"""An independent reader (the `mcap` package from PyPI) checks a `--record` file.

usage: check_mcap.py RUN.mcap TASKS.csv TEST_SET_SIZE REPS SAMPLES

Every rollout of the run must be in the file, once per signal channel: the
zero feed-forward baseline, the test set after n = 0..SAMPLES in every
repetition, and every ILC rollout listed in TASKS.csv.
"""
import collections
import csv
import json
import sys

from mcap.reader import make_reader

path, tasks_csv, test, reps, samples = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:6])
ilc = sum(int(row["rollouts"]) for row in csv.DictReader(open(tasks_csv)))
want = test + reps * test * (samples + 1) + ilc
counts = collections.Counter()
with open(path, "rb") as f:
    reader = make_reader(f)
    for schema, channel, message in reader.iter_messages():
        assert schema.encoding == "jsonschema", schema.encoding
        json.loads(message.data)
        counts[channel.topic.rsplit("/", 1)[-1]] += 1
for signal in ("q_ref", "q", "u_ffwd", "u_fb"):
    assert counts[signal] == want, (signal, counts[signal], want)
assert counts["task"] == reps * samples, counts
print(f"{path}: {want} rollouts on each of 4 signal channels, {counts['task']} tasks")
