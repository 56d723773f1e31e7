"""Frames and passes on Dask's distributed scheduler (docs/cli.md, docs/passes.md).

``--dask local`` starts a ``LocalCluster`` of this machine's cores (one single-threaded worker
process per core); ``--dask tcp://HOST:PORT`` uses a running scheduler, whose workers have
photometria installed and read the scene file (and write the output folder) at the same path as
this machine: shared storage, as on a render farm.

Sweeps submit one task per frame (:func:`photometria.sweeps.render_frame`); a worker keeps one
render session for its frames and writes each frame itself, atomically. A path-traced render
splits its samples into passes (sample ranges of one seed, docs/passes.md), renders them on the
workers and merges them with :func:`photometria.passes.merge`: the image equals the render on one
machine to float32 rounding. A worker that dies loses its task only: the scheduler gives it to
another worker.
"""

from __future__ import annotations

import contextlib
import logging
import os
import uuid
from pathlib import Path

import numpy as np

from .errors import PhotometriaError

__all__ = ["require_dask", "open_client", "run_frames", "render_split", "split_samples", "frame_threads"]

INSTALL = "pip install 'photometria[dask]'"
CONNECT_TIMEOUT = "10s"   # how long to try a scheduler's address before calling it unreachable


def require_dask(key: str = "--dask"):
    """The ``distributed`` module, or a PhotometriaError naming the extra that installs it."""
    try:
        import distributed
    except ImportError:
        raise PhotometriaError("Dask is not installed (dask[distributed], the photometria[dask] extra)", INSTALL,
                               key=key) from None
    return distributed


