"""The TOML scene file of docs/scene-format.md: ``load_scene(path)`` and ``parse_scene(text, path)``.

Tables: ``[camera]``, ``[render]``, ``[ambient]``, ``[[lights]]`` (``type = "point" | "spot" |
"directional" | "area"``), ``[materials.NAME]`` and ``[[objects]]``. Every problem (docs/errors.md) is a
:class:`PhotometriaError` carrying the scene file, the line of the offending key and the key itself,
written as a user reads the file: ``lights[2].intensity`` is the ``intensity`` of the *second*
``[[lights]]`` table (indices are 1-based), ``materials.shiny.kd``, ``camera.fov``.

Keys that are valid but do nothing are warnings, not errors (a scene may be rendered with
``--model`` or ``--reflection`` overrides that give them meaning): ``ks``/``p`` on a lambert
material, ``two_sided`` on a material without emission, ``fov`` on an orthographic camera and
``height`` on a perspective one, ``crease_angle`` unless ``normals = "auto"``, ``normal_weighting``
with ``normals = "face"``. A material whose ``kd + ks`` (``kd`` for lambert) exceeds 1 in a channel
is warned about when the file asks for normalized reflection or the path tracer, where it would
create energy. A mesh file must exist when the scene is loaded.
"""

from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..errors import PhotometriaError, did_you_mean, warn
from ..scene import (AmbientLight, Camera, Material, Object, RenderSettings, Scene)
from ..scene._checks import choice
from ..scene.lights import LIGHT_TYPES
from ..shading.models import REGISTRY, all_params, energy_sum
from ..scene.objects import SHAPE_PARAMS, SHAPES

__all__ = ["load_scene", "parse_scene"]

TABLES = ("camera", "render", "ambient", "lights", "materials", "objects")
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf")

# The keys of each area-light shape; the rest of AreaLight's fields are common to all shapes.
AREA_SHAPE_KEYS = {"rectangle": ("center", "u", "v"), "disk": ("center", "normal", "radius"),
                   "polygon": ("vertices",)}
AREA_COMMON_KEYS = ("type", "shape", "color", "intensity", "two_sided")
# Object fields a TOML file may set directly; sizes are flat keys that go into Object.params, and
# vertices/faces are for scenes built in Python.
OBJECT_KEYS = ("shape", "mesh", "material", "translate", "rotate", "scale", "normals",
               "crease_angle", "normal_weighting", "shading", "name")


def _field_names(cls, drop=()) -> tuple:
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in drop)


CAMERA_KEYS = _field_names(Camera)
RENDER_KEYS = _field_names(RenderSettings)
AMBIENT_KEYS = _field_names(AmbientLight)
MATERIAL_KEYS = _field_names(Material, drop=("name", "kd_texture"))  # textures come from mesh files
LIGHT_KEYS = {t: ("type",) + _field_names(cls) for t, cls in LIGHT_TYPES.items() if t != "area"}


# --------------------------------------------------------------------------------------------
# Locating keys: tomllib reports no positions, so the text is scanned once more, line by line.
# --------------------------------------------------------------------------------------------

_BARE = re.compile(r"[A-Za-z0-9_-]+")


