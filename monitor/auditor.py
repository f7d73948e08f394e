"""What the monitor's helper processes do (monitor/process.py runs them). The *auditor*
decodes, audits and mirrors as JSON every reading and command (monitor/robots.py); robot r goes
to auditor r % K. The *log writer* writes the MCAP log: the loop hands it its own records and the
auditors' mirror. If the monitor dies, the log writer writes what it has and leaves the log
without its summary, as a SIGKILL of both would: readable, and marked cut short. `Inline` is both
in-process, returning the records instead (tests). Per-robot work is what costs (2N messages a
tick); split over processes, it keeps pace with the agents on a loaded machine."""

from __future__ import annotations

from monitor import foxglove, mirror, schemas
from monitor.recorder import Recorder
from monitor.robots import ADVANCE, CLOSE, FINISH, Answer, RobotTraffic

WRITE, METADATA = "write", "metadata"  # the log writer's items besides FINISH (see monitor/process.py)
SCHEMAS = {s["title"]: s for s in (foxglove.SCENE_UPDATE_SCHEMA, foxglove.LOG_SCHEMA, schemas.STATE_SCHEMA,
                                   schemas.CONNECTIVITY_SCHEMA, schemas.VIOLATION_SCHEMA, mirror.READING_SCHEMA,
                                   mirror.COMMAND_SCHEMA, mirror.STATUS_SCHEMA, mirror.STATS_SCHEMA)}


class Auditor:
    """Helper: decodes, audits and mirrors the robots' messages; answers the mirror's records,
    violations, rejections and counts."""

    def __init__(self, params: dict, rids: list[str], dim: int, every: int | None):
        self.traffic = RobotTraffic(params, rids, dim, every)

    def handle(self, batch: list) -> Answer:
        answer = self.traffic.handle([item for item in batch if item[0] != FINISH])
        answer.finished = any(item[0] == FINISH for item in batch)
        return answer

    def idle(self) -> None:
        pass

    def abandon(self) -> None:
        pass


class LogWriter:
    """Helper: the MCAP log; it writes what the loop hands it."""

    def __init__(self, path: str, flush_every: float):
        self.recorder = Recorder(path, flush_every)

    def handle(self, batch: list) -> Answer:
        answer = Answer()
        for item in batch:
            if item[0] == WRITE:
                self.recorder.write(item[1], SCHEMAS[item[2]], item[3], item[4])
            elif item[0] == METADATA:
                self.recorder.metadata(item[1], item[2])
            elif item[0] == FINISH:
                answer.finished = True
        self.recorder.maybe_flush()
        if answer.finished:
            self.recorder.close()
        return answer

    def idle(self) -> None:
        self.recorder.maybe_flush()

    def abandon(self) -> None:
        self.recorder.flush()  # the monitor is gone: keep what arrived, leave the log cut short


class Inline:
    """In-process audit and mirror: every item is handled at once, its records returned."""

    def __init__(self, params: dict, rids: list[str], dim: int, every: int | None):
        self.traffic, self.answers = RobotTraffic(params, rids, dim, every), []
        self.counts = self.traffic.audit.to_json()

    def submit(self, item: tuple) -> None:
        self.answers.append(self.traffic.handle([item]))
        self.counts = self.answers[-1].counts

    def advance(self, tick: int) -> None:
        self.submit((ADVANCE, tick, "", b"", 0))

    def flush(self, wait: float = 0.0) -> list[Answer]:
        answers, self.answers = self.answers, []
        return answers

    def close(self, timeout: float = 10.0) -> list[Answer]:
        """Close the audit: what still waits becomes unaudited."""
        self.submit((CLOSE, 0, "", b"", 0))
        return self.flush()
