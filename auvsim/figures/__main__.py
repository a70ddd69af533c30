"""``python -m auvsim.figures RUN_DIR [RUN_DIR ...] [--out DIR]``: a run's map and timeline.

Exit status 0, or 2 with one line on stderr when a directory is not a run directory.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m auvsim.figures",
        description="Draw map.png and timeline.png of a run from its directory's files.",
    )
    parser.add_argument("run_dirs", nargs="+", type=Path, metavar="RUN_DIR")
    parser.add_argument("--out", type=Path, default=None,
                        help="write the PNGs here (default: into each run directory)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.out is not None and len(args.run_dirs) > 1:
        print("error: --out takes one RUN_DIR (each run's figures have the same names)",
              file=sys.stderr)  # fmt: skip
        return 2
    from auvsim.figures import RunFilesError, draw_run_figures

    for run_dir in args.run_dirs:
        try:
            paths = draw_run_figures(run_dir, args.out)
        except RunFilesError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        for p in paths:
            print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
