"""The reference documentation in docs/ (built with MkDocs, mkdocs.yml): it builds with every link
and anchor resolved, every page the code cites exists, and every test and figure a page cites
exists."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def test_docs_build_strict(tmp_path):
    # --strict turns MkDocs' warnings into errors: a link to a missing page or anchor, a page
    # left out of the navigation, an absolute link (mkdocs.yml's `validation`).
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                          "-d", str(tmp_path / "site")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    for page in DOCS.rglob("*.md"):
        built = tmp_path / "site" / page.relative_to(DOCS).with_suffix("")
        assert (built / "index.html").is_file() or page.name == "index.md", page


def _cited_pages():
    pattern = re.compile(r"docs/[A-Za-z0-9_./-]+?\.md")
    for tree in ("src", "tests"):
        for path in (ROOT / tree).rglob("*.py"):
            for m in pattern.finditer(path.read_text(encoding="utf-8")):
                yield path.relative_to(ROOT), m.group(0)


def test_every_docs_page_the_code_cites_exists():
    missing = sorted({f"{src}: {page}" for src, page in _cited_pages() if not (ROOT / page).is_file()})
    assert not missing, "cited but not written:\n" + "\n".join(missing)


def _cited_tests(text):
    """(file, test name) for `tests/test_x.py::test_name` and the `::test_name` that follow it."""
    last = None
    for m in re.finditer(r"`(tests/test_\w+\.py)?(::(test_\w+))?`", text):
        if m.group(1):
            last = m.group(1)
        if m.group(3):
            yield last, m.group(3)


@pytest.mark.parametrize("page", sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")))
def test_cited_tests_exist(page):
    text = (DOCS / page).read_text(encoding="utf-8")
    for file, name in _cited_tests(text):
        assert file is not None, f"{page}: ::{name} follows no test file"
        source = (ROOT / file).read_text(encoding="utf-8")
        assert re.search(rf"^def {name}\(", source, re.M), f"{page} cites {file}::{name}, which does not exist"


REFERENCE_PAGES = sorted([*(f"models/{p.name}" for p in (DOCS / "models").glob("*.md")),
                          *(f"lights/{p.name}" for p in (DOCS / "lights").glob("*.md")),
                          *(f"renderers/{p.name}" for p in (DOCS / "renderers").glob("*.md")), "shading.md"])


@pytest.mark.parametrize("page", REFERENCE_PAGES)
def test_each_model_light_renderer_and_shading_page_has_a_figure_and_tests(page):
    from photometria.figures import FIGURES
    text = (DOCS / page).read_text(encoding="utf-8")
    figures = re.findall(r"figures\.md#([a-z-]+)", text)
    assert figures and set(figures) <= set(FIGURES), page
    assert list(_cited_tests(text)), page
    assert re.search(r"^## (Parameters|Settings)$", text, re.M), page


def test_figures_page_has_every_figure():
    from photometria.figures import FIGURES
    text = (DOCS / "figures.md").read_text(encoding="utf-8")
    for name in FIGURES:
        assert re.search(rf"^## {re.escape(name)}$", text, re.M), name
        assert f"](figures/{name}.png)" in text, name
        assert (DOCS / "figures" / f"{name}.png").is_file(), name


def test_no_code_cites_a_document_outside_the_repository():
    """Code, tests and benches cite the reference in docs/, never the contract it was written from."""
    cites = []
    for tree in ("src", "tests", "bench", "examples"):
        for path in (ROOT / tree).rglob("*"):
            if path.suffix in (".py", ".toml", ".md") and path.is_file():
                for no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
                    if re.search(r"SPEC(\.md| §)", line):
                        cites.append(f"{path.relative_to(ROOT)}:{no}")
    assert not cites, "cites SPEC: " + ", ".join(cites)
