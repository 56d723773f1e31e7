"""The viewer without a browser (docs/viewer.md): the WebSocket framing, the frames it sends (false
colour, difference), the camera's orbit and projection, the controls, the render engine (coalesced
input, validation, pick, compare) and the server's safety (token, Host, Origin, loopback, the
assets it serves, a clean stop), over real sockets against ``photometria view`` itself.
"""

from __future__ import annotations

import asyncio
import base64
import math
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import photometria as pm
from photometria.errors import PhotometriaError
from photometria.scene.paths import parameter_paths
from photometria.viewer import frames as fr
from photometria.viewer.controls import describe, settable
from photometria.viewer.engine import Engine
from photometria.viewer.orbit import orbit, pick_overlay, project, zoom
from photometria.viewer.presets import PRESETS, preset_scene
from photometria.viewer.websocket import WebSocket, accept_key, ConnectionClosed
from viewer_scene import scene_toml, small_scene

URL_LINE = re.compile(r"^photometria: viewer at http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]{20,})$")


# --- WebSocket framing (RFC 6455) ------------------------------------------------------------------
def test_accept_key_is_rfc6455s_example():
    # RFC 6455 §1.3: this key gives this accept value.
    assert accept_key("dGhlIHNhbXBsZSBub25jZQ==") == "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="


def _client_frame(opcode, payload: bytes, fin=True, mask=b"\x01\x02\x03\x04") -> bytes:
    head = bytes([(0x80 if fin else 0) | opcode])
    n = len(payload)
    if n < 126:
        head += bytes([0x80 | n])
    elif n < 65536:
        head += bytes([0x80 | 126]) + struct.pack("!H", n)
    else:
        head += bytes([0x80 | 127]) + struct.pack("!Q", n)
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


def _run_ws(incoming: bytes):
    """Feed client bytes to a WebSocket; return (messages received, bytes the server wrote)."""
    async def main():
        reader = asyncio.StreamReader()
        reader.feed_data(incoming)
        reader.feed_eof()
        written = bytearray()

        class W:
            def write(self, b):
                written.extend(b)

            async def drain(self):
                pass

            def close(self):
                pass

        ws = WebSocket(reader, W())
        got = []
        try:
            while True:
                got.append(await ws.receive())
        except ConnectionClosed:
            pass
        return got, bytes(written)
    return asyncio.run(main())


def test_websocket_reads_masked_fragmented_and_long_messages_and_answers_pings():
    long = bytes(range(256)) * 300  # 76800 bytes: the 64-bit length form
    data = (_client_frame(0x1, "héllo".encode()) + _client_frame(0x9, b"ping!")
            + _client_frame(0x1, b"frag", fin=False) + _client_frame(0x0, b"ment", fin=True)
            + _client_frame(0x2, long) + _client_frame(0x2, b"x" * 300) + _client_frame(0x8, struct.pack("!H", 1000)))
    got, written = _run_ws(data)
    assert got == ["héllo", "fragment", long, b"x" * 300]
    # The pong echoes the ping's payload, unmasked (server frames are never masked), then the close.
    assert written.startswith(bytes([0x8A, 5]) + b"ping!")
    assert written[7:] == bytes([0x88, 2]) + struct.pack("!H", 1000)


def test_websocket_refuses_unmasked_client_frames():
    got, written = _run_ws(bytes([0x81, 2]) + b"hi")
    assert got == [] and written == bytes([0x88, 2]) + struct.pack("!H", 1002)


# --- frames -------------------------------------------------------------------------------------------
def test_frame_round_trip_and_raw_rgba():
    u8 = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    header, pixels = fr.unpack_frame(fr.pack_frame({"side": "a", "w": 3, "h": 2}, fr.encode_pixels(u8, "rgba")))
    assert header == {"side": "a", "w": 3, "h": 2}
    rgba = np.frombuffer(pixels, dtype=np.uint8).reshape(2, 3, 4)
    assert (rgba[..., :3] == u8).all() and (rgba[..., 3] == 255).all()
    from PIL import Image as PILImage
    import io
    png = fr.encode_pixels(u8, "png")
    assert (np.asarray(PILImage.open(io.BytesIO(png))) == u8).all()  # PNG is lossless


def _stop_colour(stops, t):
    xs = [s for s, _ in stops]
    return [round(float(np.interp(t, xs, [c[k] for _, c in stops]))) for k in range(3)]


