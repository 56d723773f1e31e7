"""Passes of a path-traced image: what an EXR pass records, and ``photometria merge`` (docs/passes.md).

Sample j of pixel p depends only on (seed, p, j), so a long render can be cut into passes of
sample ranges (``--spp N --sample-offset K`` renders samples K … K + N − 1), rendered at different
times or on different machines, and merged afterwards. Each pass's EXR header records

* ``photometria:spp`` — samples per pixel in the pass (int);
* ``photometria:sample_offset`` — its first sample index (int);
* ``photometria:seed`` — the seed (decimal string: seeds go beyond EXR's 32-bit ints);
* ``photometria:scene`` — a SHA-256 of the compiled scene (geometry, materials, lights, camera)
  and of the render settings, the pass keys (``spp``, ``sample_offset``, ``threads``), the
  PNG-only keys (``exposure``, ``tonemap``) and the seed (its own attribute) left out: passes
  that may be merged have the same one;
* ``photometria:sample_ranges`` — the half-open sample ranges ``"0-16,48-64"`` it holds (a merge
  of passes that leave a gap is not one range).

Merging averages by spp: ``mean = Σ n_i·m_i / Σ n_i``. The ``variance`` AOV (variance of each
pixel's mean, from the sample variance) combines exactly: with n_i samples of mean m_i and
sample variance s_i² = n_i·v_i per pass, the pooled sum of squared deviations is
``Σ (n_i − 1)·s_i² + n_i·(m_i − m)²`` (Chan, Golub & LeVeque 1979), divided by (N − 1)·N for
the variance of the merged mean. ``normal`` and ``albedo`` (per-sample means) average by spp.
``depth`` (a mean over the samples that hit, whose count the file does not hold) is not merged.
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np

from .errors import PhotometriaError, warn

PASS_KEYS = ("spp", "sample_offset", "threads")      # what differs between passes of one render
OUTPUT_KEYS = ("exposure", "tonemap")                # what shapes a PNG only
A_SPP = "photometria:spp"
A_OFFSET = "photometria:sample_offset"
A_SEED = "photometria:seed"
A_SCENE = "photometria:scene"
A_RANGES = "photometria:sample_ranges"
MERGED_AOVS = ("variance", "normal", "albedo")

_CS_ARRAYS = ("positions", "normals", "faces", "face_normals", "tri_material", "tri_shading", "materials",
              "lights", "ambient", "tri_light", "area_lights", "area_vertices", "area_tris", "area_tri_cdf",
              "uvs", "textures", "tex_info")


def scene_hash(cs) -> str:
    """SHA-256 (hex) of a compiled scene and its render settings, pass and output keys excluded."""
    h = hashlib.sha256(b"photometria scene 1\n")

    def put(name, a):
        h.update(name.encode() + b"\0")
        if a is None:
            h.update(b"none\0")
            return
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}\0".encode())
        h.update(a.tobytes())

    for name in _CS_ARRAYS:
        put(name, getattr(cs, name, None))
    cam = cs.camera
    for f in dataclasses.fields(cam):
        put("camera." + f.name, np.asarray(getattr(cam, f.name), dtype=np.float64))
    put("extent", np.asarray(cs.extent, dtype=np.float64))
    st = cs.settings
    for f in dataclasses.fields(st):
        if f.name not in PASS_KEYS + OUTPUT_KEYS + ("seed",):
            h.update(f"render.{f.name}={getattr(st, f.name)!r}\0".encode())
    return h.hexdigest()


def pass_attributes(cs, spp: int, sample_offset: int, scene_id: str | None = None) -> dict:
    """The EXR header attributes of a pass of ``spp`` samples from ``sample_offset`` (``scene_id``:
    ``scene_hash(cs)`` where already known)."""
    return {A_SPP: int(spp), A_OFFSET: int(sample_offset), A_SEED: str(int(cs.settings.seed)),
            A_SCENE: scene_id or scene_hash(cs), A_RANGES: _format_ranges([(sample_offset, sample_offset + spp)])}


def _format_ranges(ranges) -> str:
    return ",".join(f"{a}-{b}" for a, b in ranges)


def _parse_ranges(text, path):
    out = []
    try:
        for part in str(text).split(","):
            a, b = part.split("-")
            a, b = int(a), int(b)
            if not 0 <= a < b:
                raise ValueError
            out.append((a, b))
    except ValueError:
        raise PhotometriaError(f"bad {A_RANGES} attribute {text!r}", 'ranges such as "0-16,32-48"',
                               file=path) from None
    return out


def _int_attribute(attrs, name, path):
    v = attrs.get(name)
    try:
        if isinstance(v, (int, np.integer)) or (isinstance(v, str) and v.strip().isdigit()):
            return int(v)
    except ValueError:
        pass
    raise PhotometriaError(f"bad {name} attribute {v!r}", "a non-negative integer", file=path)


class Pass:
    """One pass read from an EXR: ``rgb`` (H×W×3 float32), ``spp``, ``seed``, ``scene`` (hash),
    ``ranges`` (half-open sample ranges) and ``aovs`` (the AOV files found beside it)."""

    def __init__(self, path):
        from .image import aov_path
        from .io.images import read_exr
        self.path = Path(path)
        if self.path.suffix.lower() != ".exr":
            raise PhotometriaError("not an EXR file", "passes rendered to .exr", file=path)
        rgb, attrs = read_exr(self.path, with_attributes=True)
        if rgb.ndim != 3:
            raise PhotometriaError("the EXR has no R, G, B channels", "a photometria pass", file=path)
        missing = [a for a in (A_SPP, A_OFFSET, A_SEED, A_SCENE) if a not in attrs]
        if missing:
            raise PhotometriaError(f"no {missing[0]} attribute: not a photometria path-traced pass",
                                   "an EXR rendered with --renderer path", file=path)
        self.rgb = rgb.astype(np.float64)
        self.spp = _int_attribute(attrs, A_SPP, path)
        offset = _int_attribute(attrs, A_OFFSET, path)
        self.seed = str(attrs[A_SEED]).strip()
        self.scene = str(attrs[A_SCENE])
        self.ranges = _parse_ranges(attrs[A_RANGES], path) if A_RANGES in attrs else [(offset, offset + self.spp)]
        if self.spp < 1 or sum(b - a for a, b in self.ranges) != self.spp or self.ranges[0][0] != offset:
            raise PhotometriaError(f"{A_SPP} {self.spp} does not match the sample ranges "
                                   f"{_format_ranges(self.ranges)}", "a photometria pass", file=path)
        self.aovs = {}
        for name in MERGED_AOVS:
            p = aov_path(self.path, name)
            if p.is_file():
                a = read_exr(p)
                want = rgb.shape
                if a.shape != want:
                    raise PhotometriaError(f"the {name} AOV has size {a.shape[1]}×{a.shape[0]}",
                                           f"{want[1]}×{want[0]} like {self.path.name}", file=p)
                self.aovs[name] = a.astype(np.float64)


def merge(passes):
    """Merge passes of one scene and seed: returns (rgb float32, aovs dict of float32, attributes).

    Raises PhotometriaError where passes differ in scene, seed or size, or share samples.
    """
    first = passes[0]
    for p in passes[1:]:
        # Size and seed first: the scene hash covers the size too, and these say more.
        if p.rgb.shape != first.rgb.shape:
            raise PhotometriaError(f"size {p.rgb.shape[1]}×{p.rgb.shape[0]}, but {first.path} is "
                                   f"{first.rgb.shape[1]}×{first.rgb.shape[0]}", "passes of one size", file=p.path)
        if p.seed != first.seed:
            raise PhotometriaError(f"seed {p.seed}, but {first.path} has seed {first.seed}",
                                   "passes of one seed", file=p.path)
        if p.scene != first.scene:
            raise PhotometriaError(f"another scene than {first.path} (its {A_SCENE} differs)",
                                   "passes of one scene and render settings", file=p.path)
    owned = sorted((a, b, p) for p in passes for a, b in p.ranges)
    for (a0, b0, p0), (a1, b1, p1) in zip(owned, owned[1:]):
        if a1 < b0:
            raise PhotometriaError(f"samples {a1}-{min(b0, b1) - 1} are in {p0.path} too",
                                   "passes of disjoint sample ranges: --sample-offset", file=p1.path)
    ranges = []
    for a, b, _ in owned:
        if ranges and ranges[-1][1] == a:
            ranges[-1] = (ranges[-1][0], b)
        else:
            ranges.append((a, b))
    n = np.array([p.spp for p in passes], dtype=np.float64)
    N = float(n.sum())
    mean = sum(ni * p.rgb for ni, p in zip(n, passes)) / N
    aovs = {}
    for name in ("normal", "albedo"):
        if all(name in p.aovs for p in passes):
            aovs[name] = sum(ni * p.aovs[name] for ni, p in zip(n, passes)) / N
    if all("variance" in p.aovs for p in passes):
        # Pooled squared deviations from the merged mean; a pass of one sample has none of its own.
        m2 = sum((ni - 1.0) * ni * p.aovs["variance"] + ni * (p.rgb - mean) ** 2 for ni, p in zip(n, passes))
        aovs["variance"] = np.maximum(m2, 0.0) / ((N - 1.0) * N) if N > 1 else np.zeros_like(mean)
    elif any("variance" in p.aovs for p in passes):
        lacking = next(p for p in passes if "variance" not in p.aovs)
        warn(f"the variance AOV is not merged: {lacking.path} has none beside it")
    attributes = {A_SPP: int(N), A_OFFSET: ranges[0][0], A_SEED: first.seed, A_SCENE: first.scene,
                  A_RANGES: _format_ranges(ranges)}
    return (mean.astype(np.float32), {k: v.astype(np.float32) for k, v in aovs.items()}, attributes)


def merge_files(inputs, output) -> list:
    """``photometria merge``: read the passes ``inputs``, write their merge to ``output`` (.exr)
    and its merged AOVs beside it; returns the paths written."""
    from .image import Image
    from .io.images import check_writable
    output = Path(output)
    if output.suffix.lower() != ".exr":
        raise PhotometriaError(f"unknown merge output format {output.suffix or '(no extension)'!r}", ".exr",
                               file=output)
    if not inputs:
        raise PhotometriaError("no passes to merge", "photometria merge A.exr B.exr ... -o OUT.exr")
    check_writable(output)
    passes = [Pass(p) for p in inputs]
    rgb, aovs, attributes = merge(passes)
    image = Image(rgb, aovs, attributes=attributes)
    return image.save(output, aovs=list(aovs))


def add_parser(sub) -> None:
    """Register ``photometria merge`` on the command's subparsers."""
    m = sub.add_parser("merge", help="merge path-traced EXR passes of one scene (disjoint sample ranges)")
    m.add_argument("inputs", nargs="+", metavar="PASS.exr", help="passes rendered with --spp N --sample-offset K")
    m.add_argument("-o", "--output", required=True, help="the merged EXR (its AOVs are written beside it)")
    m.add_argument("-q", "--quiet", action="store_true", help="no summary line")


def cmd_merge(args) -> int:
    import sys
    written = merge_files(args.inputs, args.output)
    if not args.quiet:
        print(f"photometria: wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
    return 0
