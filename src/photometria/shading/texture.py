"""Diffuse-colour textures: loading (sRGB-decoded), packing, and bilinear lookups with wrap modes.

A texture modulates a material's ``kd`` (OBJ/MTL ``map_Kd``, glTF ``baseColorTexture``); the
renderers look it up at a surface point's texture coordinates (u, v).

**Convention.** Texels are stored top row first, and (u, v) = (0, 0) is the *top-left* corner of
the image, u to the right and v downward — glTF's convention. The OBJ loader turns its ``vt``
(v = 0 at the bottom of the image) into this convention (v → 1 − v) as it reads them, so every
texture coordinate a kernel sees means the same thing. Texel (i, j) (column, row) has its centre at
((i + ½)/W, (j + ½)/H); a lookup blends the four nearest texel centres (bilinear, OpenGL
``GL_LINEAR``), each integer texel coordinate wrapped by the texture's mode per axis:

- ``WRAP_REPEAT`` (10497): i mod W;
- ``WRAP_CLAMP`` (33071, CLAMP_TO_EDGE): clamp(i, 0, W − 1);
- ``WRAP_MIRRORED`` (33648, MIRRORED_REPEAT): m = i mod 2W, m if m < W else 2W − 1 − m
  (OpenGL 4.6 table 8.20).

**Packing.** All textures of a scene live in one flat float32 array ``textures`` (T_texels, 3) of
linear RGB (decoded from sRGB at load, IEC 61966-2-1), with a table ``tex_info`` (T, TEX_COLS)
int64: the first texel's row, width, height, wrap_s, wrap_t. A material record's
``M_KD_TEXTURE`` column holds its texture index (−1 for none).

**Calling it from a kernel** (the path tracer at a hit on triangle t with barycentrics b1, b2)::

    tex = int(materials[m, M_KD_TEXTURE])
    kd0, kd1, kd2 = materials[m, M_KD], materials[m, M_KD + 1], materials[m, M_KD + 2]
    if tex >= 0:
        b0 = 1.0 - b1 - b2
        u = b0 * uvs[F[t, 0], 0] + b1 * uvs[F[t, 1], 0] + b2 * uvs[F[t, 2], 0]
        v = b0 * uvs[F[t, 0], 1] + b1 * uvs[F[t, 1], 1] + b2 * uvs[F[t, 2], 1]
        t0, t1, t2 = sample_texture(textures, tex_info, tex, u, v)
        kd0 *= t0; kd1 *= t1; kd2 *= t2

(:func:`texture_kd` is the same lookup writing into a 3-array.)
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path

import numpy as np
from numba import njit

from ..color import srgb_decode
from ..errors import PhotometriaError

WRAP_REPEAT = 10497
WRAP_CLAMP = 33071
WRAP_MIRRORED = 33648
WRAP_MODES = (WRAP_REPEAT, WRAP_CLAMP, WRAP_MIRRORED)

TEX_OFFSET = 0
TEX_WIDTH = 1
TEX_HEIGHT = 2
TEX_WRAP_S = 3
TEX_WRAP_T = 4
TEX_COLS = 5

MAX_TEXELS = 1 << 28  # 268 M texels (3 GiB as float32 RGB): beyond that the file is refused


class Texture:
    """One RGB texture: ``rgb`` (H, W, 3) float32 linear values, top row first; ``wrap_s`` and
    ``wrap_t`` WRAP_* codes; ``name`` where it came from (for messages). Compared by identity."""

    __slots__ = ("rgb", "wrap_s", "wrap_t", "name")

    def __init__(self, rgb, wrap_s: int = WRAP_REPEAT, wrap_t: int = WRAP_REPEAT, name: str = ""):
        a = np.ascontiguousarray(rgb, dtype=np.float32)
        if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
            raise PhotometriaError(f"a texture of shape {a.shape}", "an (H, W, 3) array", key="texture")
        if wrap_s not in WRAP_MODES or wrap_t not in WRAP_MODES:
            raise PhotometriaError(f"wrap modes {wrap_s}, {wrap_t}", "10497, 33071 or 33648", key="texture")
        self.rgb = a
        self.wrap_s = int(wrap_s)
        self.wrap_t = int(wrap_t)
        self.name = str(name)

    @property
    def width(self) -> int:
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.rgb.shape[0])

    def __repr__(self) -> str:
        return f"Texture({self.name!r}, {self.width}x{self.height})"


def decode_image(data: bytes, source, **tex_kw) -> Texture:
    """A PNG/JPEG (anything Pillow reads) as a linear, sRGB-decoded Texture. ``source`` names the
    file in errors (PhotometriaError: an unreadable image)."""
    from PIL import Image as PILImage


    try:
        with PILImage.open(io.BytesIO(data)) as im:
            w, h = im.size
            if w * h > MAX_TEXELS:
                raise PhotometriaError(f"the texture is {w}x{h} texels", f"at most {MAX_TEXELS} texels", file=source)
            if im.mode in ("I;16", "I;16B", "I;16L", "I"):
                a = np.asarray(im, dtype=np.float64) / (65535.0 if im.mode.startswith("I;16") else 255.0)
                a = np.repeat(np.clip(a, 0.0, 1.0)[:, :, None], 3, axis=2)
            else:
                a = np.asarray(im.convert("RGB"), dtype=np.float64) / 255.0
    except PhotometriaError:
        raise
    except Exception as e:  # Pillow raises many kinds (UnidentifiedImageError, OSError, SyntaxError, ...)
        if len(data) == 0:
            text = "the file is empty"
        elif isinstance(e, PILImage.UnidentifiedImageError):
            # Pillow's own message names its in-memory buffer ("<_io.BytesIO object at 0x...>").
            text = "not an image format photometria can read"
        else:
            text = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            text = re.sub(r"<[^<>]* at 0x[0-9a-fA-F]+>", "the image", text)
        raise PhotometriaError(f"cannot read the texture image ({text[:200]})", "a PNG or JPEG image",
                               file=source) from None
    return Texture(srgb_decode(a).astype(np.float32), name=str(source), **tex_kw)


def load_texture(path, **tex_kw) -> Texture:
    """Read an image file as a Texture (see :func:`decode_image`)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as e:
        raise PhotometriaError(f"cannot read the texture image: {e.strerror or e}", "a readable PNG or JPEG image",
                               file=path) from None
    return decode_image(data, path, **tex_kw)


