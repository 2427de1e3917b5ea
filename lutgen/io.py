"""LUT files through OpenImageIO: PNG for 8-bit formats, 16-bit TIFF for rgb5a1, EXR for half/float.

The file holds the format's stored values (sRGB-encoded bytes for srgb8a8), flipped so that row 0
of the file is the top (as a viewer shows the paper's figure 5), with metadata naming the encoding,
kernel, noise seed and format. Alpha is written and read as unassociated: OpenImageIO's PNG reader
otherwise premultiplies RGB by alpha, which wipes out a paper LUT whose alpha is code/256.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from .bake import ENCODINGS
from .errors import LutgenError
from .storage import FORMATS, from_storage, to_storage

FILE_TYPE = {"rgba8": ("png", "uint8"), "srgb8a8": ("png", "uint8"), "rgba4": ("png", "uint8"),
             "rgb5a1": ("tif", "uint16"), "rgba16f": ("exr", "half"), "rgba32f": ("exr", "float")}


@dataclass
class LutImage:
    """A LUT read back from a file: the values a shader samples, its storage format and its metadata."""
    lut: np.ndarray                # float32 (H, W*n, 4), row 0 = bottom: what the shader samples
    fmt: str
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def stored(self) -> np.ndarray:
        """The format's stored values (see `lutgen.to_storage`)."""
        return to_storage(self.lut, self.fmt)


def suffix_for(fmt: str) -> str:
    """The file extension `write` uses for a storage format: .png, .tif or .exr."""
    return "." + FILE_TYPE[fmt][0]


def _expand(stored: np.ndarray, fmt: str) -> np.ndarray:
    f = FORMATS[fmt]
    if f.is_float:
        return stored
    _ext, dt = FILE_TYPE[fmt]
    full = 255 if dt == "uint8" else 65535
    return np.floor(stored / f.max_values * full + 0.5).astype(np.uint8 if dt == "uint8" else np.uint16)


def _snap(pixels: np.ndarray, fmt: str) -> np.ndarray:
    f = FORMATS[fmt]
    if f.is_float:
        return pixels
    full = 255.0 if pixels.dtype == np.uint8 else 65535.0
    return np.floor(pixels / full * f.max_values + 0.5).astype(np.uint16)


def write(path: str | Path, lut: np.ndarray, fmt: str, meta: dict[str, object] | None = None) -> Path:
    """Store `lut` (float (H, W*n, 4), row 0 = bottom) in format `fmt` at `path`, atomically.

    The extension must be the format's (`suffix_for`); `meta` (encoding, seed, sizes) goes into the
    file's ImageDescription with the format. Returns the path; raises LutgenError when it cannot.
    """
    path = Path(path)
    if fmt not in FILE_TYPE:
        raise LutgenError(f"unknown storage format {fmt!r}; valid formats: {', '.join(FILE_TYPE)}")
    ext, dt = FILE_TYPE[fmt]
    if path.suffix.lower().lstrip(".") not in (ext, "tiff" if ext == "tif" else ext):
        raise LutgenError(f"{path}: format {fmt} is written as .{ext}, not {path.suffix or '(no suffix)'}")
    stored = to_storage(lut, fmt)
    pixels = np.ascontiguousarray(_expand(stored, fmt)[::-1])
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, dt)
    spec.attribute("oiio:UnassociatedAlpha", 1)
    if FORMATS[fmt].srgb:
        spec.attribute("oiio:ColorSpace", "sRGB")
    else:
        spec.attribute("oiio:ColorSpace", "Linear" if FORMATS[fmt].is_float else "Raw")
    meta = dict(meta or {}) | {"format": fmt}
    # ImageDescription is kept by PNG, TIFF and EXR alike (TIFF drops unknown attributes).
    spec.attribute("ImageDescription", json.dumps({"lutao": meta}, sort_keys=True))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp" + path.suffix)
    out = oiio.ImageOutput.create(str(tmp))
    if out is None or not out.open(str(tmp), spec) or not out.write_image(pixels) or not out.close():
        why = (out.geterror() if out is not None else "") or oiio.geterror() or "check the folder exists and is writable"
        raise LutgenError(f"{path}: OpenImageIO could not write it: {why}")
    tmp.replace(path)
    return path


def read(path: str | Path) -> LutImage:
    """Read a LUT written by `write`: what the GPU samples from it (float32, row 0 = bottom).

    Checks the metadata (format, encoding, sizes) and the values; raises LutgenError naming the file.
    """
    path = Path(path)
    cfg = oiio.ImageSpec()
    cfg.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(str(path), cfg)
    if inp is None:
        raise LutgenError(f"{path}: not a readable image ({oiio.geterror() or 'unknown error'})")
    try:
        spec = inp.spec()
        desc = spec.getattribute("ImageDescription")
        try:
            meta = json.loads(desc)["lutao"] if desc else {}
            if not isinstance(meta, dict):
                raise TypeError
        except (TypeError, KeyError, json.JSONDecodeError):
            raise LutgenError(f"{path}: its ImageDescription is not lutgen metadata: {desc!r:.80}") from None
        fmt = meta.get("format")
        if fmt not in FILE_TYPE:
            raise LutgenError(f"{path}: no lutao:format metadata (not written by lutgen.write?); "
                             f"re-bake it with `lutao bake`")
        if meta.get("encoding") not in ENCODINGS:
            raise LutgenError(f"{path}: lutao:encoding is {meta.get('encoding')!r}; valid: {', '.join(ENCODINGS)}")
        if spec.nchannels != 4:
            raise LutgenError(f"{path}: a LUT has 4 channels, this file has {spec.nchannels}")
        _, dt = FILE_TYPE[str(fmt)]
        pixels = inp.read_image(dt)
        if pixels is None:
            raise LutgenError(f"{path}: could not read pixels ({inp.geterror()})")
    finally:
        inp.close()
    pixels = np.asarray(pixels)[::-1]
    samples, nsize = meta.get("samples"), meta.get("noise_size")
    if isinstance(samples, int) and isinstance(nsize, int):
        if pixels.shape[:2] != (nsize, nsize * samples):
            raise LutgenError(f"{path}: {pixels.shape[1]}x{pixels.shape[0]} texels, but {samples} tiles of "
                             f"{nsize}x{nsize} need {nsize * samples}x{nsize}")
    if FORMATS[str(fmt)].is_float and not np.all(np.isfinite(pixels)):
        raise LutgenError(f"{path}: holds NaN or infinity; a LUT never does. Re-bake it.")
    values = from_storage(_snap(pixels, str(fmt)), str(fmt))
    return LutImage(values, str(fmt), meta)
