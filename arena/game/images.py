"""Image files: camera frames read and written as RGB ``uint8`` arrays, with a size
limit read from the file's header before anything is decoded."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

#: the image files :func:`save_png` writes, by extension
IMAGE_SUFFIXES = (".png", ".bmp", ".jpg", ".jpeg", ".tif", ".tiff")


def read_rgb(path: str | Path) -> np.ndarray:
    """A small image file (a sprite) as RGB ``uint8``, rows top-down as the file shows
    them; a missing or unreadable file is an error naming it. (Camera frames go through
    :func:`load_png`, which checks their size first.)"""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such image file")
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"{path}: not a readable image")
    return np.ascontiguousarray(img[:, :, ::-1])


def save_png(frame: np.ndarray, path: str) -> None:
    """Write an RGB frame as an image file (PNG, or another format its extension names)."""
    suffix = Path(str(path)).suffix.lower()
    if suffix not in IMAGE_SUFFIXES:
        raise ValueError(
            f"cannot write an image to {path}: unknown extension {suffix or '(none)'!r}; "
            f"allowed: {', '.join(IMAGE_SUFFIXES)}"
        )
    if not cv2.imwrite(str(path), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")


def _header_size(path: Path) -> tuple[int, int]:
    """An image file's width and height from its header alone (Pillow reads no pixels to
    open it); ``(0, 0)`` when Pillow cannot tell, and OpenCV decides."""
    from PIL import Image

    guard, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # the size is all we ask
    try:
        with Image.open(path) as im:
            return im.size
    except (OSError, ValueError):
        return 0, 0
    finally:
        Image.MAX_IMAGE_PIXELS = guard


def png_bytes(frame: np.ndarray) -> bytes:
    """An RGB frame encoded as PNG, for writing whole elsewhere."""
    ok, data = cv2.imencode(".png", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("could not encode the frame as PNG")
    return data.tobytes()


#: the largest image :func:`load_png` reads, in pixels (a camera frame has 307,200); its
#: size is read from the file's header first, so a small file that claims a huge image is
#: refused before anything is decoded
MAX_PIXELS = 50_000_000


def load_png(path: str, max_pixels: int | None = None) -> np.ndarray:
    """Read an image file as an RGB ``uint8`` frame, refusing one over ``max_pixels``
    (default :data:`MAX_PIXELS`) from its header, before decoding it."""
    where = Path(str(path))
    if where.is_dir():
        raise ValueError(f"could not read an image from {path}: it is a folder, not a file")
    if not where.is_file():  # (OpenCV would print a warning of its own first)
        raise ValueError(f"could not read an image from {path}: no such file")
    limit = MAX_PIXELS if max_pixels is None else int(max_pixels)
    w, h = _header_size(where)
    if w * h > limit:
        raise ValueError(
            f"{path}: {w} x {h} pixels ({w * h / 1e6:.1f} megapixels) is over the limit of "
            f"{limit:,} pixels; a camera frame is 640 x 480 (raise max_pixels, or "
            "--max-pixels, to read it anyway)"
        )
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise ValueError(f"could not read an image from {path}")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
