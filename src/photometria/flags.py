"""Command-line flags that several subcommands share (``render``, ``sweep``, ...): their converters,
the ``[render]`` overrides they make and the check that names a bad flag (docs/cli.md).

Its own module, so that a subcommand's module (``sweeps``) and the command (``cli``) both use it
without importing each other.
"""

from __future__ import annotations

import argparse

from .errors import PhotometriaError


def _aov_help() -> str:
    from .aovs import aovs_of
    return ("also write OUT-stem.NAME.ext: " + " ".join(aovs_of("raster")) + " (raster); "
            + " ".join(aovs_of("path")) + " (path)")


def _int(example):
    """An integer flag's converter; ``example`` ("--spp 64") shows a good value in its error."""
    def conv(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer (expected: an integer, e.g. {example})")
    return conv


def _float(example):
    def conv(text):
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number (expected: a number, e.g. {example})")
    return conv


_OVERRIDE_KEYS = ("renderer", "shading", "model", "normals", "reflection", "width", "height", "spp",
                  "max_depth", "seed", "sample_offset", "samples", "exposure", "tonemap", "threads")


def _overrides(args) -> dict:
    out = {k: getattr(args, k) for k in _OVERRIDE_KEYS if getattr(args, k) is not None}
    if args.no_shadows:
        out["shadows"] = False
    return out


def _flag_error(e: PhotometriaError, key: str, value) -> PhotometriaError:
    """A settings error about ``key`` reworded to name its flag: "--width: 0 is out of range"."""
    flag = "--no-shadows" if key == "shadows" else "--" + key.replace("_", "-")
    expected = e.expected
    if expected and expected.startswith(f"{key} = "):  # 'renderer = "raster"' -> '--renderer raster'
        expected = f"{flag} " + expected[len(key) + 3:].replace('"', "")
    message = e.message
    for prefix in (f"{key} = {value!r} ", f'{key} = "{value}" ', f"{key} = {value} "):
        if message.startswith(prefix):
            message = f"{value} " + message[len(prefix):]
            break
    return PhotometriaError(message, expected, key=flag)


def _check_flags(overrides: dict) -> None:
    """Check the flags on their own, before any file, so that a bad value names its flag."""
    from .scene import RenderSettings
    base = RenderSettings()
    for key, value in overrides.items():
        try:
            base.with_overrides(**{key: value})
        except PhotometriaError as e:
            raise _flag_error(e, key, value) from None
