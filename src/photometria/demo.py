"""The built-in demo scene (``photometria render`` without a scene file)."""

from __future__ import annotations

from importlib import resources

from .io.scene_toml import parse_scene


def demo_toml() -> str:
    """The demo scene's TOML text, a commented example of the scene format."""
    return resources.files("photometria").joinpath("data/demo.toml").read_text(encoding="utf-8")


def demo_scene():
    """The demo scene: three spheres (lambert, phong, blinn-phong), a torus and a cube on a floor."""
    return parse_scene(demo_toml(), "demo.toml")
