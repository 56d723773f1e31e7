"""The lecture's scene built in Python: a floor, three spheres with the three reflection models,
a point, a spot and a directional light and a little ambient light.

    python examples/python_scene.py          # writes python_scene.png here

It is the same scene a TOML file would describe (docs/scene-format.md), key for key: every class below takes
the keys of its TOML table as keyword arguments. Units are physical: metres, candela for point
and spot lights, lux for the directional light, nits for ambient radiance; angles in degrees.
"""

import photometria as pm
from photometria import (AmbientLight, Camera, DirectionalLight, Material, Object, PointLight, Scene,
                         SpotLight)

# The lecture's reflection models (Lambert 1760, Phong 1975, Blinn 1977): ka defaults to kd.
clay = Material(model="lambert", kd=(0.75, 0.32, 0.18))
jade = Material(model="phong", kd=(0.15, 0.5, 0.25), ks=0.45, p=24)
sapphire = Material(model="blinn-phong", kd=(0.12, 0.22, 0.6), ks=0.4, p=96)
floor = Material(kd=0.5)

scene = Scene(
    camera=Camera(position=(0.0, 2.6, 6.0), look_at=(0.0, 0.5, 0.0), fov=35),
    ambient=AmbientLight(color=(0.9, 0.95, 1.0), intensity=0.06),   # ca, in nits
    lights=[
        PointLight(position=(3.0, 4.5, 4.0), color=(1.0, 0.94, 0.84), intensity=80),  # cd
        SpotLight(position=(-2.8, 4.6, 3.0), direction=(1.8, -4.6, -1.8), intensity=50,  # cd
                  outer_angle=24, inner_angle=12),
        DirectionalLight(direction=(0.35, -0.75, 0.55), color=(0.8, 0.88, 1.0), intensity=0.8),  # lux
    ],
    objects=[
        Object(shape="plane", params={"size": 20}, material=floor),
        # Objects are placed as in TOML: scale, then rotate (degrees about X, Y, Z), then translate.
        Object(shape="sphere", params={"radius": 0.6, "segments": 48}, translate=(-1.6, 0.6, 0.0), material=clay),
        Object(shape="sphere", params={"radius": 0.6, "segments": 48}, translate=(0.0, 0.6, 0.0), material=jade),
        Object(shape="sphere", params={"radius": 0.6, "segments": 48}, translate=(1.6, 0.6, 0.0), material=sapphire),
    ],
)

if __name__ == "__main__":
    # Keyword arguments override the [render] keys: size, shading, reflection, renderer, ...
    image = pm.render(scene, width=480, height=270, shading="phong", background=(0.015, 0.02, 0.03))
    # image.rgb is the linear radiance (float32, H×W×3, nits). In Jupyter, leaving `image` as
    # the last expression of a cell displays it (Image._repr_png_), tone-mapped as the PNG is.
    written = image.save("python_scene.png")
    print("wrote", ", ".join(str(p) for p in written))
