"""The rendered image, its tone mapping and sRGB encoding, and saving it (SPEC §1, §7, §8).

A renderer's output is linear radiance in nits (cd/m²) per RGB channel. EXR and PFM files hold it
unchanged; a PNG shows it through ``exposure`` (EV) and a tone map, then the sRGB curve of
IEC 61966-2-1, rounded to 8 bits.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .color import TONEMAPS, as_floats, quantize, srgb_decode, srgb_encode, to_srgb8, tonemap
from .errors import PhotometriaError, did_you_mean, one_of
from .io.images import WRITERS, atomic_write_all, check_writable

__all__ = ["Image", "srgb_encode", "srgb_decode", "tonemap", "to_srgb8", "aov_to_uint8",
           "aov_path", "TONEMAPS", "FORMATS"]

FORMATS = (".png", ".exr", ".pfm")


def _depth_to_grey(depth) -> np.ndarray:
    d = as_floats(depth)
    finite = np.isfinite(d)
    out = np.zeros(d.shape, dtype=np.float64)
    if finite.any():
        near, far = float(d[finite].min()), float(d[finite].max())
        if far > near:
            out[finite] = (far - d[finite]) / (far - near)
        else:
            out[finite] = 1.0
    return quantize(out)


def aov_to_uint8(name: str, array, method: str = "clamp", exposure: float = 0.0) -> np.ndarray:
    """How an AOV is drawn in a PNG (EXR and PFM hold its values unchanged).

    - ``normal``: ``0.5·n + 0.5`` per component, clipped, no sRGB curve (the usual normal-map look;
      the values are directions, not light).
    - ``depth``: a grey image, linear in depth over the finite range of this image: the nearest
      surface white, the farthest black, +inf (no surface) black; no sRGB curve. A single finite
      depth is white.
    - ``albedo``: kd is a reflectance in [0, 1], not a radiance: sRGB-encoded and clipped, with no
      exposure or tone map, so that it shows the material colours.
    - any other (``ambient``, ``diffuse``, ``specular``, ``illuminance`` in lux, ...): exactly like
      the image, through ``exposure``, the tone map and sRGB.
    """
    if name == "depth":
        a = np.asarray(array)
        return _depth_to_grey(a[..., 0] if a.ndim == 3 else a)
    if name == "normal":
        return quantize(0.5 * as_floats(array) + 0.5)
    if name == "albedo":
        return quantize(srgb_encode(np.clip(as_floats(array), 0.0, 1.0)))
    return to_srgb8(array, method, exposure)


def aov_path(path, name: str) -> Path:
    """The file an AOV is saved to beside ``path``: ``out.pfm`` + ``diffuse`` → ``out.diffuse.pfm``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.{name}{path.suffix}")


def _check_output_values(name: str, a: np.ndarray) -> None:
    """NaN never reaches an output, nor infinity except a depth's +inf (SPEC §9).

    Renderers guarantee this, so a violation is a bug (RuntimeError), not bad input.
    """
    if name == "depth":
        bad = np.isnan(a) | np.isneginf(a)
    else:
        bad = ~np.isfinite(a)
    if bad.any():
        where = np.argwhere(bad)[0]
        raise RuntimeError(f"bug: {int(bad.sum())} non-finite value(s) in {name!r} "
                           f"(first at row, column {int(where[0])}, {int(where[1])}); "
                           "a renderer must never produce NaN or infinity")


def _as_aov(name: str, a, hw) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float32)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.shape[:2] != tuple(hw) or not (a.ndim == 2 or a.shape[2] == 3):
        raise PhotometriaError(f"aov {name!r} has shape {a.shape}",
                               f"{hw[0]}×{hw[1]}×3 or {hw[0]}×{hw[1]}", key="aov")
    return a


class AOVMap(Mapping):
    """``Image.aovs``: name → float32 array. Holds the AOVs computed with the image, and computes
    any other that its renderer makes on first access (``compute(name)``), so that an AOV costs
    time only when somebody reads it (docs/aovs.md)."""

    def __init__(self, hw, arrays=None, lazy_names=(), compute=None):
        self._hw = tuple(hw)
        self._arrays = {str(k): _as_aov(str(k), v, hw) for k, v in (arrays or {}).items()}
        self._lazy = tuple(n for n in lazy_names if n not in self._arrays)
        self._compute = compute

    def __getitem__(self, name):
        if name not in self._arrays:
            if name not in self._lazy or self._compute is None:
                raise KeyError(name)
            self._arrays[name] = _as_aov(name, self._compute(name), self._hw)
        return self._arrays[name]

    def __iter__(self):
        return iter(tuple(self._arrays) + tuple(n for n in self._lazy if n not in self._arrays))

    def __len__(self):
        return len(self._arrays) + sum(1 for n in self._lazy if n not in self._arrays)

    def __contains__(self, name):
        return name in self._arrays or name in self._lazy

    def __setitem__(self, name, array):
        self._arrays[str(name)] = _as_aov(str(name), array, self._hw)

    @property
    def computed(self) -> tuple:
        """The names computed so far (no work is done to answer)."""
        return tuple(self._arrays)

    def __repr__(self):
        return f"<AOVs computed: {', '.join(self._arrays) or 'none'}; on access: {', '.join(n for n in self._lazy if n not in self._arrays) or 'none'}>"


