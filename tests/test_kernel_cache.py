"""The prebuilt kernel cache (docs/compilation.md): photometria.kernel_cache's numba locator,
and, in an installed wheel, that the kernels its build compiled are loaded, not compiled again."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from photometria import kernel_cache


def test_source_stamp_is_the_content_hash_not_the_mtime(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    f, other = pkg / "sub" / "mod.py", pkg / "other.py"
    f.write_bytes(b"x = 1\n")
    other.write_bytes(b"y = 1\n")
    monkeypatch.setattr(kernel_cache, "PACKAGE", pkg)
    kernel_cache.package_hash.cache_clear()
    stamp = kernel_cache.source_stamp(f)
    assert stamp[0] == "sha256:" + hashlib.sha256(b"x = 1\n").hexdigest()
    os.utime(f, (1_000_000_000, 1_000_000_000))  # an install that does not keep mtimes
    kernel_cache.package_hash.cache_clear()
    assert kernel_cache.source_stamp(f) == stamp
    f.write_bytes(b"x = 2\n")
    kernel_cache.package_hash.cache_clear()
    assert kernel_cache.source_stamp(f)[0] != stamp[0]
    # Another module of the package changes (one whose functions the kernel may inline): stale too.
    f.write_bytes(b"x = 1\n")
    other.write_bytes(b"y = 2\n")
    kernel_cache.package_hash.cache_clear()
    assert kernel_cache.source_stamp(f)[0] == stamp[0] and kernel_cache.source_stamp(f) != stamp
    kernel_cache.package_hash.cache_clear()


def _fake_package(root: Path) -> Path:
    pkg = root / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / kernel_cache.CACHE_DIR_NAME / "sub").mkdir(parents=True)
    (pkg / kernel_cache.CACHE_DIR_NAME / kernel_cache.MARKER).write_text("test\n")
    return pkg


def test_prebuilt_dir_needs_the_marker_and_can_be_switched_off(tmp_path, monkeypatch):
    pkg = _fake_package(tmp_path)
    monkeypatch.setattr(kernel_cache, "PACKAGE", pkg)
    monkeypatch.delenv(kernel_cache.DISABLE_ENV, raising=False)
    assert kernel_cache.prebuilt_dir() == pkg / "_kernels"
    monkeypatch.setenv(kernel_cache.DISABLE_ENV, "0")
    assert kernel_cache.prebuilt_dir() is None
    monkeypatch.delenv(kernel_cache.DISABLE_ENV)
    (pkg / "_kernels" / kernel_cache.MARKER).unlink()
    assert kernel_cache.prebuilt_dir() is None
    assert kernel_cache.relative_folder(pkg / "sub" / "m.py") == Path("sub")
    assert kernel_cache.relative_folder(pkg / "m.py") == Path(".")
    assert kernel_cache.relative_folder(tmp_path / "elsewhere.py") is None


def test_unwritable_package_folder_falls_back_to_a_seeded_user_cache(tmp_path, monkeypatch):
    pkg = _fake_package(tmp_path)
    prebuilt = pkg / "_kernels" / "sub"
    (prebuilt / "m.f-3.py311.nbi").write_bytes(b"index")
    (prebuilt / "m.f-3.py311.1.nbc").write_bytes(b"code")
    (prebuilt / "notes.txt").write_text("not a cache file")
    user = tmp_path / "numba-cache"
    monkeypatch.setattr(kernel_cache, "PACKAGE", pkg)
    monkeypatch.setattr(kernel_cache, "user_dir", lambda: user)
    kernel_cache.cache_folder.cache_clear()
    root = pkg / "_kernels"
    assert kernel_cache.cache_folder(Path("sub"), root) == prebuilt  # writable: used in place

    real_writable = kernel_cache.writable
    monkeypatch.setattr(kernel_cache, "writable", lambda d: not str(d).startswith(str(root)) and real_writable(d))
    kernel_cache.cache_folder.cache_clear()
    try:
        folder = kernel_cache.cache_folder(Path("sub"), root)
        assert folder == user / "sub"
        assert sorted(p.name for p in folder.iterdir()) == ["m.f-3.py311.1.nbc", "m.f-3.py311.nbi"]
        assert (folder / "m.f-3.py311.1.nbc").read_bytes() == b"code"
        # A file the user cache already has (compiled there later) is not overwritten.
        (folder / "m.f-3.py311.1.nbc").write_bytes(b"newer")
        kernel_cache.cache_folder.cache_clear()
        kernel_cache.cache_folder(Path("sub"), root)
        assert (folder / "m.f-3.py311.1.nbc").read_bytes() == b"newer"
        # Neither writable: no folder, numba's own locators take over.
        monkeypatch.setattr(kernel_cache, "writable", lambda d: False)
        kernel_cache.cache_folder.cache_clear()
        assert kernel_cache.cache_folder(Path("sub"), root) is None
    finally:
        kernel_cache.cache_folder.cache_clear()


# A child process: point the locator at a package folder, import a module of it that has one
# cached kernel, call it, and say whether numba loaded it from the cache or compiled it.
CHILD = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    from photometria import kernel_cache
    kernel_cache.PACKAGE = Path(sys.argv[1]).resolve()
    kernel_cache.register()
    sys.path.insert(0, str(kernel_cache.PACKAGE / "sub"))
    import kern
    assert kern.f(2.0) == float(sys.argv[2])
    st = kern.f.stats
    print(json.dumps({"hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values()),
                      "cache_path": kern.f._cache.cache_path}))
""")

