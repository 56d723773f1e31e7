"""Sweeps (``photometria.sweep``, ``photometria sweep``): one scene rendered for every combination
of varied values (docs/cli.md, docs/parameters.md).

``photometria sweep SCENE --vary PATH=START:STOP:COUNT --vary PATH=[a,b,c] -o DIR`` and
``photometria.sweep(scene, {PATH: values}, output=DIR)`` render frame ``NNNN`` of the
cartesian product of the varied values (the first ``--vary`` varies slowest) to
``DIR/NNNN.EXT`` and describe them in ``DIR/manifest.json``. Every frame is the base scene with
its own values, ``base.with_values(values)``, rendered as ``photometria render --set PATH=VALUE``
renders it alone, so a frame is bit-identical to that render on any engine: in this process, or
on a Dask cluster (``client=``, ``--dask``; :mod:`photometria.distributed`).

What travels to a worker is a :class:`SceneSource` (the scene file's path and the values set on
it, or a Scene built in code) and each frame's values, never built geometry: each worker loads
the scene once and keeps one render session (:class:`photometria.Renderer`) for its frames, so
consecutive frames reuse the geometry and BVH as a session does.

Each frame has a hash of everything its pixels depend on: the scene (its values and the bytes of
the files it names), the frame's values, the render settings (``threads`` left out: it does not
change a pixel), the format and the AOVs. ``resume`` skips a frame whose file is in the folder
with the manifest entry of the same hash and the same file checksum.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import json
import sys
import time
from pathlib import Path

import numpy as np

from .errors import PhotometriaError, warn
from .scene.paths import plain
from .scene_source import SceneSource, _held, _lock, _session, scene_identity  # noqa: F401 (re-exported)

__all__ = ["sweep", "parse_vary", "sweep_values", "plan_frames", "SceneSource", "Frame", "MANIFEST",
           "MAX_FRAMES"]

MANIFEST = "manifest.json"
MAX_FRAMES = 1_000_000
MAX_COUNT = 100_000
FORMATS = ("png", "exr", "pfm")
_VARY_EXPECTED = "PATH=START:STOP:COUNT or PATH=[a, b, c], e.g. lights.0.intensity=0:10:6"


# ----------------------------------------------------------------------------------------------
# --vary values

def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _linear(start, stop, count: int) -> list:
    """``count`` evenly spaced values from ``start`` to ``stop``, both included; integers stay
    integers where every value is one (``0:10:6`` gives 0, 2, 4, ...)."""
    a = np.linspace(float(start), float(stop), count)
    if isinstance(start, int) and isinstance(stop, int) and np.all(a == np.round(a)):
        return [int(x) for x in np.round(a)]
    return [float(x) for x in a]


def _range_values(text: str, path: str) -> list:
    from .scene.paths import parse_value
    parts = text.split(":")
    if len(parts) != 3:
        raise PhotometriaError(f"{path}={text!r} is neither a range nor a list", _VARY_EXPECTED, key="--vary")
    try:
        start, stop, count = (parse_value(p) for p in parts)
    except PhotometriaError:
        raise PhotometriaError(f"{path}={text!r}: START, STOP and COUNT must be TOML values", _VARY_EXPECTED,
                               key="--vary") from None
    if not (isinstance(count, int) and not isinstance(count, bool)) or not 1 <= count <= MAX_COUNT:
        raise PhotometriaError(f"{path}={text!r}: COUNT {parts[2].strip()} is not an integer in 1..{MAX_COUNT}",
                               "START:STOP:COUNT, e.g. 0:10:6", key="--vary")
    vector = isinstance(start, list) or isinstance(stop, list)
    if vector:
        if not (isinstance(start, list) and isinstance(stop, list) and len(start) == len(stop) and start
                and all(_is_number(x) for x in start + stop)):
            raise PhotometriaError(f"{path}={text!r}: START and STOP must be numbers, or vectors of one length",
                                   "e.g. lights.0.position=[-2,3,1]:[2,3,1]:5", key="--vary")
    elif not (_is_number(start) and _is_number(stop)):
        raise PhotometriaError(f"{path}={text!r}: START and STOP must be numbers", "e.g. 0:10:6 or [a, b]:[c, d]:5",
                               key="--vary")
    if count == 1 and start != stop:
        raise PhotometriaError(f"{path}={text!r}: one value cannot run from START to a different STOP",
                               "COUNT ≥ 2, or a list [v] for one value", key="--vary")
    if not vector:
        return _linear(start, stop, count)
    columns = [_linear(a, b, count) for a, b in zip(start, stop)]
    return [list(row) for row in zip(*columns)]


def parse_vary(text: str):
    """``"PATH=START:STOP:COUNT"`` or ``"PATH=[a, b, c]"`` (the ``--vary`` syntax) → (path, values).

    A range is ``COUNT`` evenly spaced values from START to STOP, ends included; START and STOP
    may be vectors of one length (``[0,1,2]:[4,1,2]:5``). A list is a TOML array of the values
    themselves: numbers, vectors (``[[1,2,3],[0,1,0]]``), strings (``["phong", "lambert"]``).
    """
    from .scene.paths import split_path
    path, sep, spec = str(text).partition("=")
    path, spec = path.strip(), spec.strip()
    if not sep or not path or not spec:
        raise PhotometriaError(f"{text!r} is not PATH=VALUES", _VARY_EXPECTED, key="--vary")
    try:
        split_path(path)
    except PhotometriaError as e:
        raise PhotometriaError(e.message, e.expected, key="--vary") from None
    return path, sweep_values(spec, path)


def sweep_values(spec, path: str = "value") -> list:
    """The values of one varied path: a list (or tuple, or array: rows for a 2-D array) of values,
    or a string in ``--vary`` syntax (``"0:10:6"``, ``"[1, 2, 4]"``)."""
    if isinstance(spec, str):
        text = spec.strip()
        if text.startswith("["):
            from .scene.paths import parse_value
            try:
                values = parse_value(text)
            except PhotometriaError:
                values = None
            if isinstance(values, list):
                return _nonempty(values, path)
        return _range_values(text, path)
    if isinstance(spec, np.ndarray):
        spec = spec.tolist()
    try:
        values = [v.tolist() if isinstance(v, np.ndarray) else v for v in spec]
    except TypeError:
        raise PhotometriaError(f"{path}: {spec!r} is not a list of values",
                               "a list of values, or a string such as \"0:10:6\"", key=path) from None
    return _nonempty(values, path)


def _nonempty(values: list, path: str) -> list:
    if not values:
        raise PhotometriaError(f"{path}: no values to vary", "at least one value, e.g. [1, 2]", key=path)
    if len(values) > MAX_COUNT:
        raise PhotometriaError(f"{path}: {len(values)} values", f"at most {MAX_COUNT}", key=path)
    return values


def frame_scene(base, values: dict, overrides: dict):
    """A frame's scene: the base with the frame's values, then the render overrides (the order of
    ``photometria render --set ... --FLAG``)."""
    scene = base.with_values(values) if values else base
    return scene.with_render(**overrides) if overrides else scene


def frame_hash(identity: str, values: dict, settings, fmt: str, aovs) -> str:
    """SHA-256 (hex) of what a frame's pixels depend on; ``threads`` left out (it changes no pixel)."""
    from .version import __version__
    render = {k: plain(v) for k, v in dataclasses.asdict(settings).items() if k != "threads"}
    payload = {"photometria": __version__, "scene": identity, "values": {k: plain(v) for k, v in values.items()},
               "render": render, "format": fmt, "aovs": list(aovs)}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclasses.dataclass(frozen=True)
