"""The reflection-model registry (photometria.shading.models): one module per model, one dispatch.

Each registered model has a unique record code (the one ``records.MODEL_CODES`` numbers), its
docs page, parameters that are Material keys, and a branch in every dispatch function: what the
dispatch returns for its code is what its own module computes.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import photometria as pm
from photometria.compile import pack_material
from photometria.shading import records
from photometria.shading.models import MODEL_NAMES, REGISTRY, dispatch, model_module

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_every_model_is_registered_once_with_its_code():
    codes = [m.code for m in REGISTRY.values()]
    assert len(set(codes)) == len(codes)
    assert {name: m.code for name, m in REGISTRY.items()} == records.MODEL_CODES
    assert set(dispatch.DISPATCHED) == set(codes)
    assert MODEL_NAMES == tuple(REGISTRY) and MODEL_NAMES[0] == "lambert"
    fields = {f.name for f in dataclasses.fields(pm.Material)}
    for name, m in REGISTRY.items():
        assert m.name == name
        assert set(m.params) <= fields, name
        assert (DOCS / m.doc.split("docs/", 1)[1]).is_file(), m.doc
        assert m.specular == (("ks" in m.params) and ("p" in m.params)), name
        assert callable(model_module(name).pack), name


def test_the_scene_side_imports_no_numba():
    """The registry is plain Python: loading photometria and a scene with every model imports no numba."""
    import subprocess
    import sys
    code = ("import sys, photometria as pm; from photometria.shading.models import REGISTRY; "
            "[pm.Material(model=m) for m in REGISTRY]; assert 'numba' not in sys.modules, 'numba imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_dispatch_calls_the_models_own_functions(name):
    m = model_module(name)
    specular = REGISTRY[name].specular
    code = REGISTRY[name].code
    rng = np.random.default_rng(3)
    n = np.array([0.0, 0.0, 1.0])
    for p in (0.0, 3.5, 40.0):
        norm = dispatch.specular_normalization(code, p)
        assert norm == (m.normalization(p) if specular else 0.0)
        assert bool(dispatch.has_specular(code)) == specular
        for _ in range(20):
            l = rng.normal(size=3); l[2] = abs(l[2]); l /= np.linalg.norm(l)
            v = rng.normal(size=3); v[2] = abs(v[2]); v /= np.linalg.norm(v)
            lobe = dispatch.specular_lobe(code, *n, *l, *v, p)
            if name == "phong":
                assert lobe == m.phong_lobe(*n, *l, *v, p)
            elif name == "blinn-phong":
                assert lobe == m.blinn_phong_lobe(*n, *l, *v, p)
            else:
                assert lobe == 0.0
            c0, c1 = m.pack(pm.Material(model=name, roughness=35.0))
            g = dispatch.diffuse_factor(code, *n, *l, *v, c0, c1)
            assert g == (m.diffuse_factor(*n, *l, *v, c0, c1) if hasattr(m, "diffuse_factor") else 1.0)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_classic_and_normalized_weights(name):
    """reflection_weights: classic a = cos/π·g, b = lobe/π; normalized b = norm·lobe·cos."""
    code = REGISTRY[name].code
    c0, c1 = model_module(name).pack(pm.Material(model=name, roughness=35.0))
    n, l, v, p = (0.0, 0.0, 1.0), (0.6, 0.0, 0.8), (-0.3, 0.2, math.sqrt(1 - 0.13)), 12.0
    cos_l = 0.8
    norm = dispatch.specular_normalization(code, p)
    g = dispatch.diffuse_factor(code, *n, *l, *v, c0, c1)
    lobe = dispatch.specular_lobe(code, *n, *l, *v, p)
    a, b = dispatch.reflection_weights(code, True, cos_l, *n, *l, *v, p, norm, c0, c1)
    assert a == pytest.approx(cos_l / math.pi * g) and b == pytest.approx(lobe / math.pi)
    a2, b2 = dispatch.reflection_weights(code, False, cos_l, *n, *l, *v, p, norm, c0, c1)
    assert a2 == a and b2 == pytest.approx(norm * lobe * cos_l)


def test_record_holds_the_models_constants():
    row = pack_material(pm.Material(model="oren-nayar", roughness=30.0))
    assert row[records.M_MODEL] == records.MODEL_OREN_NAYAR
    s2 = math.radians(30.0) ** 2
    assert row[records.M_PARAM] == pytest.approx(1 - 0.5 * s2 / (s2 + 0.33))
    assert row[records.M_PARAM + 1] == pytest.approx(0.45 * s2 / (s2 + 0.09))
    # --model overrides the model; the material's own roughness still applies.
    row = pack_material(pm.Material(model="phong", roughness=0.0), model_override="oren-nayar")
    assert (row[records.M_PARAM], row[records.M_PARAM + 1]) == (1.0, 0.0)
    assert tuple(pack_material(pm.Material(model="phong"))[records.M_PARAM:records.M_PARAM + 2]) == (0.0, 0.0)
