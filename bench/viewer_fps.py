"""The viewer's frame rate, from input to pixels on screen, driving the real page.

Starts ``photometria view`` (the demo scene, 640×480, raster) as a user does, opens its page in
Debian's Chromium and drags the mouse across the image for a few seconds: each move is a real
mouse event through Chromium's input pipeline (DevTools ``Input.dispatchMouseEvent``, at a
mouse's 125 Hz), the page sends an orbit, the server renders the newest camera, the page draws
the frame. It reports, per frame format (raw RGBA and JPEG):

- frames/s: frames drawn on the canvas that show new input, per second of dragging;
- latency: from the input event a frame shows to the animation frame that draws it (median, p90);
- the server's share: render, tone map and encode time per frame (from the frame headers);
- frames the server rendered, the page received and the page drew (a frame the page had no
  time to take is dropped on the server, never queued);
- where the two cores went: CPU seconds per second of dragging of the viewer (render threads,
  event loop), of Chromium (all its processes) and of this harness (this script, and with
  ``--playwright`` Playwright's driver), read from /proc; and the CPU time per frame drawn, with
  the frame rate it would allow on two idle cores (a machine shared with other programs cuts
  frames/s far more than it inflates CPU time).

Chromium is driven by ``bench/devtools.py``, a minimal DevTools client, not by Playwright:
Playwright reports every WebSocket frame the page receives to its driver (see that module), a
cost no user has. ``--playwright`` measures the same drag driven by Playwright as well, to show it.

As the baseline, back to back in the same script: the same camera moves rendered by a session in
this process (``Renderer.render`` alone: no tone map, no server, no browser), the ceiling the
viewer can reach.

    python bench/viewer_fps.py [--seconds 6] [--formats rgba,jpeg] [--playwright]
"""

from __future__ import annotations

import argparse
import json
import os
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


_TICK = os.sysconf("SC_CLK_TCK")