class Frame:
    """One frame of a sweep: its ``index``, ``values`` (path → value), ``file`` (name in the
    output folder), ``aov_files`` (AOV name → file name) and ``hash``."""

    index: int
    values: dict
    file: str
    aov_files: dict
    hash: str


def plan_frames(base, vary: dict, overrides: dict, fmt: str, aovs=()) -> list:
    """Every combination of the varied values (the first path varies slowest), each checked on
    ``base`` (a bad path or value is a PhotometriaError before anything renders) → [Frame]."""
    from .image import aov_path
    if not vary:
        raise PhotometriaError("nothing to vary", "--vary PATH=START:STOP:COUNT (repeatable)", key="--vary")
    paths = list(vary)
    n = 1
    for p in paths:
        n *= len(vary[p])
        if n > MAX_FRAMES:
            raise PhotometriaError(f"the combinations make more than {MAX_FRAMES} frames", f"at most {MAX_FRAMES}",
                                   key="--vary")
    identity = scene_identity(base)
    digits = max(4, len(str(n - 1)))
    frames = []
    for i, combo in enumerate(itertools.product(*(vary[p] for p in paths))):
        values = {p: plain(v) for p, v in zip(paths, combo)}
        try:
            scene = frame_scene(base, values, overrides)
        except PhotometriaError as e:
            shown = ", ".join(f"{p}={json.dumps(v)}" for p, v in values.items())
            raise PhotometriaError(f"{e.message}, in frame {i} ({shown})", e.expected, file=e.file, line=e.line,
                                   key=e.key) from None
        if i == 0:
            from .aovs import check_aovs
            aovs = check_aovs(aovs, scene.render.renderer, key="--aov")
        name = f"{i:0{digits}d}.{fmt}"
        frames.append(Frame(i, values, name, {a: aov_path(Path(name), a).name for a in aovs},
                            frame_hash(identity, values, scene.render, fmt, aovs)))
    return frames


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def render_frame(source: SceneSource, frame: Frame, overrides: dict, folder: str, fmt: str, aovs=(),
                 threads=None) -> dict:
    """Render ``frame`` and write it (and its AOVs) to ``folder``, each file whole or not at all;
    returns what the manifest records of it. ``threads``: numba threads for this frame where
    ``overrides`` do not say (None: every core)."""
    with _lock:
        base, session = _session(source)
        extra = dict(overrides)
        if extra.get("threads") is None and threads is not None:
            extra["threads"] = int(threads)
        scene = frame_scene(base, frame.values, extra)
        got = frame_hash(source.key, frame.values, scene.render, fmt, aovs)
        if got != frame.hash:
            raise PhotometriaError(f"frame {frame.index} has another hash here than where it was planned",
                                   "the same photometria version on every worker", file=source.name)
        session.use_scene(scene)
        t0 = time.monotonic()
        image = session.render(aovs=aovs)
        out = Path(folder) / frame.file
        image.save(out, aovs=aovs)
        seconds = time.monotonic() - t0
    entry = {"index": frame.index, "file": frame.file, "values": frame.values, "hash": frame.hash,
             "sha256": file_sha256(out), "seconds": round(seconds, 4)}
    if frame.aov_files:
        entry["aovs"] = dict(frame.aov_files)
        entry["aov_sha256"] = {name: file_sha256(Path(folder) / f) for name, f in frame.aov_files.items()}
    return entry


