"""``python -m auvsim.render RUN_DIR``: a run directory replayed through the MuJoCo scene, as mp4.

Reads what ``python -m auvsim.run`` wrote: ``config.yaml`` (the truth world is drawn again from
it: the same seed gives the same obstacles' and vortices' true tracks), ``trajectory.csv`` (the
hull, 10 Hz) and ``recording.rrd`` (each plan and the time it came into force; without the
recording the plans are left out, and a line says so). Each frame poses the scene of
:mod:`auvsim.suite.arena` at its time t — the hull at the last trajectory row at or before t,
obstacles and vortex cores where the truth has them at t, the plan in force at t — and renders
the ``top`` view (north-up, the whole region) and the ``chase`` view side by side, above a strip
with the time, the speed over ground, the plan in force and a progress bar. The frames go to
ffmpeg (the binary in the ``imageio-ffmpeg`` wheel) as H.264, written to a temporary file and
renamed, so an interrupted render leaves no half video.

Options: ``--frames-per-sim-s`` (default: the number that makes a 30 s video at ``--fps``),
``--fps`` (video frames per second, 30), ``--width``/``--height`` (the whole frame, 640 x 480),
``--out`` (default ``RUN_DIR/mission.mp4``), ``--overwrite``. Bad input is one line on stderr
and exit status 2, nothing written.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

__all__ = ["Replay", "load_replay", "main", "render_mission", "row_at"]

STRIP_PX = 28  # the overlay strip under the views [px]
TOP_SHARE = 0.7  # the top view's share of the frame's width
DEFAULT_VIDEO_S = 30.0


class RenderError(ValueError):
    """Bad input to the renderer (one line, exit status 2)."""


@dataclass
class Replay:
    """What a run directory holds for a replay.

    Attributes: ``cfg`` the run's config; ``world`` its truth world; ``rows`` the trajectory
    columns (``t_s``, ``x``, ``y``, ``psi``, ``vg_x``, ``vg_y``, ``r``, ``current_x``,
    ``current_y``, ... each (n,)); ``plans`` [(t_s, path (m, 2) [m], label)] sorted by time.
    """

    cfg: Any  # the run's OmegaConf DictConfig
    world: Any  # its auvsim.world.truth.TruthWorld
    rows: dict
    plans: list
    note: str | None = None

    @property
    def duration_s(self) -> float:
        return float(self.rows["t_s"][-1])

    def plan_at(self, t_s: float):
        """The plan in force at ``t_s``: the latest with a path logged at or before it."""
        current = None
        for t_plan, path, label in self.plans:
            if t_plan > t_s:
                break
            current = (path, label)
        return current


def row_at(t_rows: np.ndarray, t_s: float) -> int:
    """Index of the last trajectory row at or before ``t_s`` (the first row before it)."""
    return max(int(np.searchsorted(t_rows, t_s, side="right")) - 1, 0)


def load_replay(run_dir: Path) -> Replay:
    """Read a run directory (RenderError naming what is missing or unreadable)."""
    from omegaconf import DictConfig, OmegaConf

    from auvsim.config.prepare import build_world
    from auvsim.config.schema import ConfigError

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RenderError(f"RUN_DIR {str(run_dir)!r} is not a directory")
    for name in ("config.yaml", "trajectory.csv"):
        if not (run_dir / name).is_file():
            raise RenderError(f"{run_dir / name} is missing: RUN_DIR must be a run directory")
    try:
        cfg = cast(DictConfig, OmegaConf.load(run_dir / "config.yaml"))  # a run writes a mapping
        world = build_world(cfg)
    except (ConfigError, OSError, ValueError, KeyError, AttributeError) as exc:
        why = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RenderError(f"{run_dir / 'config.yaml'}: {why}") from None
    with open(run_dir / "trajectory.csv") as f:
        header = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    if data.shape[0] == 0:
        raise RenderError(f"{run_dir / 'trajectory.csv'} has no rows: nothing was flown")
    rows = {name: data[:, k] for k, name in enumerate(header)}
    plans, note = [], None
    rrd = run_dir / "recording.rrd"
    if rrd.is_file():
        plans = _plans_from_recording(rrd)
    else:
        note = "no recording.rrd: the video shows no plan"
    return Replay(cfg, world, rows, plans, note)


def _plans_from_recording(rrd: Path) -> list:
    from auvsim.recording.entities import path_for, plan_indices
    from auvsim.recording.reading import entity_paths, read_entity_rows

    plans = []
    for i in plan_indices(entity_paths(rrd)):
        times, values = read_entity_rows(rrd, path_for("plan_path", i), "LineStrips2D:strips")
        _, labels = read_entity_rows(rrd, path_for("plan_path", i), "LineStrips2D:labels")
        for k, (t, strips) in enumerate(zip(times, values, strict=True)):
            path = np.asarray(strips[0] if strips else [], float).reshape(-1, 2)
            if len(path) >= 2:  # an infeasible plan logs an empty strip: not in force
                label = labels[k][0] if k < len(labels) and labels[k] else f"plan {i}"
                plans.append((float(t), path, str(label)))
    plans.sort(key=lambda p: p[0])
    return plans


def pose_frame(physics, replay: Replay, t_s: float) -> tuple[int, str]:
    """Pose the scene at ``t_s``; returns the trajectory row used and the plan's label."""
    r = replay.rows
    k = row_at(r["t_s"], t_s)
    physics.pose_hull(
        r["t_s"][k], (r["x"][k], r["y"][k]), r["psi"][k], (r["vg_x"][k], r["vg_y"][k]),
        r["r"][k], (r["current_x"][k], r["current_y"][k]),
    )  # fmt: skip
    physics.pose_world(replay.world, t_s)
    plan = replay.plan_at(t_s)
    physics.pose_plan(None if plan is None else plan[0])
    physics.forward()
    return k, "" if plan is None else plan[1]