def test_falsecolor_maps_lux_to_the_palette_linear_and_log():
    white = lambda e: np.full((1, 1, 3), e, dtype=np.float32)  # noqa: E731 -- a white light's E per channel
    lux = np.concatenate([white(0.0), white(25.0), white(50.0), white(100.0), white(400.0)], axis=1)
    u8, legend = fr.falsecolor(lux, top=100.0)
    assert legend["hi"] == 100.0 and legend["lo"] == 0.0 and legend["unit"] == "lx" and legend["max"] == pytest.approx(400)
    for i, t in enumerate([0.0, 0.25, 0.5, 1.0, 1.0]):  # above the top: the top colour
        assert u8[0, i].tolist() == _stop_colour(fr.FALSECOLOR_STOPS, t)
    u8, legend = fr.falsecolor(lux, top=100.0, scale="log", decades=3)
    assert legend["lo"] == pytest.approx(0.1)
    # log10(25/0.1)/3 and log10(50/0.1)/3 of the way up; 0 lux sits at the bottom.
    assert u8[0, 1].tolist() == _stop_colour(fr.FALSECOLOR_STOPS, math.log10(250) / 3)
    assert u8[0, 2].tolist() == _stop_colour(fr.FALSECOLOR_STOPS, math.log10(500) / 3)
    assert u8[0, 0].tolist() == _stop_colour(fr.FALSECOLOR_STOPS, 0.0)


def test_falsecolor_reads_luminance_of_coloured_light():
    # Rec. 709 weights: pure green light of 10 lx per channel is 7.152 lx of luminance.
    lux = np.array([[[0.0, 10.0, 0.0]]], dtype=np.float32)
    u8, legend = fr.falsecolor(lux, top=10.0)
    assert u8[0, 0].tolist() == _stop_colour(fr.FALSECOLOR_STOPS, 0.7152)


def test_automatic_top_is_a_round_number_above_the_99th_percentile():
    lux = np.linspace(0, 37.0, 1000, dtype=np.float32)[None, :, None].repeat(3, axis=2)
    assert fr.falsecolor(lux)[1]["hi"] == 50.0
    assert [fr.nice_ceiling(x) for x in (0.9, 1.0, 1.1, 3.0, 7.0, 0.024)] == [1.0, 1.0, 2.0, 5.0, 10.0, 0.025]


def test_difference_of_identical_images_is_zero_and_signs_show():
    a = np.random.default_rng(1).random((4, 5, 3), dtype=np.float32)
    u8, legend = fr.difference(a, a)
    assert legend["max"] == 0.0 and (u8 == 0).all()
    b = a.copy()
    b[0, 0] += 0.5   # the right side brighter: blue
    b[1, 1] -= 0.25  # the left side brighter: red
    u8, legend = fr.difference(a, b, top=0.5)
    assert legend["max"] == pytest.approx(0.5, rel=1e-6)
    assert u8[0, 0].tolist() == list(fr.DIFFERENCE_STOPS[0][1])
    assert u8[1, 1].tolist() == _stop_colour(fr.DIFFERENCE_STOPS, 0.75)
    assert u8[2, 2].tolist() == [0, 0, 0]


