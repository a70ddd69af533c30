"""Regenerate the committed reproduction of the paper, ``docs/results/paper/``, and the
README's result tables from it.

    python scripts/reproduce_paper.py                 # experiment=paper at the paper's sizes
    python scripts/reproduce_paper.py --runs 2 --executions 1 --dest /tmp/smoke   # a smoke test

Runs ``experiment=paper`` (``auvsim.experiment.paper.run_paper``, process pool, ``--workers``)
into ``runs/experiments/paper/<timestamp>/`` (or ``--out``; an interrupted run resumes with the
same ``--out``), then replaces ``--dest`` with its ``paper.md``, ``paper.json`` (the commit, the
wall time, the machine and every part's summary) and each part's ``summary.md`` and PNG
figures, and, when ``--dest`` is the committed one, rewrites the README's generated tables
(``scripts/readme_tables.py``). The new directory is written beside the old one and swapped in
with renames, so an interruption never leaves half a reproduction.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEST = ROOT / "docs" / "results" / "paper"


def copy_reproduction(run_dir: Path, dest: Path) -> None:
    """Replace ``dest`` with the report files of the paper run in ``run_dir``."""
    new = dest.with_name(dest.name + ".new")
    shutil.rmtree(new, ignore_errors=True)
    new.mkdir(parents=True)
    for name in ("paper.md", "paper.json"):
        shutil.copy2(run_dir / name, new / name)
    for part in sorted(p for p in run_dir.iterdir() if p.is_dir()):
        files = [part / "summary.md", *sorted(part.glob("*.png"))]
        if not (part / "summary.md").exists():
            continue
        (new / part.name).mkdir()
        for f in files:
            shutil.copy2(f, new / part.name / f.name)
    old = dest.with_name(dest.name + ".old")
    shutil.rmtree(old, ignore_errors=True)
    if dest.exists():
        dest.rename(old)
    new.rename(dest)
    shutil.rmtree(old, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--runs", type=int, default=None, help="worlds per part (default: paper's)")
    ap.add_argument("--executions", type=int, default=None, help="executions per world")
    ap.add_argument("--variants", action="store_true", help="add the readings of Sec. 5.1")
    ap.add_argument("--out", type=Path, default=None, help="the run's directory (resume)")
    ap.add_argument("--dest", type=Path, default=DEST, help="where the reproduction goes")
    args = ap.parse_args(argv)

    from omegaconf import OmegaConf

    from auvsim.experiment import paper
    from auvsim.experiment.spec import EXPERIMENT_DIR
    from auvsim.experiment.store import default_out_dir

    experiment = OmegaConf.to_container(OmegaConf.load(EXPERIMENT_DIR / "paper.yaml"))
    out = args.out or default_out_dir("paper", ROOT / "runs" / "experiments")
    print(f"experiment=paper -> {out}", file=sys.stderr)
    try:
        report = paper.run_paper(
            experiment, out, workers=args.workers, runs=args.runs,
            executions=args.executions, with_variants=args.variants or None,
        )  # fmt: skip
    except ValueError as e:
        print(f"error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    copy_reproduction(out, args.dest)
    print(f"{args.dest}: wall time {report['wall_s']:.1f} s", file=sys.stderr)
    if args.dest.resolve() == DEST.resolve():
        subprocess.run([sys.executable, str(ROOT / "scripts" / "readme_tables.py")], check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
