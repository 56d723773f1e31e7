"""Where the tests find the shared test assets (meshes, glTF files, scenes from public sources).

They live outside the repository, in ``shared/assets`` beside it (``<repo>/../shared/assets``);
the environment variable ``PHOTOMETRIA_ASSETS`` names another folder. A missing folder or file is
a test failure, not a skip: a suite that silently skips what it cannot find passes without testing
it (and CI has the assets).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("PHOTOMETRIA_ASSETS") or REPO.parent / "shared" / "assets")


def asset(rel) -> Path:
    """The shared asset ``rel`` (a path inside the assets folder); fails the test if it is missing."""
    if not ASSETS.is_dir():
        pytest.fail(f"the shared test assets are not at {ASSETS}: put them in shared/assets beside the "
                    "repository, or set PHOTOMETRIA_ASSETS to their folder", pytrace=False)
    p = ASSETS / rel
    if not p.exists():
        pytest.fail(f"the shared test asset {rel} is missing from {ASSETS}", pytrace=False)
    return p