def _strip(frame: np.ndarray, text: str, progress: float) -> None:
    """Draw the overlay strip (text and progress bar) into the bottom of ``frame`` in place."""
    from PIL import Image, ImageDraw

    h, w = frame.shape[:2]
    strip = Image.new("RGB", (w, STRIP_PX), (15, 20, 30))
    draw = ImageDraw.Draw(strip)
    draw.text((6, 3), text, fill=(235, 235, 235))
    bar_y = STRIP_PX - 8
    draw.rectangle((6, bar_y, w - 7, bar_y + 4), outline=(90, 90, 90))
    draw.rectangle((6, bar_y, 6 + int((w - 13) * min(max(progress, 0.0), 1.0)), bar_y + 4),
                   fill=(250, 200, 40))  # fmt: skip
    frame[h - STRIP_PX :] = np.asarray(strip)


def render_mission(
    run_dir,
    out=None,
    *,
    fps: float = 30.0,
    frames_per_sim_s: float | None = None,
    width: int = 640,
    height: int = 480,
    overwrite: bool = False,
    progress: bool = True,
) -> dict:
    """Render ``run_dir`` to ``out`` (default ``run_dir/mission.mp4``); returns the figures."""
    _check_options(fps, frames_per_sim_s, width, height)
    if not Path(run_dir).is_dir():
        raise RenderError(f"RUN_DIR {str(run_dir)!r} is not a directory")
    out = Path(out) if out is not None else Path(run_dir) / "mission.mp4"
    if out.exists() and not overwrite:
        raise RenderError(f"{out} exists: pass --overwrite to replace it")
    if not out.parent.is_dir():
        raise RenderError(f"--out {str(out)!r}: its directory does not exist")
    t0 = time.perf_counter()
    replay = load_replay(Path(run_dir))
    if replay.note and progress:
        print(f"render: {replay.note}", file=sys.stderr)
    if frames_per_sim_s is None:
        frames_per_sim_s = fps * DEFAULT_VIDEO_S / max(replay.duration_s, 1e-9)
    times = np.arange(0.0, replay.duration_s + 1e-9, 1.0 / frames_per_sim_s)
    tmp = out.with_name(out.name + ".part")
    try:
        render_s = _write_video(replay, times, tmp, fps, (width, height), progress)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return {
        "out": str(out),
        "frames": len(times),
        "video_s": len(times) / fps,
        "sim_s": replay.duration_s,
        "plans": len(replay.plans),
        "render_s": round(render_s, 2),
        "wall_s": round(time.perf_counter() - t0, 2),
    }


