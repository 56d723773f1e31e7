"""The viewer in a real browser (docs/viewer.md): Debian's Chromium driven by Playwright, against
``photometria view`` started as a user starts it.

The page must show photometria's own pixels (the canvas equals ``Image.to_uint8`` of the same
state, byte for byte, with raw RGBA frames), and its controls must change the image as the
formulas say: twice a light's intensity is twice a diffuse pixel's radiance, a slider's kd
scales it. The check on 8-bit pixels is exact in interval form: pixel value u stands for the
radiances whose sRGB encoding rounds to u, and the scaled interval must meet the new one.

Without ``/usr/bin/chromium`` these tests are skipped, unless ``PHOTOMETRIA_REQUIRE_BROWSER=1``
(as ``.ci/run`` sets it), where a missing browser is a failure.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import photometria as pm
from photometria.image import srgb_decode
from photometria.scene.paths import parameter_paths
from photometria.viewer import frames as fr
from photometria.viewer.controls import settable
from viewer_scene import scene_toml, small_scene

CHROMIUM = "/usr/bin/chromium"
REQUIRED = os.environ.get("PHOTOMETRIA_REQUIRE_BROWSER") == "1"
if not Path(CHROMIUM).exists():
    if REQUIRED:
        pytest.fail(f"{CHROMIUM} is missing (apt-get install chromium)", pytrace=False)
    pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium)", allow_module_level=True)
try:
    from playwright.sync_api import sync_playwright
except ImportError:  # pragma: no cover
    if REQUIRED:
        raise
    pytest.skip("playwright is not installed (pip install '.[test]')", allow_module_level=True)

W, H = 128, 96
URL_LINE = re.compile(r"^photometria: viewer at (http://127\.0\.0\.1:(\d+)/\?token=([A-Za-z0-9_-]+))$")
TIMEOUT = 120_000  # ms; the first frame of a fresh install compiles photometria's kernels

SCENE_TOML = scene_toml(W, H)


def scene():
    return small_scene(W, H)



@pytest.fixture(scope="module")
def server(tmp_path_factory):
    path = tmp_path_factory.mktemp("viewer") / "small.toml"
    path.write_text(SCENE_TOML)
    proc = subprocess.Popen([sys.executable, "-m", "photometria", "view", str(path), "--no-browser", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline().rstrip("\n")
    m = URL_LINE.match(line)
    assert m, f"first line {line!r}"
    yield {"url": m.group(1), "port": int(m.group(2)), "token": m.group(3), "proc": proc}
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and "Traceback" not in err, err


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=[
            "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def page(server, browser):
    # bypass_csp: Playwright's wait_for_function evaluates strings, which the page's CSP forbids.
    p = browser.new_page(viewport={"width": 1200, "height": 900}, bypass_csp=True)
    errors = []
    p.on("pageerror", lambda e: errors.append(str(e)))
    p.goto(server["url"])
    p.wait_for_function("document.getElementById('view').dataset.frame", timeout=TIMEOUT)
    p.errors = errors
    yield p
    assert not errors, errors
    p.close()


@pytest.fixture()
def fresh(page):
    """The page, back at the scene it started with (every test starts from the same state)."""
    seq = send(page, {"type": "reset"})
    wait_seq(page, seq)
    page.evaluate("document.getElementById('message').textContent = ''")
    return page


def send(page, msg) -> int:
    """Send a message as the page does; returns its sequence number."""
    return page.evaluate("(m) => { window.photometriaViewer.send(m); return window.photometriaViewer.state.seq; }", msg)


def current_seq(page) -> int:
    return page.evaluate("window.photometriaViewer.state.seq")


def wait_seq(page, seq, compare=False):
    """Wait until the canvas shows input ``seq`` or later (both sides in a split). Every input
    the page sends is answered by a frame of its number or a later one (docs/viewer.md), so this
    ends for any ``seq`` the page has sent, also one that changed no pixel."""
    cond = f"Number(document.getElementById('view').dataset.seq) >= {seq}"
    if compare:
        cond += " && document.getElementById('view').dataset.compare === '1'"
    page.wait_for_function(cond, timeout=TIMEOUT)


def canvas_pixels(page) -> np.ndarray:
    data = page.evaluate("""() => { const c = document.getElementById('view');
        return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data); }""")
    h, w = page.evaluate("[document.getElementById('view').height, document.getElementById('view').width]")
    return np.array(data, dtype=np.uint8).reshape(h, w, 4)[..., :3]


def type_value(page, path, text):
    box = page.locator(f'[data-param="{path}"] input.typed')
    box.fill(text)
    box.press("Enter")
    return current_seq(page)


def radiance_interval(u8):
    """The linear values whose 8-bit sRGB encoding rounds to u8."""
    u = np.asarray(u8, dtype=np.float64)
    return srgb_decode(np.maximum(u - 0.5, 0) / 255.0), srgb_decode(np.minimum(u + 0.5, 255) / 255.0)


def assert_scaled(before, after, factor):
    lo1, hi1 = radiance_interval(before)
    lo2, hi2 = radiance_interval(after)
    assert np.all(factor * lo1 <= hi2) and np.all(lo2 <= factor * hi1), (before, after, factor)


def floor_pixel():
    """A lit, unshadowed pixel of the lambert floor, in mid-range (not clipped, not too dark)."""
    r = pm.Renderer(scene())
    img = r.render()
    u8 = img.to_uint8()
    for y in range(H - 4, H // 2, -1):
        for x in range(W - 8, W // 2, -3):
            p = r.pick(x, y)
            if p.get("material", {}).get("model") == "lambert" and p["lights"][0]["visible"] == 1.0 \
                    and 60 < u8[y, x].min() and u8[y, x].max() < 110:
                return x, y
    raise AssertionError("no floor pixel in mid-range")


def click_pixel(page, x, y):
    box = page.locator("#view").bounding_box()
    page.mouse.click(box["x"] + (x + 0.5) * box["width"] / W, box["y"] + (y + 0.5) * box["height"] / H)


# -------------------------------------------------------------------------------------------------
def test_the_page_shows_photometrias_pixels_and_a_control_for_every_parameter(fresh):
    expected = pm.Renderer(scene()).render().to_uint8()
    assert (canvas_pixels(fresh) == expected).all()
    paths = fresh.eval_on_selector_all("[data-param]", "els => els.map(e => e.dataset.param)")
    assert len(paths) == len(set(paths))
    assert set(paths) == {p for p in parameter_paths(scene()) if settable(p)}
    for path in ("materials.shiny.p", "materials.shiny.model", "lights.0.intensity", "render.shading",
                 "render.normals", "render.reflection", "render.samples", "render.shadows", "ambient.intensity"):
        assert path in paths


def test_twice_the_intensity_is_twice_the_diffuse_pixel(fresh):
    x, y = floor_pixel()
    before = canvas_pixels(fresh)
    seq = type_value(fresh, "lights.0.intensity", "8")
    wait_seq(fresh, seq)
    after = canvas_pixels(fresh)
    assert_scaled(before[y, x], after[y, x], 2.0)
    assert (after == pm.Renderer(scene()).set("lights.0.intensity", 8.0).render().to_uint8()).all()


def test_a_kd_slider_scales_the_diffuse_pixel_by_kd(fresh):
    x, y = floor_pixel()
    before = canvas_pixels(fresh)
    slider = fresh.locator('[data-param="materials.matte.kd"] input[type=range]').first
    slider.scroll_into_view_if_needed()
    box = slider.bounding_box()
    fresh.mouse.click(box["x"] + 0.3 * box["width"], box["y"] + box["height"] / 2)
    text = fresh.locator('[data-param="materials.matte.kd"] input.typed').input_value()
    kd = json.loads(text)
    assert kd[1:] == [0.6, 0.6] and 0.1 < kd[0] < 0.5
    wait_seq(fresh, current_seq(fresh))
    after = canvas_pixels(fresh)
    assert_scaled(before[y, x][:1], after[y, x][:1], kd[0] / 0.6)  # red follows kd's red
    assert (after[y, x][1:] == before[y, x][1:]).all()
    assert (after == pm.Renderer(scene()).set("materials.matte.kd", kd).render().to_uint8()).all()


def test_a_click_explains_the_pixel_with_picks_values(fresh):
    x, y = floor_pixel()
    click_pixel(fresh, x, y)
    fresh.wait_for_function(f"document.getElementById('explain').dataset.x === '{x}'", timeout=TIMEOUT)
    shown = json.loads(fresh.get_attribute("#explain", "data-pick"))
    expected = pm.Renderer(scene()).pick(x, y)
    for key in ("position", "n", "v", "radiance", "ambient"):
        assert shown[key] == pytest.approx(expected[key], rel=1e-9, abs=1e-12), key
    light = expected["lights"][0]
    for key in ("l", "r", "h", "n_dot_l", "E", "visible", "diffuse", "specular"):
        assert shown["lights"][0][key] == pytest.approx(light[key], rel=1e-9, abs=1e-12), key
        cell = json.loads(fresh.get_attribute(f'#explain [data-key="lights.0.{key}"]', "data-value"))
        assert cell == pytest.approx(light[key], rel=1e-9, abs=1e-12)
    # E = I·cos θ/d² reads on the page as it does in the lecture, and L = kd·E·(n·l)/π for Lambert.
    assert np.array(shown["radiance"]) == pytest.approx(0.6 * np.array(light["E"]) * light["n_dot_l"] / math.pi,
                                                        rel=1e-5)
    # The vectors are drawn over the pixel's surface point, and the lecture's figure beside it.
    assert fresh.locator('#overlay [data-vector="n"]').count() == 1
    assert fresh.locator('#overlay [data-vector="l0"]').count() == 1
    assert fresh.locator("#explain-figure line").count() >= 5
    # The explanation follows the scene: twice the intensity, twice E, once the input pauses.
    type_value(fresh, "lights.0.intensity", "8")
    fresh.wait_for_function(f"JSON.parse(document.getElementById('explain').dataset.pick || '{{}}').lights"
                            f"?.[0].E[0] > {1.5 * light['E'][0]}", timeout=TIMEOUT)
    again = json.loads(fresh.get_attribute("#explain", "data-pick"))
    assert again["lights"][0]["E"] == pytest.approx(2 * np.array(light["E"]), rel=1e-6)


def test_bad_values_get_a_message_and_the_server_goes_on(fresh):
    type_value(fresh, "lights.0.intensity", "-5")
    fresh.wait_for_function("document.getElementById('message').textContent.includes('out of range')",
                            timeout=TIMEOUT)
    assert "lights.0.intensity" in fresh.text_content("#message")
    # The control keeps the value in force, marked as refused.
    fresh.wait_for_function("document.querySelector('[data-param=\"lights.0.intensity\"] input.typed')"
                            ".value === '4'", timeout=TIMEOUT)
    assert "bad" in fresh.get_attribute('[data-param="lights.0.intensity"] input.typed', "class")
    type_value(fresh, "lights.0.position", "[1, 2")
    fresh.wait_for_function("document.getElementById('message').textContent.includes('not a value')",
                            timeout=TIMEOUT)
    seq = type_value(fresh, "lights.0.intensity", "3")
    wait_seq(fresh, seq)
    assert (canvas_pixels(fresh) == pm.Renderer(scene()).set("lights.0.intensity", 3.0).render().to_uint8()).all()


def test_an_input_that_changes_no_pixel_is_answered_by_a_frame_too(fresh):
    """The canvas's data-seq (the newest input it shows) reaches every input: a click that only
    explains a pixel, the explained pixel's refresh after a change, a refused value. (Before,
    such an input took a number that no frame ever carried, and a wait for it hung: the compare
    test hung so when the explained pixel of an earlier test was refreshed in the middle of it.)"""
    x, y = floor_pixel()
    click_pixel(fresh, x, y)
    fresh.wait_for_function(f"document.getElementById('explain').dataset.x === '{x}'", timeout=TIMEOUT)
    wait_seq(fresh, current_seq(fresh))
    seq = send(fresh, {"type": "pick", "x": x, "y": y, "side": "a"})
    wait_seq(fresh, seq)
    seq = type_value(fresh, "lights.0.intensity", "-5")
    wait_seq(fresh, seq)
    assert "out of range" in fresh.text_content("#message")
    assert (canvas_pixels(fresh) == pm.Renderer(scene()).render().to_uint8()).all()


def test_compare_splits_the_image_and_shows_the_difference(fresh):
    fresh.click('#compare-quick button[data-compare="render.model"]')  # Phong | Blinn-Phong
    wait_seq(fresh, current_seq(fresh), compare=True)
    phong = pm.Renderer(scene(), model="phong").render().to_uint8()
    blinn = pm.Renderer(scene(), model="blinn-phong").render().to_uint8()
    assert (phong != blinn).any()
    shown = canvas_pixels(fresh)
    assert (shown[:, :W // 2] == phong[:, :W // 2]).all() and (shown[:, W // 2:] == blinn[:, W // 2:]).all()
    # Drag the divider to a quarter of the width: the right side now starts there.
    box = fresh.locator("#view").bounding_box()
    div = fresh.locator("#divider").bounding_box()
    fresh.mouse.move(div["x"] + div["width"] / 2, div["y"] + 10)
    fresh.mouse.down()
    fresh.mouse.move(box["x"] + 0.25 * box["width"], div["y"] + 10, steps=4)
    fresh.mouse.up()
    fresh.wait_for_function("Math.abs(window.photometriaViewer.state.divider - 0.25) < 0.01", timeout=TIMEOUT)
    fresh.evaluate("new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")
    shown = canvas_pixels(fresh)
    x = fresh.evaluate(f"Math.round(window.photometriaViewer.state.divider * {W})")
    assert abs(x - 0.25 * W) <= 2
    assert (shown[:, :x] == phong[:, :x]).all() and (shown[:, x:] == blinn[:, x:]).all()
    fresh.select_option("#view-mode", "difference")
    fresh.wait_for_function("document.getElementById('legend').dataset.kind === 'difference'", timeout=TIMEOUT)
    u8, legend = fr.difference(pm.Renderer(scene(), model="phong").render().rgb,
                               pm.Renderer(scene(), model="blinn-phong").render().rgb)
    assert (canvas_pixels(fresh) == u8).all()
    fresh.click("#compare-off")
    fresh.wait_for_function("!document.getElementById('view').dataset.compare", timeout=TIMEOUT)


def test_dragging_orbits_and_the_wheel_zooms(fresh):
    cam = scene().camera
    box = fresh.locator("#view").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    fresh.mouse.move(cx, cy)
    fresh.mouse.down()
    fresh.mouse.move(cx + 40, cy + 10, steps=5)
    fresh.mouse.up()
    fresh.wait_for_function("!document.querySelector('[data-param=\"camera.position\"] input.typed')"
                            ".value.startsWith('[0, 2, 3.5]')", timeout=TIMEOUT)
    wait_seq(fresh, current_seq(fresh))
    pos = json.loads(fresh.locator('[data-param="camera.position"] input.typed').input_value())
    dist = np.linalg.norm(np.subtract(cam.position, cam.look_at))
    assert np.linalg.norm(np.subtract(pos, cam.look_at)) == pytest.approx(dist, rel=1e-6)
    assert pos[0] < 0  # dragged right: the eye went left around the target
    fresh.mouse.move(cx, cy)
    fresh.mouse.wheel(0, 200)
    # The controls take new values every 100 ms: wait for the zoomed distance itself.
    target = dist * math.exp(0.2)
    fresh.wait_for_function(f"""(() => {{ const p = JSON.parse(document.querySelector('[data-param="camera.position"] '
                            + 'input.typed').value), t = {list(cam.look_at)};
                            return Math.abs(Math.hypot(p[0] - t[0], p[1] - t[1], p[2] - t[2]) - {target}) < 1e-6; }})()""",
                            timeout=TIMEOUT)
    zoomed = json.loads(fresh.locator('[data-param="camera.position"] input.typed').input_value())
    assert np.linalg.norm(np.subtract(zoomed, cam.look_at)) == pytest.approx(dist * math.exp(0.2), rel=1e-6)


def test_the_false_colour_view_shows_lux_on_a_scale(fresh):
    fresh.fill("#fc-top", "2")
    fresh.select_option("#view-mode", "falsecolor")
    fresh.wait_for_function("document.getElementById('legend').dataset.hi === '2'", timeout=TIMEOUT)
    lux = pm.Renderer(scene()).render(aovs=("illuminance",)).aovs["illuminance"]
    u8, _ = fr.falsecolor(lux, top=2.0)
    assert (canvas_pixels(fresh) == u8).all()
    ticks = fresh.eval_on_selector_all("#legend-ticks span", "els => els.map(e => e.textContent)")
    assert ticks == ["0", "0.5", "1", "1.5", "2"]
    assert "lux" in fresh.text_content("#legend-caption")
    fresh.fill("#fc-top", "")
    fresh.select_option("#view-mode", "image")
    fresh.wait_for_function("document.getElementById('legend').hidden", timeout=TIMEOUT)


def test_the_path_tracer_runs_progressively_and_shows_its_spp(fresh):
    seq = type_value(fresh, "render.spp", "4")
    wait_seq(fresh, seq)
    fresh.select_option('[data-param="render.renderer"] select', "path")
    fresh.wait_for_function("document.getElementById('spp').dataset.spp === '4'", timeout=TIMEOUT)
    assert "4/4 spp" in fresh.text_content("#spp")


def test_presets_set_up_their_concepts(fresh):
    titles = fresh.eval_on_selector_all("#preset option", "els => els.map(e => e.value)")
    for name in ("law-addition", "law-inverse-square", "law-cosine", "models", "phong-vs-blinn", "shading-modes",
                 "normals", "light-point", "light-spot", "light-directional", "light-area", "light-ambient",
                 "local-vs-global"):
        assert name in titles
    fresh.select_option("#preset", "law-inverse-square")
    fresh.wait_for_function("document.getElementById('legend').dataset.kind === 'falsecolor'"
                            " && document.getElementById('view').dataset.compare === '1'", timeout=TIMEOUT)
    assert "quarter" in fresh.text_content("#preset-text")
    assert fresh.text_content("#label-b") == "[0, 2, 0]"
    assert fresh.get_attribute("#label-b", "title") == "lights.0.position = [0, 2, 0]"
    fresh.select_option("#preset", "shading-modes")
    fresh.wait_for_function("document.getElementById('view').width === 640 && "
                            "document.querySelectorAll('[data-param=\"objects.3.shading\"]').length === 1",
                            timeout=TIMEOUT)
    assert fresh.locator('[data-param="objects.1.shading"] select').input_value() == "flat"
    assert not fresh.text_content("#message")


def test_the_token_and_the_origin_are_checked_in_the_browser(server, browser):
    p = browser.new_page()
    try:
        bare = server["url"].split("?")[0]
        assert p.goto(bare).status == 403
        assert p.goto(bare + "?token=wrong").status == 403
        # A page of another origin (here about:blank, origin "null") cannot open the WebSocket.
        p.goto("about:blank")
        result = p.evaluate("""(url) => new Promise((done) => {
            const ws = new WebSocket(url);
            ws.onopen = () => done('open'); ws.onerror = () => done('refused'); })""",
                            f"ws://127.0.0.1:{server['port']}/ws?token={server['token']}")
        assert result == "refused"
    finally:
        p.close()


def test_png_and_jpeg_frames_are_decoded_too(fresh):
    expected = pm.Renderer(scene()).render().to_uint8()
    try:
        for fmt in ("png", "jpeg"):
            fresh.select_option("#format", fmt)
            seq = current_seq(fresh)
            fresh.wait_for_function(f"Number(document.getElementById('view').dataset.seq) >= {seq}"
                                    f" && window.photometriaViewer.stats.lastFrame.format === '{fmt}'", timeout=TIMEOUT)
            shown = canvas_pixels(fresh).astype(int)
            if fmt == "png":  # lossless
                assert (shown == expected).all()
            else:  # JPEG at quality 90: close, not equal
                assert np.abs(shown - expected).mean() < 3
    finally:
        fresh.select_option("#format", "rgba")
        wait_seq(fresh, current_seq(fresh))


def test_every_menu_choice_and_every_kind_of_slider_renders_without_an_error(fresh):
    """A user tries every entry of every menu (light type, shape, model, shading, renderer, ...)
    and drags one slider of each kind: each gives a frame and no error message."""
    menus = fresh.eval_on_selector_all("[data-param] select", "els => els.map(e => e.closest('[data-param]').dataset.param)")
    assert {"lights.0.type", "objects.0.shape", "objects.1.shape", "materials.shiny.model", "render.shading",
            "render.renderer", "camera.projection"} <= set(menus)
    tried = 0

    def settled():
        seq = current_seq(fresh)
        fresh.wait_for_function(f"Number(document.getElementById('view').dataset.seq) >= {seq}"
                                " || document.getElementById('message').textContent", timeout=TIMEOUT)
        return fresh.text_content("#message")

    for path in menus:
        sel = f'[data-param="{path}"] select'
        options = fresh.eval_on_selector(sel, "s => [...s.options].map(o => o.value)")
        for value in options[1:] + options[:1]:  # every other entry, then back to the first
            if fresh.locator(sel).count() == 0:
                break  # the controls were rebuilt (a new shape has other keys): next menu
            fresh.evaluate("""([sel, v]) => { const s = document.querySelector(sel); s.value = v;
                s.dispatchEvent(new Event('change')); }""", [sel, value])
            assert not settled(), (path, value)
            tried += 1
        seq = send(fresh, {"type": "reset"})
        wait_seq(fresh, seq)
    for path in ("materials.shiny.p", "lights.0.position", "materials.shiny.kd"):  # log, vector, colour
        fresh.evaluate("""(p) => { const r = document.querySelector(`[data-param="${p}"] input[type=range]`);
            r.value = String((Number(r.value) + 137) % 1000); r.dispatchEvent(new Event('input')); }""", path)
        assert not settled(), path
        tried += 1
    assert tried > 30
