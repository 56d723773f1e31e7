"""glTF materials as the lecture's models: ``pbrMetallicRoughness`` and its ``baseColorTexture``
(the mapping is in :mod:`photometria.io.gltf`'s docstring; docs/scene-format.md)."""

from __future__ import annotations

import urllib.parse
from typing import Optional

from ..errors import PhotometriaError
from ..scene.material import Material
from .gltf import EMISSIVE_EXT, F0_DIELECTRIC, P_MAX, P_MIN, _TEXTURE_KEYS, GltfDocument, show

__all__ = ["pbr_material", "material_of"]


def material_of(d: GltfDocument, index: Optional[int]) -> Optional[Material]:
    if index is None:
        return None
    if index not in d._materials:
        d._materials[index] = pbr_material(d, index)
    return d._materials[index]


def pbr_material(d: GltfDocument, index: int) -> Material:
    """glTF material ``index`` of ``d`` as a photometria Material (mapping in the module docstring)."""
    ptr = f"/materials/{index}"
    m = d.item("materials", index)
    pbr = d.obj(m.get("pbrMetallicRoughness", {}), f"{ptr}/pbrMetallicRoughness")
    b = d.unit_numbers(pbr.get("baseColorFactor", [1, 1, 1, 1]), 4, f"{ptr}/pbrMetallicRoughness/baseColorFactor")[:3]
    emissive = d.unit_numbers(m.get("emissiveFactor", [0, 0, 0]), 3, f"{ptr}/emissiveFactor")
    strength_ext = d.extension(m, EMISSIVE_EXT, ptr)
    strength = 1.0 if strength_ext is None else d.number(
        strength_ext.get("emissiveStrength", 1.0), f"{ptr}/extensions/{EMISSIVE_EXT}/emissiveStrength", lo=0)
    double = m.get("doubleSided", False)
    if not isinstance(double, bool):
        raise d.error(f"{ptr}/doubleSided", f"= {show(double)} is not true or false", "true or false")
    others = sorted(k for k in _TEXTURE_KEYS if k != "baseColorTexture" and (k in pbr or k in m))
    if others:
        d.note(f"textures are ignored except baseColorTexture ({', '.join(others)}); using the colour factors")
    texture = None
    if "baseColorTexture" in pbr:
        texture = _base_color_texture(d, pbr["baseColorTexture"], f"{ptr}/pbrMetallicRoughness/baseColorTexture")
    emission = tuple(e * strength for e in emissive)
    kw = dict(emission=emission if max(emission) > 0 else None, two_sided=double, kd_texture=texture,
              name=m.get("name") if isinstance(m.get("name"), str) else f"material {index}")
    if "metallicFactor" not in pbr and "roughnessFactor" not in pbr:
        return Material(model="lambert", kd=b, **kw)
    metal = d.unit_numbers([pbr.get("metallicFactor", 1.0)], 1, f"{ptr}/pbrMetallicRoughness/metallicFactor")[0]
    rough = d.unit_numbers([pbr.get("roughnessFactor", 1.0)], 1, f"{ptr}/pbrMetallicRoughness/roughnessFactor")[0]
    kd = tuple(c * (1.0 - metal) for c in b)
    ks = tuple(F0_DIELECTRIC * (1.0 - metal) + c * metal for c in b)
    r4 = rough ** 4
    p = P_MAX if r4 <= 2.0 / (P_MAX + 2.0) else min(P_MAX, max(P_MIN, 2.0 / r4 - 2.0))
    ka = tuple(min(1.0, x + y) for x, y in zip(kd, ks))
    return Material(model="blinn-phong", kd=kd, ks=ks, ka=ka, p=p, **kw)


_IMAGE_EXTENSIONS = ("EXT_texture_webp", "KHR_texture_basisu", "MSFT_texture_dds")
_WRAPS = (10497, 33071, 33648)


