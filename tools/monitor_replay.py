"""The monitor's own work per tick, without the bus: replay what a monitor took in (captured with
TETHER_MONITOR_CAPTURE=path on a `tether run`) through its handler and the log's encoder, in one
thread, and print the thread CPU of each per tick and a hash of every record's bytes (with a fixed
start vector for λ2's sparse eigensolver, whose own start is random, so that two checkouts' hashes
compare). Run it with each checkout's python, alternating:

    TETHER_MONITOR_CAPTURE=/tmp/c32.pkl tether run paper --agents 2 --ticks 1500
    .venv/bin/python tools/monitor_replay.py /tmp/c32.pkl --repeats 3
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import logging
import pickle
import time

import numpy as np
import scipy.sparse.linalg as sparse

from tether.monitor.live.handler import Monitor, Recording
from tether.monitor.log.channels import Channels
from tether.monitor.log.scene import Scene
from tether.warm import warm

_eigsh = sparse.eigsh


def _fixed_start(matrix, *args, **kwargs):
    kwargs.setdefault("v0", np.random.default_rng(1).standard_normal(matrix.shape[0]))
    return _eigsh(matrix, *args, **kwargs)


def replay(info, recording: dict, wakes: list) -> tuple[float, float, int, str, int]:
    """(handler seconds, encoding seconds, records, hash, states) of one replay."""
    clock = itertools.count(1_000_000_000_000_000_000, 1000)
    monitor = Monitor(info, Recording(**recording), clock=lambda: next(clock))
    channels = Channels(Scene(monitor.params.d_max, monitor.rids, monitor.recording.ranges), [])
    digest, records, handling, encoding = hashlib.sha256(), 0, 0.0, 0.0

    def encode(entries) -> None:
        nonlocal records
        for entry in entries:
            for topic, data in channels.encode(entry):
                digest.update(topic.encode() + entry.log_time.to_bytes(8, "little") + data)
                records += 1

    for changes, samples in wakes:
        began = time.thread_time()
        entries = monitor.on_claims(changes) if changes else []
        entries += monitor.on_samples(samples)
        handled = time.thread_time()
        encode(entries)
        handling, encoding = handling + handled - began, encoding + time.thread_time() - handled
    encode(monitor.close())
    summary = monitor.summary("replay")
    summary.pop("profile")
    digest.update(repr(sorted(summary.items())).encode())
    return handling, encoding, records, digest.hexdigest()[:16], monitor.tally.ticks_seen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("capture")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with open(args.capture, "rb") as f:
        info, recording, wakes = pickle.load(f)
    logging.getLogger("tether").setLevel(logging.ERROR)  # (the monitor's warnings, a line per break)
    warm()
    sparse.eigsh = _fixed_start
    runs = [replay(info, recording, wakes) for _ in range(args.repeats)]
    ticks = runs[0][4]
    ms = [f"{1000 * r[0] / ticks:.3f}" for r in runs], [f"{1000 * r[1] / ticks:.3f}" for r in runs]
    print(
        f"handler ms/tick {', '.join(ms[0])}; encoding ms/tick {', '.join(ms[1])}; {runs[0][2]} records over"
        f" {ticks} states, hash {', '.join(sorted({r[3] for r in runs}))}"
    )


if __name__ == "__main__":
    main()
