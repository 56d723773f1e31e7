"""The ``photometria`` command (docs/cli.md): ``render``, ``info`` and ``--version``.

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

from .version import __version__
from .errors import PhotometriaError, PhotometriaWarning, did_you_mean, error_line, warning_line
from .flags import _OVERRIDE_KEYS, _aov_help, _check_flags, _flag_error, _float, _int, _overrides  # noqa: F401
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


def _commands(parser) -> list:
    """The subcommands' names (other modules register theirs too)."""
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            return list(a.choices)
    return []


def _commands_expected(parser) -> str:
    """"render, info, ... or --version"."""
    return ", ".join(_commands(parser)) + " or --version"


def _argparse_error(parser, message: str) -> PhotometriaError:
    """argparse's message, reworded as a photometria error in the one shape of every flag error,
    ``--flag: what is wrong (what was expected)``, with a did-you-mean."""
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
                hint = did_you_mean(c.group(1), _commands(parser))
                return PhotometriaError(f"unknown command {c.group(1)!r}" + (f", {hint}" if hint else ""),
                                        _commands_expected(parser))
        m = re.match(r"(.*) \(expected: (.*)\)$", rest)
        if m:  # our own type converters: "'abc' is not an integer (expected: an integer, e.g. --width 640)"
            return PhotometriaError(m.group(1), m.group(2), key=flag)
        if rest.startswith("expected one argument"):
            return PhotometriaError("no value given", f"{flag} VALUE; {help_hint}", key=flag)
        return PhotometriaError(rest, help_hint, key=flag)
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
    r.add_argument("--width", type=_int("--width 640"))
    r.add_argument("--height", type=_int("--height 480"))
    r.add_argument("--spp", type=_int("--spp 64"), help="path tracer samples per pixel")
    r.add_argument("--max-depth", type=_int("--max-depth 8"), dest="max_depth")
    r.add_argument("--seed", type=_int("--seed 0"))
    r.add_argument("--sample-offset", type=_int("--sample-offset 64"), dest="sample_offset",
                   help="path tracer: render samples K .. K+spp-1 (a pass to merge)")
    r.add_argument("--samples", type=_int("--samples 4"), help="raster samples per pixel")
    r.add_argument("--no-shadows", action="store_true", dest="no_shadows")
    r.add_argument("--exposure", type=_float("--exposure -1.5"), help="EV, PNG only")
    r.add_argument("--tonemap", help='"clamp" | "reinhard" | "aces" (PNG only)')
    r.add_argument("--aov", action="append", default=[], metavar="NAME", help=_aov_help())
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="values",
                   help="set a scene value by its dotted path, in TOML syntax, e.g. --set materials.jade.p=40 "
                        "--set lights.0.position=[1,2,3] (repeatable; after the file, before the other flags)")
    r.add_argument("--threads", type=_int("--threads 4"))
    r.add_argument("--ground", action="store_true", help="bare mesh: add a ground plane")
    r.add_argument("--checkpoint", type=_float("--checkpoint 60"), metavar="SECONDS",
                   help="path tracer: write the image so far every SECONDS (Ctrl-C also writes it)")
    r.add_argument("--dask", metavar="ADDRESS", help='path tracer: split the samples into passes on Dask, '
                                                      '"local" (a LocalCluster here) or tcp://HOST:PORT, and merge them')
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary line")

    i = sub.add_parser("info", help="validate a scene and summarize it")
    i.add_argument("scene", nargs="?", help="scene file; omitted: the built-in demo scene")

    from .viewer.command import add_parser as add_view_parser
    add_view_parser(sub)
    from .passes import add_parser as add_merge_parser
    add_merge_parser(sub)
    from .figures.command import add_parser as add_figures_parser
    add_figures_parser(sub)
    from .sweeps import add_parser as add_sweep_parser
    add_sweep_parser(sub)
    return p


