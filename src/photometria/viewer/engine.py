"""The viewer's render loop: one worker thread owns the render sessions and turns the page's input
into frames (docs/viewer.md).

Input is coalesced: while a frame renders, new values, drags and wheel steps pile up in an inbox
(a later value of a path replaces an earlier one, drags add up), and the next frame renders only
the newest state. So however fast the user drags, what is on screen is at most one frame behind.
The path tracer renders progressively, a pass at a time, and restarts on any change.

In the compare view a second session renders the right side: the same scene with one parameter
set to another value. Every other change goes to both sides.
"""

from __future__ import annotations

import math
import sys
import threading
import time
import traceback

import numpy as np

from ..errors import PhotometriaError, did_you_mean
from . import frames as fr
from .controls import describe, settable
from .orbit import orbit, pick_overlay, zoom
from .presets import PRESETS, preset_list, preset_scene

__all__ = ["Engine", "VIEWS", "jsonable"]

VIEWS = ("image", "falsecolor", "difference")
SIDES = ("a", "b")


def jsonable(x):
    """Plain JSON values (lists, floats, ...) from what pick and the scene hold; non-finite → None."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    if x is None or isinstance(x, str):
        return x
    if hasattr(x, "__fspath__"):
        return str(x)
    return str(x)


class _Inbox:
    """What the page asked for since the last frame (guarded by the engine's condition)."""

    def __init__(self):
        self.values = {}          # path -> value, newest wins
        self.orbit = [0.0, 0.0]   # pixels dragged, summed
        self.zoom = 1.0           # wheel factors, multiplied
        self.pick = None          # (side, x, y), the newest click
        self.preset = None
        self.compare = None       # ("on", path, a, b) | ("off",)
        self.view = None          # {"mode": ..., "scale": ..., "top": ...}
        self.format = None
        self.hello = False
        self.reset = False
        self.seq = None

    def empty(self) -> bool:
        return (not self.values and self.orbit == [0.0, 0.0] and self.zoom == 1.0 and self.pick is None
                and self.preset is None and self.compare is None and self.view is None
                and self.format is None and not self.hello and not self.reset)


class Engine:
    """The sessions and the worker thread that renders them.

    ``scene``: the scene to show (the command line's SCENE, or the demo); ``publish(message)`` is
    called from the worker thread with a dict (a JSON text message for every page) or with
    ``bytes`` (a packed frame, :func:`frames.pack_frame`); it must be thread-safe.
    ``renderer_factory(scene)`` makes a render session (``photometria.Renderer``).
    """

    def __init__(self, scene, publish, *, fmt="rgba", preset=None, renderer_factory=None):
        if renderer_factory is None:
            from ..session import Renderer
            renderer_factory = Renderer
        self._factory = renderer_factory
        self._initial = (scene, preset)
        self.publish = publish
        self.format = fmt
        self._cond = threading.Condition()
        self._inbox = _Inbox()
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="photometria-viewer-render", daemon=True)
        self.sides = {}              # "a"/"b" -> session
        self.compare = None          # {"path", "a", "b"}
        self.view = {"mode": "image", "scale": "linear", "top": None}
        self.preset = preset
        self._paths = {}             # settable path -> value, side a
        self._stale = set()          # sides whose scene changed since their last frame
        self._images = {}            # side -> (Image, illuminance or None)
        self._pass_spp = {}          # side -> spp of its next path-traced pass
        self._last_frames = {}       # side -> packed frame, for pages that connect later
        self._timings = {}           # side -> (seconds, spp) of its last render
        self._halted = False         # a frame failed: wait for new input
        self._redisplay = False      # show the images again (another view or format), no render
        self._applied_seq = 0
        self._frame_id = 0
        self._notes_sent = set()

    # --- the page's side (called from the event loop) --------------------------------------
    def start(self):
        self._thread.start()

    def stop(self, timeout: float = 5.0):
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def submit(self, msg: dict) -> None:
        """Take one message from a page (already parsed JSON). Raises PhotometriaError for a message
        that is malformed in itself; values are validated later, by the sessions."""
        kind = msg.get("type")
        with self._cond:
            box = self._inbox
            seq = msg.get("seq")
            if isinstance(seq, (int, float)) and not isinstance(seq, bool):
                box.seq = max(box.seq or 0, int(seq))
            if kind == "set":
                values = msg.get("values", {})
                texts = msg.get("texts", {})
                if not isinstance(values, dict) or not isinstance(texts, dict):
                    raise PhotometriaError("set: values must be an object", '{"values": {"PATH": VALUE}}')
                from ..scene.paths import parse_value
                for path, text in texts.items():
                    try:
                        box.values[str(path)] = parse_value(str(text))
                    except PhotometriaError as e:
                        raise e.located(key_prefix=str(path))
                for path, value in values.items():
                    box.values[str(path)] = value
            elif kind == "orbit":
                box.orbit[0] += _finite(msg.get("dx", 0), "dx")
                box.orbit[1] += _finite(msg.get("dy", 0), "dy")
            elif kind == "zoom":
                f = _finite(msg.get("factor", 1), "factor")
                if not 0.01 <= f <= 100:
                    raise PhotometriaError(f"zoom factor {f:g} is out of range", "0.01 .. 100")
                box.zoom *= f
            elif kind == "pick":
                side = msg.get("side", "a")
                if side not in SIDES:
                    raise PhotometriaError(f"pick: unknown side {side!r}", '"a" or "b"')
                box.pick = (side, _int(msg.get("x"), "x"), _int(msg.get("y"), "y"))
            elif kind == "preset":
                name = str(msg.get("name"))
                if name not in PRESETS:
                    hint = did_you_mean(name, PRESETS)
                    raise PhotometriaError(f"unknown preset {name!r}" + (f", {hint}" if hint else ""),
                                           "one of " + ", ".join(PRESETS))
                box.preset, box.values, box.compare, box.view = name, {}, None, None
            elif kind == "compare":
                if msg.get("path") in (None, "", False):
                    box.compare = ("off",)
                else:
                    a, b = msg.get("a"), msg.get("b")
                    if "texts" in msg:
                        from ..scene.paths import parse_value
                        a, b = (parse_value(str(t)) for t in msg["texts"])
                    box.compare = ("on", str(msg["path"]), a, b)
            elif kind == "view":
                mode = msg.get("mode", "image")
                if mode not in VIEWS:
                    hint = did_you_mean(mode, VIEWS)
                    raise PhotometriaError(f"unknown view {mode!r}" + (f", {hint}" if hint else ""),
                                           " | ".join(VIEWS))
                scale = msg.get("scale", "linear")
                if scale not in ("linear", "log"):
                    raise PhotometriaError(f"unknown scale {scale!r}", '"linear" | "log"')
                top = msg.get("top")
                if top is not None:
                    top = _finite(top, "top")
                    if not top > 0:
                        raise PhotometriaError(f"scale top {top:g} must be positive", "a number of lux > 0")
                box.view = {"mode": mode, "scale": scale, "top": top}
            elif kind == "format":
                if msg.get("format") not in fr.FORMATS:
                    raise PhotometriaError(f"unknown frame format {msg.get('format')!r}", " | ".join(fr.FORMATS))
                box.format = msg["format"]
            elif kind == "hello":
                box.hello = True
            elif kind == "reset":
                box.reset, box.preset, box.values, box.compare, box.view = True, None, {}, None, None
            else:
                raise PhotometriaError(f"unknown message type {kind!r}", "set, orbit, zoom, pick, preset, compare, "
                                       "view, format, hello or reset")
            self._cond.notify_all()

    # --- the worker thread ------------------------------------------------------------------
    def _run(self):
        try:
            self.publish({"type": "status", "text": "preparing the first frame (the first start compiles "
                                                   "photometria's kernels, up to a minute)…"})
            scene, preset = self._initial
            self._load(scene, preset)
        except Exception as e:  # noqa: BLE001 -- the page must hear of it; the server keeps running
            self._report(e)
        while True:
            with self._cond:
                while not self._stop and self._inbox.empty() and not self._work_left():
                    self._cond.wait()
                if self._stop:
                    return
                job, self._inbox = self._inbox, _Inbox()
            self._halted = False
            try:
                self._handle(job)
            except Exception as e:  # noqa: BLE001
                self._report(e)
                # Render nothing more until the page sends something new: the same failure again
                # and again would only flood it.
                self._stale.clear()
                self._redisplay = False
                self._halted = True

    def _report(self, e: Exception):
        if isinstance(e, PhotometriaError):
            self.publish({"type": "error", "message": str(e), "path": e.key})
        else:
            traceback.print_exc(file=sys.stderr)
            self.publish({"type": "error", "message": f"internal error: {type(e).__name__}: {e}", "path": None})

    def _work_left(self) -> bool:
        if self._stale or self._redisplay:
            return True
        return any(self._progressive(s) for s in self.sides)

    def _progressive(self, side) -> bool:
        r = self.sides[side]
        return r.settings.renderer == "path" and r.spp_done < r.settings.spp and not self._halted

    def _load(self, scene, preset=None):
        """Show ``scene`` (dropping any compare view)."""
        self.sides = {"a": self._factory(scene)}
        self.compare = None
        self.preset = preset
        self._images.clear()
        self._last_frames.clear()
        self._pass_spp.clear()
        self._stale = {"a"}
        p = PRESETS.get(preset) if preset else None
        self.view = {"mode": p.view if p else "image", "scale": p.falsecolor_scale if p else "linear", "top": None}
        if p is not None and p.compare is not None:
            path, a, b = p.compare
            self._compare_on(path, a, b)
        self._publish_scene()

    def _publish_scene(self):
        a = self.sides["a"]
        from ..scene.paths import parameter_paths
        params = parameter_paths(a.scene)
        self._paths = {k: v for k, v in params.items() if settable(k)}
        p = PRESETS.get(self.preset) if self.preset else None
        self.publish(jsonable({
            "type": "scene", "controls": describe(params, tuple(a.scene.materials)), "presets": preset_list(),
            "preset": self.preset, "preset_title": p.title if p else None, "preset_text": p.text if p else None,
            "compare": self.compare, "view": self.view, "format": self.format,
            "width": a.settings.width, "height": a.settings.height}))

    def _compare_on(self, path, a, b):
        if not settable(path) or path not in self._all_paths():
            raise self._unknown_path(path)
        left = self.sides["a"]
        old = self._all_paths()[path]
        before = left.scene
        left.set(path, a)
        try:
            live_budget(left.scene, path, before)
            right = self._factory(left.scene)
            right.set(path, b)
            live_budget(right.scene, path, before)
        except PhotometriaError:
            left.set(path, old)
            raise
        self.sides["b"] = right
        self.compare = {"path": path, "a": jsonable(a), "b": jsonable(b)}
        self._stale |= {"a", "b"}

    def _all_paths(self):
        from ..scene.paths import parameter_paths
        return parameter_paths(self.sides["a"].scene)

    def _unknown_path(self, path) -> PhotometriaError:
        hint = did_you_mean(path, self._paths)
        return PhotometriaError(f"unknown parameter {path!r}" + (f", {hint}" if hint else ""),
                                "a path the controls show (docs/parameters.md)", key=path)

    def _handle(self, job: _Inbox):
        frames_before = self._frame_id
        if job.seq is not None:
            self._applied_seq = max(self._applied_seq, job.seq)
        if job.format is not None:
            self.format = job.format
            self._redisplay = True  # the same images, encoded again: no render
        if job.reset:
            scene, preset = self._initial
            self._load(scene, preset)
        if job.preset is not None:
            self._load(preset_scene(job.preset), job.preset)
        if job.compare is not None:
            if job.compare[0] == "off":
                self.sides.pop("b", None)
                self.compare = None
                self._images.pop("b", None)
                self._last_frames.pop("b", None)
                if self.view["mode"] == "difference":
                    self.view = dict(self.view, mode="image")
                self._redisplay = True  # the left side's image is the scene's: shown again, not rendered
            else:
                try:
                    self._compare_on(*job.compare[1:])
                except PhotometriaError as e:
                    self._report(e)
            self._publish_scene()
        if job.view is not None:
            if job.view["mode"] == "difference" and "b" not in self.sides:
                self._report(PhotometriaError("the difference view needs a compare split",
                                              "choose a parameter to compare first"))
            else:
                self.view = job.view
            self.publish({"type": "view", "view": self.view})
            # A view shows the images already rendered in another way; only the false-colour view
            # of a raster side without its illuminance AOV needs a frame (the AOV comes with it).
            for side in self.sides:
                image, lux = self._images.get(side, (None, None))
                if image is None or (self.view["mode"] == "falsecolor" and lux is None
                                     and self.sides[side].settings.renderer == "raster"):
                    self._stale.add(side)
            self._redisplay = True
        changed = {}
        if job.values:
            changed.update(self._apply_values(job.values))
        if job.orbit != [0.0, 0.0] or job.zoom != 1.0:
            moved = self._move_camera(job.orbit, job.zoom)
            if not job.values:
                # Only the camera moved (a drag, every frame of it): its new values, without
                # listing every parameter of the scene again.
                from ..scene.paths import plain
                cam = self.sides["a"].scene.camera
                values = {k: plain(getattr(cam, k.split(".", 1)[1])) for k in moved}
                self._paths.update(values)
                self.publish(jsonable({"type": "values", "values": values}))
                moved = {}
            changed.update(moved)
        if changed:
            current = self._all_paths()
            if {k for k in current if settable(k)} != set(self._paths):
                self._publish_scene()  # a light changed type, an object its shape: new controls
            else:
                self._paths.update({k: current[k] for k in changed if k in current})
                self.publish(jsonable({"type": "values", "values": {k: current.get(k) for k in changed}}))
        if job.hello:
            self._publish_scene()
            for side, frame in self._last_frames.items():
                self.publish(frame)
        self._render()
        if self._frame_id == frames_before and job.seq is not None and self._images:
            # Every input is answered by a frame of its sequence number, also one that changed no
            # pixel (a click to explain a pixel, a refused value): the images already rendered go
            # again. So the page's "the canvas shows input N" reaches every N it sent.
            self._redisplay = True
            self._render()
        if job.pick is not None:
            self._pick(*job.pick)

    def _apply_values(self, values: dict) -> dict:
        """Set each value on every side (the compared path on the left only); report bad ones and
        send the page their current values back, so its controls show what is rendered."""
        changed = {}
        for path, value in values.items():
            if not settable(path) or path not in self._paths:
                self._report(self._unknown_path(path))
                changed[path] = None
                continue
            targets = ["a"] if (self.compare and self.compare["path"] == path) else list(self.sides)
            old = self._paths[path]
            done = []
            try:
                for side in targets:
                    before = self.sides[side].scene
                    self.sides[side].set(path, value)
                    done.append(side)
                    live_budget(self.sides[side].scene, path, before)
            except Exception as e:  # noqa: BLE001 - a value the checks did not foresee must not split the sides
                for side in done:  # all sides or none
                    self.sides[side].set(path, old)
                self._report(e if isinstance(e, PhotometriaError) else
                             PhotometriaError(f"{path} = {value!r} is not valid ({type(e).__name__})", key=path))
            else:
                self._stale |= set(targets)
                if self.compare and self.compare["path"] == path:
                    self.compare["a"] = jsonable(value)
            changed[path] = None
        return changed

    def _move_camera(self, drag, factor) -> dict:
        cam = self.sides["a"].scene.camera
        values = {}
        if drag != [0.0, 0.0]:
            values["camera.position"] = orbit(cam, drag[0], drag[1])
        if factor != 1.0:
            import dataclasses
            if values:
                cam = dataclasses.replace(cam, position=tuple(values["camera.position"]))
            values.update(zoom(cam, factor))
        return self._apply_values(values)

    # --- frames -----------------------------------------------------------------------------
    def _render(self):
        mode = self.view["mode"]
        rendered = []
        for side in [s for s in SIDES if s in self.sides]:
            r = self.sides[side]
            path = r.settings.renderer == "path"
            if side in self._stale or (path and self._progressive(side)):
                self._images[side] = self._render_side(side, r, mode)
                rendered.append(side)
            self._stale.discard(side)
        if self._redisplay:
            self._redisplay = False
            rendered = [s for s in SIDES if s in self.sides and s in self._images]
        if not rendered:
            return
        if mode == "difference" and "b" in self.sides:
            ia, ib = self._images.get("a"), self._images.get("b")
            if ia is not None and ib is not None and ia[0].rgb.shape == ib[0].rgb.shape:
                u8, legend = fr.difference(ia[0].rgb, ib[0].rgb)
                self._send("d", u8, legend, self.sides["b"] if "b" in rendered else self.sides["a"], 0.0)
                return
            mode = "image"
        top = self.view["top"]
        if mode == "falsecolor" and top is None:
            # Both sides on one scale, or the compare would mislead.
            tops = []
            for side in self.sides:
                lux = self._images.get(side, (None, None))[1]
                if lux is not None:
                    tops.append(fr.falsecolor(lux, scale=self.view["scale"])[1]["hi"])
            top = max(tops) if tops else None
        # Every side shown goes with each frame of input, the one not rendered again too (encoded
        # again from its image, a few ms): a frame's sequence number then says that the whole
        # canvas shows that input, not one side of it (the page takes the oldest of the sides).
        sides = [s for s in SIDES if s in self.sides and s in self._images]
        for side in sides:
            image, lux = self._images[side]
            t0 = time.perf_counter()
            if mode == "falsecolor" and lux is not None:
                u8, legend = fr.falsecolor(lux, top=top, scale=self.view["scale"])
            else:
                if mode == "falsecolor":
                    self._note("path-falsecolor", "the false-colour view shows the raster renderer's illuminance "
                                                  "AOV; the path tracer has none, so its side shows the image")
                u8, legend = self._display(image), None
            self._send(side, u8, legend, self.sides[side], time.perf_counter() - t0)

    def _display(self, image):
        """The image's 8-bit pixels, exactly ``Image.to_uint8``: RGBA straight from the fast
        encoder when frames are raw RGBA, else RGB."""
        from .display import encode_rgb, encode_rgba
        encode = encode_rgba if self.format == "rgba" else encode_rgb
        return encode(image.rgb, image.tonemap, image.exposure)

    def _render_side(self, side, r, mode):
        settings = r.settings
        t0 = time.perf_counter()
        if settings.renderer == "path":
            if side in self._stale:
                self._pass_spp[side] = 1
            spp = max(1, min(self._pass_spp.get(side, 1), settings.spp - r.spp_done))
            image = r.render_pass(spp=spp)
            elapsed = time.perf_counter() - t0
            # Passes of about a quarter second: short enough to restart quickly, long enough not
            # to spend the time on sending frames.
            if elapsed < 0.12:
                self._pass_spp[side] = min(2 * spp, 64)
            elif elapsed > 0.5 and spp > 1:
                self._pass_spp[side] = spp // 2
            self._timings[side] = (elapsed, r.spp_done)
            return image, None
        aovs = ("illuminance",) if mode == "falsecolor" else ()
        image = r.render(aovs=aovs)
        self._timings[side] = (time.perf_counter() - t0, None)
        return image, (image.aovs["illuminance"] if aovs else None)

    def _send(self, side, u8, legend, r, tonemap_seconds):
        self._frame_id += 1
        h, w = u8.shape[:2]
        elapsed, spp = self._timings.get(side if side in SIDES else "b", (0.0, None))
        header = {"side": side, "w": int(w), "h": int(h), "format": self.format, "seq": self._applied_seq,
                  "frame": self._frame_id, "renderer": r.settings.renderer, "render_ms": round(1000 * elapsed, 2),
                  "spp": spp, "spp_target": r.settings.spp if r.settings.renderer == "path" else None,
                  "legend": jsonable(legend) if legend else None}
        t0 = time.perf_counter()
        pixels = fr.encode_pixels(np.ascontiguousarray(u8), self.format)
        header["encode_ms"] = round(1000 * (time.perf_counter() - t0), 2)
        header["tonemap_ms"] = round(1000 * tonemap_seconds, 2)
        frame = fr.pack_frame(header, pixels)
        self._last_frames[side] = frame
        self.publish(frame)

    def _note(self, key, text):
        if key not in self._notes_sent:
            self._notes_sent.add(key)
            self.publish({"type": "note", "message": text})

    def _pick(self, side, x, y):
        r = self.sides.get(side) or self.sides["a"]
        w, h = r.settings.width, r.settings.height
        if not (0 <= x < w and 0 <= y < h):
            self._report(PhotometriaError(f"pixel ({x}, {y}) is outside the image", f"0 <= x < {w}, 0 <= y < {h}"))
            return
        result = r.pick(x, y)
        overlay = pick_overlay(result, r.scene.camera, w, h)
        self.publish(jsonable({"type": "pick", "side": side, "x": x, "y": y, "result": result, "overlay": overlay,
                               "renderer": r.settings.renderer}))


