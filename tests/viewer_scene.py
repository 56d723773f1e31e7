"""The small scene of the viewer's tests (a Lambert plane, a Phong sphere, one point light), shared
by the tests without a browser and the browser tests."""

from photometria.io.scene_toml import parse_scene

_TEMPLATE = """\
[camera]
position = [0, 2.0, 3.5]
look_at = [0, 0.3, 0]
fov = 45

[render]
width = {width}
height = {height}

[[lights]]
type = "point"
position = [1.0, 2.5, 1.5]
intensity = 4

[materials.matte]
model = "lambert"
kd = 0.6

[materials.shiny]
model = "phong"
kd = [0.5, 0.3, 0.2]
ks = 0.3
p = 20

[[objects]]
shape = "plane"
size = 6
material = "matte"

[[objects]]
shape = "sphere"
radius = 0.5
segments = 24
translate = [0, 0.5, 0]
material = "shiny"
"""


def scene_toml(width=64, height=48) -> str:
    return _TEMPLATE.format(width=width, height=height)


def small_scene(width=64, height=48):
    return parse_scene(scene_toml(width, height), "small.toml")