class _Scanner:
    """Records the line of every table header and ``key =`` of a (valid) TOML text.

    Paths are tuples as the parsed data is indexed: ``("lights", 1, "intensity")`` is the key of
    the second ``[[lights]]``. Keys inside inline tables and multi-line arrays are not recorded;
    a lookup falls back to the line of the key that holds them.
    """

    def __init__(self, text: str):
        self.lines: dict[tuple, int] = {}
        self._arrays: dict[tuple, int] = {}  # array-of-tables path -> how many seen so far
        self._table: tuple = ()
        self._scan(text)

    def line_of(self, path) -> int | None:
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return None

    def _record(self, path, lineno):
        for i in range(1, len(path) + 1):
            self.lines.setdefault(path[:i], lineno)

    def _resolve(self, parts) -> tuple:
        """A header's dotted name with the current index of each array of tables along it."""
        out = []
        for p in parts:
            out.append(p)
            n = self._arrays.get(tuple(out))
            if n is not None:
                out.append(n - 1)
        return tuple(out)

    def _scan(self, text):
        pending = None  # the closing delimiter of a multi-line string still open
        depth = 0  # brackets/braces open in a value that spans lines
        for lineno, line in enumerate(text.splitlines(), start=1):
            if pending is not None:
                end = self._close(line, 0, pending)
                if end is not None:
                    # The rest of the line still belongs to the value the string is part of.
                    _, pending, depth = self._value(line, end, depth)
                continue
            if depth > 0:
                _, pending, depth = self._value(line, 0, depth)
                continue
            i = _skip_ws(line, 0)
            if i >= len(line) or line[i] == "#":
                continue
            if line[i] == "[":
                self._header(line, i, lineno)
                continue
            parts, i = _key(line, i)
            if parts is None:
                continue  # cannot happen in valid TOML; locating is best effort
            self._record(self._table + tuple(parts), lineno)
            i = _skip_ws(line, i)
            if i < len(line) and line[i] == "=":
                _, pending, depth = self._value(line, i + 1, 0)

    def _header(self, line, i, lineno):
        double = line.startswith("[[", i)
        parts, _ = _key(line, i + (2 if double else 1))
        if parts is None:
            return
        if double:
            base = self._resolve(parts[:-1]) + (parts[-1],)
            self._arrays[base] = self._arrays.get(base, 0) + 1
            self._table = base + (self._arrays[base] - 1,)
        else:
            self._table = self._resolve(parts)
        self._record(self._table, lineno)

    @staticmethod
    def _close(line, i, delim):
        """Index after the closing delimiter of a multi-line string, or None if not on this line."""
        while i < len(line):
            if delim == '"""' and line[i] == "\\":
                i += 2
                continue
            if line.startswith(delim, i):
                i += 3
                # Up to two quotes just before the delimiter belong to the string.
                while i < len(line) and line[i] == delim[0] and line.startswith(delim, i - 2):
                    i += 1
                return i
            i += 1
        return None

    def _value(self, line, i, depth):
        """Scan a value from i: returns (end or None, open multi-line delimiter, bracket depth)."""
        while i < len(line):
            c = line[i]
            if c in "\"'":
                triple = c * 3
                if line.startswith(triple, i):
                    end = self._close(line, i + 3, triple)
                    if end is None:
                        return None, triple, depth
                    i = end
                    continue
                i += 1
                while i < len(line) and line[i] != c:
                    i += 2 if (c == '"' and line[i] == "\\") else 1
                i += 1
                continue
            if c in "[{":
                depth += 1
            elif c in "]}":
                depth -= 1
            elif c == "#":
                break
            i += 1
        return len(line), None, depth


def _skip_ws(line, i):
    while i < len(line) and line[i] in " \t":
        i += 1
    return i


def _key(line, i):
    """Parse a (dotted, maybe quoted) key at i: (parts, index after it) or (None, i)."""
    parts = []
    while True:
        i = _skip_ws(line, i)
        if i >= len(line):
            return None, i
        c = line[i]
        if c in "\"'":
            j = i + 1
            while j < len(line) and line[j] != c:
                j += 2 if (c == '"' and line[j] == "\\") else 1
            raw = line[i:j + 1]
            try:
                parts.append(next(iter(tomllib.loads(f"{raw} = 0"))))
            except (tomllib.TOMLDecodeError, StopIteration):
                return None, i
            i = j + 1
        else:
            m = _BARE.match(line, i)
            if not m:
                return None, i
            parts.append(m.group())
            i = m.end()
        i = _skip_ws(line, i)
        if i < len(line) and line[i] == ".":
            i += 1
            continue
        return parts, i


# --------------------------------------------------------------------------------------------
# Building the scene
# --------------------------------------------------------------------------------------------

def _show_key(path) -> str:
    """("lights", 1, "intensity") -> 'lights[2].intensity' (1-based, as a reader counts tables)."""
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p + 1}]"
        else:
            name = p if _BARE.fullmatch(p) else '"' + p.replace('"', '\\"') + '"'
            out += ("." if out else "") + name
    return out


def _article(what: str) -> str:
    return ("an " if what[:1] in "aeiou" else "a ") + what