# What the viewer renders live: a frame of at most 4K, and at most 2^28 pixel samples times area
# samples (about a second of shadow rays here). A scene file may ask for more; `photometria
# render` makes it. Past these, one frame would hold the viewer for minutes (nothing interrupts a
# raster frame), or a mesh of 2 × 8192² triangles exhaust the memory.
MAX_LIVE_PIXELS = 3840 * 2160
MAX_LIVE_WORK = 1 << 28
MAX_LIVE_SEGMENTS = 1024


def live_budget(scene, path=None, before=None) -> None:
    """Raise PhotometriaError (located at ``path``, the value just set) if ``scene`` is beyond
    what the viewer renders live, in a way ``before`` (the scene before the change) was not: a
    scene opened as it is beyond it stays usable, only a change may not go further."""
    old = {rule for rule, _ in _over_budget(before, path)} if before is not None else set()
    for rule, error in _over_budget(scene, path):
        if rule not in old:
            raise error


def _over_budget(scene, path):
    """(rule, PhotometriaError) for each way ``scene`` is beyond a live frame."""
    from ..scene.lights import AreaLight
    out = []
    s = scene.render
    pixels = s.width * s.height
    if pixels > MAX_LIVE_PIXELS:
        out.append(("pixels", PhotometriaError(
            f"{path}: a {s.width}×{s.height} frame is too large to render live",
            f"at most {MAX_LIVE_PIXELS} pixels (3840×2160); photometria render makes larger images", key=path)))
    area = s.area_samples if any(isinstance(li, AreaLight) for li in scene.lights) else 1
    if s.renderer == "raster" and pixels * s.samples * area > MAX_LIVE_WORK:
        out.append(("work", PhotometriaError(
            f"{path}: {s.width}×{s.height} pixels × {s.samples} samples"
            + (f" × {area} area samples" if area > 1 else "") + " is too much to render live",
            f"at most {MAX_LIVE_WORK} in all; photometria render makes it", key=path)))
    for i, obj in enumerate(scene.objects):
        n = (obj.params or {}).get("segments", 0) if obj.shape is not None else 0
        if n > MAX_LIVE_SEGMENTS:
            out.append((f"segments {i}", PhotometriaError(
                f"objects.{i}.segments = {n} is too many to render live",
                f"at most {MAX_LIVE_SEGMENTS}; photometria render takes more", key=f"objects.{i}.segments")))
    return out


def _finite(value, name) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PhotometriaError(f"{name} = {value!r} is not a finite number", "a number")
    return float(value)


def _int(value, name) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value != int(value):
        raise PhotometriaError(f"{name} = {value!r} is not a whole number", "a pixel index")
    return int(value)
