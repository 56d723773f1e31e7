"""The ``photometria`` command (SPEC §7): ``render``, ``info`` and ``--version``.

A thin layer over the library: parse flags, load, render, save. Bad input of any kind ends in
exit status 2 and one line ``photometria: error: FILE[:LINE]: what is wrong (what was expected)``
on stderr, after any warnings; exit 1 means a bug in photometria.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
import warnings
from pathlib import Path

from . import __version__
from .errors import PhotometriaError, PhotometriaWarning, did_you_mean
from .io.load import load_any



class _Parser(argparse.ArgumentParser):
    """argparse, but its errors are photometria's one-line errors (exit 2, no usage dump)."""

    def error(self, message):
        raise _argparse_error(self, message)


def _option_strings(parser) -> list:
    """Every long option of ``parser`` and its subcommands (for a did-you-mean)."""
    out = []
    for a in parser._actions:
        out += [o for o in a.option_strings if o.startswith("--")]
        if isinstance(a, argparse._SubParsersAction):
            for sub in a.choices.values():
                out += _option_strings(sub)
    return list(dict.fromkeys(out))


def _argparse_error(parser, message: str) -> PhotometriaError:
    """argparse's message, reworded as a photometria error (flag first, with a did-you-mean)."""
    help_hint = f"see {parser.prog} --help"
    m = re.match(r"unrecognized arguments: (.*)$", message)
    if m:
        words = m.group(1).split()
        first = words[0]
        if first.startswith("-"):
            hint = did_you_mean(first.split("=")[0], _option_strings(parser))
            return PhotometriaError(f"unknown option {first!r}" + (f", {hint}" if hint else ""), help_hint)
        return PhotometriaError(f"unexpected argument {first!r}" + (" (and more)" if len(words) > 1 else ""),
                                f"one SCENE; {help_hint}")
    m = re.match(r"argument (\S+?): (.*)$", message)
    if m:
        flags, rest = m.group(1), m.group(2)
        flag = flags.split("/")[-1]
        if flag == "command":
            c = re.match(r"invalid choice: '([^']*)'", rest)
            if c:
                hint = did_you_mean(c.group(1), ("render", "info"))
                return PhotometriaError(f"unknown command {c.group(1)!r}" + (f", {hint}" if hint else ""),
                                        "render, info or --version")
        if rest.startswith(flag + " "):
            # Our own type converters already name the flag: "--width 'abc' is not an integer".
            expected = "an integer" if rest.endswith("not an integer") else "a number"
            return PhotometriaError(rest, expected)
        if rest.startswith("expected one argument"):
            return PhotometriaError(f"{flag} needs a value", help_hint)
        return PhotometriaError(f"{flag}: {rest}", help_hint)
    return PhotometriaError(message, help_hint)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="photometria", description="Render illumination and shading: Lambert to Kajiya.")
    p.add_argument("--version", action="version", version=f"photometria {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    r = sub.add_parser("render", help="render a scene (.toml), a glTF file, a mesh, or the built-in demo")
    r.add_argument("scene", nargs="?", help="scene file; omitted: the built-in demo scene")
    r.add_argument("-o", "--output", help="output file .png | .exr | .pfm (default: SCENE-NAME.png here)")
    r.add_argument("--renderer", help='"raster" | "path"')
    r.add_argument("--shading", help='"flat" | "gouraud" | "phong"')
    r.add_argument("--model", help='override every material\'s model: "lambert" | "phong" | "blinn-phong"')
    r.add_argument("--normals", help='override every object\'s normals: "face" | "vertex" | "auto"')
    r.add_argument("--reflection", help='"classic" | "normalized"')
    r.add_argument("--width", type=_int("--width"))
    r.add_argument("--height", type=_int("--height"))
    r.add_argument("--spp", type=_int("--spp"), help="path tracer samples per pixel")
    r.add_argument("--max-depth", type=_int("--max-depth"), dest="max_depth")
    r.add_argument("--seed", type=_int("--seed"))
    r.add_argument("--samples", type=_int("--samples"), help="raster samples per pixel")
    r.add_argument("--no-shadows", action="store_true", dest="no_shadows")
    r.add_argument("--exposure", type=_float("--exposure"), help="EV, PNG only")
    r.add_argument("--tonemap", help='"clamp" | "reinhard" | "aces" (PNG only)')
    r.add_argument("--aov", action="append", default=[], metavar="NAME", help=_aov_help())
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="values",
                   help="set a scene value by its dotted path, in TOML syntax, e.g. --set materials.jade.p=40 "
                        "--set lights.0.position=[1,2,3] (repeatable; after the file, before the other flags)")
    r.add_argument("--threads", type=_int("--threads"))
    r.add_argument("--ground", action="store_true", help="bare mesh: add a ground plane")
    r.add_argument("--checkpoint", type=_float("--checkpoint"), metavar="SECONDS",
                   help="path tracer: write the image so far every SECONDS (Ctrl-C also writes it)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary line")

    i = sub.add_parser("info", help="validate a scene and summarize it")
    i.add_argument("scene", nargs="?", help="scene file; omitted: the built-in demo scene")

    from .viewer.command import add_parser as add_view_parser
    add_view_parser(sub)
    return p


def _aov_help() -> str:
    from .aovs import aovs_of
    return ("also write OUT-stem.NAME.ext: " + " ".join(aovs_of("raster")) + " (raster); "
            + " ".join(aovs_of("path")) + " (path)")


def _int(flag):
    def conv(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} {text!r} is not an integer")
    return conv


def _float(flag):
    def conv(text):
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} {text!r} is not a number")
    return conv


_OVERRIDE_KEYS = ("renderer", "shading", "model", "normals", "reflection", "width", "height", "spp",
                  "max_depth", "seed", "samples", "exposure", "tonemap", "threads")


