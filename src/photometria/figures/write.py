"""Writing figures: NAME.png (drawn with matplotlib), NAME.csv and the index.html gallery."""

from __future__ import annotations

import csv
import html
import io
import os
from pathlib import Path

from ..errors import PhotometriaError
from ..io.images import atomic_write, atomic_write_all
from ._base import FigureData, require_matplotlib

DPI = 100


def csv_text(data: FigureData) -> str:
    """The header row, then one row per measurement; floats as their shortest exact repr."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(data.columns)
    for row in data.rows:
        w.writerow([repr(float(v)) if isinstance(v, float) else v for v in row])
    return out.getvalue()


def png_bytes(spec, data: FigureData) -> bytes:
    Figure = require_matplotlib()
    fig = Figure(figsize=spec.size, dpi=DPI, layout="constrained")
    spec.plot(data, fig)
    buf = io.BytesIO()
    # No software/date metadata: the same numbers give the same bytes.
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def _writer(payload):
    mode = "wb" if isinstance(payload, bytes) else "w"

    def write(tmp):
        with open(tmp, mode, **({} if mode == "wb" else {"encoding": "utf-8", "newline": ""})) as f:
            f.write(payload)
    return write


def _prepare(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise PhotometriaError("cannot write figures: it is not a folder", "a folder name", file=folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise PhotometriaError(f"cannot create the folder: {err.strerror or err}", "a writable place",
                               file=folder) from None
    # Refused before the first render rather than after it (the writes would fail anyway).
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PhotometriaError("cannot write figures: the folder is not writable", "a writable folder",
                               file=folder)


def write_all(folder, names=None, progress=None) -> dict:
    from .registry import FIGURES, check_names
    require_matplotlib()   # before any render: a missing extra is found in a second, not a minute
    names = list(FIGURES) if not names else list(dict.fromkeys(check_names(names)))
    folder = Path(folder)
    _prepare(folder)
    done = {}
    for name in names:
        spec = FIGURES[name]
        if progress:
            progress(name)
        data = spec.measure()
        atomic_write_all([(folder / f"{name}.png", _writer(png_bytes(spec, data))),
                          (folder / f"{name}.csv", _writer(csv_text(data)))])
        done[name] = data
    atomic_write(folder / "index.html", _writer(gallery_html(folder)))
    return done


def gallery_html(folder: Path) -> str:
    """Every figure present in ``folder`` (in gallery order), with its caption and its numbers."""
    from .registry import FIGURES
    from ..version import __version__
    parts = []
    for name, spec in FIGURES.items():
        png, table = folder / f"{name}.png", folder / f"{name}.csv"
        if not (png.is_file() and table.is_file()):
            continue
        with open(table, encoding="utf-8", newline="") as f:
            rows = list(csv.reader(f))
        head = "".join(f"<th>{html.escape(c)}</th>" for c in rows[0])
        body = "".join("<tr>" + "".join(f"<td>{html.escape(_short(c))}</td>" for c in r) + "</tr>" for r in rows[1:])
        parts.append(
            f'<section id="{name}">\n<h2><a href="#{name}">{name}</a></h2>\n'
            f'<img src="{name}.png" alt="{html.escape(name)}">\n'
            f"<p>{html.escape(spec.caption)}</p>\n"
            f'<details><summary>The numbers (<a href="{name}.csv">{name}.csv</a>)</summary>\n'
            f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></details>\n</section>")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>photometria figures</title>
<style>
body {{ font-family: sans-serif; max-width: 1000px; margin: 2em auto; padding: 0 1em; color: #222; }}
img {{ max-width: 100%; }}
section {{ margin-bottom: 3em; }}
h2 a {{ color: inherit; text-decoration: none; }}
table {{ border-collapse: collapse; font-size: 0.9em; }}
td, th {{ border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: right; }}
</style>
</head>
<body>
<h1>photometria figures</h1>
<p>The illumination lecture's figures, rendered and measured by photometria {html.escape(__version__)}.
Each figure's numbers are in its CSV file; regenerate them with <code>photometria figures</code>.</p>
{chr(10).join(parts)}
</body>
</html>
"""


def _short(cell: str) -> str:
    """A CSV cell for reading: numbers to 6 significant digits (the CSV keeps them all)."""
    try:
        v = float(cell)
    except ValueError:
        return cell
    return cell if cell.lstrip("-").isdigit() else f"{v:.6g}"
