"""dora world node: one reading per robot per tick on its own output, the next tick once every
robot's command of this one is in. A tick that stalls 2 s (a message lost) is sent again and
counted. Writes the measurement (JSON) to $OUT."""

import json
import os
import statistics
import struct
import time

import numpy as np
import pyarrow as pa
from dora import Node

ROBOTS, TICKS, WARMUP, STALL = int(os.environ["ROBOTS"]), int(os.environ["TICKS"]), 3, 2.0
READING_BYTES = 8 + 16 * 10 + 40  # as bench/ceiling.py's


def main() -> None:
    node = Node()
    outputs = [f"r{i}" for i in range(ROBOTS)]

    def send(tick: int) -> float:
        body = pa.array(np.frombuffer(struct.pack("<q", tick) + bytes(READING_BYTES - 8), dtype=np.uint8))
        for output in outputs:
            node.send_output(output, body)
        return time.perf_counter()

    tick, answered, sent, stalled, durations, started = -1, set(), 0.0, 0, [], 0.0
    for event in node:
        if event["type"] == "STOP":
            break
        if event["type"] != "INPUT":
            continue
        if event["id"] == "kick":  # dora's timer: start once every node is up, resend a stalled tick
            if tick < 0:
                tick, sent = 0, send(0)
            elif time.perf_counter() - sent > STALL:
                stalled += 1
                sent = send(tick)
            continue
        if struct.unpack_from("<q", event["value"].to_numpy(zero_copy_only=False).tobytes())[0] != tick:
            continue
        answered.add(event["id"])
        if len(answered) < ROBOTS:
            continue
        now = time.perf_counter()
        if tick >= WARMUP:
            durations.append(now - sent)
        answered, tick = set(), tick + 1
        if tick == WARMUP:
            started = now
        if tick == WARMUP + TICKS:
            seconds = now - started
            result = {
                "ticks": TICKS,
                "seconds": seconds,
                "ticks_per_second": TICKS / seconds,
                "stalled_ticks": stalled,
                "median_tick_ticks_per_second": 1 / statistics.median(durations),
            }
            with open(os.environ["OUT"], "w") as out:
                json.dump(result, out)
            break
        sent = send(tick)


if __name__ == "__main__":
    main()