# ----------------------------------------------------------------------------------------------
# The manifest

def _frame_entry(frame: Frame) -> dict:
    entry = {"index": frame.index, "file": frame.file, "values": frame.values, "hash": frame.hash}
    if frame.aov_files:
        entry["aovs"] = dict(frame.aov_files)
    return entry


def _read_manifest(folder: Path) -> dict:
    """The frames of an earlier sweep's manifest that are done, by index (empty where there is none)."""
    p = folder / MANIFEST
    if not p.is_file():
        return {}
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
        frames = doc["frames"]
        return {int(f["index"]): f for f in frames if isinstance(f, dict) and f.get("done")}
    except (OSError, ValueError, KeyError, TypeError):
        warn(f"{p}: not a sweep manifest; every frame is rendered again")
        return {}


def _still_good(entry: dict | None, frame: Frame, folder: Path) -> bool:
    """An earlier frame counts where its entry has this frame's file and hash, and the file (and its
    AOV files) are there with the checksum the manifest recorded."""
    if not entry or entry.get("file") != frame.file or entry.get("hash") != frame.hash:
        return False
    if (entry.get("aovs") or {}) != frame.aov_files:
        return False
    sums = entry.get("aov_sha256") or {}
    try:
        if file_sha256(folder / frame.file) != entry.get("sha256"):
            return False
        return all(file_sha256(folder / f) == sums.get(name) for name, f in frame.aov_files.items())
    except OSError:
        return False


