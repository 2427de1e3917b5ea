"""Stage 6: a cell's images on disk -- PNGs a person looks at, the raw float image, a heat map."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from ..errors import LutaoError
from ..files import atomic_path, check_png_complete

HEAT_SCALE = 0.25   # |difference| mapped to the top of the colour map


def save_png(path: Path, img: np.ndarray) -> Path:
    """An AO (H, W) or colour (H, W, 3) image in [0, 1]; row 0 = bottom in memory, files are top-down."""
    a = np.ascontiguousarray(np.clip(np.nan_to_num(img, nan=1.0), 0, 1)[::-1].astype(np.float32))
    if a.ndim == 2:
        a = np.repeat(a[..., None], 3, axis=2)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise LutaoError(f"{path.parent}: cannot create the image folder: {e.strerror}") from None
    buf = oiio.ImageBuf(a)
    with atomic_path(path) as tmp:
        if not buf.write(str(tmp), "uint8"):
            raise LutaoError(f"{path}: OpenImageIO could not write it: {buf.geterror()}")
        check_png_complete(tmp, path)
    return path


def read_pixels(path: Path, keep_uint8: bool = False) -> tuple[np.ndarray, int]:
    """An image file's pixels as written (top row first) and its channel count: float, or uint8
    where the file is 8-bit and `keep_uint8`. OpenImageIO premultiplies a PNG with alpha unless
    told the alpha is unassociated (an image with alpha 0 would read as black): it is read as is."""
    cfg = oiio.ImageSpec()
    cfg.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(str(path), cfg)
    if inp is None:
        raise LutaoError(f"{path}: not a readable image ({oiio.geterror() or 'unknown error'})")
    try:
        spec = inp.spec()
        eight = keep_uint8 and spec.format == oiio.UINT8
        pixels = inp.read_image("uint8" if eight else "float")
    finally:
        inp.close()
    if pixels is None:
        raise LutaoError(f"{path}: its pixels could not be read")
    return np.asarray(pixels), int(spec.nchannels)


def heat(diff: np.ndarray, scale: float = HEAT_SCALE) -> np.ndarray:
    """|difference| (H, W) as an inferno colour map, NaN at the top."""
    from matplotlib import colormaps
    return colormaps["inferno"](np.clip(np.nan_to_num(diff, nan=1.0) / scale, 0, 1))[..., :3]


def image_digest(img: np.ndarray) -> str:
    return hashlib.sha256(img.astype(np.float32).tobytes()).hexdigest()


# Each image of a cell, by the name the record gives it, and its file's suffix.
SUFFIXES = {"gpu": ".gpu.png", "reference": ".ref.png", "diff": ".diff.png", "original": ".orig.png",
            "original_twin": ".orig-twin.png", "blurred": ".blur.png", "original_blurred": ".orig-blur.png",
            "ground_truth": ".gt.png"}


def save_cell_images(out: Path, cell_id: str, images: dict[str, np.ndarray]) -> dict[str, str]:
    """Every image of one cell under out/images/ (names from SUFFIXES), and the GPU image as .npy;
    returns the paths relative to out."""
    base = out / "images"
    saved = {k: str(save_png(base / (cell_id + SUFFIXES[k]), img).relative_to(out)) for k, img in images.items()}
    npy = base / (cell_id + ".gpu.npy")
    try:
        np.save(npy, images["gpu"].astype(np.float32))
    except OSError as e:
        raise LutaoError(f"{npy}: cannot write it: {e.strerror}") from None
    return saved
