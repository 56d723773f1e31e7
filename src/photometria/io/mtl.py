"""MTL material libraries (the materials of an OBJ file) as photometria Materials (docs/scene-format.md).

``Kd`` → kd, ``Ka`` → ka, ``Ks`` → ks, ``Ns`` → p, ``Ke`` (if any channel > 0) → emission (nits):
trimesh keeps colours as 8-bit and drops ``Ke``, so this small parser reads them. ``illum`` 0 or 1
→ "lambert", 2 and higher → "blinn-phong"; without ``illum``, "blinn-phong" if ``Ks`` is non-zero.
``map_Kd file`` (relative to the MTL file; options are ignored with a warning) → ``kd_texture``.
Errors carry the file and line.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import PhotometriaError, warn
from ..scene.material import Material
from .text import floats, logical_lines, read_text

__all__ = ["parse_mtl"]


_MTL_COLOR_KEYS = {"kd": "kd", "ka": "ka", "ks": "ks", "ke": "emission"}


def parse_mtl(path) -> dict:
    """Read an MTL file into ``{name: Material}`` (mapping in the module docstring)."""
    path = Path(path)
    text = read_text(path, "MTL file")
    entries: list[tuple[str, int, dict]] = []  # (name, line of newmtl, {key: (value, line)})
    textures: set = set()
    loaded: dict = {}  # texture file -> Texture (a file named by several materials is read once)
    for no, line in logical_lines(text):
        toks = line.split()
        tag = toks[0].lower()
        if tag == "newmtl":
            entries.append((line.replace("\t", " ").partition(" ")[2].strip(), no, {}))
            continue
        if not entries:
            continue
        fields = entries[-1][2]
        if tag in _MTL_COLOR_KEYS:
            args = toks[1:]
            if args and args[0].lower() in ("spectral", "xyz"):
                warn(f"{path}:{no}: {toks[0]} {args[0]} is not supported; ignored")
                continue
            if len(args) == 0:
                raise PhotometriaError(f"{toks[0]} has no value", f"{toks[0]} r g b", file=path, line=no)
            vals = floats(args, min(3, len(args)), path, no, toks[0])
            if len(vals) < 3:
                vals = [vals[0]] * 3
            fields[tag] = (tuple(vals), no)
        elif tag in ("ns", "illum"):
            fields[tag] = (floats(toks[1:], 1, path, no, toks[0])[0], no)
        elif tag in ("d", "tr"):
            # Dissolve (opacity; Tr = 1 − d): photometria's surfaces are opaque, so say so once.
            value = floats(toks[1:], 1, path, no, toks[0])[0]
            opacity = value if tag == "d" else 1.0 - value
            if opacity < 1.0:
                warn(f"{path}:{no}: material {entries[-1][0]!r} is partly transparent ({toks[0]} {value:g}); "
                     "photometria renders it opaque")
        elif tag == "map_kd":
            tex = _map_kd(path, no, line, loaded)
            if tex is not None:
                fields["map_kd"] = (tex, no)
        elif tag.startswith("map_") or tag in ("bump", "disp", "decal", "refl"):
            textures.add(toks[0])
    if textures:
        warn(f"{path}: texture maps other than map_Kd are ignored ({', '.join(sorted(textures))})")
    out = {}
    for name, line, fields in entries:
        out[name] = _mtl_material(path, name, line, fields)
    return out


# map_Kd options and how many values each takes (MTL spec); all are ignored with a warning.
_MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1,
                "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1}


def _map_kd(path: Path, no: int, line: str, loaded: dict):
    """The Texture of a ``map_Kd [options] file`` line (file relative to the MTL file), or None
    (with a warning) for a line without a file name. Raises PhotometriaError for a missing or
    unreadable image."""
    from ..shading.texture import load_texture

    toks = line.split()[1:]
    ignored = []
    while toks and toks[0].lower() in _MAP_OPTIONS:
        opt = toks[0]
        n = _MAP_OPTIONS[opt.lower()]
        k = 1
        # -o, -s and -t take 1 to 3 numbers
        while k <= n and k < len(toks) and _is_number(toks[k]):
            k += 1
        if opt.lower() in ("-o", "-s", "-t") and k == 1:
            break
        if k == 1 and n:
            k = 2
        ignored.append(" ".join(toks[:k]))
        toks = toks[k:]
    if ignored:
        warn(f"{path}:{no}: map_Kd options are not supported; ignored ({', '.join(ignored)})")
    if not toks:
        warn(f"{path}:{no}: map_Kd without a file name; ignored")
        return None
    name = " ".join(toks)  # file names may hold spaces
    candidates = [path.parent / name, path.parent / Path(name.replace("\\", "/")).name]
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        # A missing file is bad input (docs/errors.md), not a silently untextured material.
        what = "is a folder" if candidates[0].is_dir() else "not found"
        raise PhotometriaError(f"map_Kd texture {name!r} {what}", "an image file relative to the MTL file's folder",
                               file=path, line=no)
    if found not in loaded:
        loaded[found] = load_texture(found)
    return loaded[found]


def _is_number(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def _mtl_material(path: Path, name: str, line: int, fields: dict) -> Material:
    kw: dict = {"name": name}
    for tag, dest in _MTL_COLOR_KEYS.items():
        if tag in fields:
            kw[dest] = fields[tag][0]
    if "emission" in kw and max(kw["emission"]) <= 0:
        del kw["emission"]
    if "ns" in fields:
        kw["p"] = fields["ns"][0]
    if "map_kd" in fields:
        kw["kd_texture"] = fields["map_kd"][0]
        kw.setdefault("kd", (1.0, 1.0, 1.0))  # the texture alone, where no Kd scales it
    if "illum" in fields:
        illum = fields["illum"][0]
        kw["model"] = "lambert" if illum < 2 else "blinn-phong"
    else:
        kw["model"] = "blinn-phong" if "ks" in fields and max(fields["ks"][0]) > 0 else "lambert"
    try:
        return Material(**kw)
    except PhotometriaError as e:
        # Point at the line of the offending key where we know it.
        src = {"kd": "kd", "ka": "ka", "ks": "ks", "emission": "ke", "p": "ns"}.get(e.key or "")
        at = fields[src][1] if src in fields else line
        mtl_key = {"kd": "Kd", "ka": "Ka", "ks": "Ks", "emission": "Ke", "p": "Ns"}.get(e.key or "", e.key)
        e.message = e.message.replace(f"{e.key} =", f"{mtl_key} =", 1) if e.key else e.message
        e.key = f"material {name!r}"
        raise e.located(file=path, line=at) from None
