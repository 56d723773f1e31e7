"""photometria: illumination and shading from Lambert's Photometria (1760) to Kajiya's
rendering equation (1986).

    >>> import photometria as pm
    >>> scene = pm.load_scene("scene.toml")
    >>> image = pm.render(scene, width=320, height=240)
    >>> image.save("out.png")
"""

from .version import __version__

from . import kernel_cache as _kernel_cache

_kernel_cache.install()  # before any kernel module: a wheel's prebuilt kernels (docs/compilation.md)

from .errors import PhotometriaError, PhotometriaWarning
from .scene import (AmbientLight, AreaLight, Camera, DirectionalLight, Material, Object, PointLight,
                    RenderSettings, Scene, SpotLight)


def load_scene(path, **options):
    """Read a scene: a ``.toml`` file (docs/scene-format.md), a glTF file with its cameras and lights, or a bare
    mesh (``ground=True`` adds a floor). Raises PhotometriaError on bad input."""
    from .io.load import load_any
    unknown = sorted(set(options) - {"ground", "width", "height"})
    if unknown:
        from .errors import did_you_mean
        hint = did_you_mean(unknown[0], ("ground", "width", "height"))
        raise PhotometriaError(f"load_scene() has no option {unknown[0]!r}" + (f", {hint}" if hint else ""),
                               "ground, width or height")
    return load_any(path, **options)


def render(scene, **overrides):
    """Render ``scene``; returns an :class:`Image` (``.rgb``: linear radiance in nits, ``.aovs``).

    Keyword arguments override the scene's ``[render]`` keys (None: as the scene says); see
    :class:`RenderSettings` for their units and ranges. ``aovs``: names of AOVs to compute with
    the image (any other is computed when ``Image.aovs[NAME]`` is first read); ``progress(stage,
    fraction)`` reports how far it is; ``checkpoint = (seconds, callback(image, spp_done))`` saves
    a path-traced render as it goes. An unknown keyword is a PhotometriaError with a did-you-mean.
    """
    from .rendering import render as _render
    return _render(scene, **overrides)


def _render_signature():
    """``render``'s signature with every ``[render]`` key by name, so that ``help()`` and editors
    show them (the function itself takes ``**overrides`` and checks them)."""
    import inspect
    from dataclasses import fields
    P = inspect.Parameter
    params = [P("scene", P.POSITIONAL_OR_KEYWORD),
              P("aovs", P.KEYWORD_ONLY, default=()), P("progress", P.KEYWORD_ONLY, default=None),
              P("checkpoint", P.KEYWORD_ONLY, default=None)]
    taken = {p.name for p in params}
    params += [P(f.name, P.KEYWORD_ONLY, default=None) for f in fields(RenderSettings) if f.name not in taken]
    return inspect.Signature(params)


render.__signature__ = _render_signature()


def sweep(scene, vary, client=None, **options):
    """Render ``scene`` for every combination of ``vary`` ({PATH: values}, docs/parameters.md) to
    ``output/NNNN.png`` (``output="sweep"``) and ``output/manifest.json``; returns the manifest.
    ``client``: None (this process), a ``distributed.Client``, ``"local"`` or ``"tcp://HOST:PORT"``
    (Dask). See :func:`photometria.sweeps.sweep` for the options."""
    from .sweeps import sweep as _sweep
    return _sweep(scene, vary, client, **options)


def __getattr__(name):
    if name == "Image":
        from .image import Image
        return Image
    if name == "Renderer":
        from .session import Renderer
        return Renderer
    raise AttributeError(name)


__all__ = ["load_scene", "render", "sweep", "Renderer", "Image", "Scene", "Camera", "AmbientLight", "AreaLight",
           "DirectionalLight", "PointLight", "SpotLight", "Material", "Object", "RenderSettings",
           "PhotometriaError", "PhotometriaWarning", "__version__"]
