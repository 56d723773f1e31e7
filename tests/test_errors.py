"""Bad input in Python (SPEC §8, §9): one exception type, one line, warnings at the caller's line."""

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