def _base_color_texture(d: GltfDocument, info, ptr: str):
    """The Texture of a ``baseColorTexture`` textureInfo (None, with a note, where it cannot be
    used: another texCoord set, no PNG or JPEG source). A missing or unreadable image file is an error."""
    from ..shading.texture import decode_image

    info = d.obj(info, ptr)
    ti = d.ref(info.get("index"), "textures", f"{ptr}/index")
    tex_coord = d.integer(info.get("texCoord", 0), f"{ptr}/texCoord")
    if tex_coord != 0:
        d.note(f"{ptr} uses TEXCOORD_{tex_coord}; only TEXCOORD_0 is supported, so it is drawn untextured")
        return None
    if isinstance(info.get("extensions"), dict) and "KHR_texture_transform" in info["extensions"]:
        d.note("KHR_texture_transform is ignored")
    tptr = f"/textures/{ti}"
    t = d.item("textures", ti)
    wrap_s = wrap_t = 10497
    if t.get("sampler") is not None:
        si = d.ref(t["sampler"], "samplers", f"{tptr}/sampler")
        sampler = d.item("samplers", si)
        for axis in ("wrapS", "wrapT"):
            w = sampler.get(axis, 10497)
            if isinstance(w, bool) or w not in _WRAPS:
                raise d.error(f"/samplers/{si}/{axis}", f"= {show(w)} is not a wrap mode",
                              "10497 (REPEAT), 33071 (CLAMP_TO_EDGE) or 33648 (MIRRORED_REPEAT)")
        wrap_s, wrap_t = sampler.get("wrapS", 10497), sampler.get("wrapT", 10497)
    if t.get("source") is None:
        exts = sorted(set(t.get("extensions") or {}) & set(_IMAGE_EXTENSIONS)) if isinstance(t.get("extensions"), dict) else []
        d.note(f"{tptr} has no PNG or JPEG source" + (f" (only {', '.join(exts)})" if exts else "")
               + "; drawn untextured")
        return None
    ii = d.ref(t["source"], "images", f"{tptr}/source")
    key = (ii, wrap_s, wrap_t)
    if key in d._textures:
        return d._textures[key]
    iptr = f"/images/{ii}"
    image = d.item("images", ii)
    uri = image.get("uri")
    source = d.path
    if uri is not None:
        if not isinstance(uri, str):
            raise d.error(f"{iptr}/uri", f"= {show(uri)} is not a string", "a data: URI or a relative file name")
        if uri.startswith("data:"):
            data = d.data_uri(uri, f"{iptr}/uri", "data:image/png;base64,...")
        else:
            if "://" in uri or uri.startswith(("/", "\\")):
                raise d.error(f"{iptr}/uri", f"= {show(uri)} is not a relative file name",
                              "a data: URI or a file name relative to the glTF file")
            p = d.path.parent / urllib.parse.unquote(uri)
            if not p.is_file():
                # A missing file is bad input (docs/errors.md), not a silently untextured material.
                raise d.error(f"{iptr}/uri", f"= {show(uri)}: texture image "
                              + ("is a folder" if p.is_dir() else "not found"),
                              "an image file relative to the glTF file's folder")
            source = p
            try:
                data = p.read_bytes()
            except OSError as e:
                raise PhotometriaError(f"cannot read the texture image: {e.strerror or e}", "a readable PNG or JPEG image",
                                       file=p) from None
    elif image.get("bufferView") is not None:
        view, _ = d.view(d.ref(image["bufferView"], "bufferViews", f"{iptr}/bufferView"))
        data = bytes(view)
    else:
        raise d.error(iptr, "has neither a uri nor a bufferView", "an image with a uri or a bufferView")
    try:
        tex = decode_image(data, source, wrap_s=wrap_s, wrap_t=wrap_t)
    except PhotometriaError as e:
        if source == d.path and e.key is None:
            e.key = iptr
        raise
    d._textures[key] = tex
    return tex