def _processes():
    """{pid: (parent pid, name, CPU seconds so far)} of every process, from /proc."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as f:
                stat = f.read().decode("latin-1")
        except OSError:
            continue
        # The name is in parentheses and may hold spaces: split after its closing one.
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2:].split()
        out[int(entry)] = (int(fields[1]), name, (int(fields[11]) + int(fields[12])) / _TICK)
    return out


def cpu_by_role(server_pid: int) -> dict:
    """CPU seconds so far of the viewer, of Chromium and of this harness (this script and every
    process below it but the viewer: Playwright's driver and the browser it started)."""
    procs = _processes()
    children = {}
    for pid, (ppid, _, _) in procs.items():
        children.setdefault(ppid, []).append(pid)
    roles = {"viewer": 0.0, "chromium": 0.0, "harness": 0.0}
    stack = [(os.getpid(), "harness")]
    while stack:
        pid, role = stack.pop()
        if pid not in procs:
            continue
        name = procs[pid][1]
        if pid == server_pid:
            role = "viewer"
        elif "chrom" in name.lower() or role == "chromium":
            role = "chromium"
        roles[role] += procs[pid][2]
        stack.extend((c, role) for c in children.get(pid, ()))
    return roles


STATS_BEFORE = ("(() => { const s = window.photometriaViewer.stats; return {drawn: s.drawn, frames: s.frames,"
                " last: s.lastFrame.frame, lat: s.latencies.length}; })()")
STATS_AFTER = """((b) => { const s = window.photometriaViewer.stats;
    return {drawn: s.drawn - b.drawn, frames: s.frames - b.frames, rendered: s.lastFrame.frame - b.last,
            lat: s.latencies.slice(b.lat), hdr: s.headers.slice(-(s.drawn - b.drawn))}; })"""


class _DevToolsPage:
    """What ``drive`` needs of a page, over bench/devtools.py."""

    def __init__(self, chromium):
        self.c = chromium
        self.outstanding = []

    def box(self):
        return self.c.evaluate("(() => { const r = document.getElementById('view').getBoundingClientRect();"
                               " return {x: r.x, y: r.y, width: r.width, height: r.height}; })()")

    def evaluate(self, expression, arg=None):
        return self.c.evaluate(expression if arg is None else f"({expression})({json.dumps(arg)})")

    def move(self, x, y):
        # As a mouse does, moves do not wait for the page; at most a few are in flight (Chromium
        # coalesces the moves a busy page has not taken yet).
        self.outstanding.append(self.c.mouse("mouseMoved", x, y, wait=False))
        while len(self.outstanding) > 3:
            self.c.answer(self.outstanding.pop(0))

    def settle(self):
        while self.outstanding:
            self.c.answer(self.outstanding.pop(0))

    def down(self, x, y):
        self.c.mouse("mouseMoved", x, y)
        self.c.mouse("mousePressed", x, y)

    def up(self, x, y):
        self.settle()
        self.c.mouse("mouseReleased", x, y)

    def pause(self, seconds):
        time.sleep(seconds)

    def select_format(self, fmt):
        self.c.evaluate(f"(() => {{ const s = document.getElementById('format'); s.value = {json.dumps(fmt)};"
                        " s.dispatchEvent(new Event('change')); })()")


class _PlaywrightPage:
    """The same over Playwright (``--playwright``): each move waits for Chromium's answer."""

    def __init__(self, page):
        self.p = page

    def box(self):
        return self.p.locator("#view").bounding_box()

    def evaluate(self, expression, arg=None):
        return self.p.evaluate(expression, arg) if arg is not None else self.p.evaluate(expression)

    def move(self, x, y):
        self.p.mouse.move(x, y)

    def settle(self):
        pass

    def down(self, x, y):
        self.p.mouse.move(x, y)
        self.p.mouse.down()

    def up(self, x, y):
        self.p.mouse.up()

    def pause(self, seconds):
        self.p.wait_for_timeout(1000 * seconds)

    def select_format(self, fmt):
        self.p.select_option("#format", fmt)


def _sweep(page, cx, cy, width, t0, seconds, hz):
    """Mouse moves to and fro across the middle of the image at ``hz``; returns (moves, last x)."""
    x, step, moves, due = cx, 3, 0, t0
    while time.perf_counter() - t0 < seconds:
        x += step
        if abs(x - cx) > width / 3:
            step = -step
        page.move(x, cy)
        moves += 1
        due += 1.0 / hz
        wait = due - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        else:
            due = time.perf_counter()  # behind: a mouse does not make up for lost time
    page.settle()
    return moves, x


def drive(page, seconds: float, server_pid: int, hz: float = 125.0):
    """Drag across the canvas for ``seconds``; returns (frames drawn, latencies ms, headers,
    seconds, input events, frames received, frames rendered, CPU seconds by role)."""
    box = page.box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.down(cx, cy)
    before = page.evaluate(STATS_BEFORE)
    cpu0 = cpu_by_role(server_pid)
    t0 = time.perf_counter()
    moves, x = _sweep(page, cx, cy, box["width"], t0, seconds, hz)
    elapsed = time.perf_counter() - t0
    cpu1 = cpu_by_role(server_pid)
    page.up(x, cy)
    page.pause(1.5)  # the last frame lands
    after = page.evaluate(STATS_AFTER, before)
    cpu = {k: (cpu1[k] - cpu0[k]) / elapsed for k in cpu0}
    return (after["drawn"], after["lat"], after["hdr"], elapsed, moves, after["frames"], after["rendered"], cpu)


def measure(page, formats, seconds, server_pid):
    page.evaluate("window.photometriaViewer.stats.drawn")  # the page is up
    results = {}
    for fmt in formats:
        page.select_format(fmt)
        page.pause(1.5)
        drive(page, 1.0, server_pid)  # warm-up
        drawn, lat, hdr, elapsed, moves, received, rendered, cpu = drive(page, seconds, server_pid)
        results[fmt] = (drawn / elapsed, lat, hdr, moves / elapsed, received, rendered, drawn, cpu)
    return results


def baseline(seconds: float):
    """The same orbit in this process: the session's render alone."""
    import photometria as pm
    from photometria.demo import demo_scene
    from photometria.viewer.orbit import orbit
    r = pm.Renderer(demo_scene())
    r.render()  # compile / warm up
    n, t0, c0 = 0, time.perf_counter(), _own_cpu()
    while time.perf_counter() - t0 < seconds:
        r.set("camera.position", orbit(r.scene.camera, 6, 0))
        r.render()
        n += 1
    return n / (time.perf_counter() - t0), (_own_cpu() - c0) / n


def _own_cpu() -> float:
    import resource
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update"]


def report(title, results):
    print(title)
    for fmt, (fps, lat, hdr, rate, received, rendered, drawn, cpu) in results.items():
        render = statistics.median(h["render_ms"] for h in hdr) if hdr else float("nan")
        tone = statistics.median(h.get("tonemap_ms", 0) for h in hdr) if hdr else float("nan")
        enc = statistics.median(h.get("encode_ms", 0) for h in hdr) if hdr else float("nan")
        print(f"  {fmt:5s}: {fps:5.1f} frames/s input→screen; latency median {percentile(lat, 0.5):6.0f} ms, "
              f"p90 {percentile(lat, 0.9):6.0f} ms; per frame on the server: render {render:.0f} ms, "
              f"tone map {tone:.1f} ms, encode {enc:.1f} ms ({rate:.0f} input events/s)")
        print(f"         frames rendered {rendered}, received {received}, drawn {drawn}; CPU s per s: viewer "
              f"{cpu['viewer']:.2f}, Chromium {cpu['chromium']:.2f}, harness {cpu['harness']:.2f} (of 2 cores)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--formats", default="rgba,jpeg")
    ap.add_argument("--playwright", action="store_true", help="also drive the page with Playwright")
    args = ap.parse_args(argv)
    formats = args.formats.split(",")
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from devtools import Chromium

    def viewer(drive_with):
        # A viewer of its own per driver: frames carry the input sequence of the page that sent it.
        proc = subprocess.Popen([sys.executable, "-m", "photometria", "view", "--no-browser", "--port", "0"],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            m = URL_LINE.match(proc.stdout.readline().strip())
            if not m:
                raise SystemExit("viewer did not start")
            return drive_with(m.group(1), proc.pid)
        finally:
            proc.terminate()
            proc.wait(timeout=30)

    def with_devtools(url, pid):
        chromium = Chromium(CHROMIUM, url, 1300, 900, ARGS)
        try:
            chromium.wait_for("document.getElementById('view').dataset.frame")
            return measure(_DevToolsPage(chromium), formats, args.seconds, pid)
        finally:
            chromium.close()

    def with_playwright(url, pid):
        from playwright.sync_api import sync_playwright
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1300, "height": 900}, bypass_csp=True)
            page.goto(url)
            page.wait_for_function("document.getElementById('view').dataset.frame", timeout=300_000)
            results = measure(_PlaywrightPage(page), formats, args.seconds, pid)
            browser.close()
            return results

    # The baseline before and after the viewer, so that a machine whose load changes meanwhile shows it.
    bases = [baseline(args.seconds / 2)]
    runs = {"mouse events from DevTools, 125 Hz": viewer(with_devtools)}
    if args.playwright:
        runs["mouse events from Playwright (its driver is sent every frame)"] = viewer(with_playwright)
    bases.append(baseline(args.seconds / 2))
    base = statistics.mean(b[0] for b in bases)
    base_cpu = statistics.mean(b[1] for b in bases)

    print(f"photometria view, demo scene 640×480 raster, Chromium headless, {args.seconds:g} s of dragging per format")
    for title, results in runs.items():
        report(title + ":", results)
    print(f"  baseline, same orbit in-process (Renderer.render alone): {base:5.1f} frames/s "
          f"(before {bases[0][0]:.1f}, after {bases[1][0]:.1f}), {1000 * base_cpu:.0f} ms CPU a frame")
    for title, results in runs.items():
        for fmt, (fps, *_rest) in results.items():
            print(f"  {fmt}: viewer / baseline = {fps / base:.2f} ({title.split(',')[0]})")
    # CPU time per frame drawn, all of it (the mouse's too), during the drag: on two idle cores
    # N ms of it allow at most 2000/N frames a second. Load from other programs inflates CPU
    # time less than it cuts frames/s, so this stays a (conservative) bound on a shared machine.
    print("  CPU time per frame drawn during the drag, and the frame rate it allows on 2 idle cores:")
    print(f"    baseline: {1000 * base_cpu:5.1f} ms → ≤ {2 / base_cpu:4.1f} frames/s")
    for title, results in runs.items():
        for fmt, (fps, lat, hdr, rate, received, rendered, drawn, cpu) in results.items():
            per = {k: v / fps for k, v in cpu.items()}
            total = sum(per.values())
            print(f"    {fmt} ({title.split(',')[0]}): viewer {1000 * per['viewer']:5.1f} + Chromium "
                  f"{1000 * per['chromium']:5.1f} + harness {1000 * per['harness']:4.1f} = {1000 * total:5.1f} ms "
                  f"→ ≤ {2 / total:4.1f} frames/s, {base_cpu / total:.2f} of the baseline's")
    load = os.getloadavg()
    print(f"  load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
