"""glTF 2.0 scenes and meshes (``.gltf``, ``.glb``): nodes, cameras, ``KHR_lights_punctual``
lights, triangle geometry and materials (docs/conventions.md, docs/lights/point.md, docs/scene-format.md, docs/errors.md).

This module is the document: :func:`read_gltf` reads the JSON (of a ``.glb``: its 12-byte
header, JSON chunk and BIN chunk) into a :class:`GltfDocument` of checked accessors, buffers and
the scene's node tree (:func:`scene_nodes`). A file is read once; the modules that use it take the
document:

- :mod:`photometria.io.gltf_mesh`: :func:`~photometria.io.gltf_mesh.mesh_parts`, the geometry alone
  (``mesh = "x.glb"`` in a TOML scene): one part per placed triangle primitive, in world space;
- :mod:`photometria.io.gltf_material`: ``pbrMetallicRoughness`` and ``baseColorTexture`` as Materials;
- :mod:`photometria.io.gltf_scene`: the whole file as a scene (``photometria render scene.glb``),
  its cameras and ``KHR_lights_punctual`` lights.

The JSON is parsed here, not by trimesh: trimesh drops the geometry of a node that also holds a
camera, fails on meshes below a camera node and loads nothing from a file without ``scenes``.

**Nodes.** The scene is ``scenes[scene]`` (``scene`` defaults to 0); a file without ``scenes``
shows all its root nodes. A node's local transform is its ``matrix`` (column-major) or
``T·R·S`` from ``translation``, ``rotation`` (unit quaternion x, y, z, w) and ``scale``; a
child's world matrix is its parent's times its own. Nodes with a zero scale are hidden (glTF's
idiom), and skipped. glTF units are metres, +Y up, as photometria's.

**Cameras.** The first camera in node order (the lowest node index in the scene) is used; it
looks along its node's −Z with +Y up. Perspective ``yfov`` (radians) → ``fov`` (degrees,
vertical); orthographic ``ymag`` → ``Camera(projection="orthographic", height=2·ymag)``. Image
size (docs/scene-format.md): ``width``/``height`` given are used as they are, keeping the vertical field of
view (so both override the camera's aspect ratio); a missing one follows the camera's
``aspectRatio`` (orthographic: ``xmag/ymag``) from a width of 640, or takes the usual default
(640 × 480) when the camera gives none. ``znear``/``zfar`` are not used (no clipping planes).
Without a camera in the scene, the automatic camera of a bare mesh frames the geometry
(:mod:`photometria.io.bare_mesh`).

**Lights** (``KHR_lights_punctual``, photometric units as docs/conventions.md): ``point`` → PointLight,
``spot`` → SpotLight (``intensity`` in candela), ``directional`` → DirectionalLight (lux);
``color`` (default [1, 1, 1]), ``intensity`` (default 1). ``range`` → ``range``: the falloff is
glTF's inverse square times ``clamp(1 − (d/range)⁴, 0, 1)``, exactly as docs/lights/point.md has it. A directional
light's ``range`` is ignored with a warning. Spot ``innerConeAngle`` (default 0) and
``outerConeAngle`` (default π/4), radians in [0, π/2], → ``inner_angle``/``outer_angle``
(degrees), with glTF's smooth ``t²`` fade between them; inner > outer is an error (inner = outer
is accepted: a hard edge). A light shines from its node's origin along the node's −Z. Only
lights placed by a node of the scene light it; a definition no node uses is ignored with a
warning. When no light is placed, the key/fill/rim rig of a bare mesh lights the geometry.
glTF has no ambient light; a file with lights gets none.

**Materials** (``pbrMetallicRoughness``) become the lecture's models:

- A material that gives neither ``metallicFactor`` nor ``roughnessFactor`` is ``"lambert"``
  with ``kd`` = ``baseColorFactor`` (docs/scene-format.md: "base colour → kd": such files nearly always mean
  a plain colour, although glTF's defaults would make them a rough metal).
- Otherwise, with base colour b, metallic m (default 1) and roughness r (default 1), as glTF's
  BRDF approximates: ``"blinn-phong"`` with ``kd = b·(1 − m)``, ``ks = 0.04·(1 − m) + b·m``
  (a dielectric's 4 % Fresnel reflectance, a metal's coloured one), ``p = 2/r⁴ − 2`` (the
  Blinn-Phong exponent whose lobe matches the microfacet distribution of GGX roughness α = r²,
  Walter et al. 2007) clamped to [1, 10⁴], and ``ka = min(1, kd + ks)`` (what the surface
  reflects of a uniform ambient light). ``kd + ks`` exceeds 1 by at most 0.04·(1 − m).
- ``emissiveFactor`` × ``KHR_materials_emissive_strength.emissiveStrength`` → ``emission``
  (nits), ``two_sided = doubleSided``.
- ``baseColorTexture`` (its image from a file beside the glTF, a data URI or a .glb bufferView,
  PNG or JPEG, sRGB-decoded; its sampler's ``wrapS``/``wrapT``; ``TEXCOORD_0``, v = 0 at the top
  of the image) → ``kd_texture``, multiplying ``kd`` (so ``baseColorFactor`` scales it; for a
  metal it is b·(1 − m)·texture; ``ks`` is untextured). Another ``texCoord`` than 0 or an image in
  another format draws untextured (a warning); a missing or unreadable image file is an error.
  Other textures, vertex colours, alpha, skins and morph targets are ignored (with a warning). A
  primitive without a material gets photometria's default material. A primitive without
  ``NORMAL`` is shaded with face normals in a glTF scene, as glTF requires flat normals then.

**Bad input** is a :class:`PhotometriaError` naming the file and, as a JSON pointer
(``/extensions/KHR_lights_punctual/lights/0/spot``), the element.
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import struct
import urllib.parse
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import PhotometriaError, warn
from ..scene._checks import range_text

__all__ = ["read_gltf", "scene_nodes", "GltfDocument"]

LIMIT = 1e15  # docs/errors.md
LIGHTS_EXT = "KHR_lights_punctual"
EMISSIVE_EXT = "KHR_materials_emissive_strength"
# Extensions this loader reads, or whose absence changes nothing it renders.
KNOWN_EXTENSIONS = {LIGHTS_EXT, EMISSIVE_EXT, "KHR_mesh_quantization", "KHR_texture_transform",
                    "KHR_materials_variants", "KHR_texture_basisu", "EXT_texture_webp"}
COMPRESSION_EXTENSIONS = {"KHR_draco_mesh_compression", "EXT_meshopt_compression"}

COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32,
                   5126: np.float32}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
INDEX_TYPES = (5121, 5123, 5125)
MAX_UNBACKED = 1 << 24  # elements of an accessor without a bufferView (all zeros): no memory bombs
DEFAULT_WIDTH = 640
F0_DIELECTRIC = 0.04
P_MIN, P_MAX = 1.0, 1e4
_TEXTURE_KEYS = ("baseColorTexture", "metallicRoughnessTexture", "normalTexture", "occlusionTexture",
                 "emissiveTexture")


# ------------------------------------------------------------------------------- the document

class GltfDocument:
    """A parsed glTF file: ``json`` (the document), ``bin`` (a GLB's BIN chunk, or None) and
    checked accessors for its parts. ``notes`` collects warnings about the file as a whole, given
    once by whoever uses it (:func:`gltf_mesh_parts` or :func:`load_gltf_scene`)."""

    def __init__(self, path: Path, doc: dict, bin_chunk: Optional[bytes]):
        self.path = Path(path)
        self.json = doc
        self.bin = bin_chunk
        self.notes: list[str] = []
        self.skipped: list[str] = []  # what _mesh_parts left out (points, lines, hidden nodes)
        self.scene_notes: list[str] = []  # about lights and cameras: load_gltf_scene's alone
        self._buffers: dict = {}
        self._meshes: dict = {}
        self._materials: dict = {}
        self._textures: dict = {}
        self._walk = None

    # -- errors and checked values ------------------------------------------------------------
    def data_uri(self, uri: str, pointer: str, example: str) -> bytes:
        """The bytes of a base64 ``data:`` URI (buffers and images alike)."""
        head, comma, payload = uri.partition(",")
        if not comma or not head.endswith(";base64"):
            raise self.error(pointer, "is a data URI that is not base64", example)
        try:
            return base64.b64decode(payload, validate=True)
        except (binascii.Error, ValueError):
            raise self.error(pointer, "holds invalid base64 data", "a valid base64 data URI") from None

    def error(self, pointer: str, message: str, expected: str) -> PhotometriaError:
        """The error at JSON pointer ``pointer``. A message about a value ("= 3 ...", "is ...")
        names the value's key in the message and its owner as the location: ``/nodes/0: mesh = 3
        refers to ...``, ``/scenes/0: nodes is an object, not an array``."""
        last = pointer.rsplit("/", 1)[-1]
        if message.startswith("= ") or (message.startswith("is ") and last and not last.isdigit()):
            owner, name = _split_pointer(pointer)
            return PhotometriaError(f"{name} {message}", expected, file=self.path, key=owner or None)
        return PhotometriaError(message, expected, file=self.path, key=pointer or "/")

    def note(self, message: str, scene: bool = False) -> None:
        notes = self.scene_notes if scene else self.notes
        if message not in notes:
            notes.append(message)

    def flush_notes(self, scene: bool = False) -> None:
        for message in (self.scene_notes if scene else self.notes):
            warn(f"{self.path}: {message}")
        if scene:
            self.scene_notes = []
        else:
            self.notes = []

    def obj(self, value, pointer: str) -> dict:
        if not isinstance(value, dict):
            raise self.error(pointer, f"is {kind_of(value)}, not a JSON object", "an object {...}")
        return value

    def array(self, name: str) -> list:
        """A top-level array such as ``nodes`` ([] where absent)."""
        value = self.json.get(name, [])
        if not isinstance(value, list):
            raise self.error(f"/{name}", f"is {kind_of(value)}, not an array", "an array [...]")
        return value

    def item(self, name: str, index: int) -> dict:
        return self.obj(self.array(name)[index], f"/{name}/{index}")

    def ref(self, value, name: str, pointer: str) -> int:
        """An index into the top-level array ``name``."""
        n = len(self.array(name))
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(pointer, f"= {show(value)} is not an index", f"an integer index into /{name}")
        if not 0 <= value < n:
            raise self.error(pointer, f"= {value} refers to {name}[{value}], but the file has "
                             + (f"{n} {name}" if n else f"no {name}"),
                             f"an index 0..{n - 1}" if n else f"a /{name} array")
        return value

    def integer(self, value, pointer: str, lo: int = 0, hi: Optional[int] = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < lo or (hi is not None and value > hi):
            rng = range_text(lo, hi, False, False, True)
            raise self.error(pointer, f"= {show(value)} is not {rng}", rng)
        return value

    def number(self, value, pointer: str, lo=None, hi=None, lo_open=False, hi_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(pointer, f"= {show(value)} is not a number", "a number")
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
        if not math.isfinite(v) or abs(v) > LIMIT:
            raise self.error(pointer, f"= {show(value)} is not a finite number", f"a magnitude <= {LIMIT:g}")
        if (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and (v > hi or (hi_open and v == hi))):
            raise self.error(pointer, f"= {show(value)} is out of range", range_text(lo, hi, lo_open, hi_open, False))
        return v

    def numbers(self, value, n: int, pointer: str, lo=None, hi=None) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            raise self.error(pointer, f"= {show(value)} is not {n} numbers", f"an array of {n} numbers")
        return tuple(self.number(x, f"{pointer}/{i}", lo=lo, hi=hi) for i, x in enumerate(value))

    def unit_numbers(self, value, n: int, pointer: str) -> tuple:
        """n numbers in [0, 1] (a colour factor); values within 1e-6 beyond are clamped."""
        raw = self.numbers(value, n, pointer)
        for i, x in enumerate(raw):
            if not -1e-6 <= x <= 1 + 1e-6:
                raise self.error(f"{pointer}/{i}", f"= {x:g} is out of range", "a number in [0, 1]")
        return tuple(min(1.0, max(0.0, x)) for x in raw)

    def extension(self, owner: dict, name: str, pointer: str) -> Optional[dict]:
        exts = owner.get("extensions")
        if exts is None:
            return None
        exts = self.obj(exts, f"{pointer}/extensions")
        if name not in exts:
            return None
        return self.obj(exts[name], f"{pointer}/extensions/{name}")

    # -- binary data --------------------------------------------------------------------------
    def buffer(self, index: int) -> bytes:
        if index in self._buffers:
            return self._buffers[index]
        ptr = f"/buffers/{index}"
        b = self.item("buffers", index)
        length = self.integer(b.get("byteLength"), f"{ptr}/byteLength", lo=1)
        uri = b.get("uri")
        if uri is None:
            if index != 0 or self.bin is None:
                raise self.error(ptr, "has no uri" + (", and the file has no GLB BIN chunk" if index == 0 else ""),
                                 "a uri, or buffer 0 of a .glb with a BIN chunk")
            data = self.bin
        elif not isinstance(uri, str):
            raise self.error(f"{ptr}/uri", f"= {show(uri)} is not a string", "a data: URI or a relative file name")
        elif uri.startswith("data:"):
            data = self.data_uri(uri, f"{ptr}/uri", "data:application/octet-stream;base64,...")
        else:
            data = self._external(uri, f"{ptr}/uri", "buffer")
        if len(data) < length:
            raise self.error(ptr, f"holds {len(data)} bytes, but its byteLength is {length}",
                             "at least byteLength bytes of data")
        self._buffers[index] = data
        return data

    def _external(self, uri: str, pointer: str, what: str) -> bytes:
        if "://" in uri or uri.startswith(("/", "\\")):
            raise self.error(pointer, f"= {show(uri)} is not a relative file name",
                             "a data: URI or a file name relative to the glTF file")
        p = self.path.parent / urllib.parse.unquote(uri)
        try:
            return p.read_bytes()
        except OSError as e:
            raise self.error(pointer, f"{what} file {str(p)!r} cannot be read: {e.strerror or e}",
                             "the file beside the glTF file") from None

    def view(self, index: int) -> tuple[memoryview, Optional[int]]:
        ptr = f"/bufferViews/{index}"
        v = self.item("bufferViews", index)
        data = self.buffer(self.ref(v.get("buffer"), "buffers", f"{ptr}/buffer"))
        offset = self.integer(v.get("byteOffset", 0), f"{ptr}/byteOffset")
        length = self.integer(v.get("byteLength"), f"{ptr}/byteLength", lo=1)
        stride = v.get("byteStride")
        if stride is not None:
            stride = self.integer(stride, f"{ptr}/byteStride", lo=4, hi=252)
        if offset + length > len(data):
            raise self.error(ptr, f"bytes {offset}..{offset + length} lie beyond its buffer of {len(data)} bytes",
                             "a view inside its buffer")
        return memoryview(data)[offset:offset + length], stride

    def accessor(self, index: int, pointer: str, types: tuple) -> np.ndarray:
        """Accessor ``index`` as a (count, components) array: float64, or int64 for an index
        accessor (``types == ("SCALAR",)``); normalized integers are scaled to [0, 1] / [−1, 1]."""
        ptr = f"/accessors/{index}"
        a = self.item("accessors", index)
        ctype = a.get("componentType")
        # Test the type first: a list or a table (unhashable) is as wrong as an unknown number.
        if not isinstance(ctype, int) or isinstance(ctype, bool) or ctype not in COMPONENT_TYPES:
            raise self.error(f"{ptr}/componentType", f"= {show(ctype)} is not a component type",
                             "one of 5120, 5121, 5122, 5123, 5125, 5126")
        kind = a.get("type")
        if kind not in types:
            raise self.error(f"{ptr}/type", f"= {show(kind)}, but {pointer} needs " + " or ".join(types),
                             "an accessor of type " + " or ".join(types))
        count = self.integer(a.get("count"), f"{ptr}/count", lo=1)
        ncomp = TYPE_SIZES[kind]
        dtype = np.dtype(COMPONENT_TYPES[ctype]).newbyteorder("<")
        elem = ncomp * dtype.itemsize
        if "bufferView" in a:
            data, stride = self.view(self.ref(a["bufferView"], "bufferViews", f"{ptr}/bufferView"))
            offset = self.integer(a.get("byteOffset", 0), f"{ptr}/byteOffset")
            stride = stride or elem
            if stride < elem:
                raise self.error(ptr, f"has elements of {elem} bytes but a byteStride of {stride}",
                                 "a byteStride of at least the element size")
            need = offset + stride * (count - 1) + elem
            if need > len(data):
                raise self.error(ptr, f"needs {need} bytes, but its buffer view has {len(data)}",
                                 "count elements inside the buffer view")
            arr = np.ndarray((count, ncomp), dtype=dtype, buffer=data, offset=offset,
                             strides=(stride, dtype.itemsize)).copy()
        else:
            if count * ncomp > MAX_UNBACKED:
                raise self.error(ptr, f"has {count} elements and no bufferView", f"at most {MAX_UNBACKED} elements")
            arr = np.zeros((count, ncomp), dtype=dtype)
        if "sparse" in a:
            self._sparse(arr, self.obj(a["sparse"], f"{ptr}/sparse"), f"{ptr}/sparse", count, dtype, ncomp)
        if types == ("SCALAR",) and ctype in INDEX_TYPES:
            return arr.astype(np.int64)
        out = arr.astype(np.float64)
        normalized = a.get("normalized", False)
        if not isinstance(normalized, bool):
            raise self.error(f"{ptr}/normalized", f"= {show(normalized)} is not true or false", "true or false")
        if normalized and ctype != 5126:
            top = float(np.iinfo(dtype).max)
            out = out / top
            if np.iinfo(dtype).min < 0:
                out = np.maximum(out, -1.0)
        return out

    def _sparse(self, arr, sp, ptr, count, dtype, ncomp):
        n = self.integer(sp.get("count"), f"{ptr}/count", lo=1, hi=count)
        idx = self.obj(sp.get("indices"), f"{ptr}/indices")
        vals = self.obj(sp.get("values"), f"{ptr}/values")
        ictype = idx.get("componentType")
        if ictype not in INDEX_TYPES or isinstance(ictype, bool):
            raise self.error(f"{ptr}/indices/componentType", f"= {show(ictype)} is not an index type", "5121, 5123 or 5125")
        idtype = np.dtype(COMPONENT_TYPES[ictype]).newbyteorder("<")
        ind = self._packed(idx, f"{ptr}/indices", n, idtype, 1).reshape(-1).astype(np.int64)
        if ind.size and (ind.max() >= count):
            raise self.error(f"{ptr}/indices", f"refers to element {int(ind.max())} of {count}", f"indices 0..{count - 1}")
        arr[ind] = self._packed(vals, f"{ptr}/values", n, dtype, ncomp)

    def _packed(self, spec, ptr, n, dtype, ncomp):
        data, _ = self.view(self.ref(spec.get("bufferView"), "bufferViews", f"{ptr}/bufferView"))
        offset = self.integer(spec.get("byteOffset", 0), f"{ptr}/byteOffset")
        size = n * ncomp * dtype.itemsize
        if offset + size > len(data):
            raise self.error(ptr, f"needs {offset + size} bytes, but its buffer view has {len(data)}",
                             "the data inside its buffer view")
        return np.frombuffer(bytes(data[offset:offset + size]), dtype=dtype).reshape(n, ncomp)


def _split_pointer(pointer: str) -> tuple[str, str]:
    """'/nodes/0/children/3' -> ('/nodes/0', 'children[3]'); '/scene' -> ('', 'scene')."""
    parts = pointer.split("/")[1:]
    tail = ""
    while parts and parts[-1].isdigit() and len(parts) > 1:
        tail = f"[{parts.pop()}]" + tail
    name = (parts.pop() if parts else "") + tail
    return ("/" + "/".join(parts)) if parts else "", name


def kind_of(value) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), "a number")


def show(value) -> str:
    try:
        text = json.dumps(value)  # as the file writes it: NaN, true, "name"
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


# ------------------------------------------------------------------------------- reading

def read_gltf(path) -> GltfDocument:
    """Read a ``.gltf`` (JSON) or ``.glb`` (binary) file into a :class:`GltfDocument`.

    Checks the container and ``asset.version`` (2.x); notes (does not yet warn about)
    extensions it cannot honour. Raises PhotometriaError for a missing, unreadable or malformed
    file, and for required compression extensions (Draco, meshopt).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise PhotometriaError("no such file", "an existing .gltf or .glb file", file=path) from None
    except IsADirectoryError:
        raise PhotometriaError("is a folder, not a glTF file", "a .gltf or .glb file", file=path) from None
    except OSError as e:
        raise PhotometriaError(f"cannot be read: {e.strerror or e}", "a readable glTF file", file=path) from None
    if not data.strip():
        raise PhotometriaError("the file is empty", "a glTF 2.0 file", file=path)
    bin_chunk = None
    if data[:4] == b"glTF":
        text, bin_chunk = _glb_chunks(path, data)
    elif path.suffix.lower() == ".glb":
        raise PhotometriaError("not a binary glTF file (it does not start with 'glTF')",
                               "a .glb file: 12-byte header, JSON chunk, BIN chunk", file=path)
    else:
        text = data
    if text.startswith(b"\xef\xbb\xbf"):
        text = text[3:]
    try:
        doc = json.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise PhotometriaError("not a text glTF file (not UTF-8)", "a JSON .gltf file (or a binary .glb)", file=path) from None
    except json.JSONDecodeError as e:
        raise PhotometriaError(f"invalid glTF JSON: {e.msg}", "a JSON .gltf file", file=path,
                               line=e.lineno if bin_chunk is None and data[:4] != b"glTF" else None) from None
    except RecursionError:
        raise PhotometriaError("invalid glTF JSON: nested too deeply", "a JSON .gltf file", file=path) from None
    if not isinstance(doc, dict):
        raise PhotometriaError(f"the glTF JSON is {kind_of(doc)}, not an object", "a JSON object {\"asset\": ...}", file=path)
    d = GltfDocument(path, doc, bin_chunk)
    asset = doc.get("asset")
    if not isinstance(asset, dict) or "version" not in asset:
        raise d.error("/asset", "is missing or has no version", 'a glTF 2.0 file: "asset": {"version": "2.0"}')
    version = asset["version"]
    if not isinstance(version, str) or version.split(".")[0] != "2":
        raise d.error("/asset/version", f"= {show(version)} is not a glTF 2.x version",
                      'a glTF 2.0 file ("version": "2.0")')
    for key in ("extensionsUsed", "extensionsRequired"):
        if not isinstance(doc.get(key, []), list) or not all(isinstance(x, str) for x in doc.get(key, [])):
            raise d.error(f"/{key}", "is not an array of names", "an array of extension names")
    required = [x for x in doc.get("extensionsRequired", [])]
    packed = [x for x in required if x in COMPRESSION_EXTENSIONS]
    if packed:
        raise d.error("/extensionsRequired", f"needs {packed[0]} (compressed geometry), which photometria cannot decode",
                      "uncompressed geometry (e.g. re-export without compression)")
    unknown = [x for x in required if x not in KNOWN_EXTENSIONS]
    if unknown:
        d.note(f"requires {', '.join(unknown)}, which photometria ignores; the render may differ")
    return d


def _glb_chunks(path: Path, data: bytes):
    """The JSON and BIN chunks of a GLB (glTF 2.0 §4.4)."""
    def bad(message):
        return PhotometriaError(message, "a valid .glb: 12-byte header, JSON chunk, optional BIN chunk", file=path)
    if len(data) < 20:
        raise bad(f"a binary glTF file of {len(data)} bytes is truncated")
    _magic, version, length = struct.unpack_from("<4sII", data, 0)
    if version != 2:
        raise bad(f"binary glTF version {version} is not supported")
    if length > len(data):
        raise bad(f"the header says {length} bytes, the file has {len(data)} (truncated)")
    pos, chunks = 12, []
    while pos + 8 <= length:
        clen, ctype = struct.unpack_from("<I4s", data, pos)
        if pos + 8 + clen > length:
            raise bad(f"chunk {len(chunks)} ({ctype!r}) runs past the end of the file")
        chunks.append((ctype, data[pos + 8:pos + 8 + clen]))
        pos += 8 + clen + (-clen % 4)
    if not chunks or chunks[0][0] != b"JSON":
        raise bad("the first chunk is not JSON")
    bins = [c for t, c in chunks[1:] if t == b"BIN\x00"]
    return chunks[0][1], (bins[0] if bins else None)


# ------------------------------------------------------------------------------- nodes

def _node_matrix(d: GltfDocument, node: dict, ptr: str) -> np.ndarray:
    if "matrix" in node:
        m = d.numbers(node["matrix"], 16, f"{ptr}/matrix")
        M = np.array(m, dtype=np.float64).reshape(4, 4).T  # column-major
        if not np.allclose(M[3], (0.0, 0.0, 0.0, 1.0), atol=1e-6):
            raise d.error(f"{ptr}/matrix", "is not an affine transform (its last row is not 0, 0, 0, 1)",
                          "a column-major affine 4×4 matrix")
        M[3] = (0.0, 0.0, 0.0, 1.0)
        if any(k in node for k in ("translation", "rotation", "scale")):
            d.note(f"{ptr} has both a matrix and translation/rotation/scale; the matrix is used")
        return M
    t = d.numbers(node.get("translation", [0, 0, 0]), 3, f"{ptr}/translation")
    q = d.numbers(node.get("rotation", [0, 0, 0, 1]), 4, f"{ptr}/rotation")
    s = d.numbers(node.get("scale", [1, 1, 1]), 3, f"{ptr}/scale")
    qn = math.sqrt(sum(c * c for c in q))
    if qn < 1e-12:
        raise d.error(f"{ptr}/rotation", "is a zero quaternion", "a unit quaternion [x, y, z, w]")
    x, y, z, w = (c / qn for c in q)
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    M = np.eye(4)
    M[:3, :3] = R * np.asarray(s, dtype=np.float64)[None, :]
    M[:3, 3] = t
    return M


def scene_nodes(d: GltfDocument) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) of every node of the scene, depth first in file order."""
    if d._walk is not None:
        return d._walk
    nodes = d.array("nodes")
    children: list[list[int]] = []
    parent: dict = {}
    for i in range(len(nodes)):
        node = d.item("nodes", i)
        kids = node.get("children", [])
        if not isinstance(kids, list):
            raise d.error(f"/nodes/{i}/children", f"is {kind_of(kids)}, not an array", "an array of node indices")
        ks = [d.ref(k, "nodes", f"/nodes/{i}/children/{j}") for j, k in enumerate(kids)]
        for k in ks:
            if k in parent or k == i:
                raise d.error(f"/nodes/{i}/children", f"makes node {k} " +
                              ("its own child" if k == i else f"a child of both node {parent[k]} and node {i}"),
                              "a strict tree: every node has at most one parent")
            parent[k] = i
        children.append(ks)
    scenes = d.json.get("scenes")
    if scenes is None or scenes == []:
        if "scene" in d.json:
            raise d.error("/scene", "is given, but the file has no scenes", "a /scenes array")
        roots = [i for i in range(len(nodes)) if i not in parent]
        if nodes and not roots:
            raise d.error("/nodes", "form a cycle: every node is another's child", "a tree of nodes")
    else:
        s = d.ref(d.json.get("scene", 0), "scenes", "/scene")
        sc = d.item("scenes", s)
        rs = sc.get("nodes", [])
        if not isinstance(rs, list):
            raise d.error(f"/scenes/{s}/nodes", f"is {kind_of(rs)}, not an array", "an array of node indices")
        roots = [d.ref(r, "nodes", f"/scenes/{s}/nodes/{j}") for j, r in enumerate(rs)]
        for r in roots:
            if r in parent:
                raise d.error(f"/scenes/{s}/nodes", f"lists node {r}, which is a child of node {parent[r]}",
                              "root nodes only")
    out, seen = [], set()
    stack = [(r, np.eye(4)) for r in reversed(roots)]
    while stack:
        i, P = stack.pop()
        if i in seen:
            raise d.error("/nodes", f"node {i} is reached twice (a cycle, or listed twice)", "a tree of nodes")
        seen.add(i)
        M = P @ _node_matrix(d, nodes[i], f"/nodes/{i}")
        out.append((i, M))
        stack.extend((k, M) for k in reversed(children[i]))
    d._walk = out
    return out


def singular(M: np.ndarray) -> bool:
    A = M[:3, :3]
    scale = max(float(np.abs(A).max()), 1e-300)
    return abs(float(np.linalg.det(A / scale))) < 1e-12