class _Manifest:
    """``DIR/manifest.json``, rewritten (atomically) as frames finish: a sweep stopped at any point
    leaves a manifest that ``resume`` can trust."""

    def __init__(self, folder: Path, header: dict, frames: list):
        self.path = folder / MANIFEST
        self.header = header
        self.entries = {f.index: {**_frame_entry(f), "done": False} for f in frames}
        self.written = 0.0

    def done(self, entry: dict):
        self.entries[entry["index"]] = {**entry, "done": True}

    def document(self) -> dict:
        frames = [self.entries[i] for i in sorted(self.entries)]
        return {**self.header, "frames_done": sum(1 for f in frames if f["done"]), "frames": frames}

    def write(self, force=True):
        from .io.images import atomic_write
        now = time.monotonic()
        if not force and now - self.written < 0.5:
            return
        doc = self.document()
        frames = doc.pop("frames")
        # One line per frame: a manifest of a thousand frames stays readable (and diffable).
        lines = ",\n".join("  " + json.dumps(f, allow_nan=False, ensure_ascii=False) for f in frames)
        head = "".join(f" {json.dumps(k)}: {json.dumps(v, allow_nan=False, ensure_ascii=False)},\n"
                       for k, v in doc.items())
        text = "{\n" + head + ' "frames": [\n' + lines + "\n ]\n}\n"
        atomic_write(self.path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
        self.written = now


# ----------------------------------------------------------------------------------------------
# The sweep

def sweep(scene, vary: dict, client=None, *, output="sweep", format: str = "png", aovs=(), resume: bool = False,
          values=None, progress=None, **overrides) -> dict:
    """Render ``scene`` for every combination of ``vary`` (path → values, docs/parameters.md;
    the first path varies slowest) to ``output/NNNN.FORMAT``; returns the manifest (also written
    to ``output/manifest.json``).

    ``scene``: a :class:`Scene`, a scene file's path, or None (the demo). ``vary`` values: a list
    (``[1, 2, 4]``, ``[[1, 2, 3], [0, 1, 0]]``) or a string in ``--vary`` syntax (``"0:10:6"``).
    ``client``: None renders here; a ``distributed.Client``, ``"local"`` (a LocalCluster of this
    machine's cores) or a scheduler address (``"tcp://HOST:8786"``) renders on Dask.
    ``format`` "png" | "exr" | "pfm"; ``aovs`` AOV names written beside each frame; ``resume``
    skips frames already in ``output`` with a matching manifest entry; ``values`` are set on the
    scene before it is varied (``--set``); ``overrides`` are ``[render]`` keys (``width=320``).
    ``progress(stage, fraction)`` is told each finished frame.
    """
    if format not in FORMATS:
        from .errors import one_of
        one_of(format, FORMATS, "frame format", key="--format")
    vary = {str(p): sweep_values(v, str(p)) for p, v in dict(vary).items()}
    if isinstance(scene, (str, Path)) or scene is None:
        source, base = SceneSource.of(path=scene, values=values)
    else:
        source, base = SceneSource.of(scene=scene, values=values)
    return _run_sweep(source, base, vary, client, output, format, aovs, resume, values, progress, overrides)


def _run_sweep(source, base, vary, client, output, format, aovs, resume, values, progress, overrides) -> dict:
    from .io.images import check_writable
    overrides = {k: v for k, v in overrides.items() if v is not None}
    base.render.with_overrides(**overrides)  # an unknown key or a bad value, before any work
    frames = plan_frames(base, vary, overrides, format, aovs)
    aovs = tuple(frames[0].aov_files)

    folder = Path(output)
    if folder.exists() and not folder.is_dir():
        raise PhotometriaError("the output is not a folder", "a folder for the frames", file=folder)
    earlier = _read_manifest(folder) if resume and folder.is_dir() else {}
    kept = {f.index for f in frames if _still_good(earlier.get(f.index), f, folder)}
    if client is None or len(kept) == len(frames):
        engine = contextlib.nullcontext(None)
    else:
        from .distributed import open_client
        engine = open_client(client)
    with engine as c:  # a cluster that cannot be reached is refused before anything is written
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise PhotometriaError(f"cannot make the output folder: {e.strerror or e}", "a folder that can be written",
                                   file=folder) from None
        check_writable(folder / MANIFEST)
        from .version import __version__
        header = {"photometria": __version__, "scene": source.name, "scene_id": source.key,
                  "set": {k: plain(v) for k, v in (values or {}).items()},
                  "vary": [{"path": p, "values": [plain(v) for v in vary[p]]} for p in vary],
                  "render": {k: plain(v) for k, v in overrides.items()}, "format": format, "aovs": list(aovs),
                  "frame_count": len(frames)}
        manifest = _Manifest(folder, header, frames)
        todo = []
        for f in frames:
            if f.index in kept:
                manifest.done(earlier[f.index])
            else:
                todo.append(f)
        manifest.write()
        tick = progress or (lambda stage, fraction=None: None)
        total, done = len(frames), len(frames) - len(todo)

        def finished(entry):
            nonlocal done
            manifest.done(entry)
            manifest.write(force=False)
            done += 1
            tick(f"frame {done}/{total}", done / total)

        try:
            if c is None:
                for f in todo:
                    finished(render_frame(source, f, overrides, str(folder.absolute()), format, aovs))
            else:
                from .distributed import run_frames
                run_frames(c, source, todo, overrides, folder.absolute(), format, aovs, finished, render_frame)
        finally:
            manifest.write()
    _remove_leftovers(folder, frames)
    doc = manifest.document()
    doc["rendered"] = len(todo)
    return doc


def _remove_leftovers(folder: Path, frames) -> None:
    """Temporary files of frames whose worker died while writing them (the frame itself was
    written again elsewhere): ``.NNNN.EXT.PID.HEX.tmp`` beside the frame."""
    names = {f.file for f in frames} | {a for f in frames for a in f.aov_files.values()}
    for p in folder.glob(".*.tmp"):
        stem = p.name[1:].split(".")
        if len(stem) >= 4 and ".".join(stem[:-3]) in names:
            try:
                p.unlink()
            except OSError:
                pass


# ----------------------------------------------------------------------------------------------
# The command

def add_parser(sub) -> None:
    """Register ``photometria sweep`` on the command's subparsers."""
    from .flags import _aov_help, _float, _int
    s = sub.add_parser("sweep", help="render a scene for every combination of varied values (frames + manifest)")
    s.add_argument("scene", nargs="?", help="scene file; omitted: the built-in demo scene")
    s.add_argument("--vary", action="append", default=[], metavar="PATH=VALUES",
                   help="vary a dotted path: PATH=START:STOP:COUNT (linear, ends included) or PATH=[a,b,c] "
                        "(a TOML list); several --vary render every combination, the first slowest")
    s.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for NNNN.EXT and manifest.json")
    s.add_argument("--format", default="png", help='frame format: "png" (default) | "exr" | "pfm"')
    s.add_argument("--dask", metavar="ADDRESS", help='render on Dask: "local" (a LocalCluster here) or '
                                                      'tcp://HOST:PORT of a running scheduler')
    s.add_argument("--resume", action="store_true",
                   help="keep the frames already in DIR whose manifest entry matches; render the rest")
    s.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="values",
                   help="set a value on the scene before varying (as for render)")
    s.add_argument("--aov", action="append", default=[], metavar="NAME", help=_aov_help())
    for flag in ("--renderer", "--shading", "--model", "--normals", "--reflection", "--tonemap"):
        s.add_argument(flag)
    for flag, example in (("--width", "--width 640"), ("--height", "--height 480"), ("--spp", "--spp 64"),
                          ("--max-depth", "--max-depth 8"), ("--seed", "--seed 0"),
                          ("--sample-offset", "--sample-offset 64"), ("--samples", "--samples 4"),
                          ("--threads", "--threads 4")):
        s.add_argument(flag, type=_int(example), dest=flag[2:].replace("-", "_"))
    s.add_argument("--exposure", type=_float("--exposure -1.5"))
    s.add_argument("--no-shadows", action="store_true", dest="no_shadows")
    s.add_argument("--ground", action="store_true", help="bare mesh: add a ground plane")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary line")


