"""Image files: PNG (8-bit sRGB), OpenEXR and PFM (32-bit float, linear), written atomically.

Every writer goes through :func:`atomic_write`: the bytes go to a temporary file in the output's
own folder and are renamed over the output only once complete (SPEC §7), so a reader never sees
a half-written file and a failure leaves nothing behind. Arrays are row 0 = top of the image.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

import numpy as np

from ..errors import PhotometriaError

__all__ = ["atomic_write", "atomic_write_all", "check_writable", "write_png", "write_exr",
           "write_pfm", "read_png", "read_exr", "read_exr_attributes", "read_pfm", "WRITERS"]


# --------------------------------------------------------------------------- atomic writing

def _unwritable(path, err: OSError) -> PhotometriaError:
    reason = err.strerror or str(err)
    return PhotometriaError(f"cannot write output: {reason}",
                            "an existing, writable folder", file=path)


def check_writable(path) -> None:
    """Raise PhotometriaError (file=path) if ``path`` clearly cannot be written.

    A pre-flight check only, so that several outputs can be refused before any is written; the
    write itself still handles whatever this cannot foresee (a full disk, a race).
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.exists():
        raise PhotometriaError(f"cannot write output: folder {str(folder)!r} does not exist",
                               "an existing, writable folder", file=path)
    if not folder.is_dir():
        raise PhotometriaError(f"cannot write output: {str(folder)!r} is not a folder",
                               "an existing, writable folder", file=path)
    if path.is_dir():
        raise PhotometriaError("cannot write output: it is a folder", "a file name", file=path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PhotometriaError(f"cannot write output: folder {str(folder)!r} is not writable",
                               "an existing, writable folder", file=path)


def _make_temp(path: Path) -> Path:
    """Create an empty temporary file beside ``path`` and return its name.

    os.open with mode 0o666 (not tempfile.mkstemp, whose 0o600 would survive the rename) so that
    the final file gets the usual permissions under the user's umask.
    """
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {path}")


def _remove_quietly(p: Path) -> None:
    try:
        os.unlink(p)
    except OSError:
        pass


def atomic_write_all(jobs) -> list[Path]:
    """Write several files, each whole or not at all; ``jobs`` is a list of (path, writer).

    ``writer(tmp_path)`` writes the complete file to ``tmp_path``. All temporaries are written
    first and renamed only when every one succeeded, so one failing output leaves none of the
    others behind either (short of a rename itself failing, which is rare and leaves the earlier
    outputs whole). An OSError becomes a PhotometriaError with file= the output's path; any other
    exception is re-raised after the temporaries are removed.
    """
    jobs = [(Path(p), w) for p, w in jobs]
    temps: list[tuple[Path, Path]] = []
    try:
        for path, writer in jobs:
            try:
                tmp = _make_temp(path)
            except OSError as err:
                raise _unwritable(path, err) from None
            temps.append((tmp, path))
            try:
                writer(tmp)
            except OSError as err:
                raise _unwritable(path, err) from None
        for tmp, path in temps:
            try:
                os.replace(tmp, path)
            except OSError as err:
                raise _unwritable(path, err) from None
    except BaseException:
        for tmp, _ in temps:
            _remove_quietly(tmp)  # already-renamed ones are gone, so this skips them
        raise
    return [path for path, _ in jobs]


def atomic_write(path, writer) -> Path:
    """Write one file whole or not at all: ``writer(tmp_path)`` fills a temporary beside
    ``path``, which is then renamed over it. Unwritable paths raise PhotometriaError(file=path)."""
    return atomic_write_all([(path, writer)])[0]


# --------------------------------------------------------------------------- array checks

def _as_float_image(array, what: str) -> np.ndarray:
    a = np.asarray(array)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] == 3)) or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"{what}: expected an H×W×3 or H×W array, got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.floating):
        raise TypeError(f"{what}: expected a float array, got {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float32)


# --------------------------------------------------------------------------- PNG

def _png_raw(path, rgb_uint8: np.ndarray) -> None:
    from PIL import Image as PILImage
    a = np.asarray(rgb_uint8)
    if a.dtype != np.uint8:
        raise TypeError(f"write_png: expected uint8, got {a.dtype}")
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim == 2:
        img = PILImage.fromarray(np.ascontiguousarray(a))
    elif a.ndim == 3 and a.shape[2] == 3:
        img = PILImage.fromarray(np.ascontiguousarray(a))
    else:
        raise ValueError(f"write_png: expected an H×W×3 or H×W array, got shape {a.shape}")
    # The format is named because the temporary's suffix is ".tmp", not ".png".
    with open(path, "wb") as f:
        img.save(f, format="PNG")


def write_png(path, rgb_uint8) -> Path:
    """Write an 8-bit PNG from a uint8 H×W×3 (RGB) or H×W (grey) array, already encoded."""
    return atomic_write(path, lambda tmp: _png_raw(tmp, rgb_uint8))


def read_png(path) -> np.ndarray:
    """Read a PNG as uint8 H×W×3 (or H×W for grey); for tests."""
    from PIL import Image as PILImage
    with PILImage.open(path) as img:
        return np.array(img)


# --------------------------------------------------------------------------- OpenEXR

# Header attributes: EXR's int attribute is 32-bit and its string attribute holds anything, so
# integers that fit are ints and larger ones (a 50-bit seed) are decimal strings.
_INT32 = (-(1 << 31), (1 << 31) - 1)


def _exr_attribute(name, value):
    if not isinstance(name, str) or ":" not in name:
        raise ValueError(f"EXR attribute {name!r}: expected a namespaced name such as 'photometria:spp'")
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"EXR attribute {name!r}: a bool has no EXR type")
    if isinstance(value, (int, np.integer)):
        value = int(value)
        return value if _INT32[0] <= value <= _INT32[1] else str(value)
    if isinstance(value, str):
        return value
    raise TypeError(f"EXR attribute {name!r}: expected an int or a str, got {type(value).__name__}")


