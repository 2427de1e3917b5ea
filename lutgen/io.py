"""LUT files through OpenImageIO: PNG for 8-bit formats, 16-bit TIFF for rgb5a1, EXR for half/float.

The file format is written down in lutgen/README.md. In short: the file holds the format's stored
values (sRGB-encoded bytes for srgb8a8), top row first, so that a viewer shows the paper's figure 5
(the texture's row 0 is the file's last row, as Unity's EncodeToPNG writes it); a JSON object under
the key "lutgen" in ImageDescription names the format, encoding, sizes and seed. Alpha is written and
read as unassociated: OpenImageIO's PNG reader otherwise premultiplies RGB by alpha, which wipes out a
paper LUT whose alpha is code/256.

OpenImageIO is an optional dependency (`pip install lutgen[io]`), imported only here, only when a
file is read or written.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

import numpy as np

from .bake import ENCODINGS
from .errors import LutgenError, MissingExtra
from .storage import FORMATS, from_storage, to_storage

FILE_TYPE = {"rgba8": ("png", "uint8"), "srgb8a8": ("png", "uint8"), "rgba4": ("png", "uint8"),
             "rgb5a1": ("tif", "uint16"), "rgba16f": ("exr", "half"), "rgba32f": ("exr", "float")}
FILE_FORMAT = 1          # the version of the layout + metadata written down in README.md
META_KEY = "lutgen"      # files written before lutgen was its own distribution say "lutao"
# What a file without lutgen metadata (a LUT from another tool) is taken to be, by its pixel type.
FOREIGN_FORMATS = {"uint8": "rgba8", "half": "rgba16f", "float": "rgba32f"}


def _oiio() -> ModuleType:
    try:
        import OpenImageIO
    except ImportError:
        raise MissingExtra("lutgen.read and lutgen.write need OpenImageIO: install the extra with "
                           "`pip install 'lutgen[io]'` (or `pip install OpenImageIO`)") from None
    return OpenImageIO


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
    if fmt not in FILE_TYPE:
        raise LutgenError(f"unknown storage format {fmt!r}; valid formats: {', '.join(FILE_TYPE)}")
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


def _sizes(shape: tuple[int, ...], where: str) -> tuple[int, int]:
    """(samples, noise_size) of a LUT image: n square tiles of noise_size side by side."""
    h, w = shape[:2]
    if h < 1 or w % h:
        raise LutgenError(f"{where}: {w}x{h} texels is not a row of square tiles (width a multiple of height)")
    return w // h, h


def _full_meta(meta: dict[str, object] | None, fmt: str, shape: tuple[int, ...], path: Path) -> dict[str, object]:
    from . import __version__
    samples, noise_size = _sizes(shape, str(path))
    meta = dict(meta or {})
    for key, value in (("samples", samples), ("noise_size", noise_size)):
        if meta.setdefault(key, value) != value:
            raise LutgenError(f"{path}: metadata says {key} = {meta[key]}, the LUT has {value}")
    return meta | {"format": fmt, "file_format": FILE_FORMAT, "lutgen_version": __version__}


def _write_pixels(oiio: ModuleType, path: Path, pixels: np.ndarray, fmt: str, meta: dict[str, object]) -> None:
    _ext, dt = FILE_TYPE[fmt]
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, dt)
    spec.attribute("oiio:UnassociatedAlpha", 1)
    if FORMATS[fmt].srgb:
        spec.attribute("oiio:ColorSpace", "sRGB")
    else:
        spec.attribute("oiio:ColorSpace", "Linear" if FORMATS[fmt].is_float else "Raw")
    # ImageDescription is kept by PNG, TIFF and EXR alike (TIFF drops unknown attributes).
    spec.attribute("ImageDescription", json.dumps({META_KEY: meta}, sort_keys=True))
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec) or not out.write_image(pixels) or not out.close():
        why = (out.geterror() if out is not None else "") or oiio.geterror() or "check the folder exists and is writable"
        raise LutgenError(f"{path}: OpenImageIO could not write it: {why}")


def _probe(tmp: Path) -> None:
    """A plain write and fsync of a few KiB to `tmp`: raises the OSError (ENOSPC, EIO) that made a
    library's write fail, where the library only says that it failed."""
    with open(tmp, "wb") as fh:
        fh.write(bytes(65536))
        fh.flush()
        os.fsync(fh.fileno())


