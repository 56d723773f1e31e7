"""The one exception type of photometria, and its warnings.

Every check of bad input (SPEC §9) raises :class:`PhotometriaError`. It carries the file, the line
and the key where the problem is, so that the command line can print the one-line message of
SPEC §7: ``photometria: error: FILE[:LINE]: what is wrong (what was expected)``.
"""

from __future__ import annotations

import difflib
import os
import sys
import warnings


class PhotometriaError(ValueError):
    """Bad input: a scene, a mesh, an option or an output path that cannot be used.

    ``message`` says what is wrong, ``expected`` what was expected; ``file``, ``line`` and ``key``
    locate it (each may be unknown, e.g. for a scene built in Python).
    """

    def __init__(self, message: str, expected: str | None = None, *, file=None, line=None, key=None):
        super().__init__(message)
        self.message = message
        self.expected = expected
        self.file = None if file is None else str(file)
        self.line = line
        self.key = key

    def located(self, file=None, line=None, key_prefix: str | None = None) -> "PhotometriaError":
        """Fill in the location where it is still unknown (returns self)."""
        if self.file is None and file is not None:
            self.file = str(file)
        if self.line is None and line is not None:
            self.line = line
        if key_prefix and self.key and not (self.key == key_prefix or self.key.startswith(key_prefix + ".")):
            bare, self.key = self.key, f"{key_prefix}.{self.key}"
            # "intensity = -1 is out of range" reads "lights[2].intensity = -1 ..." once located,
            # rather than repeating the key in front of it.
            if self.message.startswith(bare + " "):
                self.message = self.key + self.message[len(bare):]
        elif key_prefix and not self.key:
            self.key = key_prefix
        return self

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file + (f":{self.line}" if self.line is not None else "") + ": "
        what = self.message
        if self.key and not what.startswith(self.key):
            what = f"{self.key}: {what}"
        tail = f" ({self.expected})" if self.expected else ""
        # One line, always: a message may quote user text containing newlines.
        return (where + what + tail).replace("\n", " ")


class PhotometriaWarning(UserWarning):
    """Input that works but is probably not what was meant (e.g. kd + ks > 1 when normalized)."""


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def _outside_stacklevel() -> int:
    """The ``stacklevel`` of the first frame outside photometria, counted from :func:`warn`'s
    call of ``warnings.warn``: a warning should point at the user's line that caused it, however
    deep inside the package it was found."""
    frame, level = sys._getframe(2), 2
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame, level = frame.f_back, level + 1
    return level


def warn(message: str) -> None:
    """Warn (PhotometriaWarning) at the caller's line outside photometria."""
    warnings.warn(message, PhotometriaWarning, stacklevel=_outside_stacklevel())


def error_line(error) -> str:
    """The one line printed for bad input: ``photometria: error: FILE[:LINE]: what is wrong (what
    was expected)``. Every command prints its errors through this."""
    return f"photometria: error: {error}".replace("\n", " ")


def warning_line(message) -> str:
    """The one line printed for a warning: ``photometria: warning: ...``."""
    return f"photometria: warning: {message}".replace("\n", " ")


def did_you_mean(word: str, choices) -> str:
    """' (did you mean "x"?)'-style hint, or '' when nothing is close."""
    word, choices = str(word), [str(c) for c in choices]
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    if not close:
        # Abbreviations ("ortho") and a different case ("Phong") are too short or too far for difflib.
        close = [c for c in choices if c.lower() == word.lower()] or \
                [c for c in choices if len(word) >= 3 and c.lower().startswith(word.lower())][:1]
    return f'did you mean "{close[0]}"?' if close else ""


def one_of(word, choices, what: str, key: str | None = None):
    """Return word if it is one of choices, else raise an error with a did-you-mean."""
    if word in choices:
        return word
    hint = did_you_mean(word, choices)
    listed = " | ".join(f'"{c}"' for c in choices)
    raise PhotometriaError(
        f"unknown {what} {word!r}" + (f", {hint}" if hint else ""), f"one of {listed}", key=key
    )