def _exr_raw(path, array, attributes=None) -> None:
    import OpenEXR
    a = _as_float_image(array, "write_exr")
    if a.ndim == 2:
        channels = {"Y": a}
    else:
        channels = {c: np.ascontiguousarray(a[:, :, k]) for k, c in enumerate("RGB")}
    # ZIP is lossless and what most EXR tools default to; float32 channels keep radiance exact.
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    for name, value in (attributes or {}).items():
        header[name] = _exr_attribute(name, value)
    try:
        OpenEXR.File(header, channels).write(str(path))
    except RuntimeError as err:  # the binding reports I/O failures as RuntimeError
        raise OSError(str(err)) from None


def write_exr(path, array, attributes=None) -> Path:
    """Write a float32 OpenEXR: H×W×3 → channels R, G, B; H×W → channel Y. Values unchanged.

    ``attributes``: extra header attributes, name → int or str (names namespaced, e.g.
    ``photometria:spp``; an int beyond 32 bits is stored as its decimal string).
    """
    return atomic_write(path, lambda tmp: _exr_raw(tmp, array, attributes))


def _open_exr(path):
    import OpenEXR
    if not Path(path).is_file():
        raise PhotometriaError("no such file", "an existing OpenEXR file", file=path)
    try:
        return OpenEXR.File(str(path), separate_channels=True)
    except (RuntimeError, OSError) as err:
        raise PhotometriaError(f"cannot read EXR: {err}", "an OpenEXR file", file=path) from None


def read_exr_attributes(path) -> dict:
    """The header attributes of an EXR whose names have a namespace (``photometria:spp`` …), as
    written by :func:`write_exr` (ints, and strings)."""
    header = _open_exr(path).header()
    return {k: v for k, v in header.items() if ":" in k}


def read_exr(path, with_attributes: bool = False):
    """Read an EXR written by :func:`write_exr`: float32 H×W×3 (R, G, B) or H×W (Y).

    With ``with_attributes``, returns (array, attributes) (see :func:`read_exr_attributes`).
    """
    f = _open_exr(path)
    if with_attributes:
        attributes = {k: v for k, v in f.header().items() if ":" in k}
        return _exr_pixels(f, path), attributes
    return _exr_pixels(f, path)


def _exr_pixels(f, path) -> np.ndarray:
    ch = f.channels()
    if all(c in ch for c in "RGB"):
        return np.stack([np.asarray(ch[c].pixels, dtype=np.float32) for c in "RGB"], axis=-1)
    if "Y" in ch:
        return np.asarray(ch["Y"].pixels, dtype=np.float32)
    raise PhotometriaError(f"EXR has channels {sorted(ch)}", "R, G, B or Y", file=path)


# --------------------------------------------------------------------------- PFM

def _pfm_raw(path, array) -> None:
    a = _as_float_image(array, "write_pfm")
    h, w = a.shape[:2]
    kind = b"Pf" if a.ndim == 2 else b"PF"
    # Negative scale = little-endian, as the PFM format defines; rows go bottom to top.
    header = kind + b"\n%d %d\n-1.0\n" % (w, h)
    data = np.ascontiguousarray(a[::-1], dtype="<f4")
    with open(path, "wb") as f:
        f.write(header)
        f.write(data.tobytes())


def write_pfm(path, array) -> Path:
    """Write a PFM (Portable Float Map): H×W×3 → "PF", H×W → "Pf"; float32 little-endian,
    scale −1.0, rows bottom to top as the format defines. Values unchanged."""
    return atomic_write(path, lambda tmp: _pfm_raw(tmp, array))


def read_pfm(path) -> np.ndarray:
    """Read a PFM of either byte order: float32 H×W×3 ("PF") or H×W ("Pf"), row 0 = top."""
    data = Path(path).read_bytes()
    tokens, pos = [], 0
    # Header: four whitespace-separated tokens (type, width, height, scale), then one whitespace
    # byte, then raw floats; width and height may share a line or not.
    for _ in range(4):
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        tokens.append(data[start:pos])
    pos += 1
    try:
        kind, w, h, scale = tokens[0], int(tokens[1]), int(tokens[2]), float(tokens[3])
    except (ValueError, IndexError):
        raise PhotometriaError("bad PFM header", '"PF"/"Pf", width, height, scale',
                               file=path) from None
    if kind not in (b"PF", b"Pf") or w < 1 or h < 1 or scale == 0:
        raise PhotometriaError("bad PFM header", '"PF"/"Pf", width, height, scale', file=path)
    nch = 3 if kind == b"PF" else 1
    count = w * h * nch
    dtype = "<f4" if scale < 0 else ">f4"
    if len(data) - pos < 4 * count:
        raise PhotometriaError("PFM data is truncated", f"{4 * count} bytes of floats", file=path)
    a = np.frombuffer(data, dtype=dtype, count=count, offset=pos).astype(np.float32)
    a = a.reshape((h, w, 3) if nch == 3 else (h, w))
    return np.ascontiguousarray(a[::-1])


# Raw writers by extension: each writes a complete file to the path it is given (no atomicity;
# callers wrap them in atomic_write / atomic_write_all).
WRITERS = {".png": _png_raw, ".exr": _exr_raw, ".pfm": _pfm_raw}
