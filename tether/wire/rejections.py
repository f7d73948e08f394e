"""Counting of dropped messages: a malformed message is counted, logged and dropped."""

from __future__ import annotations

import logging
from collections import Counter

from tether.errors import WireError


class Rejections:
    """Counts rejected messages per reason; logs the first few of each and then every 1000th."""

    def __init__(self, logger: logging.Logger, first: int = 20):
        self.counts: Counter = Counter()
        self.logger, self.first = logger, first

    def add(self, error: WireError) -> None:
        self.counts[error.reason] += 1
        n = self.counts[error.reason]
        if n <= self.first or n % 1000 == 0:
            self.logger.warning("dropped message #%d of reason %s: %s", n, error.reason, error)

    @property
    def total(self) -> int:
        return sum(self.counts.values())
