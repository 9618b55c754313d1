"""Animations of a trial: real GIF and MP4 files, damage marked, nothing half-written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from snakebot.analysis import animation
from snakebot.analysis.animation import (
    DAMAGED_COLOR,
    SEGMENT_COLOR,
    ffmpeg_path,
    frame_steps,
    render_animation,
)
from snakebot.errors import MediaError


def render(rec, physics, path: Path, **kwargs):
    return render_animation(
        rec.trajectory, dt=physics.control_dt, radius=physics.radius, path=path, **kwargs
    )


def frame_rgb(path: Path, index: int = 0) -> np.ndarray:
    with Image.open(path) as image:
        image.seek(index)
        return np.asarray(image.convert("RGB")).astype(int)


def pixels_of(rgb: np.ndarray, color: str, tolerance: int = 30) -> int:
    """How many pixels are within ``tolerance`` (per channel) of ``color``."""
    target = np.array([round(255 * c) for c in to_rgb(color)])
    return int(np.all(np.abs(rgb - target) <= tolerance, axis=-1).sum())


def only_files(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


def mp4_boxes(data: bytes) -> dict[bytes, bytes]:
    """The top-level boxes of an MP4 file (type -> content), checking that they tile it."""
    boxes, offset = {}, 0
    while offset < len(data):
        size = int.from_bytes(data[offset : offset + 4], "big")
        kind = data[offset + 4 : offset + 8]
        if size == 1:
            size = int.from_bytes(data[offset + 8 : offset + 16], "big")
        elif size == 0:
            size = len(data) - offset
        assert size >= 8, f"box {kind!r} at {offset} has size {size}"
        boxes[kind] = data[offset : offset + size]
        offset += size
    assert offset == len(data)  # the boxes cover the file exactly: nothing truncated
    return boxes


@pytest.mark.parametrize("steps, most", [(61, 120), (181, 120), (181, 1), (7, 7), (100, 33)])
def test_frame_steps_are_even_and_keep_both_ends(steps, most):
    shown = frame_steps(steps, most)
    assert shown.size == min(steps, most)
    assert shown[0] == 0
    if shown.size > 1:
        assert shown[-1] == steps - 1
        gaps = np.diff(shown)
        assert gaps.min() >= 1 and gaps.max() - gaps.min() <= 1


def test_gif_has_the_reported_frames_and_size(tmp_path, smoke_reference_recording, smoke_physics):
    rec = smoke_reference_recording
    steps = rec.trajectory.shape[0]  # 61: fewer than max_frames, so every step is a frame
    info = render(
        rec,
        smoke_physics,
        tmp_path / "gait.gif",
        ground_contacts=rec.ground_contacts,
        title="reference",
    )
    assert info.frames == steps and info.fps == 20
    with Image.open(info.path) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == info.frames
        assert gif.size == (info.width, info.height)
        assert gif.info["duration"] == 50  # 20 fps
    assert info.width % 2 == 0 and info.height % 2 == 0
    assert only_files(tmp_path) == ["gait.gif"]  # no temporary file left

    fewer = render(rec, smoke_physics, tmp_path / "fewer.gif", max_frames=12, fps=10)
    with Image.open(fewer.path) as gif:
        assert fewer.frames == gif.n_frames == 12


def test_damaged_segments_are_drawn_in_the_damage_colour(
    tmp_path, smoke_reference_recording, smoke_physics
):
    rec = smoke_reference_recording
    healthy = render(rec, smoke_physics, tmp_path / "healthy.gif", max_frames=2)
    damaged = render(rec, smoke_physics, tmp_path / "damaged.gif", max_frames=2, damaged=(3, 7))
    assert pixels_of(frame_rgb(healthy.path), DAMAGED_COLOR) == 0
    red = pixels_of(frame_rgb(damaged.path), DAMAGED_COLOR)
    # two segments in two views plus the legend's marker: well over a few stray pixels
    assert red > 200
    assert pixels_of(frame_rgb(healthy.path), SEGMENT_COLOR) > pixels_of(
        frame_rgb(damaged.path), SEGMENT_COLOR
    )


def test_ground_contacts_fill_the_segments(tmp_path, smoke_reference_recording, smoke_physics):
    rec = smoke_reference_recording
    down = np.ones_like(rec.ground_contacts)
    filled = render(rec, smoke_physics, tmp_path / "down.gif", max_frames=1, ground_contacts=down)
    hollow = render(rec, smoke_physics, tmp_path / "up.gif", max_frames=1, ground_contacts=~down)
    blue_filled = pixels_of(frame_rgb(filled.path), SEGMENT_COLOR)
    blue_hollow = pixels_of(frame_rgb(hollow.path), SEGMENT_COLOR)
    assert blue_filled > 2 * blue_hollow > 0


@pytest.mark.skipif(ffmpeg_path() is None, reason="no ffmpeg (apt-get install ffmpeg)")
def test_mp4_is_a_complete_h264_movie(tmp_path, smoke_reference_recording, smoke_physics):
    rec = smoke_reference_recording
    info = render(rec, smoke_physics, tmp_path / "gait.mp4", max_frames=30)
    data = info.path.read_bytes()
    assert data[4:8] == b"ftyp"
    boxes = mp4_boxes(data)
    assert {b"ftyp", b"moov", b"mdat"} <= set(boxes)
    moov = boxes[b"moov"]
    stsz = moov.index(b"stsz")  # the sample-size table: one sample per frame
    assert int.from_bytes(moov[stsz + 12 : stsz + 16], "big") == info.frames == 30
    avc1 = moov.index(b"avc1")  # the H.264 sample entry holds the frame size
    width = int.from_bytes(moov[avc1 + 28 : avc1 + 30], "big")
    height = int.from_bytes(moov[avc1 + 30 : avc1 + 32], "big")
    assert (width, height) == (info.width, info.height)
    assert only_files(tmp_path) == ["gait.mp4"]


def test_mp4_without_ffmpeg_is_a_media_error(
    tmp_path, monkeypatch, smoke_reference_recording, smoke_physics
):
    monkeypatch.setattr(animation, "ffmpeg_path", lambda: None)
    with pytest.raises(MediaError, match="ffmpeg") as caught:
        render(smoke_reference_recording, smoke_physics, tmp_path / "gait.mp4")
    assert "apt-get install ffmpeg" in str(caught.value) and ".gif" in str(caught.value)
    assert only_files(tmp_path) == []


@pytest.mark.parametrize("name", ["gait.avi", "gait", "gait.png"])
def test_unknown_suffix_is_a_media_error(tmp_path, name, smoke_reference_recording, smoke_physics):
    with pytest.raises(MediaError, match="cannot write an animation"):
        render(smoke_reference_recording, smoke_physics, tmp_path / name)
    assert only_files(tmp_path) == []


def test_a_failure_while_rendering_leaves_nothing(
    tmp_path, monkeypatch, smoke_reference_recording, smoke_physics
):
    calls = []

    def broken_grab(self, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("disk on fire")

    monkeypatch.setattr(animation._SharedPaletteGifWriter, "grab_frame", broken_grab)
    (tmp_path / "gait.gif").write_bytes(b"the old animation")
    with pytest.raises(RuntimeError, match="disk on fire"):
        render(smoke_reference_recording, smoke_physics, tmp_path / "gait.gif")
    assert only_files(tmp_path) == ["gait.gif"]
    assert (tmp_path / "gait.gif").read_bytes() == b"the old animation"  # untouched


def test_ffmpeg_path_prefers_the_system_one(monkeypatch):
    monkeypatch.setattr(animation.shutil, "which", lambda name: f"/opt/bin/{name}")
    assert ffmpeg_path() == "/opt/bin/ffmpeg"
    monkeypatch.setattr(animation.shutil, "which", lambda name: None)
    found = ffmpeg_path()
    pytest.importorskip("imageio_ffmpeg")
    assert found is not None and Path(found).is_file()


def test_input_checks(tmp_path, smoke_reference_recording, smoke_physics):
    rec = smoke_reference_recording
    with pytest.raises(ValueError, match="trajectory"):
        render_animation(rec.trajectory[:, :, :2], dt=0.05, radius=0.05, path=tmp_path / "a.gif")
    with pytest.raises(ValueError, match="ground_contacts"):
        render(rec, smoke_physics, tmp_path / "a.gif", ground_contacts=rec.ground_contacts[1:])
    with pytest.raises(ValueError, match="damaged segment 15"):
        render(rec, smoke_physics, tmp_path / "a.gif", damaged=(15,))
    with pytest.raises(ValueError, match="max_frames"):
        render(rec, smoke_physics, tmp_path / "a.gif", max_frames=0)
    assert only_files(tmp_path) == []


def test_a_still_body_still_gets_every_frame(tmp_path, smoke_reference_recording):
    # Pillow merges identical GIF frames: only the clock tells these frames apart
    still = np.repeat(smoke_reference_recording.trajectory[:1], 40, axis=0)
    info = render_animation(still, dt=0.001, radius=0.05, path=tmp_path / "still.gif")
    with Image.open(info.path) as gif:
        assert gif.n_frames == info.frames == 40


def test_an_unwritable_place_is_a_media_error(tmp_path, smoke_reference_recording, smoke_physics):
    (tmp_path / "a-file").write_text("not a directory")
    with pytest.raises(MediaError, match="cannot write"):
        render(smoke_reference_recording, smoke_physics, tmp_path / "a-file" / "gait.gif")
    (tmp_path / "dir.gif").mkdir()
    with pytest.raises(MediaError, match="is a directory"):
        render(smoke_reference_recording, smoke_physics, tmp_path / "dir.gif")
    assert only_files(tmp_path) == ["a-file", "dir.gif"]
