"""The top and side view animation: size, length, frames that follow the run, GIF and MP4."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from aeroguide.params import Scenario
from aeroguide.plots.anim import (
    FPS,
    Track,
    animation_frames,
    animation_writers,
    default_frames,
    mp4_available,
    write_animation,
)
from aeroguide.sim import simulate


@pytest.fixture(scope="module")
def track():
    # Starts slack (robot 1 m above the human, rest length 1.5 m) and then pulls taut.
    s = Scenario().with_updates({"sim.duration": 12.0, "initial.p_r": [0.0, 0.0, 1.0]})
    return Track.from_result(simulate(s))


def test_gif_is_readable_and_covers_the_whole_run(track):
    buf = io.BytesIO()
    write_animation([track], buf)
    gif = Image.open(io.BytesIO(buf.getvalue()))
    assert gif.n_frames == default_frames(12.0) == 24
    assert gif.size[0] >= 800 and gif.size[0] % 16 == 0 and gif.size[1] % 16 == 0
    assert gif.info["duration"] == round(1000 / FPS)


def test_frames_follow_the_run(track):
    frames = list(animation_frames([track], n_frames=3))
    assert len(frames) == 3 and frames[0].dtype == np.uint8
    assert not np.array_equal(frames[0], frames[-1])  # the clock, the human, the cable moved
    # Slack at t = 0: the cable is drawn grey (0.55 → 140) instead of a tension colour.
    grey = np.all(np.abs(frames[0].astype(int) - 140) <= 2, axis=-1).sum()
    assert grey > np.all(np.abs(frames[-1].astype(int) - 140) <= 2, axis=-1).sum()


def test_two_runs_side_by_side(track):
    frame = next(animation_frames([track, track], n_frames=1, width_px=1000))
    assert frame.shape[1] == 1008  # rounded up to a multiple of 16
    assert frame.shape[0] > next(animation_frames([track], n_frames=1, width_px=1000)).shape[0]


@pytest.mark.parametrize(("kwargs", "match"), [({"n_frames": 0}, "n_frames = 0"),
                                               ({"width_px": 640}, "width_px = 640")])  # fmt: skip
def test_bad_sizes_are_refused(track, kwargs, match):
    with pytest.raises(ValueError, match=match):
        next(animation_frames([track], **kwargs))
    with pytest.raises(ValueError, match="at least one run"):
        next(animation_frames([]))


@pytest.mark.skipif(not mp4_available(), reason="imageio-ffmpeg not installed")
def test_mp4_is_written_from_the_same_frames(track):
    writers = animation_writers([track])
    assert set(writers) == {"animation", "animation_mp4"}
    gif, mp4 = io.BytesIO(), io.BytesIO()
    writers["animation_mp4"](mp4)
    writers["animation"](gif)  # rendered once, on first use
    assert mp4.getvalue()[4:8] == b"ftyp" and gif.getvalue()[:6] == b"GIF89a"
    import tempfile
    from pathlib import Path

    import imageio_ffmpeg

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "a.mp4"
        path.write_bytes(mp4.getvalue())
        reader = imageio_ffmpeg.read_frames(str(path))
        meta = next(reader)
        n = sum(1 for _ in reader)
    assert n == default_frames(12.0) and meta["size"][0] >= 800
