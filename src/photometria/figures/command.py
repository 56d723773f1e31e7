"""``photometria figures [-o DIR] [--only NAME ...]`` (docs/figures.md, docs/cli.md)."""

from __future__ import annotations

import sys
import time


def add_parser(sub) -> None:
    from . import FIGURES
    f = sub.add_parser("figures", help="write the lecture's figures: PNG + CSV each, and an index.html gallery")
    f.add_argument("-o", "--output", default="figures", metavar="DIR", help="folder to write into (default: figures)")
    f.add_argument("--only", nargs="+", metavar="NAME", default=None,
                   help="only these figures: " + " ".join(FIGURES))
    f.add_argument("-q", "--quiet", action="store_true", help="no progress lines")


def run(args) -> int:
    from . import check_names, write_figures
    if args.only:
        check_names(args.only)
    t0 = time.monotonic()

    def progress(name):
        if not args.quiet:
            print(f"photometria: figure {name}", file=sys.stderr)

    written = write_figures(args.output, args.only, progress)
    if not args.quiet:
        print(f"photometria: wrote {len(written)} figures to {args.output} ({time.monotonic() - t0:.1f} s); "
              f"open {args.output}/index.html", file=sys.stderr)
    return 0
