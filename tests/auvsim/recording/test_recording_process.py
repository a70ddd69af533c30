"""The recorder in a child process (auvsim/recording/process.py): the same file as in
process, errors that come back as one line, and a dead child that hangs nothing."""

import subprocess
import sys

import numpy as np

from auvsim.recording import (
    ENTITY_PATHS,
    MissionRecorder,
    RecorderProcess,
    entity_paths,
    read_entity_rows,
    read_trajectory,
)
from planner.chart.grid import Chart


def _log_a_mission(rec) -> None:
    """The calls a mission makes, in its order (setup, vehicle rows, a plan, events)."""
    water = np.ones((20, 30), bool)
    water[5:9, 10:14] = False
    rec.log_setup(Chart(water, (0.0, 0.0), 5.0), (5.0, 5.0), (140.0, 90.0))
    t = np.arange(0.0, 30.0, 0.1)
    xy = np.stack((5.0 + t, 5.0 + 0.5 * t), -1)
    for k in range(0, len(t), 10):
        sl = slice(k, k + 10)
        rec.log_vehicle(t[sl], xy[sl], np.full(10, 0.46), np.ones(10), np.zeros(10), t[sl] * 9.0)
    rec.log_plan(0.0, 0, xy[::30], "departure", 200.0)
    rec.log_planning_time(0.0, 0.12)
    rec.log_event(12.0, "collision with obstacle 0", "WARN")


def test_the_child_writes_the_file_the_recorder_writes_in_process(tmp_path):
    inproc = tmp_path / "inproc.rrd"
    child = tmp_path / "child.rrd"
    with MissionRecorder(inproc, recording_name="t") as rec:
        _log_a_mission(rec)
    proc = RecorderProcess(child, recording_name="t")
    _log_a_mission(proc)
    proc.close()
    assert proc.error is None
    assert entity_paths(child) == entity_paths(inproc)
    np.testing.assert_array_equal(read_trajectory(child), read_trajectory(inproc))
    for entity, component in ((ENTITY_PATHS["events"], "TextLog:text"),):
        assert (
            read_entity_rows(child, entity, component)[1]
            == read_entity_rows(inproc, entity, component)[1]
        )


def test_an_error_in_the_child_comes_back_as_one_line_and_the_file_keeps_its_rows(tmp_path, capsys):
    path = tmp_path / "r.rrd"
    proc = RecorderProcess(path)
    _log_a_mission(proc)
    proc.log_event(13.0, "text", "LOUD")  # not a Rerun level: MissionRecorder raises
    proc.log_event(14.0, "after the error", "INFO")
    proc.close()
    assert proc.error.startswith("recorder log_event: ValueError: log_event level must be")
    assert "recording: recorder log_event" in capsys.readouterr().err
    assert len(read_trajectory(path)) == 300  # what came before the error is in the file
    texts = read_entity_rows(path, ENTITY_PATHS["events"], "TextLog:text")[1]
    assert all("after the error" not in str(x) for x in texts)


def test_a_child_that_dies_is_reported_and_nothing_waits_for_it(tmp_path):
    proc = RecorderProcess(tmp_path / "r.rrd")
    proc._proc.kill()
    proc._proc.wait()
    for _ in range(50):  # the sender notices at a write, or close() at the end
        _log_a_mission(proc)
    proc.close(timeout_s=10.0)
    assert proc.error is not None and "ended" in proc.error
    assert proc.close() is None  # idempotent


def test_a_script_without_a_main_guard_can_record(tmp_path):
    """The child is ``python -c``, not multiprocessing: a caller's script (here read from
    stdin, which multiprocessing's spawn cannot re-import) is never run again."""
    code = (
        "from auvsim.recording import RecorderProcess\n"
        f"r = RecorderProcess({str(tmp_path / 'r.rrd')!r})\n"
        "r.log_event(1.0, 'hello', 'INFO')\n"
        "r.close()\n"
        "print('error', r.error)\n"
    )
    out = subprocess.run([sys.executable, "-"], input=code, capture_output=True, text=True,
                         timeout=120, check=True)  # fmt: skip
    assert out.stdout.strip() == "error None"
    assert (tmp_path / "r.rrd").stat().st_size > 0


def test_a_misspelt_call_fails_here_not_in_the_child(tmp_path):
    import pytest

    proc = RecorderProcess(tmp_path / "r.rrd")
    with pytest.raises(AttributeError, match="log_vehicles"):
        proc.log_vehicles(0.0)
    proc.close()
    assert proc.error is None
