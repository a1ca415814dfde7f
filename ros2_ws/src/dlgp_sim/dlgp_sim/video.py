"""Recording camera frames to an mp4 file (H.264 through imageio-ffmpeg's bundled ffmpeg)."""

from __future__ import annotations

import os
from collections.abc import Generator
from pathlib import Path
from types import TracebackType
from typing import Any

import imageio_ffmpeg
import numpy as np
from numpy.typing import NDArray


class VideoRecorder:
    """Write ``height x width x 3`` RGB uint8 frames at ``fps`` (frames per second of sim time) to ``path``.

    The file is complete only after :meth:`close` (also called when used as a context manager).
    """

    def __init__(self, path: str | os.PathLike[str], width: int, height: int, fps: float = 30.0) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.size = (width, height)
        self.frames = 0
        self._writer: Generator[Any, Any, None] | None = imageio_ffmpeg.write_frames(
            str(self.path),
            self.size,
            fps=fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=7,
            macro_block_size=8,
            ffmpeg_log_level="error",
            output_params=["-preset", "veryfast"],
        )
        self._writer.send(None)

    def write(self, frame: NDArray[np.uint8]) -> None:
        """Append one frame (must have the recorder's size)."""
        if self._writer is None:
            raise RuntimeError(f"video {self.path} is closed")
        if frame.shape != (self.size[1], self.size[0], 3) or frame.dtype != np.uint8:
            raise ValueError(
                f"frame {frame.shape} {frame.dtype} does not match {self.size[1]}x{self.size[0]}x3 uint8"
            )
        self._writer.send(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        """Finish the file (idempotent)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()
