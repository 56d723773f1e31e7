"""Parameters by name: one dotted path for every value of a scene (docs/parameters.md).

``camera.KEY``, ``render.KEY``, ``ambient.KEY``, ``lights.N.KEY`` (N 0-based in scene order),
``materials.NAME.KEY`` and ``objects.N.KEY`` (an object's fields and its shape's size keys, e.g.
``objects.0.radius``). The same paths serve the command line (``--set``), ``Scene.with_values``,
a render session's ``Renderer.set``, the viewer's controls and sweeps: one parser and one
validator for all of them.

A new value goes through the same dataclass checks as a scene file's (the objects are rebuilt with
``dataclasses.replace``), so a bad value is a :class:`PhotometriaError` located at its path, and
the scene it would have changed is left as it was. Everything the change does not touch keeps its
identity (the same ``Object`` instance, the same ``Material``), which is what lets a render session
keep built geometry when only a material, a light or the camera changes.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..errors import PhotometriaError, did_you_mean
from .camera import Camera
from .lights import LIGHT_TYPES, AmbientLight, AreaLight
from .material import Material
from .objects import MIN_SEGMENTS, SHAPE_PARAMS, Object
from .settings import RenderSettings

__all__ = ["parse_value", "parse_assignment", "apply_values", "parameter_paths", "plain", "split_path", "set_values", "set_error", "TABLES"]

TABLES = ("camera", "render", "ambient", "lights", "materials", "objects")
# Object fields a path may set; vertices/faces/uvs are arrays built in code, not parameters.
OBJECT_FIELDS = ("mesh", "shape", "material", "translate", "rotate", "scale", "normals", "crease_angle",
                 "normal_weighting", "shading", "name")


def _fields(cls, drop=()) -> tuple:
    return tuple(f.name for f in dataclasses.fields(cls) if f.name not in drop)


CAMERA_KEYS = _fields(Camera)
RENDER_KEYS = _fields(RenderSettings)
AMBIENT_KEYS = _fields(AmbientLight)
MATERIAL_KEYS = _fields(Material, drop=("name", "kd_texture"))
LIGHT_CLASS_TYPE = {cls: name for name, cls in LIGHT_TYPES.items()}


def parse_value(text: str):
    """A value written in TOML syntax (``[1, 2, 3]``, ``40``, ``"phong"``, ``true``); a bare word
    that is not TOML (``phong``, ``blinn-phong``) is taken as that string, as a shell user types it."""
    text = str(text).strip()
    try:
        return tomllib.loads("v = " + text)["v"]
    except tomllib.TOMLDecodeError:
        if text and not any(c in text for c in "[]{}\"'=,") and " " not in text:
            return text
        raise PhotometriaError(f"{text!r} is not a value", "a TOML value: 40, [1, 2, 3], \"phong\", true") from None


def parse_assignment(text: str):
    """``"PATH=VALUE"`` (the ``--set`` syntax) → ``(path, value)``."""
    path, sep, value = str(text).partition("=")
    if not sep or not path.strip():
        raise PhotometriaError(f"{text!r} is not PATH=VALUE", "e.g. materials.jade.p=40 or lights.0.position=[1,2,3]")
    path = path.strip()
    try:
        return path, parse_value(value)
    except PhotometriaError as e:
        raise e.located(key_prefix=path)


def split_path(path: str) -> list:
    parts = str(path).split(".")
    if not all(parts):
        raise PhotometriaError("not a parameter path", "e.g. materials.jade.p or lights.0.intensity", key=str(path))
    return parts


def _unknown(what: str, word, choices, path: str, expected: str | None = None) -> PhotometriaError:
    hint = did_you_mean(word, choices)
    listed = ", ".join(str(c) for c in choices)
    return PhotometriaError(f"unknown {what} {word!r}" + (f", {hint}" if hint else ""),
                            expected or (f"one of {listed}" if listed else "nothing here to set"), key=path)


def _index(word: str, n: int, what: str, path: str) -> int:
    try:
        i = int(word)
    except ValueError:
        raise PhotometriaError(f"{word!r} is not a {what} number",
                               f"0..{n - 1}" if n else f"the scene has no {what}s", key=path) from None
    if not 0 <= i < n:
        raise PhotometriaError(f"there is no {what} {i}",
                               f"0..{n - 1}" if n else f"the scene has no {what}s", key=path)
    return i


def _replace(obj, key: str, value, path: str, **also):
    """``dataclasses.replace(obj, key=value, **also)`` (or ``obj(**value)`` when ``obj`` is a
    class) with any error as a PhotometriaError located at the path."""
    try:
        if isinstance(obj, type):
            if not isinstance(value, dict):
                raise PhotometriaError(f"{path} = {value!r} is not a table", "{kd = ..., ...}", key=path)
            names = _fields(obj, drop=("name", "kd_texture"))
            for k in value:
                if k not in names:
                    raise _unknown("key", k, names, path)
            return obj(**value)
        return dataclasses.replace(obj, **{key: value}, **also)
    except PhotometriaError as e:
        # "intensity = -1 is out of range" reads "lights.0.intensity = -1 is out of range".
        if e.key is None:
            e.key = key
        raise e.located(key_prefix=path if isinstance(obj, type) else path.rsplit(".", 1)[0])
    except (TypeError, ValueError) as e:
        raise PhotometriaError(f"{path} = {value!r} is not valid ({e})", key=path) from None


def _set_material(m: Material, key: str, value, path: str) -> Material:
    if key not in MATERIAL_KEYS:
        raise _unknown("material key", key, MATERIAL_KEYS, path)
    if key != "ka" and getattr(m, "_ka_follows_kd", False):
        # ka left to its default stays the default: it follows kd, as in a scene file without ka.
        return _replace(m, key, value, path, ka=None)
    return _replace(m, key, value, path)


def _set_light(light, key: str, value, path: str):
    kind = LIGHT_CLASS_TYPE[type(light)]
    if key == "type":
        if not isinstance(value, str) or value not in LIGHT_TYPES:
            raise _unknown("light type", value, tuple(LIGHT_TYPES), path)
        cls = LIGHT_TYPES[value]
        if cls is type(light):
            return light
        if AreaLight in (cls, type(light)):
            raise PhotometriaError(f"a {kind} light cannot become a {value} light" if value != "area" else
                                   f"a {kind} light cannot become an area light",
                                   "a punctual type (point, spot, directional)", key=path)
        keep = {f: getattr(light, f) for f in _fields(cls) if hasattr(light, f)}
        return _replace(cls, key, keep, path)
    names = ("type",) + _fields(type(light))
    if key not in names:
        raise _unknown(f"key of a {kind} light", key, names, path)
    if key == "shape" and isinstance(light, AreaLight) and isinstance(value, str) and value != light.shape:
        # The same emitter in another outline: a polygon starts as the rectangle's corners
        # (center ± u/2 ± v/2, counter-clockwise about u × v, docs/lights/area.md); a rectangle
        # or a disk drops the polygon's vertices.
        if value == "polygon" and light.vertices is None:
            c, u, v = (np.asarray(x, dtype=np.float64) for x in (light.center, light.u, light.v))
            corners = [c + (su * u + sv * v) / 2 for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            return _replace(light, key, value, path, vertices=[[float(x) for x in p] for p in corners])
        if value != "polygon" and light.vertices is not None:
            return _replace(light, key, value, path, vertices=None)
    return _replace(light, key, value, path)


def _set_object(obj: Object, key: str, rest: list, value, path: str) -> Object:
    if obj.shape is not None and key in SHAPE_PARAMS[obj.shape]:
        if rest:
            raise _unknown("key", rest[0], (), path)
        return _replace(obj, "params", {**obj.params, key: value}, path)
    if key == "material" and rest:
        if not isinstance(obj.material, Material):
            raise PhotometriaError("the object's material is not an inline table",
                                   "materials.NAME.KEY for a named material", key=path)
        if len(rest) != 1:
            raise _unknown("material key", ".".join(rest), MATERIAL_KEYS, path)
        return _replace(obj, "material", _set_material(obj.material, rest[0], value, path), path)
    allowed = OBJECT_FIELDS + (tuple(SHAPE_PARAMS[obj.shape]) if obj.shape is not None else ())
    if key not in OBJECT_FIELDS or rest:
        raise _unknown("object key", ".".join([key] + rest), allowed, path)
    if key == "material" and isinstance(value, dict):
        value = _replace(Material, key, value, path)
    if key == "shape" and obj.shape is not None and value in SHAPE_PARAMS:
        # As a light changing type keeps the keys both types have: a sphere's radius stays the
        # cylinder's radius, the other size keys take the new shape's defaults (and so do a
        # plane's segments, too few for a round shape).
        kept = {k: v for k, v in obj.params.items() if k in SHAPE_PARAMS[value]
                and not (k == "segments" and v < MIN_SEGMENTS.get(value, 1))}
        return _replace(obj, key, value, path, params=kept)
    return _replace(obj, key, value, path)


def _apply_one(scene, path: str, value):
    parts = split_path(path)
    table, rest = parts[0], parts[1:]
    if table not in TABLES:
        raise _unknown("table", table, TABLES, path)
    if table in ("camera", "render", "ambient"):
        keys = {"camera": CAMERA_KEYS, "render": RENDER_KEYS, "ambient": AMBIENT_KEYS}[table]
        if len(rest) != 1 or rest[0] not in keys:
            raise _unknown(f"{table} key", ".".join(rest) or "(none)", keys, path)
        key = rest[0]
        if table == "camera":
            return dataclasses.replace(scene, camera=_replace(scene.camera, key, value, path))
        if table == "render":
            return dataclasses.replace(scene, render=_replace(scene.render, key, value, path))
        ambient = scene.ambient if scene.ambient is not None else AmbientLight(intensity=0.0)
        return dataclasses.replace(scene, ambient=_replace(ambient, key, value, path))
    if table == "lights":
        if len(rest) != 2:
            raise PhotometriaError("not a light parameter", "lights.N.KEY, e.g. lights.0.intensity", key=path)
        i = _index(rest[0], len(scene.lights), "light", path)
        lights = list(scene.lights)
        lights[i] = _set_light(lights[i], rest[1], value, path)
        return dataclasses.replace(scene, lights=tuple(lights))
    if table == "materials":
        if len(rest) != 2:
            raise PhotometriaError("not a material parameter", "materials.NAME.KEY, e.g. materials.jade.p", key=path)
        name, key = rest
        if name not in scene.materials:
            raise _unknown("material", name, tuple(scene.materials), path,
                           None if scene.materials else "a material defined under [materials]")
        materials = dict(scene.materials)
        materials[name] = _set_material(materials[name], key, value, path)
        return dataclasses.replace(scene, materials=materials)
    # objects
    if len(rest) < 2:
        raise PhotometriaError("not an object parameter", "objects.N.KEY, e.g. objects.0.translate", key=path)
    i = _index(rest[0], len(scene.objects), "object", path)
    objects = list(scene.objects)
    objects[i] = _set_object(objects[i], rest[1], rest[2:], value, path)
    return dataclasses.replace(scene, objects=tuple(objects))


def apply_values(scene, values: dict):
    """A new, validated Scene with each ``{path: value}`` applied in order; ``scene`` is unchanged.
    Values are Python values (a string for a TOML-syntax value goes through :func:`parse_value`
    first). Raises :class:`PhotometriaError` at the first bad path or value."""
    out = scene
    for path, value in dict(values).items():
        out = _apply_one(out, path, value)
    return out


def parameter_paths(scene) -> dict:
    """Every settable path of ``scene`` and its current value (lists for vectors), in scene order:
    what a viewer turns into controls and a sweep can vary."""
    out = {}
    for k in CAMERA_KEYS:
        out[f"camera.{k}"] = plain(getattr(scene.camera, k))
    for k in RENDER_KEYS:
        out[f"render.{k}"] = plain(getattr(scene.render, k))
    ambient = scene.ambient if scene.ambient is not None else AmbientLight(intensity=0.0)
    for k in AMBIENT_KEYS:
        out[f"ambient.{k}"] = plain(getattr(ambient, k))
    for i, light in enumerate(scene.lights):
        out[f"lights.{i}.type"] = LIGHT_CLASS_TYPE[type(light)]
        for k in _fields(type(light)):
            out[f"lights.{i}.{k}"] = plain(getattr(light, k))
    for name, m in scene.materials.items():
        for k in MATERIAL_KEYS:
            out[f"materials.{name}.{k}"] = plain(getattr(m, k))
    for i, obj in enumerate(scene.objects):
        for k in OBJECT_FIELDS:
            v = getattr(obj, k)
            if k == "material" and isinstance(v, Material):
                for mk in MATERIAL_KEYS:
                    out[f"objects.{i}.material.{mk}"] = plain(getattr(v, mk))
                continue
            if k in ("mesh", "shape") and v is None:
                continue
            out[f"objects.{i}.{k}"] = plain(v)
        if obj.shape is not None:
            for k, v in obj.params.items():
                out[f"objects.{i}.{k}"] = plain(v)
    return out


def plain(v):
    """A value as TOML and JSON hold it: lists for vectors and arrays, Python numbers, strings for
    paths (what :func:`parameter_paths` reports and what a sweep's manifest records)."""
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return plain(v.tolist())
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if hasattr(v, "__fspath__"):
        return str(v)
    return v


# The command line's --set flags (render and sweep).

def set_values(texts) -> dict:
    """The ``--set PATH=VALUE`` flags → ``{path: value}``; a malformed one names the flag."""
    values = {}
    for text in texts:
        try:
            path, value = parse_assignment(text)
        except PhotometriaError as e:
            raise set_error(e) from None
        values[path] = value
    return values


def set_error(e: PhotometriaError) -> PhotometriaError:
    """An error of a ``--set`` value, named by the flag and its path: "--set lights.9.intensity: ..."."""
    if e.key and e.message.startswith(e.key):  # "lights.0.intensity = -1 is out of range"
        e.message = f"--set {e.message}"
    e.key = f"--set {e.key}" if e.key else "--set"
    e.file = None  # a value set by name is not in the scene file
    return e
