"""What the viewer sends the page: frames as bytes, the false-colour illuminance view and the
difference view (docs/viewer.md).

A frame is one binary WebSocket message: a 4-byte big-endian length, a UTF-8 JSON header (side,
size, format, the input it shows, spp, a legend), then the pixels, either raw RGBA (what the
page's ``putImageData`` takes, no decoding) or a JPEG/PNG file. The pixels are always
photometria's own: the image through its exposure, tone map and sRGB curve (``Image.to_uint8``),
or a false-colour map of one of its AOVs.
"""

from __future__ import annotations

import io
import json
import math
import struct

import numpy as np

from ..color import Y_B, Y_G, Y_R

__all__ = ["pack_frame", "unpack_frame", "encode_pixels", "falsecolor", "difference", "FORMATS",
           "FALSECOLOR_STOPS", "DIFFERENCE_STOPS", "luminance"]

FORMATS = ("rgba", "jpeg", "png")

# The false-colour palette, as Radiance's falsecolor shows illuminance: dark blue for little light
# through cyan, green and yellow to red for the most (sRGB 8-bit stops at fractions of the scale,
# interpolated linearly in between; the page draws its legend from the same stops).
FALSECOLOR_STOPS = ((0.0, (20, 0, 80)), (0.2, (40, 70, 230)), (0.4, (0, 190, 210)), (0.6, (70, 200, 60)),
                    (0.8, (250, 215, 30)), (1.0, (225, 30, 30)))
# Signed differences: blue where the right side is brighter, black where equal, red where the left is.
DIFFERENCE_STOPS = ((0.0, (60, 140, 255)), (0.5, (0, 0, 0)), (1.0, (255, 70, 50)))

# Rec. 709 / sRGB luminance weights of linear RGB, as color.luminance has them for one triple: a
# white light (color = [1, 1, 1]) has Y equal to each channel, so Y of the RGB illuminance AOV is
# the illuminance in lux.
_Y = np.array([Y_R, Y_G, Y_B], dtype=np.float32)


def luminance(rgb) -> np.ndarray:
    """Y of linear RGB (H×W×3 → H×W), with the Rec. 709 weights."""
    return np.asarray(rgb, dtype=np.float32) @ _Y


def encode_pixels(u8: np.ndarray, fmt: str = "rgba", quality: int = 90) -> bytes:
    """H×W×3 (or ×4, RGBA) uint8 sRGB → the bytes of a frame: raw RGBA rows, or a JPEG or PNG file."""
    if u8.shape[2] == 4:
        if fmt == "rgba":
            return np.ascontiguousarray(u8).tobytes()
        u8 = np.ascontiguousarray(u8[..., :3])
    if fmt == "rgba":
        h, w = u8.shape[:2]
        rgba = np.empty((h, w, 4), dtype=np.uint8)
        rgba[..., :3] = u8
        rgba[..., 3] = 255
        return rgba.tobytes()
    from PIL import Image as PILImage
    buf = io.BytesIO()
    if fmt == "jpeg":
        PILImage.fromarray(u8).save(buf, format="JPEG", quality=quality)
    elif fmt == "png":
        # Level 1: a frame is shown once, so speed matters more than size.
        PILImage.fromarray(u8).save(buf, format="PNG", compress_level=1)
    else:
        raise ValueError(f"unknown frame format {fmt!r}")
    return buf.getvalue()


def pack_frame(header: dict, pixels: bytes) -> bytes:
    head = json.dumps(header, separators=(",", ":")).encode("utf-8")
    return struct.pack("!I", len(head)) + head + pixels


def unpack_frame(data: bytes):
    """(header, pixels) of a packed frame (for tests and the bench)."""
    (n,) = struct.unpack("!I", data[:4])
    return json.loads(data[4:4 + n].decode("utf-8")), data[4 + n:]


def _palette(stops, t: np.ndarray) -> np.ndarray:
    """t in [0, 1] (H×W) → H×W×3 uint8 by linear interpolation between sRGB stops."""
    xs = np.array([s[0] for s in stops], dtype=np.float32)
    out = np.empty(t.shape + (3,), dtype=np.uint8)
    for c in range(3):
        ys = np.array([s[1][c] for s in stops], dtype=np.float32)
        out[..., c] = np.floor(np.interp(t, xs, ys) + 0.5).astype(np.uint8)
    return out


def nice_ceiling(x: float) -> float:
    """The smallest 1, 2, 2.5 or 5 × 10^k at or above x (a scale end that reads well)."""
    if not x > 0 or not math.isfinite(x):
        return 1.0
    k = math.floor(math.log10(x))
    for m in (1, 2, 2.5, 5, 10):
        if m * 10.0 ** k >= x * (1 - 1e-9):
            return m * 10.0 ** k
    return 10.0 ** (k + 1)


def falsecolor(lux_rgb, *, top: float | None = None, scale: str = "linear", decades: int = 3):
    """The false-colour view of an illuminance AOV (RGB lux): ``(H×W×3 uint8, legend)``.

    Each pixel's illuminance Y (lux) is mapped to the palette: ``"linear"`` from 0 to ``top``,
    ``"log"`` over ``decades`` decades below ``top`` (like Radiance's ``falsecolor -log``).
    ``top`` defaults to a round number at or above the 99th percentile of the lit pixels, so a few
    hot spots do not wash out the scale. Values above ``top`` show the top colour.
    """
    y = luminance(lux_rgb)
    if top is None:
        lit = y[y > 0]
        top = nice_ceiling(float(np.percentile(lit, 99.0))) if lit.size else 1.0
    top = float(top)
    if scale == "log":
        bottom = top / 10.0 ** decades
        with np.errstate(divide="ignore"):
            t = (np.log10(np.maximum(y, bottom)) - math.log10(bottom)) / decades
        lo = bottom
    else:
        t = y / top
        lo = 0.0
    u8 = _palette(FALSECOLOR_STOPS, np.clip(t, 0.0, 1.0))
    legend = {"kind": "falsecolor", "unit": "lx", "lo": lo, "hi": top, "scale": scale,
              "stops": [[s, list(c)] for s, c in FALSECOLOR_STOPS], "max": float(y.max()) if y.size else 0.0}
    return u8, legend


def difference(rgb_a, rgb_b, *, top: float | None = None):
    """The difference view of two radiance images: ``(H×W×3 uint8, legend)``.

    ΔY = Y(left) − Y(right) in nits, red where the left side is brighter, blue where the right is,
    black where they agree; full colour at ``±top`` (default: a round number at or above the 99th
    percentile of |ΔY|). ``legend["max"]`` is the largest |ΔY|: 0 means identical images.
    """
    a = np.asarray(rgb_a, dtype=np.float32)
    b = np.asarray(rgb_b, dtype=np.float32)
    if a.shape != b.shape:
        raise ValueError(f"images of different sizes {a.shape} and {b.shape}")
    d = luminance(a) - luminance(b)
    m = np.abs(d)
    biggest = float(m.max()) if m.size else 0.0
    if top is None:
        nz = m[m > 0]
        top = nice_ceiling(float(np.percentile(nz, 99.0))) if nz.size else 1.0
    t = 0.5 + 0.5 * np.clip(d / float(top), -1.0, 1.0)
    u8 = _palette(DIFFERENCE_STOPS, t)
    legend = {"kind": "difference", "unit": "nits", "lo": -float(top), "hi": float(top), "scale": "linear",
              "stops": [[s, list(c)] for s, c in DIFFERENCE_STOPS], "max": biggest}
    return u8, legend
