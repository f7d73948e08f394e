"""dora agent node: answers each robot's reading with that robot's command, no steering work."""

import numpy as np
import pyarrow as pa
from dora import Node

COMMAND_BYTES = 8 + 16 + 40


def main() -> None:
    node = Node()
    for event in node:
        if event["type"] == "INPUT":
            tick = event["value"].to_numpy(zero_copy_only=False)[:8].tobytes()
            node.send_output("c" + event["id"][1:], pa.array(np.frombuffer(tick + bytes(COMMAND_BYTES - 8), np.uint8)))
        elif event["type"] == "STOP":
            break


if __name__ == "__main__":
    main()
