"""``python -m auvsim.render RUN_DIR`` (issue 26): the replay's poses, the video, bad input."""

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("dm_control")
imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")

import auvsim.suite  # noqa: E402, F401  (MUJOCO_GL defaults to egl)
from auvsim import render  # noqa: E402
from auvsim.suite.arena import build_arena  # noqa: E402
from auvsim.suite.physics import AUVPhysics  # noqa: E402


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A short dynamic_obstacles run with its recording (the plans come from it)."""
    d = tmp_path_factory.mktemp("render") / "run"
    cmd = [
        sys.executable, "-m", "auvsim.run", "scenario=dynamic_obstacles", "planner=fcp",
        "seed=2", "mission.max_time_s=80", "mission.presense_s=20", f"hydra.run.dir={d}",
        "quiet=true",
    ]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return d


def test_a_frame_poses_the_hull_at_the_trajectory_row_of_its_time(run_dir):
    replay = render.load_replay(run_dir)
    physics = AUVPhysics.from_arena(build_arena(replay.world))
    rows = replay.rows
    for k in (0, 1, 7, 150, len(rows["t_s"]) - 1):
        for t in (rows["t_s"][k], rows["t_s"][k] + 0.04):  # at the row, and just after it
            used, _ = render.pose_frame(physics, replay, float(t))
            assert used == k
            np.testing.assert_array_equal(physics.hull_position(), [rows["x"][k], rows["y"][k]])
            assert physics.speed_over_ground() == pytest.approx(
                np.hypot(rows["vg_x"][k], rows["vg_y"][k])
            )
            ob = replay.world.obstacle_states(float(t))
            np.testing.assert_allclose(physics.named.data.mocap_pos["obstacle_0"][:2], ob[0, :2])


def test_the_plan_in_force_is_the_latest_logged_one(run_dir):
    replay = render.load_replay(run_dir)
    assert replay.plans and replay.plans[0][0] == 0.0  # the departure plan, from the recording
    np.testing.assert_allclose(replay.plans[0][1][0], replay.world.start, atol=1e-3)
    times = [p[0] for p in replay.plans]
    assert times == sorted(times)
    for i, (t, path, _) in enumerate(replay.plans):
        later = replay.plans[i + 1][0] if i + 1 < len(replay.plans) else np.inf
        if later > t:
            assert (
                replay.plan_at(t)[0] is path
                and replay.plan_at(0.5 * (t + min(later, 1e4)))[0] is path
            )
    assert replay.plan_at(-1.0) is None


def test_the_video_has_the_frames_size_and_overlay_asked_for(run_dir):
    out = run_dir / "small.mp4"
    stats = render.render_mission(
        run_dir, out, fps=10, frames_per_sim_s=0.25, width=192, height=128, progress=False
    )
    replay = render.load_replay(run_dir)
    expected = int(np.floor(replay.duration_s * 0.25 + 1e-9)) + 1
    assert stats["frames"] == expected
    n, secs = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert n == expected and secs == pytest.approx(expected / 10, abs=0.11)
    # Decoded by the same ffmpeg binary (imageio_ffmpeg.read_frames leaves its pipes open).
    raw = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(out), "-f", "rawvideo",
         "-pix_fmt", "rgb24", "-"],
        check=True, capture_output=True,
    ).stdout  # fmt: skip
    frames = np.frombuffer(raw, np.uint8).reshape(-1, 128, 192, 3)
    assert len(frames) == expected
    # The progress bar (yellow) grows along the strip: empty at the first frame, full at the last.
    bar_row = 128 - render.STRIP_PX + 22

    def bar(frame):
        row = frame[bar_row, :, :].astype(int)
        return int(((row[:, 0] > 180) & (row[:, 1] > 140) & (row[:, 2] < 120)).sum())

    assert bar(frames[0]) < 5 and bar(frames[-1]) > 150
    assert not list(run_dir.glob("*.part"))


def test_bad_input_is_one_line_and_status_2(run_dir, tmp_path, capsys):
    cases = [
        ([str(tmp_path / "nowhere")], "not a directory"),
        ([str(tmp_path)], "config.yaml is missing"),
        ([str(run_dir), "--width", "101"], "--width must be an even number"),
        ([str(run_dir), "--fps", "0"], "--fps must be in [1, 120]"),
        ([str(run_dir), "--frames-per-sim-s", "nan"], "--frames-per-sim-s must be in"),
    ]
    for argv, message in cases:
        assert render.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: ") and message in err and "\n" not in err, err
    (run_dir / "taken.mp4").write_bytes(b"keep me")
    assert render.main([str(run_dir), "--out", str(run_dir / "taken.mp4")]) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (run_dir / "taken.mp4").read_bytes() == b"keep me"
