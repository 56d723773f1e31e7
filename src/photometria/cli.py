"""The ``photometria`` command (SPEC §7): ``render``, ``info`` and ``--version``.

A thin layer over the library: parse flags, load, render, save. Bad input of any kind ends in
exit status 2 and one line ``photometria: error: FILE[:LINE]: what is wrong (what was expected)``
on stderr, after any warnings; exit 1 means a bug in photometria.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

from . import __version__
from .errors import PhotometriaError, PhotometriaWarning

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off")
GLTF_SUFFIXES = (".gltf", ".glb")


class _Parser(argparse.ArgumentParser):
    """argparse, but its errors are photometria's one-line errors (exit 2, no usage dump)."""

    def error(self, message):
        raise PhotometriaError(message, "see photometria --help")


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
    r.add_argument("--aov", action="append", default=[], metavar="NAME",
                   help="also write OUT-stem.NAME.ext: ambient diffuse specular normal depth albedo illuminance")
    r.add_argument("--threads", type=_int("--threads"))
    r.add_argument("--ground", action="store_true", help="bare mesh: add a ground plane")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary line")

    i = sub.add_parser("info", help="validate a scene and summarize it")
    i.add_argument("scene", nargs="?", help="scene file; omitted: the built-in demo scene")
    return p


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


def load_any(path, ground=False, width=None, height=None):
    """The scene a command-line SCENE names: TOML, glTF, a bare mesh, or the demo when None."""
    from .demo import demo_scene
    if path is None:
        return demo_scene()
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".toml":
        from .io.scene_toml import load_scene
        return load_scene(p)
    if suffix in GLTF_SUFFIXES or suffix in MESH_SUFFIXES:
        if not p.is_file():
            raise PhotometriaError("no such file", "an existing scene or mesh file", file=p)
        from .io.bare_mesh import mesh_scene
        return mesh_scene(p, ground=ground, width=width, height=height)
    if not p.exists():
        raise PhotometriaError("no such file", "an existing .toml, .gltf, .glb, .obj, .ply or .stl file", file=p)
    raise PhotometriaError(f"unknown scene format {p.suffix or '(no extension)'!r}",
                           ".toml, .gltf, .glb, .obj, .ply or .stl", file=p)


def _overrides(args) -> dict:
    keys = ("renderer", "shading", "model", "normals", "reflection", "width", "height", "spp", "max_depth",
            "seed", "samples", "exposure", "tonemap", "threads")
    out = {k: getattr(args, k) for k in keys if getattr(args, k) is not None}
    if args.no_shadows:
        out["shadows"] = False
    return out


def cmd_render(args) -> int:
    from .image import FORMATS, aov_path
    from .io.images import check_writable
    from .progress import Progress
    from .errors import one_of
    from .render import AOV_NAMES, render
    from .scene import RenderSettings

    overrides = _overrides(args)
    try:
        # Check the flags on their own first, so a bad value names the flag, not a file.
        RenderSettings().with_overrides(**overrides)
    except PhotometriaError as e:
        flag = "--" + (e.key or "").split(".")[-1].replace("_", "-")
        raise PhotometriaError(f"{flag}: {e.message}", e.expected)
    scene = load_any(args.scene, ground=args.ground, width=args.width, height=args.height)
    scene = scene.with_render(**overrides)
    default_name = "demo" if args.scene is None else Path(args.scene).stem
    out = Path(args.output or f"{default_name}.png")
    if out.suffix.lower() not in FORMATS:
        raise PhotometriaError(f"unknown output format {out.suffix or '(no extension)'!r}", ".png, .exr or .pfm", file=out)
    # Refuse an unknown AOV or an unwritable output before spending time on the render.
    for name in args.aov:
        one_of(name, AOV_NAMES, "aov", key="--aov")
    check_writable(out)
    for name in args.aov:
        check_writable(aov_path(out, name))
    progress = Progress(stages=("rasterize", "shading points", "shadows", "shade", "resolve"), enabled=not args.quiet)
    t0 = time.monotonic()
    try:
        image = render(scene, progress=progress)
    finally:
        progress.close()
    seconds = time.monotonic() - t0
    written = image.save(out, aovs=args.aov)
    if not args.quiet:
        print(f"photometria: wrote {', '.join(str(p) for p in written)} "
              f"({image.width}×{image.height}, {seconds:.2f} s)", file=sys.stderr)
    return 0


def cmd_info(args) -> int:
    from .info import summarize
    scene = load_any(args.scene)
    print(summarize(scene))
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, PhotometriaWarning):
        print(f"photometria: warning: {message}", file=sys.stderr)
    else:
        print(warnings.formatwarning(message, category, filename, lineno, line), file=sys.stderr, end="")


def main(argv=None) -> int:
    warnings.showwarning = _show_warning
    warnings.simplefilter("always", PhotometriaWarning)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help(sys.stderr)
            return 2
        if args.command == "render":
            return cmd_render(args)
        return cmd_info(args)
    except PhotometriaError as e:
        print(f"photometria: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("photometria: error: interrupted", file=sys.stderr)
        return 130
    except (BrokenPipeError,):
        return 1


if __name__ == "__main__":
    sys.exit(main())
