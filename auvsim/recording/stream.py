"""Opening the Rerun stream of one mission: the file first, a live viewer when one listens.

Each recorder owns a dedicated :class:`rerun.RecordingStream` (never Rerun's global one),
so several missions in one process (experiments, tests) never mix their data. Only the
simulated clock is kept: the stream logs no wall-clock or tick timelines.
"""

from __future__ import annotations

import pathlib
import sys
import uuid

from auvsim.recording.entities import SPATIAL_ROOTS


def open_stream(rr, path: pathlib.Path | None, recording_name: str, spawn_viewer: bool):
    """A stream writing to ``path`` (if any) and to a live viewer (if wanted and one listens).

    ``rr`` is the Rerun module (imported by the caller, so that importing this module stays
    cheap). Returns ``(stream, live, viewer_message)``: ``stream`` is None when there is
    nowhere to write (a viewer was wanted, none could show, and there is no file);
    ``live`` says whether a viewer takes the stream, ``viewer_message`` is the viewer's
    one-line answer ("" when none was asked for).
    """
    # Every chunk costs about 1 kB of Arrow schema in the file, so when nobody watches
    # live the batcher may hold rows for longer and merge more of them per chunk.
    batcher = (
        rr.ChunkBatcherConfig.DEFAULT()
        if spawn_viewer
        else rr.ChunkBatcherConfig(flush_tick=10.0, flush_num_bytes=8 << 20)
    )
    rec = rr.RecordingStream("auvsim", recording_id=uuid.uuid4(), batcher_config=batcher)
    # Only the simulated clock matters; wall-clock timelines would just add bytes.
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    # The file first: it is the product. The live stream is added only when a viewer
    # listens (auvsim.recording.viewer); otherwise one line says why and the file is all there is.
    sinks = []
    live, message = False, ""
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        sinks.append(rr.FileSink(str(path)))
    if spawn_viewer:
        from auvsim.recording.viewer import open_live_viewer

        url, message = open_live_viewer()
        if url is None:
            where = f"; the recording still goes to {path}" if path else ""
            print(f"{message}{where}", file=sys.stderr, flush=True)
        else:
            sinks.append(rr.GrpcSink(url))
            live = True
    if not sinks:  # viewer wanted, none available, and no file: recording is off
        return None, live, message
    rec.set_sinks(*sinks)
    rec.send_recording_name(recording_name)
    # Rerun draws 2-D views with y down; this mirror makes the map north-up (see entities).
    for root in SPATIAL_ROOTS:
        rec.log(root, rr.Transform3D(scale=(1.0, -1.0, 1.0)), static=True)
    return rec, live, message
