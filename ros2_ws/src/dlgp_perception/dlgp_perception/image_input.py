"""Camera images from their raw fields (those of ``sensor_msgs/Image``) to a checked grey uint8 array.

Anything that is not a well-formed image of the expected size in a supported encoding raises
:class:`ImageError` with the reason, so that the node can log it and drop the frame.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Supported encodings and their channel counts (8 bits per channel).
ENCODINGS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}


class ImageError(ValueError):
    """A frame that cannot be used (bad encoding, size, stride or data length)."""


def decode_image(
    width: int,
    height: int,
    encoding: str,
    step: int,
    data: bytes | bytearray | memoryview | np.ndarray,
    expected_size: tuple[int, int] | None = None,
) -> np.ndarray:
    """The grey image (height x width uint8) of a raw frame; ``expected_size`` is (width, height) in px."""
    if encoding not in ENCODINGS:
        raise ImageError(f"unsupported encoding {encoding!r} (supported: {sorted(ENCODINGS)})")
    if width <= 0 or height <= 0:
        raise ImageError(f"empty image {width}x{height}")
    if expected_size is not None and (width, height) != tuple(expected_size):
        raise ImageError(f"image is {width}x{height}, camera_info says {expected_size[0]}x{expected_size[1]}")
    channels = ENCODINGS[encoding]
    if step < width * channels:
        raise ImageError(f"step {step} is shorter than a row of {width} x {channels} bytes")
    buf = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data.reshape(-1)
    if buf.dtype != np.uint8:
        raise ImageError(f"image data must be bytes, got {buf.dtype}")
    if buf.size != step * height:
        raise ImageError(f"image data has {buf.size} bytes, expected step {step} x height {height}")
    rows = buf.reshape(height, step)[:, : width * channels]
    if channels == 1:
        return np.ascontiguousarray(rows)
    pixels = rows.reshape(height, width, channels)
    codes = {
        "rgb8": cv2.COLOR_RGB2GRAY,
        "bgr8": cv2.COLOR_BGR2GRAY,
        "rgba8": cv2.COLOR_RGBA2GRAY,
        "bgra8": cv2.COLOR_BGRA2GRAY,
    }
    return np.asarray(cv2.cvtColor(np.ascontiguousarray(pixels), codes[encoding]), dtype=np.uint8)


def is_blank(grey: np.ndarray, min_std: float = 2.0) -> bool:
    """True for an image without structure (uniform black, white or grey; std below ``min_std``)."""
    return float(grey.std()) < min_std