class Image:
    """A rendered image: linear radiance plus its AOVs.

    - ``rgb``: float32 H×W×3, linear radiance in nits (cd/m²) per channel; row 0 is the top.
    - ``aovs``: name → float32 array, H×W×3 (``depth``: H×W, distance along the camera ray in
      scene units, +inf where nothing is hit). AOVs not asked for when rendering are computed on
      first access (:class:`AOVMap`).
    - ``exposure`` (EV) and ``tonemap`` ("clamp", "reinhard" or "aces") shape PNG output and
      :meth:`to_uint8` only; the render settings give them (defaults 0 and "clamp").
    - ``attributes``: name → int or str, written into the header of EXR outputs (a path-traced
      pass's ``photometria:spp``, ``photometria:sample_offset``, ``photometria:seed``,
      ``photometria:scene``; docs/passes.md).
    """

    def __init__(self, rgb, aovs=None, *, exposure: float = 0.0, tonemap: str = "clamp", lazy=None,
                 attributes=None):
        rgb = np.ascontiguousarray(rgb, dtype=np.float32)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[0] < 1 or rgb.shape[1] < 1:
            raise PhotometriaError(f"image rgb has shape {rgb.shape}", "an H×W×3 array")
        self.rgb = rgb
        self.aovs = AOVMap(rgb.shape[:2], aovs, *(lazy or ((), None)))
        self.exposure = exposure
        self.tonemap = tonemap
        self.attributes = dict(attributes or {})

    @property
    def width(self) -> int:
        """Width in pixels."""
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        """Height in pixels."""
        return int(self.rgb.shape[0])

    def __repr__(self) -> str:
        aovs = ", ".join(self.aovs) or "none"
        return (f"<photometria.Image {self.width}×{self.height}, aovs: {aovs}, "
                f"exposure {self.exposure:+g} EV, tonemap {self.tonemap!r}>")

    def _display(self) -> tuple[str, float]:
        method = one_of(self.tonemap, TONEMAPS, "tone map", key="tonemap")
        e = self.exposure
        if isinstance(e, bool) or not isinstance(e, (int, float, np.integer, np.floating)) \
                or not np.isfinite(e):
            raise PhotometriaError(f"exposure {e!r} is not a finite number", "a number of EV",
                                   key="exposure")
        return method, float(e)

    def to_uint8(self) -> np.ndarray:
        """The image as shown in a PNG: uint8 H×W×3, tone-mapped and sRGB-encoded."""
        _check_output_values("rgb", self.rgb)
        method, exposure = self._display()
        return to_srgb8(self.rgb, method, exposure)

    def _repr_png_(self) -> bytes:
        """PNG bytes, for Jupyter's rich display."""
        from PIL import Image as PILImage
        buf = io.BytesIO()
        PILImage.fromarray(self.to_uint8()).save(buf, format="PNG")
        return buf.getvalue()

    def save(self, path, aovs=()) -> list[Path]:
        """Write the image to ``path`` and each AOV named in ``aovs`` beside it; returns the paths.

        The extension picks the format: ``.png`` (tone-mapped 8-bit sRGB), ``.exr`` or ``.pfm``
        (float32 linear radiance, unchanged). AOV ``NAME`` goes to ``STEM.NAME.EXT``
        (:func:`aov_path`; see :func:`aov_to_uint8` for how AOVs look in a PNG). Every name and
        path is checked before anything is written, and all files are written to temporaries
        first and renamed only when all succeeded, so each output is whole or absent.
        Raises PhotometriaError for an unknown extension, an unknown AOV or an unwritable path.
        """
        path = Path(path)
        ext = path.suffix.lower()
        if ext not in FORMATS:
            shown = repr(path.suffix) if path.suffix else "(no extension)"
            raise PhotometriaError(f"unknown output format {shown}", ".png, .exr or .pfm",
                                   file=path)
        names = [aovs] if isinstance(aovs, str) else list(aovs)
        names = list(dict.fromkeys(str(n) for n in names))
        for name in names:
            if name not in self.aovs:
                available = ", ".join(self.aovs) if self.aovs else "none"
                hint = did_you_mean(name, self.aovs)
                raise PhotometriaError(f"aov {name!r} is not in this image"
                                       + (f", {hint}" if hint else ""),
                                       f"available: {available}", key="aov")

        outputs = [(path, "rgb", self.rgb)] + [(aov_path(path, n), n, self.aovs[n]) for n in names]
        if ext == ".png":
            method, exposure = self._display()
        jobs = []
        for out, name, arr in outputs:
            _check_output_values(name, arr)
            check_writable(out)
            if ext == ".png":
                data = (to_srgb8(arr, method, exposure) if name == "rgb"
                        else aov_to_uint8(name, arr, method, exposure))
                jobs.append((out, lambda tmp, data=data: WRITERS[ext](tmp, data)))
            elif ext == ".exr":
                jobs.append((out, lambda tmp, data=arr: WRITERS[ext](tmp, data, self.attributes)))
            else:
                jobs.append((out, lambda tmp, data=arr: WRITERS[ext](tmp, data)))
        return atomic_write_all(jobs)
