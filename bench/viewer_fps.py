"""The viewer's frame rate, from input to pixels on screen, driving the real page.

Starts ``photometria view`` (the demo scene, 640×480, raster) as a user does, opens its page in
Debian's Chromium through Playwright and drags the mouse across the image for a few seconds (each
move is a real pointer event: the page sends an orbit, the server renders the newest camera, the
page draws the frame). It reports, per frame format (raw RGBA and JPEG):

- frames/s: frames drawn on the canvas that show new input, per second of dragging;
- latency: from the input event a frame shows to the animation frame that draws it (median, p90);
- the server's share: render, tone map and encode time per frame (from the frame headers).

As the baseline, back to back in the same script: the same camera moves rendered by a session in
this process (``Renderer.render`` alone: no tone map, no server, no browser), the ceiling the
viewer can reach.

    python bench/viewer_fps.py [--seconds 6] [--formats rgba,jpeg]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import time

CHROMIUM = "/usr/bin/chromium"
URL_LINE = re.compile(r"^photometria: viewer at (http://127\.0\.0\.1:\d+/\?token=\S+)$")


def percentile(xs, q):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    k = min(len(xs) - 1, max(0, round(q * (len(xs) - 1))))
    return xs[k]


def drive(page, seconds: float):
    """Drag across the canvas for ``seconds``; returns (frames drawn, latencies ms, headers, seconds)."""
    box = page.locator("#view").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(cx, cy)
    page.mouse.down()
    before = page.evaluate("({drawn: window.photometriaViewer.stats.drawn,"
                           " lat: window.photometriaViewer.stats.latencies.length,"
                           " hdr: window.photometriaViewer.stats.headers.length})")
    t0 = time.perf_counter()
    x, step, moves = cx, 3, 0
    while time.perf_counter() - t0 < seconds:
        x += step
        if abs(x - cx) > box["width"] / 3:
            step = -step
        page.mouse.move(x, cy)
        moves += 1
        page.wait_for_timeout(8)  # a mouse reports about every 8-16 ms
    elapsed = time.perf_counter() - t0
    page.mouse.up()
    page.wait_for_timeout(1500)  # the last frame lands
    after = page.evaluate("""(b) => { const s = window.photometriaViewer.stats;
        return {drawn: s.drawn - b.drawn, lat: s.latencies.slice(b.lat), hdr: s.headers.slice(-(s.drawn - b.drawn))}; }""",
                          before)
    return after["drawn"], after["lat"], after["hdr"], elapsed, moves


def baseline(seconds: float):
    """The same orbit in this process: the session's render alone."""
    import photometria as pm
    from photometria.demo import demo_scene
    from photometria.viewer.orbit import orbit
    r = pm.Renderer(demo_scene())
    r.render()  # compile / warm up
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        r.set("camera.position", orbit(r.scene.camera, 6, 0))
        r.render()
        n += 1
    return n / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--formats", default="rgba,jpeg")
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    proc = subprocess.Popen([sys.executable, "-m", "photometria", "view", "--no-browser", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        m = URL_LINE.match(proc.stdout.readline().strip())
        if not m:
            raise SystemExit("viewer did not start")
        url = m.group(1)
        results = {}
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=[
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update"])
            page = browser.new_page(viewport={"width": 1300, "height": 900}, bypass_csp=True)
            page.goto(url)
            page.wait_for_function("document.getElementById('view').dataset.frame", timeout=300_000)
            for fmt in args.formats.split(","):
                page.select_option("#format", fmt)
                page.wait_for_timeout(1500)
                drive(page, 1.0)  # warm-up
                drawn, lat, hdr, elapsed, moves = drive(page, args.seconds)
                results[fmt] = (drawn / elapsed, lat, hdr, moves / elapsed)
            browser.close()
        base = baseline(args.seconds)
    finally:
        proc.terminate()
        proc.wait(timeout=30)

    print(f"photometria view, demo scene 640×480 raster, Chromium headless, {args.seconds:g} s of dragging per format")
    for fmt, (fps, lat, hdr, rate) in results.items():
        render = statistics.median(h["render_ms"] for h in hdr) if hdr else float("nan")
        tone = statistics.median(h.get("tonemap_ms", 0) for h in hdr) if hdr else float("nan")
        enc = statistics.median(h.get("encode_ms", 0) for h in hdr) if hdr else float("nan")
        print(f"  {fmt:5s}: {fps:5.1f} frames/s input→screen; latency median {percentile(lat, 0.5):6.0f} ms, "
              f"p90 {percentile(lat, 0.9):6.0f} ms; per frame on the server: render {render:.0f} ms, "
              f"tone map {tone:.1f} ms, encode {enc:.1f} ms ({rate:.0f} input events/s)")
    print(f"  baseline, same orbit in-process (Renderer.render alone): {base:5.1f} frames/s")
    for fmt, (fps, *_rest) in results.items():
        print(f"  {fmt}: viewer / baseline = {fps / base:.2f}")


if __name__ == "__main__":
    main()