def _output_path(args) -> Path:
    from .image import FORMATS
    default_name = "demo" if args.scene is None else Path(args.scene).stem
    text = args.output if args.output is not None else f"{default_name}.png"
    out = Path(text)
    if text.strip() == "":
        raise PhotometriaError("the output file name is empty", "a file name ending in .png, .exr or .pfm", key="-o")
    if out.is_dir() or text.endswith("/"):
        raise PhotometriaError("the output is a folder", "a file name ending in .png, .exr or .pfm", file=text)
    if out.suffix.lower() not in FORMATS:
        raise PhotometriaError(f"unknown output format {out.suffix or '(no extension)'!r}",
                               ".png, .exr or .pfm", file=out)
    return out


def cmd_render(args) -> int:
    from .scene.paths import set_error, set_values
    from .image import aov_path
    from .io.images import check_writable
    from .progress import Progress
    from .aovs import check_aovs
    from .rendering import render

    overrides = _overrides(args)
    _check_flags(overrides)
    values = set_values(args.values)
    # Refuse an unknown AOV or an unwritable output before loading or rendering anything.
    out = _output_path(args)
    aovs = list(check_aovs(args.aov, key="--aov"))
    check_writable(out)
    for name in aovs:
        check_writable(aov_path(out, name))

    scene = load_any(args.scene, ground=args.ground, width=args.width, height=args.height)
    if values:
        try:
            scene = scene.with_values(values)
        except PhotometriaError as e:
            raise set_error(e) from None
    scene = scene.with_render(**overrides)
    progress = Progress(stages=("rasterize", "shading points", "shadows", "shade", "resolve"),
                        enabled=not args.quiet)
    t0 = time.monotonic()
    try:
        check_aovs(aovs, scene.render.renderer, key="--aov")
        checkpoint = None
        if args.checkpoint is not None:
            if not (args.checkpoint > 0 and args.checkpoint < 1e9):
                raise PhotometriaError(f"{args.checkpoint:g} is out of range", "a number of seconds > 0",
                                       key="--checkpoint")
            checkpoint = (args.checkpoint, lambda img, spp: img.save(out, aovs=aovs))
        with warnings.catch_warnings():
            # An interrupted render is reported below, with the file it wrote.
            warnings.filterwarnings("ignore", "render interrupted", PhotometriaWarning)
            if args.dask is not None:
                from .distributed import render_split_cli
                image = render_split_cli(args, scene, values, aovs, progress)
            else:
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
    files = ", ".join(str(p) for p in written)
    if getattr(image, "interrupted", False):
        # Ctrl-C in the path tracer: the finished samples are written, and said to be partial.
        print(f"photometria: interrupted: wrote {files} with {image.spp} of {scene.render.spp} samples per pixel "
              f"({image.width}×{image.height}, {seconds:.2f} s)", file=sys.stderr)
        return 130
    if not args.quiet:
        print(f"photometria: wrote {files} ({image.width}×{image.height}, {seconds:.2f} s)", file=sys.stderr)
    return 0


def cmd_info(args) -> int:
    from .info import summarize
    scene = load_any(args.scene)
    print(summarize(scene, name="built-in demo scene" if args.scene is None else None))
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, PhotometriaWarning):
        print(warning_line(message), file=sys.stderr)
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
    args = None
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        warnings.simplefilter("always", PhotometriaWarning)
        try:
            args = parser.parse_args(argv)
            if args.command is None:
                raise PhotometriaError("no command given", f"{_commands_expected(parser)}; "
                                       "see photometria --help")
            if args.command == "render":
                return cmd_render(args)
            if args.command == "view":
                from .viewer.command import cmd_view
                return cmd_view(args)
            if args.command == "sweep":
                from .sweeps import cmd_sweep
                return cmd_sweep(args)
            if args.command == "merge":
                from .passes import cmd_merge
                return cmd_merge(args)
            if args.command == "figures":
                from .figures.command import run as cmd_figures
                return cmd_figures(args)
            return cmd_info(args)
        except PhotometriaError as e:
            print(error_line(e), file=sys.stderr)
            return 2
        except MemoryError:
            scene = getattr(args, "scene", None)
            print(error_line(PhotometriaError(
                "out of memory", "a smaller --width/--height, --samples or mesh",
                file=scene if scene is not None else "built-in demo scene")), file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("photometria: interrupted: nothing written", file=sys.stderr)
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
