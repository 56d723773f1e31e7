"""A progress bar on stderr for renders longer than about a second (only on a terminal, docs/cli.md)."""

from __future__ import annotations

import sys
import threading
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

    While a kernel is being compiled (the first use of a feature after installing: numba keeps
    the machine code in its cache afterwards), the line says so and names the kernel, since the
    bar itself cannot move then.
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
        self.stage = self.stages[0] if self.stages else ""
        self.fraction = 0.0
        self._compiling = []
        self._lock = threading.Lock()
        self._listener = _CompileListener(self) if self.enabled else None

    def __call__(self, stage: str, fraction: float | None = None):
        estimate = fraction is not None
        if fraction is None:
            self.done += 1
            fraction = self.done / max(len(self.stages), 1)
            if self.stages:
                stage = self.stages[self.done] if self.done < len(self.stages) else "done"
        if not self.enabled:
            return
        try:
            fraction = min(max(float(fraction), 0.0), 1.0)
        except (TypeError, ValueError):
            return
        if fraction != fraction:  # NaN
            return
        self.stage, self.fraction = stage, fraction
        if self._compiling:
            stage = f"compiling {self._compiling[-1]}… (first use only)"
        elif time.monotonic() - self.start < self.delay:
            return
        self._draw(stage, fraction, estimate)

    def _draw(self, stage, fraction, estimate=False):
        elapsed = time.monotonic() - self.start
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

    def compiling(self, name: str, started: bool):
        """A kernel's compilation starts or ends (called by numba's event hook, from any thread)."""
        with self._lock:
            if started:
                self._compiling.append(name)
            elif name in self._compiling:
                self._compiling.remove(name)
            if not self.enabled:
                return
            if self._compiling:
                self._draw(f"compiling {self._compiling[-1]}… (first use only)", self.fraction)
            elif self.shown:
                self._draw(self.stage, self.fraction)

    def close(self):
        """Erase the bar (if one was drawn)."""
        if self._listener is not None:
            self._listener.remove()
            self._listener = None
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


class _CompileListener:
    """Tells a Progress when numba starts and ends compiling one of photometria's kernels."""

    def __init__(self, progress):
        try:
            from numba.core import event
        except ImportError:  # an older or newer numba without the event API: no notice
            self._event = None
            return
        self._event = event
        progress_ref = progress

        class Listener(event.Listener):
            def on_start(self, ev):
                name = _kernel_name(ev)
                if name:
                    progress_ref.compiling(name, True)

            def on_end(self, ev):
                name = _kernel_name(ev)
                if name:
                    progress_ref.compiling(name, False)

        self._listener = Listener()
        event.register("numba:compile", self._listener)

    def remove(self):
        if self._event is not None:
            try:
                self._event.unregister("numba:compile", self._listener)
            except (ValueError, KeyError):
                pass
            self._event = None


def _kernel_name(ev) -> str:
    """'raster.phong.shade_phong_rows' for a photometria kernel; '' for numba's own helpers."""
    data = ev.data if isinstance(getattr(ev, "data", None), dict) else {}
    func = getattr(data.get("dispatcher"), "py_func", None)
    module = getattr(func, "__module__", "") or ""
    if not module.startswith("photometria."):
        return ""
    return f"{module.removeprefix('photometria.')}.{func.__name__}"