class _Loader:
    def __init__(self, text: str, path):
        self.file = str(path)
        self.base_dir = Path(path).absolute().parent
        self.scan = _Scanner(text)

    # -- errors and warnings ------------------------------------------------------------------
    def error(self, path, message, expected=None) -> PhotometriaError:
        return PhotometriaError(message, expected, file=self.file, line=self.scan.line_of(path),
                                key=_show_key(path))

    def warn(self, path, message, at=()):
        """Warn about the table at path, on the line of its key ``at`` where given."""
        line = self.scan.line_of(tuple(path) + tuple(at))
        where = self.file + (f":{line}" if line is not None else "")
        warn(f"{where}: {_show_key(path)}: {message}")

    def build(self, cls, path, **kwargs):
        """cls(**kwargs), its error located at the line of the key it names."""
        try:
            return cls(**kwargs)
        except PhotometriaError as e:
            sub = tuple(e.key.split(".")) if e.key else ()
            raise e.located(self.file, self.scan.line_of(tuple(path) + sub), _show_key(path)) from None

    def table(self, value, path, header):
        if not isinstance(value, dict):
            raise self.error(path, f"{_show_key(path)} is not a table", f"a {header} table")
        return value

    def check_keys(self, table, path, allowed, what):
        for k in table:
            if k not in allowed:
                hint = did_you_mean(k, allowed)
                raise self.error(tuple(path) + (k,),
                                 f"{_show_key(tuple(path) + (k,))} is not a key of {what}"
                                 + (f", {hint}" if hint else ""), "one of " + ", ".join(allowed))

    # -- tables -------------------------------------------------------------------------------
    def load(self, data: dict) -> Scene:
        # Tables in the order the file has them, so that the first error reported is the first
        # in the file; material names are checked once all materials are known.
        built = {}
        for k, value in data.items():
            if k not in TABLES:
                self.unknown_top_level(k, value)
            built[k] = getattr(self, k)(value)
        render = built.get("render") or self.render({})
        camera = built.get("camera") or self.camera({})
        ambient = built.get("ambient")
        lights = built.get("lights", [])
        materials = built.get("materials", {})
        objects = built.get("objects", [])
        for i, obj in enumerate(objects):
            if isinstance(obj.material, str):
                self.material_name(obj.material, ("objects", i, "material"), materials)
        if render.reflection == "normalized" or render.renderer == "path":
            for name, m in materials.items():
                self.energy(("materials", name), m)
            for i, obj in enumerate(objects):
                if isinstance(obj.material, Material):
                    self.energy(("objects", i, "material"), obj.material)
        try:
            return Scene(camera=camera, lights=tuple(lights), ambient=ambient, materials=materials,
                         objects=tuple(objects), render=render, base_dir=self.base_dir,
                         source=self.file)
        except PhotometriaError as e:  # the loader checks everything first; this is a safety net
            raise e.located(self.file) from None

    def unknown_top_level(self, k, value):
        # A bare key before the first table most likely belongs in one (e.g. width -> [render]).
        home = [t for t, keys in (("render", RENDER_KEYS), ("camera", CAMERA_KEYS)) if k in keys]
        if home and not isinstance(value, dict):
            hint = f"put it under [{home[0]}]"
        else:
            hint = did_you_mean(k, TABLES)
        raise self.error((k,), f"{_show_key((k,))} is not a table of a scene file"
                         + (f", {hint}" if hint else ""),
                         "one of [camera], [render], [ambient], [[lights]], [materials.NAME], [[objects]]")

    def ambient(self, t) -> AmbientLight:
        t = self.table(t, ("ambient",), "[ambient]")
        self.check_keys(t, ("ambient",), AMBIENT_KEYS, "[ambient]")
        return self.build(AmbientLight, ("ambient",), **t)

    def render(self, t) -> RenderSettings:
        t = self.table(t, ("render",), "[render]")
        self.check_keys(t, ("render",), RENDER_KEYS, "[render]")
        return self.build(RenderSettings, ("render",), **t)

    def camera(self, t) -> Camera:
        t = self.table(t, ("camera",), "[camera]")
        self.check_keys(t, ("camera",), CAMERA_KEYS, "[camera]")
        cam = self.build(Camera, ("camera",), **t)
        if cam.projection == "orthographic" and "fov" in t:
            self.warn(("camera",), 'fov does nothing for projection = "orthographic" (height sets its view)',
                      at=("fov",))
        if cam.projection == "perspective" and "height" in t:
            self.warn(("camera",), 'height does nothing for projection = "perspective" (fov sets its view)',
                      at=("height",))
        return cam

    def lights(self, arr) -> list:
        if not isinstance(arr, list) or not all(isinstance(x, dict) for x in arr):
            raise self.error(("lights",), "lights is not an array of tables", "[[lights]] tables")
        return [self.light(t, ("lights", i)) for i, t in enumerate(arr)]

    def light(self, t, path):
        types = tuple(LIGHT_TYPES)
        listed = " | ".join(f'"{x}"' for x in types)
        if "type" not in t:
            raise self.error(path, f"{_show_key(path)} has no type", f"type = {listed}")
        kind = self.build(choice, path, value=t["type"], key="type", choices=types)
        kw = {k: v for k, v in t.items() if k != "type"}
        if kind == "area":
            shape = self.build(choice, path, value=t.get("shape", "rectangle"), key="shape",
                               choices=tuple(AREA_SHAPE_KEYS))
            allowed = AREA_COMMON_KEYS + AREA_SHAPE_KEYS[shape]
            for k in t:
                other = [s for s, keys in AREA_SHAPE_KEYS.items() if k in keys and s != shape]
                if k not in allowed and other:
                    raise self.error(path + (k,), f'{_show_key(path + (k,))} is a key of an area light '
                                     f'of shape "{other[0]}", not "{shape}"',
                                     f'keys of shape "{shape}": ' + ", ".join(AREA_SHAPE_KEYS[shape]))
            self.check_keys(t, path, allowed, f'an area light of shape "{shape}"')
        else:
            self.check_keys(t, path, LIGHT_KEYS[kind], _article(f"{kind} light"))
        return self.build(LIGHT_TYPES[kind], path, **kw)

    def materials(self, t) -> dict:
        t = self.table(t, ("materials",), "[materials.NAME]")
        return {name: self.material(m, ("materials", name), name) for name, m in t.items()}

    def material(self, t, path, name="") -> Material:
        t = self.table(t, path, "[materials.NAME]" if path[0] == "materials" else "material = {...}")
        self.check_keys(t, path, MATERIAL_KEYS, "a material")
        m = self.build(Material, path, name=name, **t)
        # A key of another model (ks, p, roughness) does nothing for this one: say so, and whose it is.
        idle = [k for k in all_params() if k in t and k not in REGISTRY[m.model].params]
        if idle:
            users = [name for name, mod in REGISTRY.items() if any(k in mod.params for k in idle)]
            self.warn(path, f'{" and ".join(idle)} do{"es" if len(idle) == 1 else ""} '
                      f'nothing for model = "{m.model}" (they apply to ' + " and ".join(users) + ")",
                      at=(idle[0],))
        if "two_sided" in t and m.emission is None:
            self.warn(path, "two_sided does nothing without emission", at=("two_sided",))
        return m

    def energy(self, path, m: Material):
        """Warn where a material reflects more than it receives under normalized reflection."""
        what, total = energy_sum(m)
        if max(total) > 1 + 1e-9:  # kd = 0.6, ks = 0.4 must not warn for a rounding error
            self.warn(path, f"{what} > 1 is not energy-conserving under normalized reflection")

    def objects(self, arr) -> list:
        if not isinstance(arr, list) or not all(isinstance(x, dict) for x in arr):
            raise self.error(("objects",), "objects is not an array of tables", "[[objects]] tables")
        return [self.object(t, ("objects", i)) for i, t in enumerate(arr)]

    def object(self, t, path) -> Object:
        shape = None
        if "shape" in t:
            shape = self.build(choice, path, value=t["shape"], key="shape", choices=SHAPES)
        sizes = SHAPE_PARAMS[shape] if shape else {}
        kw, params = {}, {}
        for k, v in t.items():
            if k in OBJECT_KEYS:
                kw[k] = v
            elif k in sizes:
                params[k] = v
            else:
                owners = [s for s in SHAPES if k in SHAPE_PARAMS[s]]
                key = _show_key(path + (k,))
                if owners and shape:
                    raise self.error(path + (k,), f'{key} is a size of shape "{owners[0]}", not "{shape}"',
                                     f"sizes of a {shape}: " + ", ".join(sizes))
                if owners:
                    raise self.error(path + (k,), f"{key} is a shape size, but this object has no shape",
                                     'shape = "' + '" | "'.join(owners) + '", or no size keys for a mesh')
                what = f'an object of shape "{shape}"' if shape else "an object"
                self.check_keys({k: v}, path, OBJECT_KEYS + tuple(sizes), what)
        if "material" in kw:
            kw["material"] = self.object_material(kw["material"], path + ("material",))
        if "name" in kw and not isinstance(kw["name"], str):
            raise self.error(path + ("name",), f"{_show_key(path + ('name',))} = {kw['name']!r} is not a string",
                             'name = "..."')
        if "mesh" in kw and "shape" not in kw:
            self.mesh_file(kw["mesh"], path + ("mesh",))
        obj = self.build(Object, path, params=params, **kw)
        normals = obj.normals
        if "crease_angle" in t and normals != "auto":
            self.warn(path, f'crease_angle does nothing with normals = "{normals}" '
                      '(it splits computed normals for "auto")', at=("crease_angle",))
        if "normal_weighting" in t and normals == "face":
            self.warn(path, 'normal_weighting does nothing with normals = "face"', at=("normal_weighting",))
        return obj

    def object_material(self, value, path):
        if isinstance(value, dict):
            return self.material(value, path)
        if isinstance(value, str):
            return value
        raise self.error(path, f"{_show_key(path)} = {value!r} is neither a material name nor a table",
                         'material = "NAME" or material = {kd = ...}')

    def material_name(self, value, path, materials):
        if value not in materials:
            hint = did_you_mean(value, materials)
            raise self.error(path, f'{_show_key(path)} = "{value}" is not a defined material'
                             + (f", {hint}" if hint else ""),
                             "a name defined by a [materials.NAME] table, or an inline table {kd = ...}")

    def mesh_file(self, value, path):
        if not isinstance(value, str):
            raise self.error(path, f"{_show_key(path)} = {value!r} is not a file name", 'mesh = "file.obj"')
        if Path(value).suffix.lower() not in MESH_SUFFIXES:
            raise self.error(path, f'{_show_key(path)} = "{value}" is not a mesh file type',
                             "a file ending in " + ", ".join(MESH_SUFFIXES))
        full = self.base_dir / value
        if not full.is_file():
            what = f"is a folder ({full})" if full.is_dir() else f"no such file {full}"
            raise self.error(path, f'{_show_key(path)} = "{value}": {what}',
                             "a mesh file, relative to the scene file's folder")


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------