def cmd_sweep(args) -> int:
    from .flags import _check_flags, _overrides
    from .scene.paths import set_error, set_values
    from .progress import Progress
    overrides = _overrides(args)
    _check_flags(overrides)
    if args.format not in FORMATS:
        from .errors import one_of
        one_of(args.format, FORMATS, "frame format", key="--format")
    vary = {}
    for text in args.vary:
        path, values = parse_vary(text)
        if path in vary:
            raise PhotometriaError(f"{path} is varied twice", "one --vary per path", key="--vary")
        vary[path] = values
    if not vary:
        raise PhotometriaError("nothing to vary", "--vary PATH=START:STOP:COUNT (repeatable)", key="--vary")
    values = set_values(args.values)
    if args.dask is not None:
        from .distributed import require_dask
        require_dask()
    # Loaded as render loads it: --ground, --width and --height shape a mesh or glTF file's scene.
    try:
        source, base = SceneSource.of(path=args.scene, values=values,
                                      options={"ground": args.ground, "width": args.width, "height": args.height})
    except PhotometriaError as e:
        if e.key is not None and any(e.key == p or e.key.startswith(p + ".") for p in values):
            raise set_error(e) from None
        raise
    progress = Progress(enabled=not args.quiet)
    t0 = time.monotonic()
    try:
        manifest = _run_sweep(source, base, vary, args.dask, args.output, args.format, args.aov, args.resume,
                              values, progress, overrides)
    except KeyboardInterrupt:
        progress.close()
        doc = _manifest_after_interrupt(Path(args.output))
        print(f"photometria: interrupted: {doc} (--resume renders the rest)", file=sys.stderr)
        return 130
    finally:
        progress.close()
    seconds = time.monotonic() - t0
    if not args.quiet:
        kept = manifest["frame_count"] - manifest["rendered"]
        print(f"photometria: wrote {manifest['rendered']} frames" + (f" ({kept} already there)" if kept else "")
              + f" and {Path(args.output) / MANIFEST} ({seconds:.2f} s)", file=sys.stderr)
    return 0


def _manifest_after_interrupt(folder: Path) -> str:
    try:
        doc = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        return f"{doc['frames_done']} of {doc['frame_count']} frames in {folder}"
    except (OSError, ValueError, KeyError):
        return f"nothing written to {folder}"
