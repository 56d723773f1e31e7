"""A progress bar on stderr for renders longer than about a second (only on a terminal, docs/cli.md)."""

from __future__ import annotations

import sys
import time


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):  # no isatty, or a closed stream
        return False


class Progress:
    """Call with a stage name as work advances; ``fraction`` in [0, 1] if known.

    A call without ``fraction`` says that the stage ``stage`` has just finished: the bar then
    advances by one of ``stages`` and names the next stage, the one now running. A call with
    ``fraction`` (e.g. the path tracer's share of samples done) sets the bar to it and names
    ``stage``; only then is a time left estimated, since the stages of a render take very
    different times.

    Nothing is printed during the first ``delay`` seconds, so quick renders stay silent; nothing at
    all when the stream is not a terminal or when ``enabled`` is false (``--quiet``). :meth:`close`
    erases the bar, so that what is printed next (the summary, or an error) starts a clean line.
    """

    WIDTH = 30

    def __init__(self, stages=(), enabled=True, delay=1.0, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = bool(enabled) and _is_terminal(self.stream)
        self.stages = list(stages)
        self.done = 0
        self.delay = delay
        self.start = time.monotonic()
        self.shown = False

    def __call__(self, stage: str, fraction: float | None = None):
        estimate = fraction is not None
        if fraction is None:
            self.done += 1
            fraction = self.done / max(len(self.stages), 1)
            if self.stages:
                stage = self.stages[self.done] if self.done < len(self.stages) else "done"
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.start
        if elapsed < self.delay:
            return
        try:
            fraction = min(max(float(fraction), 0.0), 1.0)
        except (TypeError, ValueError):
            return
        if fraction != fraction:  # NaN
            return
        filled = int(round(self.WIDTH * fraction))
        eta = ""
        if estimate and 0.0 < fraction < 1.0:
            eta = f", {elapsed * (1.0 - fraction) / fraction:.0f} s left"
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        try:
            self.stream.write(f"\r[{bar}] {100 * fraction:3.0f}% {stage} ({elapsed:.1f} s{eta})\x1b[K")
            self.stream.flush()
        except (OSError, ValueError):
            self.enabled = False  # the terminal went away: carry on rendering, silently
            return
        self.shown = True

    def close(self):
        """Erase the bar (if one was drawn)."""
        if self.shown:
            self.shown = False
            try:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
            except (OSError, ValueError):
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