_AT = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def parse_scene(text: str, path="<string>") -> Scene:
    """A Scene from TOML text; ``path`` names it in messages and its folder resolves mesh files."""
    file = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = str(e.args[0] if e.args else e)
        m = _AT.search(msg)
        line = getattr(e, "lineno", None)
        if m:
            msg, line, col = msg[:m.start()], line or int(m.group(1)), int(m.group(2))
            msg += f" at column {col}"
        elif msg.endswith("(at end of document)"):
            msg, line = msg[: -len("(at end of document)")].rstrip() + " at the end of the file", \
                max(1, len(text.splitlines()))
        raise PhotometriaError(f"TOML syntax error: {msg[:1].lower() + msg[1:]}", "valid TOML 1.0, see toml.io",
                               file=file, line=line) from None
    except ValueError as e:  # e.g. an integer literal beyond Python's digit limit
        raise PhotometriaError(f"TOML value error: {e}", "valid TOML 1.0, see toml.io", file=file) from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise PhotometriaError("TOML nested too deeply", "arrays and tables nested a few levels deep",
                               file=file) from None
    return _Loader(text, path).load(data)


def load_scene(path) -> Scene:
    """Read and validate a ``.toml`` scene file (docs/scene-format.md); bad input raises PhotometriaError."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise PhotometriaError("no such file", "an existing scene file", file=path) from None
    except IsADirectoryError:
        raise PhotometriaError("is a directory, not a scene file", "a .toml scene file", file=path) from None
    except PermissionError:
        raise PhotometriaError("cannot be read: permission denied", "a readable scene file", file=path) from None
    except OSError as e:
        raise PhotometriaError(f"cannot be read: {e.strerror or e}", "a readable scene file", file=path) from None
    if raw.startswith(b"\xef\xbb\xbf"):  # a UTF-8 byte-order mark, as some Windows editors write
        raw = raw[3:]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise PhotometriaError(f"is not UTF-8 text (byte {e.start})", "a UTF-8 encoded TOML file",
                               file=path, line=line) from None
    return parse_scene(text, path)
