"""A progress bar on stderr for renders longer than about a second (only on a terminal)."""

from __future__ import annotations

import sys
import time


class Progress:
    """Call with a stage name as work advances; ``fraction`` in [0, 1] if known.

    Nothing is printed during the first ``delay`` seconds, so quick renders stay silent; nothing at
    all when stderr is not a terminal or when ``enabled`` is false (``--quiet``).
    """

    def __init__(self, stages=(), enabled=True, delay=1.0, stream=None):
        self.stream = stream or sys.stderr
        self.enabled = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.stages = list(stages)
        self.done = 0
        self.delay = delay
        self.start = time.monotonic()
        self.shown = False

    def __call__(self, stage: str, fraction: float | None = None):
        if fraction is None:
            self.done += 1
            fraction = self.done / max(len(self.stages), 1)
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.start
        if elapsed < self.delay:
            return
        fraction = min(max(fraction, 0.0), 1.0)
        width = 30
        filled = int(round(width * fraction))
        eta = ""
        if 0.0 < fraction < 1.0:
            eta = f", {elapsed * (1.0 - fraction) / fraction:.0f} s left"
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(f"\r[{bar}] {100 * fraction:3.0f}% {stage} ({elapsed:.1f} s{eta})\x1b[K")
        self.stream.flush()
        self.shown = True

    def close(self):
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False