def _tmp_for(path: Path) -> Path:
    """Where `write` stages `path` (beside it; the suffix last: OpenImageIO picks the format by it)."""
    return path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")


def _checked_output(path: Path, fmt: str) -> Path:
    """`path` when a LUT of `fmt` can be written there, else the LutgenError that says why."""
    ext = suffix_for(fmt)[1:]
    if path.is_dir():
        raise LutgenError(f"{path} is a folder; give a file name in it, e.g. {path / ('lut' + suffix_for(fmt))}")
    if path.is_symlink() and not path.exists():
        raise LutgenError(f"{path} is a symbolic link loop or a link to nothing; remove the link or give another "
                          "file name")
    parent = next((p for p in path.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise LutgenError(f"{path}: {parent} is a file, not a folder; give a path in a folder")
    if path.suffix.lower().lstrip(".") not in (ext, "tiff" if ext == "tif" else ext):
        raise LutgenError(f"{path}: format {fmt} is written as .{ext}, not {path.suffix or '(no suffix)'}")
    return path


def write(path: str | Path, lut: np.ndarray, fmt: str, meta: dict[str, object] | None = None) -> Path:
    """Store `lut` (float (H, W*n, 4), row 0 = bottom) in format `fmt` at `path`, atomically.

    The extension must be the format's (`suffix_for`). `meta` (encoding, kernel, noise_seed, ...) goes
    into the file with the format, the sizes and lutgen's version. The file is written beside `path`,
    read back and compared, synced, then renamed into place, so a full disk never replaces a good
    LUT with a truncated one. Returns the path; raises LutgenError when it cannot.
    """
    path = _checked_output(Path(path), fmt)
    oiio = _oiio()
    stored = to_storage(lut, fmt)
    if FORMATS[fmt].is_float and not np.all(np.isfinite(stored)):
        raise LutgenError(f"{path}: the LUT overflows {fmt} (a value beyond the format's range)")
    pixels = np.ascontiguousarray(_expand(stored, fmt)[::-1])
    full = _full_meta(meta, fmt, pixels.shape, path)
    tmp = _tmp_for(path)
    kept = f"the old {path.name} is kept" if path.exists() else "nothing was written"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # Opened here first, so a read-only or full folder is named with its reason (OpenImageIO says
        # only "Could not open file" of the temporary).
        with open(tmp, "wb"):
            pass
        try:
            _write_pixels(oiio, tmp, pixels, fmt, full)
        except LutgenError as e:
            _probe(tmp)         # the reason OpenImageIO does not give ("File output failed"): ENOSPC, EIO
            why = str(e).split(": ", 1)[-1].replace(str(tmp), str(path))
            raise LutgenError(f"{path}: cannot write it ({why}); check that the folder is writable and has free "
                              f"space; {kept}") from None
        try:
            back = _read_pixels(oiio, tmp, FILE_TYPE[fmt][1])[1]
        except LutgenError:     # OpenImageIO's writers report success on a full disk: the file is cut short
            back = None
        if back is None or back.shape != pixels.shape or not np.array_equal(back, pixels, equal_nan=True):
            _probe(tmp)
            raise LutgenError(f"{path}: cannot write it (the image came out incomplete: is the disk full?); "
                              f"check free space and bake again; {kept}")
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        tmp.replace(path)
    except OSError as e:
        raise LutgenError(f"{path}: cannot write it ({e.strerror or e}); check that the folder is writable and "
                          f"has free space; {kept}") from None
    finally:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:         # a read-only folder refuses even the unlink of nothing
            pass
    return path


def _open(oiio: ModuleType, path: Path):
    cfg = oiio.ImageSpec()
    cfg.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(str(path), cfg)
    if inp is None:
        raise LutgenError(f"{path}: not a readable image ({oiio.geterror() or 'unknown error'})")
    return inp


def _read_pixels(oiio: ModuleType, path: Path, dtype: str) -> tuple[object, np.ndarray | None]:
    """(spec, pixels top row first) of an image file, alpha unassociated; pixels None on a read error."""
    inp = _open(oiio, path)
    try:
        pixels = inp.read_image(dtype)
        return inp.spec(), None if pixels is None else np.asarray(pixels)
    finally:
        inp.close()


def _file_meta(path: Path, desc: str | None) -> dict[str, object] | None:
    if not desc:
        return None
    try:
        d = json.loads(desc)
    except json.JSONDecodeError:
        return None
    meta = d.get(META_KEY, d.get("lutao")) if isinstance(d, dict) else None
    if meta is not None and not isinstance(meta, dict):
        raise LutgenError(f"{path}: its ImageDescription holds malformed lutgen metadata: {desc!r:.80}")
    return meta


def _resolve(path: Path, meta: dict[str, object] | None, spec: object, encoding: str | None,
             fmt: str | None) -> dict[str, object]:
    """The file's metadata, or for a file from another tool what the caller says it is."""
    if meta is None:
        if encoding is None:
            raise LutgenError(f"{path}: no lutgen metadata (a file from another tool?); say what it holds with "
                              "read(path, encoding=...) -- the paper's own C# bake is encoding 'paper'")
        pixel_type = str(spec.format)  # type: ignore[attr-defined]
        fmt = fmt or FOREIGN_FORMATS.get(pixel_type)
        if fmt is None:
            raise LutgenError(f"{path}: {pixel_type} pixels; say which storage format with read(path, fmt=...)")
        return {"encoding": encoding, "format": fmt, "source": "foreign"}
    for key, given in (("encoding", encoding), ("format", fmt)):
        if given is not None and meta.get(key) != given:
            raise LutgenError(f"{path}: the file says {key} {meta.get(key)!r}, the caller {given!r}")
    return meta


def _check_meta(path: Path, meta: dict[str, object], shape: tuple[int, ...], nchannels: int) -> None:
    if meta.get("format") not in FILE_TYPE:
        raise LutgenError(f"{path}: format {meta.get('format')!r} is not one of {', '.join(FILE_TYPE)}; "
                          "re-bake it with `lutgen bake`")
    if meta.get("encoding") not in ENCODINGS:
        raise LutgenError(f"{path}: encoding is {meta.get('encoding')!r}; valid: {', '.join(ENCODINGS)}")
    if nchannels != 4:
        raise LutgenError(f"{path}: a LUT has 4 channels, this file has {nchannels}")
    samples, nsize = _sizes(shape, str(path))
    if meta.get("source") == "foreign":
        meta.update(samples=samples, noise_size=nsize)
        return
    want_s, want_n = meta.get("samples"), meta.get("noise_size")
    if not isinstance(want_s, int) or not isinstance(want_n, int):
        raise LutgenError(f"{path}: its metadata lacks samples and noise_size; re-bake it with `lutgen bake`")
    if (samples, nsize) != (want_s, want_n):
        raise LutgenError(f"{path}: {shape[1]}x{shape[0]} texels, but {want_s} tiles of {want_n}x{want_n} "
                          f"need {want_n * want_s}x{want_n}")


def read(path: str | Path, encoding: str | None = None, fmt: str | None = None) -> LutImage:
    """Read a LUT file: what the GPU samples from it, float32 (H, W*n, 4), row 0 = bottom.

    A file written by `write` describes itself; `encoding`/`fmt`, when given, must agree with it. A
    file from another tool (the paper's Unity bake saved with EncodeToPNG, say) has no metadata: pass
    `encoding` (and `fmt` unless its pixel type says it: 8-bit -> rgba8, half -> rgba16f, float ->
    rgba32f); its sizes come from the image (square tiles side by side). Raises LutgenError naming
    the file for anything else.
    """
    path = Path(path)
    oiio = _oiio()
    inp = _open(oiio, path)
    try:
        spec = inp.spec()
        meta = _resolve(path, _file_meta(path, spec.getattribute("ImageDescription")), spec, encoding, fmt)
        _check_meta(path, meta, (spec.height, spec.width), spec.nchannels)
        f = str(meta["format"])
        pixels = inp.read_image(FILE_TYPE[f][1])
        if pixels is None:
            raise LutgenError(f"{path}: could not read its pixels ({inp.geterror()})")
    finally:
        inp.close()
    pixels = np.asarray(pixels)[::-1]
    if FORMATS[f].is_float and not np.all(np.isfinite(pixels)):
        raise LutgenError(f"{path}: holds NaN or infinity; a LUT never does. Re-bake it.")
    return LutImage(from_storage(_snap(pixels, f), f), f, meta)