@contextlib.contextmanager
def open_client(target, key: str = "--dask"):
    """A ``distributed.Client`` for ``target``: a Client (used as it is), ``"local"`` (a
    LocalCluster here, closed afterwards) or a scheduler address (``tcp://HOST:PORT``)."""
    distributed = require_dask(key)
    if isinstance(target, distributed.Client):
        yield target
        return
    if not isinstance(target, str) or not target.strip():
        raise PhotometriaError(f"{target!r} is not a Dask cluster", '"local" or tcp://HOST:PORT', key=key)
    target = target.strip()
    if target == "local":
        n = max(1, os.cpu_count() or 1)
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.ERROR)
        try:
            with distributed.Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    if "://" not in target and ":" not in target:
        raise PhotometriaError(f"{target!r} is not a scheduler address", '"local" or tcp://HOST:PORT', key=key)
    try:
        client = distributed.Client(target, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as e:
        raise PhotometriaError(f"cannot reach the Dask scheduler at {target} ({type(e).__name__})",
                               "a running scheduler: dask scheduler, then dask worker ADDRESS", key=key) from None
    try:
        yield client
    finally:
        client.close()


def _cpu_count() -> int:
    return os.cpu_count() or 1


def frame_threads(client) -> dict:
    """Numba threads per frame on each worker (address → threads): a host's cores shared by the
    worker processes on it. A worker renders one frame at a time, whatever its thread count."""
    workers = client.scheduler_info(n_workers=-1)["workers"]
    cores = client.run(_cpu_count)
    per_host = {}
    for addr, info in workers.items():
        per_host.setdefault(info.get("host", addr), []).append(addr)
    out = {}
    for host, addrs in per_host.items():
        for a in addrs:
            out[a] = max(1, int(cores.get(a, 1)) // len(addrs))
    return out


def _here_threads(plan: dict):
    """This worker's share of the plan (None outside a worker: every core)."""
    try:
        from distributed import get_worker
        w = get_worker()
    except (ImportError, ValueError):
        return None
    return plan.get(w.address, max(1, _cpu_count() // max(1, w.state.nthreads)))


def _keep(x):
    return x


def _source_future(client, source, run):
    """The scene source as one task's result, which every frame task depends on: it travels once
    to each worker (from the scheduler or a peer), and a copy lost with a worker is made again,
    which a scattered value is not."""
    return client.submit(_keep, source, key=f"photometria-scene-{run}", pure=False)


def _frame_task(render_frame, source, frame, overrides, folder, fmt, aovs, plan):
    return render_frame(source, frame, overrides, folder, fmt, aovs, threads=_here_threads(plan))


def _wait_for_workers(client, key):
    try:
        client.wait_for_workers(1, timeout=60)
    except TimeoutError:
        raise PhotometriaError("the Dask cluster has no workers", "a scheduler with at least one worker",
                               key=key) from None


def run_frames(client, source, frames, overrides, folder: Path, fmt, aovs, finished, render_frame) -> None:
    """Render ``frames`` on the cluster with ``render_frame`` (:func:`photometria.sweeps.render_frame`,
    given by the caller so that this module does not import the sweeps); ``finished(entry)`` is
    called (here) as each is written.

    The scene source goes to each worker once (:func:`_source_future`); each task carries one
    frame's values. A task
    whose worker dies is run again by the scheduler on another worker; an error in a frame
    cancels the rest and is raised here.
    """
    distributed = require_dask()
    if not frames:
        return
    _wait_for_workers(client, "--dask")
    plan = frame_threads(client)
    run = uuid.uuid4().hex[:8]
    src = _source_future(client, source, run)
    futures = [client.submit(_frame_task, render_frame, src, f, dict(overrides), str(folder), fmt, tuple(aovs), plan,
                             key=f"photometria-frame-{f.index}-{run}", pure=False) for f in frames]
    try:
        for fut in distributed.as_completed(futures):
            entry = fut.result()
            if not (folder / entry["file"]).is_file():
                raise PhotometriaError(f"frame {entry['index']} was written on a worker but is not here",
                                       "an output folder on storage that every worker shares", file=folder)
            finished(entry)
    finally:
        client.cancel(futures + [src])


# ----------------------------------------------------------------------------------------------
# A path-traced render split into passes

def split_samples(spp: int, sample_offset: int, passes: int) -> list:
    """``passes`` contiguous sample ranges (offset, count) covering ``sample_offset`` …
    ``sample_offset + spp − 1``, as equal as can be (at most ``spp`` of them)."""
    passes = max(1, min(int(passes), int(spp)))
    base, extra = divmod(int(spp), passes)
    out, k = [], int(sample_offset)
    for i in range(passes):
        n = base + (1 if i < extra else 0)
        out.append((k, n))
        k += n
    return out


def _pass_task(source, settings, offset, spp, aovs, plan):
    import dataclasses

    from .scene_source import _lock, _session
    threads = _here_threads(plan) if settings.threads is None else settings.threads
    with _lock:
        base, session = _session(source)
        st = dataclasses.replace(settings, spp=int(spp), sample_offset=int(offset), threads=threads)
        session.use_scene(dataclasses.replace(base, render=st))
        image = session.render(aovs=aovs)
        return image.rgb, {a: np.asarray(image.aovs[a]) for a in aovs}, dict(image.attributes)


class _ReceivedPass:
    """A pass that came back from a worker, with what :func:`photometria.passes.merge` reads of
    a pass file (``path`` names it in messages)."""

    def __init__(self, rgb, aovs, attributes):
        from .passes import A_OFFSET, A_SCENE, A_SEED, A_SPP
        self.spp = int(attributes[A_SPP])
        offset = int(attributes[A_OFFSET])
        self.path = f"pass of samples {offset}-{offset + self.spp - 1}"
        self.rgb = np.asarray(rgb, dtype=np.float64)
        self.seed = str(attributes[A_SEED])
        self.scene = str(attributes[A_SCENE])
        self.ranges = [(offset, offset + self.spp)]
        self.aovs = {k: np.asarray(v, dtype=np.float64) for k, v in aovs.items()}


def render_split(target, source, settings, aovs=(), progress=None, passes=None):
    """A path-traced image of ``source``'s base scene with ``settings``, its samples split into
    passes on the Dask cluster ``target`` (see :func:`open_client`) and merged → :class:`Image`.

    ``passes``: how many (default 4 per worker, at most ``spp``). ``aovs``: any of the AOVs that
    merge (``variance``, ``normal``, ``albedo``); ``depth`` does not merge and is refused.
    """
    from .image import Image
    from .passes import MERGED_AOVS, merge
    if settings.renderer != "path":
        raise PhotometriaError(f"--dask splits a path-traced render into passes; this one is {settings.renderer}",
                               "--renderer path, or photometria sweep for raster frames", key="--dask")
    bad = [a for a in aovs if a not in MERGED_AOVS]
    if bad:
        raise PhotometriaError(f"{bad[0]!r} is not merged across passes", "one of " + ", ".join(MERGED_AOVS),
                               key="--aov")
    distributed = require_dask()
    tick = progress or (lambda stage, fraction=None: None)
    with open_client(target) as client:
        _wait_for_workers(client, "--dask")
        plan = frame_threads(client)
        n = int(passes) if passes else 4 * len(plan)
        ranges = split_samples(settings.spp, settings.sample_offset, n)
        run = uuid.uuid4().hex[:8]
        src = _source_future(client, source, run)
        futures = [client.submit(_pass_task, src, settings, k, m, tuple(aovs), plan,
                                 key=f"photometria-pass-{k}-{run}", pure=False) for k, m in ranges]
        got = []
        try:
            for fut in distributed.as_completed(futures):
                got.append(_ReceivedPass(*fut.result()))
                tick(f"pass {len(got)}/{len(ranges)}", len(got) / len(ranges))
        finally:
            client.cancel(futures + [src])
    got.sort(key=lambda p: p.ranges[0][0])
    rgb, merged, attributes = merge(got)
    image = Image(rgb, merged, exposure=settings.exposure, tonemap=settings.tonemap, attributes=attributes)
    image.spp, image.interrupted = int(settings.spp), False
    return image



def render_split_cli(args, scene, values, aovs, progress):
    """``photometria render --dask ADDRESS``: ``scene`` as the command loaded it (file, ``--set``
    values, flags); the workers load the same file with the same values."""
    from .scene_source import SceneSource, scene_identity
    if args.checkpoint is not None:
        raise PhotometriaError("--checkpoint does not apply to a render split on Dask",
                               "either --checkpoint or --dask", key="--checkpoint")
    options = {"ground": args.ground, "width": args.width, "height": args.height}
    path = None if args.scene is None else str(Path(args.scene).absolute())
    source = SceneSource(path=path, options=tuple(sorted(options.items())), values=tuple(dict(values).items()),
                         key=scene_identity(scene))
    return render_split(args.dask, source, scene.render, aovs, progress)