def _write_video(replay: Replay, times, path: Path, fps: float, size, progress: bool) -> float:
    """Pose, render and encode one frame per time of ``times`` into ``path``; returns the
    seconds spent rendering (MuJoCo's scene update and draw, both views)."""
    import imageio_ffmpeg
    import mujoco

    from auvsim.suite.arena import build_arena, show_top_view_groups
    from auvsim.suite.physics import AUVPhysics

    width, height = size
    view_h = height - STRIP_PX
    top_w = int(round(width * TOP_SHARE / 2)) * 2
    zones = replay.cfg.scenario.get("static_zones", None) or ()
    physics = AUVPhysics.from_arena(build_arena(replay.world, zones, top_aspect=top_w / view_h))
    data = physics.data.ptr
    top = mujoco.Renderer(physics.model.ptr, view_h, top_w)
    chase = mujoco.Renderer(physics.model.ptr, view_h, width - top_w)
    top_option = show_top_view_groups(mujoco.MjvOption())
    writer = imageio_ffmpeg.write_frames(
        str(path), (width, height), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
        macro_block_size=1, quality=6, ffmpeg_log_level="error", output_params=["-f", "mp4"],
    )  # fmt: skip
    writer.send(None)
    frame = np.zeros((height, width, 3), np.uint8)
    render_s, t_end = 0.0, max(float(times[-1]), 1e-9)
    bar = _progress_bar(len(times), progress)
    try:
        for t in times:
            k, label = pose_frame(physics, replay, float(t))
            c0 = time.perf_counter()
            top.update_scene(data, camera="top", scene_option=top_option)
            frame[:view_h, :top_w] = top.render()
            chase.update_scene(data, camera="th_b050r/chase")
            frame[:view_h, top_w:] = chase.render()
            render_s += time.perf_counter() - c0
            speed = math.hypot(replay.rows["vg_x"][k], replay.rows["vg_y"][k])
            _strip(frame, f"t {t:6.0f} s   speed {speed:4.2f} m/s   {label}", t / t_end)
            writer.send(frame)
            bar.update(1)
    finally:
        writer.close()  # ends ffmpeg and waits for it: the file is complete
        bar.close()
        top.close()
        chase.close()
    return render_s


def _progress_bar(total: int, show: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", disable=not show, file=sys.stderr)


def _check_options(fps, frames_per_sim_s, width, height) -> None:
    if not (math.isfinite(fps) and 1.0 <= fps <= 120.0):
        raise RenderError(f"--fps must be in [1, 120] frames per second; got {fps}")
    if frames_per_sim_s is not None and not (
        math.isfinite(frames_per_sim_s) and 0.001 <= frames_per_sim_s <= 100.0
    ):
        raise RenderError(f"--frames-per-sim-s must be in [0.001, 100]; got {frames_per_sim_s}")
    for name, v, hi in (("--width", width, 1920), ("--height", height, 1080)):
        if not (isinstance(v, int) and 96 <= v <= hi and v % 2 == 0):
            raise RenderError(f"{name} must be an even number of pixels in [96, {hi}]; got {v}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m auvsim.render", description=__doc__.split("\n")[0])
    ap.add_argument(
        "run_dir", metavar="RUN_DIR", help="a directory written by python -m auvsim.run"
    )
    ap.add_argument("--out", default=None, help="the video file (default RUN_DIR/mission.mp4)")
    ap.add_argument("--fps", type=float, default=30.0, help="video frames per second (30)")
    ap.add_argument("--frames-per-sim-s", type=float, default=None,
                    help="frames per simulated second (default: a 30 s video)")  # fmt: skip
    ap.add_argument("--width", type=int, default=640, help="frame width [px] (640)")
    ap.add_argument("--height", type=int, default=480, help="frame height [px] (480)")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing video")
    ap.add_argument("--quiet", action="store_true", help="no progress bar; print the file only")
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")  # headless, as auvsim.suite
    try:
        stats = render_mission(
            args.run_dir, args.out, fps=args.fps, frames_per_sim_s=args.frames_per_sim_s,
            width=args.width, height=args.height, overwrite=args.overwrite,
            progress=not args.quiet,
        )  # fmt: skip
    except RenderError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(stats["out"] if args.quiet else json.dumps(stats))
    return 0


if __name__ == "__main__":
    sys.exit(main())
