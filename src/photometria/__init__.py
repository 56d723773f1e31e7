"""photometria: illumination and shading from Lambert's Photometria (1760) to Kajiya's
rendering equation (1986).

    >>> import photometria as pm
    >>> scene = pm.load_scene("scene.toml")
    >>> image = pm.render(scene, width=320, height=240)
    >>> image.save("out.png")
"""

__version__ = "0.1.0"

from .errors import PhotometriaError, PhotometriaWarning
from .scene import (AmbientLight, AreaLight, Camera, DirectionalLight, Material, Object, PointLight,
                    RenderSettings, Scene, SpotLight)


def load_scene(path, **options):
    """Read a scene: a ``.toml`` file (SPEC §6), a glTF file with its cameras and lights, or a bare
    mesh (``ground=True`` adds a floor). Raises PhotometriaError on bad input."""
    from .io.load import load_any
    return load_any(path, **options)


def render(scene, **overrides):
    """Render ``scene`` with ``[render]`` keys overridden by keyword; returns an :class:`Image`."""
    from .rendering import render as _render
    return _render(scene, **overrides)


def __getattr__(name):
    if name == "Image":
        from .image import Image
        return Image
    if name == "Renderer":
        from .session import Renderer
        return Renderer
    raise AttributeError(name)


__all__ = ["load_scene", "render", "Renderer", "Image", "Scene", "Camera", "AmbientLight", "AreaLight",
           "DirectionalLight", "PointLight", "SpotLight", "Material", "Object", "RenderSettings",
           "PhotometriaError", "PhotometriaWarning", "__version__"]