def pack_textures(textures: list) -> tuple[np.ndarray, np.ndarray]:
    """``(textures (N, 3) float32, tex_info (T, TEX_COLS) int64)`` for a list of Texture; index k of
    the list is texture k. Never empty (one black texel), so kernels always get the same types."""
    info = np.zeros((len(textures), TEX_COLS), dtype=np.int64)
    rows, offset = [], 0
    for k, t in enumerate(textures):
        info[k] = (offset, t.width, t.height, t.wrap_s, t.wrap_t)
        rows.append(t.rgb.reshape(-1, 3))
        offset += t.width * t.height
    if not rows:
        rows = [np.zeros((1, 3), dtype=np.float32)]
    return np.ascontiguousarray(np.concatenate(rows), dtype=np.float32), info


@njit(cache=True, nogil=True, inline="always")
def wrap_texel(i, n, mode):
    """Integer texel coordinate i wrapped into 0..n−1 by a WRAP_* mode."""
    if mode == WRAP_CLAMP:
        return min(max(i, 0), n - 1)
    if mode == WRAP_MIRRORED:
        m = i % (2 * n)  # Python semantics: 0 <= m < 2n also for negative i
        return m if m < n else 2 * n - 1 - m
    return i % n


@njit(cache=True, nogil=True, inline="always")
def _reduce(x, mode):
    """x moved by a whole period (2 covers both repeat and mirrored repeat) so that the texel
    arithmetic stays exact for huge coordinates; NaN/inf become 0."""
    if not math.isfinite(x):
        return 0.0
    if mode == WRAP_CLAMP:
        return min(max(x, -1.0), 2.0)
    if x < -2.0 or x > 2.0:
        return x - 2.0 * np.floor(0.5 * x)  # (math.floor gives an int64 in numba: it would overflow)
    return x


@njit(cache=True)
def sample_texture(textures, tex_info, tex_id, u, v):
    """Bilinear lookup of texture ``tex_id`` at (u, v) (module docstring): linear (r, g, b)."""
    off = tex_info[tex_id, TEX_OFFSET]
    W = tex_info[tex_id, TEX_WIDTH]
    H = tex_info[tex_id, TEX_HEIGHT]
    ms = tex_info[tex_id, TEX_WRAP_S]
    mt = tex_info[tex_id, TEX_WRAP_T]
    x = _reduce(u, ms) * W - 0.5
    y = _reduce(v, mt) * H - 0.5
    fx0 = math.floor(x)
    fy0 = math.floor(y)
    fx = x - fx0
    fy = y - fy0
    x0 = int(fx0)
    y0 = int(fy0)
    i0 = wrap_texel(x0, W, ms)
    i1 = wrap_texel(x0 + 1, W, ms)
    j0 = wrap_texel(y0, H, mt)
    j1 = wrap_texel(y0 + 1, H, mt)
    w00 = (1.0 - fx) * (1.0 - fy)
    w10 = fx * (1.0 - fy)
    w01 = (1.0 - fx) * fy
    w11 = fx * fy
    a = off + j0 * W + i0
    b = off + j0 * W + i1
    c = off + j1 * W + i0
    d = off + j1 * W + i1
    r = w00 * textures[a, 0] + w10 * textures[b, 0] + w01 * textures[c, 0] + w11 * textures[d, 0]
    g = w00 * textures[a, 1] + w10 * textures[b, 1] + w01 * textures[c, 1] + w11 * textures[d, 1]
    bl = w00 * textures[a, 2] + w10 * textures[b, 2] + w01 * textures[c, 2] + w11 * textures[d, 2]
    return r, g, bl


@njit(cache=True)
def texture_kd(textures, tex_info, tex_id, u, v, out3):
    """out3[0:3] = the texture colour at (u, v); (1, 1, 1) when tex_id < 0 (no texture), so that
    ``kd · out3`` is always the textured kd."""
    if tex_id < 0:
        out3[0] = 1.0
        out3[1] = 1.0
        out3[2] = 1.0
        return
    r, g, b = sample_texture(textures, tex_info, tex_id, u, v)
    out3[0] = r
    out3[1] = g
    out3[2] = b


__all__ = ["Texture", "decode_image", "load_texture", "pack_textures", "sample_texture", "texture_kd",
           "wrap_texel", "WRAP_REPEAT", "WRAP_CLAMP", "WRAP_MIRRORED", "TEX_COLS"]
