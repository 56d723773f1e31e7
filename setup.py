"""Builds the wheel with photometria's numba kernels compiled into it (docs/compilation.md).

Everything else is in pyproject.toml. After copying the package into the build folder, the
build renders small scenes with it (``python -m photometria.warmup``), which compiles every
kernel into ``photometria/_kernels/``; that folder ships in the wheel, so the first render after
``pip install .`` loads the kernels instead of compiling them. If that fails (no numba in the
build environment, a compiler error), the wheel is built without it and the kernels compile on
first use, as in an editable install (``pip install -e .``), which never runs it.
``PHOTOMETRIA_BUILD_KERNELS=0`` skips it.
"""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

WARMUP_TIMEOUT_S = 1800


class build_py_with_kernels(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False) or os.environ.get("PHOTOMETRIA_BUILD_KERNELS", "").strip() == "0":
            return
        package = Path(self.build_lib) / "photometria"
        compile_kernels(package)


def _say(message):
    print(f"photometria build: {message}", file=sys.stderr, flush=True)


def compile_kernels(package: Path) -> bool:
    """Fill ``package/_kernels`` by running the warm-up on the built package; True on success."""
    cache = package / "_kernels"
    shutil.rmtree(cache, ignore_errors=True)  # a previous build's, for other sources
    cache.mkdir(parents=True)
    marker = cache / "BUILT"
    marker.write_text("being built\n", encoding="utf-8")  # the locator uses a folder with this file
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", PHOTOMETRIA_PREBUILT_KERNELS="1")
    env["PYTHONPATH"] = os.pathsep.join([str(package.parent)] + [p for p in [env.get("PYTHONPATH")] if p])
    env.pop("NUMBA_DISABLE_JIT", None)
    _say("compiling the numba kernels into the wheel (about a minute on 2 cores)...")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-m", "photometria.warmup"], cwd=str(package.parent), env=env,
                              capture_output=True, text=True, timeout=WARMUP_TIMEOUT_S)
        ok = proc.returncode == 0
        log = proc.stdout + proc.stderr
        probe = subprocess.run([sys.executable, "-c", "import numba, platform; "
                                "print(numba.__version__, platform.python_version(), platform.machine())"],
                               cwd=str(package.parent), env=env, capture_output=True, text=True, timeout=120)
        built_with = probe.stdout.strip()
    except (OSError, subprocess.SubprocessError) as exc:
        ok, log, built_with = False, str(exc), ""
    seconds = time.perf_counter() - t0
    n_files = sum(1 for p in cache.rglob("*.nbc"))
    if not ok and n_files == 0:
        shutil.rmtree(cache, ignore_errors=True)
        _say(f"could not compile the kernels ({seconds:.0f} s); they will compile on first use:\n{log[-3000:]}")
        return False
    marker.write_text(f"numba, Python, machine: {built_with}\nwarm-up: {seconds:.0f} s, {n_files} kernels"
                      f"{'' if ok else ' (some cases failed: those kernels compile on first use)'}\n",
                      encoding="utf-8")
    _say(f"compiled {n_files} kernels in {seconds:.0f} s" + ("" if ok else f"; some cases failed:\n{log[-3000:]}"))
    return True


setup(cmdclass={"build_py": build_py_with_kernels})