KERNEL = "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x * {factor}\n"


def _child(pkg: Path, expect: float) -> dict:
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop(kernel_cache.DISABLE_ENV, None)
    out = subprocess.run([sys.executable, "-c", CHILD, str(pkg), str(expect)], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_moved_package_loads_its_cache_and_a_changed_source_recompiles(tmp_path):
    pkg = _fake_package(tmp_path / "build")
    (pkg / "sub" / "kern.py").write_text(KERNEL.format(factor=3))
    first = _child(pkg, 6.0)
    assert (first["hits"], first["misses"]) == (0, 1)
    assert Path(first["cache_path"]) == (pkg / "_kernels" / "sub").resolve()
    assert any((pkg / "_kernels" / "sub").glob("kern.f-*.nbc"))

    # "Installed": the package copied elsewhere, every file with a new mtime. The cache folder
    # is found by the module's place in the package and the stamp is the content's: a hit.
    installed = tmp_path / "site-packages" / "pkg"
    shutil.copytree(pkg, installed, copy_function=shutil.copyfile)
    os.utime(installed / "sub" / "kern.py", (2_000_000_000, 2_000_000_000))
    again = _child(installed, 6.0)
    assert (again["hits"], again["misses"]) == (1, 0)
    assert Path(again["cache_path"]) == (installed / "_kernels" / "sub").resolve()

    # A changed source (same lines, same bytecode size) is not taken for the cached one.
    (installed / "sub" / "kern.py").write_text(KERNEL.format(factor=5))
    changed = _child(installed, 10.0)
    assert (changed["hits"], changed["misses"]) == (0, 1)
    assert _child(installed, 10.0)["hits"] == 1


def _installed_with_kernels() -> bool:
    return kernel_cache.prebuilt_dir() is not None


# In the wheel that `pip install .` built: render the demo in a new process and count the
# kernels numba had to compile. .ci/run sets PHOTOMETRIA_REQUIRE_PREBUILT=1, so that there this
# test fails, rather than skips, when the install did not compile the kernels.
RENDER = textwrap.dedent("""
    import json, time
    t0 = time.perf_counter()
    import photometria
    from numba.core import event
    from photometria.demo import demo_scene
    compiled = []

    class Count(event.Listener):
        def on_start(self, ev):
            f = getattr(ev.data.get("dispatcher"), "py_func", None)
            if f is not None and f.__module__.startswith("photometria."):
                compiled.append(f.__module__ + "." + f.__name__)

        def on_end(self, ev):
            pass

    event.register("numba:compile", Count())
    photometria.render(demo_scene())
    demo = time.perf_counter() - t0
    # The first area-light and path-traced renders (the scenes are the warm-up's, the sizes not).
    from photometria.warmup import area_scene
    photometria.render(area_scene(), width=64, height=48, area_samples=8)
    photometria.render(demo_scene(), width=64, height=48, renderer="path", spp=2)
    print(json.dumps({"compiled": compiled, "demo_seconds": demo}))
""")


def test_an_installed_wheel_renders_without_compiling(tmp_path):
    if not _installed_with_kernels():
        if os.environ.get("PHOTOMETRIA_REQUIRE_PREBUILT") == "1":
            pytest.fail(f"photometria at {kernel_cache.PACKAGE} has no prebuilt kernel cache "
                        "(was it installed by `pip install .`, and did its build compile the kernels?)")
        pytest.skip("not an installed wheel with prebuilt kernels (an editable install or a source checkout)")
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", RENDER], env=env, capture_output=True, text=True, timeout=600,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["compiled"] == [], f"compiled at first render: {result['compiled']}"


def test_the_locator_is_registered_when_numba_is_imported_later(tmp_path):
    pkg = _fake_package(tmp_path)
    code = textwrap.dedent(f"""
        import sys
        from pathlib import Path
        from photometria import kernel_cache
        assert "numba" not in sys.modules  # import photometria does not import numba
        kernel_cache.PACKAGE = Path({str(pkg)!r})
        kernel_cache.install()
        assert "numba" not in sys.modules
        import numba
        from numba.core import caching
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
        assert impl._locator_classes[0] is kernel_cache.locator_class(), impl._locator_classes
        print("ok")
    """)
    env = {k: v for k, v in os.environ.items() if k != kernel_cache.DISABLE_ENV}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-3000:]


def test_every_warmup_case_runs():
    # The wheel's build runs these; one that breaks (an API change) would leave its kernels to
    # compile on first use, and the build would only say so in pip's verbose output.
    import io
    from photometria import warmup
    log = io.StringIO()
    assert warmup.run(stream=log) == 0, log.getvalue()[-5000:]
