"""Bad input in Python (docs/python-api.md, docs/errors.md): one exception type, one line, warnings at the caller's line."""

from __future__ import annotations

import inspect
import warnings

import pytest

import photometria
from photometria import PhotometriaError, PhotometriaWarning
from photometria.errors import error_line, warning_line


def test_warning_points_at_the_callers_line(tmp_path):
    """A degenerate triangle is found deep inside io/meshes.py; the warning points here, at the
    line that loaded the mesh, as Python's own warnings do."""
    from photometria.io.meshes import load_mesh
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = inspect.currentframe().f_lineno + 1
        load_mesh(tmp_path / "m.obj")
    ours = [w for w in caught if issubclass(w.category, PhotometriaWarning)]
    assert len(ours) == 1 and "degenerate" in str(ours[0].message)
    assert (ours[0].filename, ours[0].lineno) == (__file__, line)


def test_error_and_warning_lines_have_one_shape():
    e = PhotometriaError("0 is out of range", "an integer in 1..1048576", key="--spp")
    assert error_line(e) == "photometria: error: --spp: 0 is out of range (an integer in 1..1048576)"
    e = PhotometriaError("no such file", "a mesh file", file="a.obj", line=3)
    assert error_line(e) == "photometria: error: a.obj:3: no such file (a mesh file)"
    e = PhotometriaError("two\nlines", "x\ny", file="f")
    assert error_line(e).count("\n") == 0
    assert warning_line("a\nb") == "photometria: warning: a b"


@pytest.mark.parametrize("kw,says", [
    (dict(lights=photometria.PointLight(position=(0, 1, 0))), "lights is a PointLight, not a list of lights"),
    (dict(objects=photometria.Object(shape="sphere")), "objects is an Object, not a list of objects"),
    (dict(lights=[photometria.AmbientLight()]), "an AmbientLight goes in ambient="),
    (dict(lights=[3]), "lights[0] is an int, not a light"),
    (dict(materials=[photometria.Material()]), "materials is a list, not a dict"),
    (dict(camera=(0, 0, 5)), "camera is a tuple, not a Camera"),
    (dict(render={"width": 3}), "render is a dict, not a RenderSettings"),
    (dict(ambient=0.1), "ambient is a float, not an AmbientLight"),
])
def test_scene_parts_of_the_wrong_kind_are_photometria_errors(kw, says):
    """Regression: Scene(lights=PointLight()) raised a bare TypeError."""
    with pytest.raises(PhotometriaError) as e:
        photometria.Scene(**kw)
    assert says in str(e.value) and "\n" not in str(e.value) and e.value.expected


def test_help_shows_the_render_keywords():
    import inspect
    import pydoc
    params = inspect.signature(photometria.render).parameters
    for name in ("width", "height", "renderer", "shading", "spp", "seed", "exposure", "tonemap", "aovs", "progress"):
        assert name in params and params[name].kind is inspect.Parameter.KEYWORD_ONLY
    assert "spp=None" in pydoc.render_doc(photometria.render, renderer=pydoc.plaintext)
    with pytest.raises(PhotometriaError, match='did you mean "width"'):
        photometria.render(photometria.Scene(), widht=8)


def test_rendering_an_empty_scene_warns_with_the_caller_line():
    scene = photometria.Scene(render=photometria.RenderSettings(width=4, height=3, background=(0.5, 0.5, 0.5)))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = inspect.currentframe().f_lineno + 1
        image = photometria.render(scene)
    ours = [w for w in caught if issubclass(w.category, PhotometriaWarning)]
    assert [str(w.message) for w in ours] == ["the scene has no objects; the image shows only the background"]
    assert (ours[0].filename, ours[0].lineno) == (__file__, line)
    assert (image.rgb == 0.5).all()


def test_trimesh_log_messages_do_not_reach_the_terminal(tmp_path, capfd, monkeypatch):
    """trimesh logs notes such as "unable to use sparse matrix, falling back!" (with a traceback)
    through logging's last-resort handler onto stderr; loading a mesh must keep them quiet."""
    import logging

    import trimesh

    from photometria.io.meshes import load_mesh

    real = trimesh.load

    def chatty(*a, **k):
        logging.getLogger("trimesh").warning("unable to use sparse matrix, falling back!")
        return real(*a, **k)

    monkeypatch.setattr(trimesh, "load", chatty)
    level = logging.getLogger("trimesh").level
    (tmp_path / "t.stl").write_text("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                    "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n")
    capfd.readouterr()
    (part,) = load_mesh(tmp_path / "t.stl")
    assert capfd.readouterr().err == ""
    assert logging.getLogger("trimesh").level == level  # restored


def test_more_python_mistakes_are_clear(tmp_path):
    with pytest.raises(PhotometriaError, match=r"render\(\) needs a Scene, not str") as e:
        photometria.render("scene.toml")
    assert "load_scene" in e.value.expected
    with pytest.raises(PhotometriaError, match="a scene file name is needed, not int"):
        photometria.load_scene(123)
    with pytest.raises(PhotometriaError, match='no option \'grund\', did you mean "ground"'):
        photometria.load_scene(tmp_path / "s.toml", grund=True)


def test_obj_index_zero_says_what_is_wrong(tmp_path):
    from photometria.io.meshes import load_mesh
    (tmp_path / "z.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    with pytest.raises(PhotometriaError) as e:
        load_mesh(tmp_path / "z.obj")
    assert str(e.value).endswith("z.obj:4: face index 0 is not an OBJ index "
                                 "(indices from 1, or negative ones counting back from -1)")
