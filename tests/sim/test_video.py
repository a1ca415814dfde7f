"""Camera frames recorded to mp4 and read back."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from dlgp_sim.simulation import Simulation
from dlgp_sim.video import VideoRecorder
from support.problems import problem_of


def test_recorded_frames_play_back(tmp_path: Path) -> None:
    sim = Simulation(problem_of("fig3"))
    path = tmp_path / "run" / "camera.mp4"
    frames = []
    with VideoRecorder(path, sim.camera.width, sim.camera.height, fps=30.0) as video:
        for _ in range(15):
            sim.step(33)
            frames.append(sim.render())
            video.write(frames[-1])
        with pytest.raises(ValueError):
            video.write(np.zeros((10, 10, 3), np.uint8))
    sim.close()
    assert video.frames == 15
    played = list(iio.imiter(path))
    assert len(played) == 15 and played[0].shape == (480, 640, 3)
    assert np.abs(played[-1].astype(float) - frames[-1]).mean() < 6.0, "lossy but the same picture"
    with pytest.raises(RuntimeError):
        video.write(frames[0])