# --- the fast 8-bit encoding ---------------------------------------------------------------------
def _around_thresholds(method, width=1500):
    from photometria.viewer.display import thresholds
    t = thresholds(method)
    band = (t.view(np.int32).astype(np.int64)[:, None] + np.arange(-width, width + 1)[None, :]).ravel()
    band = band[band >= 0].astype(np.int32).view(np.float32)
    spread = (10.0 ** np.random.default_rng(0).uniform(-9, 3, 300000)).astype(np.float32)
    # -0.0 has its sign bit set: as a bit pattern it is no small float, and must still encode to 0.
    special = np.array([0.0, -0.0, -1.0, 1.0, 2.0, np.finfo(np.float32).max, np.finfo(np.float32).tiny, 1e-45],
                       np.float32)
    values = np.concatenate([band, spread, special])
    return values[: len(values) // 3 * 3].reshape(1, -1, 3)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # float32 max × 2^e: inf, on purpose
@pytest.mark.parametrize("exposure", [0.0, 1.5, -2.3, 7.0, -30.0])
def test_the_fast_encoding_is_to_srgb8_exactly(exposure):
    from photometria.color import to_srgb8
    from photometria.viewer.display import encode_rgb, encode_rgba, thresholds
    t = thresholds("clamp")
    assert np.all(np.diff(t) > 0) and to_srgb8(t[:1], "clamp")[0] == 1
    values = _around_thresholds("clamp")
    assert (encode_rgb(values, "clamp", exposure) == to_srgb8(values, "clamp", exposure)).all()
    rgba = encode_rgba(values, "clamp", exposure)
    assert (rgba[..., :3] == to_srgb8(values, "clamp", exposure)).all() and (rgba[..., 3] == 255).all()


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # float32 max × 2^e: inf, on purpose
@pytest.mark.parametrize("method", ["reinhard", "aces"])
def test_other_tone_maps_take_the_reference_path(method):
    from photometria.color import to_srgb8
    from photometria.viewer.display import encode_rgba
    values = _around_thresholds(method, width=50)
    assert (encode_rgba(values, method, 0.5)[..., :3] == to_srgb8(values, method, 0.5)).all()


# --- camera -------------------------------------------------------------------------------------------
CAM = pm.Camera(position=(1.0, 2.0, 5.0), look_at=(0.5, 0.3, -0.2), fov=50.0)


def test_orbit_keeps_the_distance_and_the_target():
    for dx, dy in ((0, 0), (40, 0), (0, -30), (123, 77)):
        p = np.array(orbit(CAM, dx, dy))
        assert np.linalg.norm(p - CAM.look_at) == pytest.approx(np.linalg.norm(np.subtract(CAM.position, CAM.look_at)))
    assert orbit(CAM, 0, 0) == pytest.approx(list(CAM.position))
    # Dragging down raises the eye; a huge drag stops short of the pole (1° below it).
    assert orbit(CAM, 0, 50)[1] > CAM.position[1]
    top = np.array(orbit(CAM, 0, 1e6)) - CAM.look_at
    assert math.degrees(math.asin(top[1] / np.linalg.norm(top))) == pytest.approx(89.0)


def test_zoom_scales_the_distance():
    p = zoom(CAM, 0.5)["camera.position"]
    assert np.subtract(p, CAM.look_at) == pytest.approx(0.5 * np.subtract(CAM.position, CAM.look_at))
    ortho = pm.Camera(position=(0, 0, 5), projection="orthographic", height=3.0)
    assert zoom(ortho, 2.0) == {"camera.height": 6.0}


@pytest.mark.parametrize("camera", [CAM, pm.Camera(position=(0, 3, 0.1), look_at=(0, 0, 0), projection="orthographic",
                                                    height=2.5)])
def test_project_inverts_the_pixel_to_ray_map(camera):
    # The camera of docs/conventions.md: pixel (i, j)'s centre is the image-plane point
    # ((2(i+½)/W − 1)·t·W/H, (1 − 2(j+½)/H)·t); a point along that ray projects back to it.
    W, H = 64, 48
    f, r, u = (np.array(a) for a in camera.basis())
    for i, j in ((0, 0), (10, 7), (63, 47), (31.5, 23.5)):
        sx, sy = 2 * (i + 0.5) / W - 1, 1 - 2 * (j + 0.5) / H
        if camera.projection == "orthographic":
            half = camera.height / 2
            point = np.array(camera.position) + sx * half * W / H * r + sy * half * u + 2.0 * f
        else:
            t = math.tan(math.radians(camera.fov) / 2)
            point = np.array(camera.position) + 3.7 * (f + sx * t * W / H * r + sy * t * u)
        assert project(camera, W, H, point) == pytest.approx((i + 0.5, j + 0.5))
    assert project(camera, W, H, camera.look_at) == pytest.approx((W / 2, H / 2))


def test_pick_overlay_draws_each_vector_from_the_surface_point():
    cam = pm.Camera(position=(0, 0, 5), look_at=(0, 0, 0), fov=40)
    pick = {"position": [0, 0, 0], "n": [0, 1, 0], "v": [0, 0, 1],
            "lights": [{"l": [1, 0, 0], "r": [-1, 0, 0], "h": [0.6, 0.8, 0]}]}
    ov = pick_overlay(pick, cam, 100, 100, length_px=50)
    assert ov["origin"] == pytest.approx([50, 50])
    to = {(a["name"], a["light"]): a["to"] for a in ov["arrows"]}
    assert to[("n", None)] == pytest.approx([50, 0], abs=0.2)      # up the screen
    assert to[("v", None)] == pytest.approx([50, 50], abs=1e-6)    # toward the eye: a point
    assert to[("l", 0)] == pytest.approx([100, 50], abs=0.2)
    assert to[("r", 0)] == pytest.approx([0, 50], abs=0.2)
    assert pick_overlay({"background": [0, 0, 0]}, cam, 100, 100) == {}


# --- controls and presets ---------------------------------------------------------------------------
def test_every_parameter_of_the_demo_has_a_control_except_file_names():
    from photometria.demo import demo_scene
    scene = demo_scene()
    params = parameter_paths(scene)
    controls = {c["path"]: c for c in describe(params, tuple(scene.materials))}
    assert set(controls) == {p for p in params if settable(p)}
    assert not [p for p in controls if p.endswith((".mesh", ".name", ".threads"))]
    kinds = {p: c["kind"] for p, c in controls.items()}
    assert kinds["materials.jade.p"] == "number" and controls["materials.jade.p"]["scale"] == "log"
    assert kinds["materials.jade.model"] == "choice"
    assert controls["materials.jade.model"]["choices"] == ["lambert", "phong", "blinn-phong", "oren-nayar"]
    assert kinds["materials.jade.kd"] == "color" and kinds["lights.0.position"] == "vector"
    assert kinds["render.shadows"] == "bool" and controls["render.shading"]["choices"] == ["flat", "gouraud", "phong"]
    assert controls["render.model"]["choices"][0] is None  # "as each material says"
    for light in ("lights.0", "lights.1", "lights.2"):
        assert f"{light}.intensity" in controls and f"{light}.color" in controls
    assert {"lights.1.inner_angle", "lights.1.outer_angle", "lights.1.direction", "lights.0.falloff"} <= set(controls)
    for c in controls.values():  # a slider's range holds the value it starts at
        if c["kind"] == "number":
            assert c["lo"] <= c["value"] <= c["hi"]


def test_every_preset_is_a_valid_scene_with_a_valid_compare():
    assert {"law-addition", "law-inverse-square", "law-cosine", "models", "phong-vs-blinn", "shading-modes",
            "normals", "light-point", "light-spot", "light-directional", "light-area", "light-ambient",
            "local-vs-global"} <= set(PRESETS)
    for name, p in PRESETS.items():
        scene = preset_scene(name)
        if p.compare is not None:
            path, a, b = p.compare
            assert path in parameter_paths(scene)
            scene.with_values({path: a}).with_values({path: b})


# --- the engine ---------------------------------------------------------------------------------------
SCENE_TOML = scene_toml()


class Recorder:
    def __init__(self):
        self.messages = []
        self.cond = threading.Condition()

    def __call__(self, m):
        with self.cond:
            self.messages.append(m)
            self.cond.notify_all()

    def frames(self):
        return [fr.unpack_frame(m) for m in self.messages if isinstance(m, bytes)]

    def texts(self, kind=None):
        return [m for m in self.messages if isinstance(m, dict) and (kind is None or m["type"] == kind)]

    def wait(self, predicate, timeout=120.0):
        end = time.monotonic() + timeout
        with self.cond:
            while not predicate():
                left = end - time.monotonic()
                assert left > 0, f"timed out; got {[m if isinstance(m, dict) else 'frame' for m in self.messages][-8:]}"
                self.cond.wait(left)


@pytest.fixture()
def engine():
    rec = Recorder()
    e = Engine(small_scene(), rec)
    e.start()
    rec.wait(lambda: len(rec.frames()) >= 1)
    yield e, rec
    e.stop()


def test_the_engine_shows_photometrias_own_pixels(engine):
    e, rec = engine
    header, pixels = rec.frames()[0]
    assert (header["side"], header["w"], header["h"], header["format"]) == ("a", 64, 48, "rgba")
    rgba = np.frombuffer(pixels, dtype=np.uint8).reshape(48, 64, 4)
    expected = pm.Renderer(small_scene()).render().to_uint8()
    assert (rgba[..., :3] == expected).all()
    scene_msg = rec.texts("scene")[0]
    assert {c["path"] for c in scene_msg["controls"]} == {p for p in parameter_paths(small_scene()) if settable(p)}


def test_input_is_coalesced_to_the_newest_state(engine):
    e, rec = engine
    before = len(rec.frames())
    for k in range(1, 31):
        e.submit({"type": "set", "values": {"lights.0.intensity": float(k)}, "seq": k})
    rec.wait(lambda: rec.frames() and rec.frames()[-1][0]["seq"] == 30)
    time.sleep(0.3)
    new = rec.frames()[before:]
    assert len(new) < 30  # intermediate states were dropped
    header, pixels = new[-1]
    rgba = np.frombuffer(pixels, dtype=np.uint8).reshape(48, 64, 4)
    expected = pm.Renderer(small_scene(), ).set("lights.0.intensity", 30.0).render().to_uint8()
    assert (rgba[..., :3] == expected).all()


def test_bad_values_are_messages_and_the_engine_goes_on(engine):
    e, rec = engine
    e.submit({"type": "set", "values": {"lights.0.intensity": -5}})
    e.submit({"type": "set", "values": {"objects.0.mesh": "/etc/passwd"}})
    rec.wait(lambda: len(rec.texts("error")) >= 2)
    errors = [m["message"] for m in rec.texts("error")]
    assert any("lights.0.intensity" in m and "out of range" in m for m in errors)
    assert any("unknown parameter 'objects.0.mesh'" in m for m in errors)
    # The page is told the value in force, so its control shows what is rendered.
    rec.wait(lambda: any(m["values"].get("lights.0.intensity") == 4.0 for m in rec.texts("values")))
    with pytest.raises(PhotometriaError, match="not a value"):
        e.submit({"type": "set", "texts": {"lights.0.intensity": "[1, 2"}})
    n = len(rec.frames())
    e.submit({"type": "set", "texts": {"lights.0.intensity": "8"}, "seq": 99})
    rec.wait(lambda: len(rec.frames()) > n and rec.frames()[-1][0]["seq"] == 99)


def test_pick_is_the_sessions_pick(engine):
    e, rec = engine
    e.submit({"type": "pick", "x": 32, "y": 30})
    rec.wait(lambda: rec.texts("pick"))
    msg = rec.texts("pick")[0]
    expected = pm.Renderer(small_scene()).pick(32, 30)
    assert msg["result"]["radiance"] == pytest.approx(expected["radiance"], rel=1e-6)
    assert msg["result"]["lights"][0]["E"] == pytest.approx(expected["lights"][0]["E"], rel=1e-6)
    assert msg["overlay"]["origin"] == pytest.approx(list(project(small_scene().camera, 64, 48, expected["position"])))
    e.submit({"type": "pick", "x": 64, "y": 0})
    rec.wait(lambda: any("outside" in m["message"] for m in rec.texts("error")))


def test_every_input_is_answered_by_a_frame_of_its_sequence_number(engine):
    """The page reads "the canvas shows input N" from the frames: an input that changes no pixel
    (a click that explains one, a refused value, a compare refused) gets a frame of its number
    too (the images already rendered, sent again), and in a compare every frame of input goes
    with both sides, also when only one of them changed."""
    e, rec = engine
    first = rec.frames()[0][1]

    def answered(msg, seq, sides=("a",)):
        e.submit(dict(msg, seq=seq))
        rec.wait(lambda: {h["side"] for h, _ in rec.frames() if h["seq"] == seq} >= set(sides))
        time.sleep(0.2)
        return [(h["side"], p) for h, p in rec.frames() if h["seq"] == seq]

    assert answered({"type": "pick", "x": 32, "y": 30}, 1) == [("a", first)]
    rec.wait(lambda: rec.texts("pick"))
    assert answered({"type": "set", "values": {"lights.0.intensity": -5}}, 2) == [("a", first)]
    assert answered({"type": "compare", "path": "render.nonsense", "a": 1, "b": 2}, 3) == [("a", first)]
    assert len(rec.texts("error")) == 2
    both = dict(answered({"type": "compare", "path": "render.reflection", "a": "classic", "b": "normalized"}, 4,
                         "ab"))
    assert len(both) == 2 and both["a"] == first and both["b"] != first
    # The compared path changes the left side only: the right one goes again as it was.
    again = answered({"type": "set", "values": {"render.reflection": "normalized"}}, 5, "ab")
    assert again == [("a", both["b"]), ("b", both["b"])]


def test_compare_renders_both_sides_and_the_difference(engine):
    e, rec = engine
    # Classic and normalized Lambert are the same image (docs/models/normalized.md): on the
    # lambert floor the difference is exactly 0; the phong sphere differs.
    e.submit({"type": "compare", "path": "render.reflection", "a": "classic", "b": "normalized"})
    e.submit({"type": "view", "mode": "difference"})
    rec.wait(lambda: any(h["side"] == "d" for h, _ in rec.frames()))
    header, pixels = [f for f in rec.frames() if f[0]["side"] == "d"][-1]
    legend = header["legend"]
    a = pm.Renderer(small_scene(), reflection="classic").render().rgb
    b = pm.Renderer(small_scene(), reflection="normalized").render().rgb
    assert legend["max"] == pytest.approx(float(np.abs(fr.luminance(a) - fr.luminance(b)).max()), rel=1e-5)
    rgba = np.frombuffer(pixels, dtype=np.uint8).reshape(48, 64, 4)
    floor_only = np.abs(fr.luminance(a) - fr.luminance(b)) == 0
    assert (rgba[floor_only][:, :3] == 0).all() and floor_only.sum() > 1000
    e.submit({"type": "view", "mode": "image"})
    e.submit({"type": "set", "values": {"lights.0.intensity": 6.0}, "seq": 5})
    rec.wait(lambda: {h["side"] for h, _ in rec.frames() if h["seq"] == 5} == {"a", "b"})
    last = {h["side"]: p for h, p in rec.frames() if h["seq"] == 5}
    want_b = pm.Renderer(small_scene(), reflection="normalized").set("lights.0.intensity", 6.0).render().to_uint8()
    assert (np.frombuffer(last["b"], dtype=np.uint8).reshape(48, 64, 4)[..., :3] == want_b).all()


def test_falsecolor_view_uses_the_illuminance_aov(engine):
    e, rec = engine
    e.submit({"type": "view", "mode": "falsecolor", "scale": "linear", "top": 2.0})
    rec.wait(lambda: any(h.get("legend") for h, _ in rec.frames()))
    header, pixels = [f for f in rec.frames() if f[0].get("legend")][-1]
    lux = pm.Renderer(small_scene()).render(aovs=("illuminance",)).aovs["illuminance"]
    u8, legend = fr.falsecolor(lux, top=2.0)
    assert header["legend"]["hi"] == 2.0 and header["legend"]["unit"] == "lx"
    assert (np.frombuffer(pixels, dtype=np.uint8).reshape(48, 64, 4)[..., :3] == u8).all()


def test_orbit_and_zoom_move_the_camera(engine):
    e, rec = engine
    cam = small_scene().camera
    e.submit({"type": "orbit", "dx": 10, "dy": 0, "seq": 1})
    e.submit({"type": "orbit", "dx": 15, "dy": 5, "seq": 2})  # drags add up
    e.submit({"type": "zoom", "factor": 0.8, "seq": 3})
    rec.wait(lambda: any("camera.position" in m["values"] for m in rec.texts("values")))
    pos = [m for m in rec.texts("values") if "camera.position" in m["values"]][-1]["values"]["camera.position"]
    expected = np.array(cam.look_at) + 0.8 * (np.array(orbit(cam, 25, 5)) - cam.look_at)
    assert pos == pytest.approx(list(expected))


def test_the_path_tracer_renders_pass_by_pass_and_restarts_on_a_change(engine):
    e, rec = engine
    e.submit({"type": "set", "values": {"render.spp": 16, "render.renderer": "path"}, "seq": 1})
    rec.wait(lambda: any(h["spp"] == 16 and h["seq"] == 1 for h, _ in rec.frames()))
    passes = [h["spp"] for h, _ in rec.frames() if h["seq"] == 1 and h["renderer"] == "path"]
    assert passes == sorted(passes) and passes[-1] == 16 and passes[0] < 16  # progressive, then done
    time.sleep(0.3)
    assert [h["spp"] for h, _ in rec.frames() if h["seq"] == 1][-1] == 16  # it stops at the target
    e.submit({"type": "set", "values": {"lights.0.intensity": 5.0}, "seq": 2})
    rec.wait(lambda: any(h["spp"] == 16 and h["seq"] == 2 for h, _ in rec.frames()))
    again = [h["spp"] for h, _ in rec.frames() if h["seq"] == 2]
    assert again[0] < 16  # started over
    header, pixels = [f for f in rec.frames() if f[0]["seq"] == 2][-1]
    # All the passes together are the 16-spp image of the changed scene (samples depend only on
    # seed, pixel and sample index); passes agree with one render to 1e-5 relative
    # (docs/passes.md), so an 8-bit value may differ by one where it sits on a rounding boundary.
    want = pm.Renderer(small_scene(), renderer="path", spp=16).set("lights.0.intensity", 5.0).render().to_uint8()
    got = np.frombuffer(pixels, dtype=np.uint8).reshape(48, 64, 4)[..., :3].astype(int)
    assert np.abs(got - want).max() <= 1 and (got != want).mean() < 0.001


def test_every_preset_loads_and_renders(engine):
    e, rec = engine
    for name in PRESETS:
        if name == "local-vs-global":
            continue  # a path-traced side: its first frame is checked in the browser test
        n = len(rec.frames())
        e.submit({"type": "preset", "name": name})
        rec.wait(lambda: len(rec.frames()) > n and any(m.get("preset") == name for m in rec.texts("scene")))
    assert not rec.texts("error")


# --- the server, over real sockets ------------------------------------------------------------------
def start_viewer(*args, env=None):
    proc = subprocess.Popen([sys.executable, "-m", "photometria", "view", "--no-browser", "--port", "0", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline().rstrip("\n")
    m = URL_LINE.match(line)
    if not m:
        proc.kill()
        raise AssertionError(f"first line {line!r}; stderr: {proc.stderr.read()}")
    return proc, int(m.group(1)), m.group(2)


def stop_viewer(proc, sig=signal.SIGTERM):
    proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def viewer(tmp_path_factory):
    path = tmp_path_factory.mktemp("viewer") / "small.toml"
    path.write_text(SCENE_TOML)
    proc, port, token = start_viewer(str(path))
    yield port, token
    stop_viewer(proc)


def http(port, request: bytes) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=20) as s:
        s.sendall(request)
        out = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                return out
            out += chunk
            if out.startswith(b"HTTP/1.1 101"):
                return out


def get(port, target, host=None, extra=""):
    host = host or f"127.0.0.1:{port}"
    return http(port, f"GET {target} HTTP/1.1\r\nHost: {host}\r\n{extra}\r\n".encode())


def status(response: bytes) -> int:
    return int(response.split(b" ", 2)[1])


def test_every_request_needs_the_token(viewer):
    port, token = viewer
    for target in ("/", "/viewer.js", "/viewer.css", "/ws", "/?token=", f"/?token={token[:-1]}",
                   f"/?token={token}x", "/?tok=" + token):
        assert status(get(port, target)) == 403, target
    page = get(port, f"/?token={token}")
    assert status(page) == 200 and b'id="view"' in page and b"Content-Security-Policy" in page
    assert f"viewer.js?token={token}".encode() in page  # the page's assets carry it too
    assert status(get(port, f"/viewer.js?token={token}")) == 200


def test_only_the_packaged_assets_are_served(viewer):
    port, token = viewer
    for target in ("/../../etc/passwd", "/static/index.html", "/small.toml", "/%2e%2e/cli.py", "/viewer.js/.."):
        assert status(get(port, f"{target}?token={token}")) == 404, target
    assert status(http(port, f"POST /?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
                             f"Content-Length: 0\r\n\r\n".encode())) == 405


def test_a_foreign_host_header_is_refused(viewer):
    # DNS rebinding: a page of evil.example whose name now points at 127.0.0.1.
    port, token = viewer
    assert status(get(port, f"/?token={token}", host=f"evil.example:{port}")) == 403
    # One origin only, the printed address: a page from localhost could not open its WebSocket.
    assert status(get(port, f"/?token={token}", host=f"localhost:{port}")) == 403
    assert status(get(port, f"/?token={token}", host=f"127.0.0.1:{port}")) == 200


def _handshake(port, token, origin):
    key = base64.b64encode(os.urandom(16)).decode()
    extra = (f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
             f"Sec-WebSocket-Version: 13\r\n" + (f"Origin: {origin}\r\n" if origin else ""))
    return get(port, f"/ws?token={token}", extra=extra), key


def test_websockets_from_another_origin_are_refused(viewer):
    port, token = viewer
    for origin in (None, "null", "http://evil.example", f"http://localhost:{port}", f"https://127.0.0.1:{port}",
                   f"http://127.0.0.1:{port + 1}"):
        assert status(_handshake(port, token, origin)[0]) == 403, origin
    response, key = _handshake(port, token, f"http://127.0.0.1:{port}")
    assert status(response) == 101 and f"Sec-WebSocket-Accept: {accept_key(key)}".encode() in response
    assert status(_handshake(port, "wrong", f"http://127.0.0.1:{port}")[0]) == 403


def test_the_server_listens_on_loopback_only(viewer):
    port, token = viewer
    out = subprocess.run(["ss", "-ltnH", f"sport = :{port}"], capture_output=True, text=True)
    if out.returncode == 0 and out.stdout.strip():
        assert all(line.split()[3] == f"127.0.0.1:{port}" for line in out.stdout.strip().splitlines())
    # Another address of this machine, if it has one, does not answer.
    try:
        others = {a[4][0] for a in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET)} - {"127.0.0.1"}
    except socket.gaierror:
        others = set()
    for addr in others:
        if addr.startswith("127."):
            continue
        with pytest.raises(OSError):
            socket.create_connection((addr, port), timeout=2).close()


def test_sigterm_and_ctrl_c_stop_it_cleanly(tmp_path):
    for sig in (signal.SIGTERM, signal.SIGINT):
        proc, port, token = start_viewer()
        assert status(get(port, f"/?token={token}")) == 200
        # A page is connected when it stops: its WebSocket is closed, not left hanging.
        key = base64.b64encode(os.urandom(16)).decode()
        ws = socket.create_connection(("127.0.0.1", port), timeout=30)
        ws.sendall(f"GET /ws?token={token} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
                   f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                   f"Origin: http://127.0.0.1:{port}\r\n\r\n".encode())
        assert ws.recv(12) == b"HTTP/1.1 101"
        rc, out, err = stop_viewer(proc, sig)
        rest = b""
        while True:
            chunk = ws.recv(65536)
            if not chunk:
                break
            rest += chunk
        ws.close()
        assert bytes([0x88, 2]) + struct.pack("!H", 1001) in rest  # "going away"
        assert rc == 0, err
        assert "Traceback" not in err and out == ""


def test_a_bad_port_is_a_one_line_error():
    out = subprocess.run([sys.executable, "-m", "photometria", "view", "--no-browser", "--port", "70000"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stderr.strip().splitlines()[-1] == \
        "photometria: error: --port 70000 is out of range (0 .. 65535)"
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        busy = s.getsockname()[1]
        out = subprocess.run([sys.executable, "-m", "photometria", "view", "--no-browser", "--port", str(busy)],
                             capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stderr.strip().splitlines()[-1].startswith(
        f"photometria: error: cannot listen on 127.0.0.1:{busy}")
    assert "Traceback" not in out.stderr


def test_a_malformed_message_is_answered_and_the_queue_stays_bounded():
    """Deeply nested JSON (RecursionError in the parser) gets an error reply, not a dropped
    connection; a page that never reads gets the newest replies, not an ever longer queue."""
    import json as _json
    from photometria.viewer import server as S

    class Engine:
        def __init__(self):
            self.got = []

        def submit(self, msg):
            self.got.append(msg)

    srv = S.ViewerServer(lambda publish: Engine())
    srv.engine = Engine()
    client = S._Client(ws=None)
    srv._message(client, "[" * 100000)
    assert _json.loads(client.texts[-1])["type"] == "error"
    for k in range(3 * S.MAX_QUEUED_TEXTS):
        srv._message(client, "not json")
    assert len(client.texts) == S.MAX_QUEUED_TEXTS
    srv._message(client, '{"type": "hello"}')
    assert srv.engine.got == [{"type": "hello"}]


def test_a_view_or_format_change_shows_the_rendered_images_again_without_a_render():
    class Counting(pm.Renderer):
        renders = 0

        def render(self, *args, **kwargs):
            Counting.renders += 1
            return super().render(*args, **kwargs)

    rec = Recorder()
    e = Engine(small_scene(), rec, renderer_factory=Counting)
    e.start()
    try:
        rec.wait(lambda: len(rec.frames()) >= 1)

        def step(msg, seq, sides):
            e.submit(dict(msg, seq=seq))
            rec.wait(lambda: {h["side"] for h, _ in rec.frames() if h["seq"] == seq} >= sides)
            return Counting.renders

        assert Counting.renders == 1
        assert step({"type": "compare", "path": "render.reflection", "a": "classic", "b": "normalized"},
                    1, {"a", "b"}) == 3
        assert step({"type": "view", "mode": "difference"}, 2, {"d"}) == 3
        assert step({"type": "view", "mode": "image"}, 3, {"a", "b"}) == 3
        assert step({"type": "format", "format": "png"}, 4, {"a", "b"}) == 3
        # The false-colour view needs the illuminance AOV: one frame per side, with the AOV.
        assert step({"type": "view", "mode": "falsecolor"}, 5, {"a", "b"}) == 5
        assert step({"type": "view", "mode": "falsecolor", "scale": "log"}, 6, {"a", "b"}) == 5
        assert step({"type": "view", "mode": "image"}, 7, {"a", "b"}) == 5
        assert step({"type": "compare", "path": None}, 8, {"a"}) == 5
        # What the re-shown frames hold is what a render shows.
        header, pixels = [f for f in rec.frames() if f[0]["seq"] == 8][-1]
        assert header["format"] == "png"
        from PIL import Image as PILImage
        import io
        shown = np.asarray(PILImage.open(io.BytesIO(pixels)))
        assert (shown == pm.Renderer(small_scene(), reflection="classic").render().to_uint8()).all()
        assert not rec.texts("error")
    finally:
        e.stop()


def test_values_beyond_a_live_frame_are_refused_with_a_message(engine):
    e, rec = engine

    def refused(values, seq, text):
        n = len(rec.texts("error"))
        e.submit({"type": "set", "values": values, "seq": seq})
        rec.wait(lambda: len(rec.texts("error")) > n)
        assert text in rec.texts("error")[-1]["message"]

    refused({"render.height": 2400, "render.width": 4000}, 1, "a 4000×2400 frame is too large to render live")
    refused({"objects.1.segments": 8192}, 2, "objects.1.segments = 8192 is too many to render live")
    # Nothing of a refused value stays: the next frame is the small scene's, at its own size.
    e.submit({"type": "set", "values": {"render.height": 48, "render.width": 64, "lights.0.intensity": 5.0},
              "seq": 9})
    rec.wait(lambda: any(h["seq"] == 9 for h, _ in rec.frames()))
    header, pixels = [f for f in rec.frames() if f[0]["seq"] == 9][-1]
    assert (header["w"], header["h"]) == (64, 48)
    expected = pm.Renderer(small_scene()).set("lights.0.intensity", 5.0).render().to_uint8()
    assert (np.frombuffer(pixels, dtype=np.uint8).reshape(48, 64, 4)[..., :3] == expected).all()


def test_the_live_budget_counts_pixels_samples_and_area_samples():
    from photometria.viewer.engine import MAX_LIVE_WORK, live_budget
    scene = small_scene().with_values({"render.width": 1920, "render.height": 1080})
    live_budget(scene)  # 2.1 M pixel samples: live
    with pytest.raises(PhotometriaError, match="1920×1080 pixels × 256 samples is too much"):
        live_budget(scene.with_values({"render.samples": 256}), "render.samples")
    area = pm.Scene(lights=(pm.AreaLight(intensity=1.0),), render=scene.render)
    live_budget(area.with_values({"render.area_samples": 64}))  # 1920·1080·64 < 2^28
    assert 1920 * 1080 * 256 > MAX_LIVE_WORK
    with pytest.raises(PhotometriaError, match="× 256 area samples"):
        live_budget(area.with_values({"render.area_samples": 256}), "render.area_samples")
    # A scene that is beyond it as opened stays usable: only a change may not go further.
    big = scene.with_values({"render.samples": 256})
    live_budget(big.with_values({"lights.0.intensity": 2.0}), "lights.0.intensity", before=big)
    with pytest.raises(PhotometriaError, match="too large to render live"):
        live_budget(big.with_values({"render.width": 3841, "render.height": 2160}), "render.width", before=big)
    # The path tracer renders a pass at a time: its spp is no limit.
    live_budget(scene.with_values({"render.renderer": "path", "render.spp": 1 << 20}))