def _overrides(args) -> dict:
    out = {k: getattr(args, k) for k in _OVERRIDE_KEYS if getattr(args, k) is not None}
    if args.no_shadows:
        out["shadows"] = False
    return out


def _flag_error(e: PhotometriaError, key: str, value) -> PhotometriaError:
    """A settings error about ``key`` reworded to name its flag: "--width 0 is out of range"."""
    flag = "--no-shadows" if key == "shadows" else "--" + key.replace("_", "-")
    expected = e.expected
    if expected and expected.startswith(f"{key} = "):  # 'renderer = "raster"' -> '--renderer raster'
        expected = f"{flag} " + expected[len(key) + 3:].replace('"', "")
    for prefix in (f"{key} = {value!r} ", f'{key} = "{value}" ', f"{key} = {value} "):
        if e.message.startswith(prefix):
            return PhotometriaError(f"{flag} {value} " + e.message[len(prefix):], expected)
    return PhotometriaError(f"{flag}: {e.message}", expected)


def _check_flags(overrides: dict) -> None:
    """Check the flags on their own, before any file, so that a bad value names its flag."""
    from .scene import RenderSettings
    base = RenderSettings()
    for key, value in overrides.items():
        try:
            base.with_overrides(**{key: value})
        except PhotometriaError as e:
            raise _flag_error(e, key, value) from None


def _output_path(args) -> Path:
    from .image import FORMATS
    default_name = "demo" if args.scene is None else Path(args.scene).stem
    text = args.output if args.output is not None else f"{default_name}.png"
    out = Path(text)
    if text.strip() == "":
        raise PhotometriaError("-o: the output file name is empty", "a file name ending in .png, .exr or .pfm")
    if out.is_dir() or text.endswith("/"):
        raise PhotometriaError("the output is a folder", "a file name ending in .png, .exr or .pfm", file=text)
    if out.suffix.lower() not in FORMATS:
        raise PhotometriaError(f"unknown output format {out.suffix or '(no extension)'!r}",
                               ".png, .exr or .pfm", file=out)
    return out


def cmd_render(args) -> int:
    from .image import aov_path
    from .io.images import check_writable
    from .progress import Progress
    from .aovs import check_aovs
    from .rendering import render
    from .scene.paths import parse_assignment

    overrides = _overrides(args)
    _check_flags(overrides)
    values = dict(parse_assignment(text) for text in args.values)
    # Refuse an unknown AOV or an unwritable output before loading or rendering anything.
    out = _output_path(args)
    aovs = list(check_aovs(args.aov, key="--aov"))
    check_writable(out)
    for name in aovs:
        check_writable(aov_path(out, name))

    scene = load_any(args.scene, ground=args.ground, width=args.width, height=args.height)
    if values:
        scene = scene.with_values(values)
    scene = scene.with_render(**overrides)
    progress = Progress(stages=("rasterize", "shading points", "shadows", "shade", "resolve"),
                        enabled=not args.quiet)
    t0 = time.monotonic()
    try:
        check_aovs(aovs, scene.render.renderer, key="--aov")
        checkpoint = None
        if args.checkpoint is not None:
            if not (args.checkpoint > 0 and args.checkpoint < 1e9):
                raise PhotometriaError(f"--checkpoint {args.checkpoint:g} is out of range", "a number of seconds > 0")
            checkpoint = (args.checkpoint, lambda img, spp: img.save(out, aovs=args.aov))
        image = render(scene, progress=progress, aovs=aovs, checkpoint=checkpoint)
    except PhotometriaError as e:
        # A setting the flags chose but this version cannot do (e.g. --renderer path): name the flag.
        key = (e.key or "").removeprefix("render.")
        if key in overrides and key != "":
            raise _flag_error(e, key, overrides[key]) from None
        raise
    finally:
        progress.close()
    seconds = time.monotonic() - t0
    written = image.save(out, aovs=aovs)
    if not args.quiet:
        print(f"photometria: wrote {', '.join(str(p) for p in written)} "
              f"({image.width}×{image.height}, {seconds:.2f} s)", file=sys.stderr)
    return 0


def cmd_info(args) -> int:
    from .info import summarize
    scene = load_any(args.scene)
    print(summarize(scene, name="built-in demo scene" if args.scene is None else None))
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, PhotometriaWarning):
        print(f"photometria: warning: {message}", file=sys.stderr)
    else:
        print(warnings.formatwarning(message, category, filename, lineno, line), file=sys.stderr, end="")


def main(argv=None) -> int:
    for stream in (sys.stdout, sys.stderr):
        # A summary with "×" or "°" must not crash on an ASCII-only terminal.
        if hasattr(stream, "reconfigure"):
            try:
                stream.reconfigure(errors="backslashreplace")
            except (ValueError, OSError):
                pass
    parser = build_parser()
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        warnings.simplefilter("always", PhotometriaWarning)
        try:
            args = parser.parse_args(argv)
            if args.command is None:
                parser.print_usage(sys.stderr)
                raise PhotometriaError("no command given", "render [SCENE], info [SCENE] or --version")
            if args.command == "render":
                return cmd_render(args)
            if args.command == "view":
                from .viewer.command import cmd_view
                return cmd_view(args)
            return cmd_info(args)
        except PhotometriaError as e:
            print(f"photometria: error: {e}", file=sys.stderr)
            return 2
        except MemoryError:
            print("photometria: error: out of memory (a smaller --width/--height or --samples)", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("photometria: error: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            # stdout went away (e.g. "photometria info | head -1"): stop quietly, without the
            # interpreter's own complaint when it flushes stdout at exit.
            try:
                import os
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            except (OSError, ValueError, AttributeError):
                pass
            return 1


if __name__ == "__main__":
    sys.exit(main())
