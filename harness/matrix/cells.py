"""What a cell is, and expanding matrix.toml into cells."""

from __future__ import annotations

import itertools
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

import lutgen

from .. import runtimes, targets, tomlfile
from ..errors import LutaoError
from ..stages.inputs import LUT_FILTERS, LutSpec
from ..toolchain.variants import Variant, catalog

MATRIX_FILE = Path(__file__).with_name("matrix.toml")
# The browser runtimes and the shading language each one takes (harness/runtimes.py).
BROWSERS = {n: runtimes.RUNTIMES[n].languages[0] for n in runtimes.BROWSER}
AXES = ("shader", "variant", "target", "lut_encoding", "lut_format", "lut_filter", "premultiplied", "scene",
        "resolution", "browser")
# Axes added after records were first written, with the value an older record means by leaving
# them out (the cell's own id already reflects that value).
LATER_AXES = {"browser": None}


@dataclass(frozen=True)
class Cell:
    shader: str
    variant: str
    target: str
    lut_encoding: str | None
    lut_format: str | None
    lut_filter: str | None
    premultiplied: bool
    scene: str
    resolution: tuple[int, int]
    # None: the target's own runtime (moderngl or wgpu); webgl1 | webgl2 | webgpu | threejs: headless
    # Chromium, drawing through the exported bundles' modules (harness/runners/browser.py).
    browser: str | None = None

    @property
    def algorithm(self) -> str:
        return {"ssao_reflect": "original", "ssao_lut": "lut"}.get(self.shader, self.shader)

    @property
    def variant_info(self) -> Variant:
        return catalog()[self.shader].variants[self.variant]

    @property
    def precision(self) -> str:
        return self.variant_info.precision

    @property
    def runtime(self) -> str:
        return self.browser or targets.get(self.target).runtime

    @property
    def lut(self) -> LutSpec | None:
        if self.lut_encoding is None:
            return None
        return LutSpec(self.lut_encoding, str(self.lut_format), str(self.lut_filter), self.premultiplied)

    @property
    def id(self) -> str:
        parts = [self.shader, self.variant, self.target] + ([self.browser] if self.browser else [])
        if self.shader == "ssao_lut":
            parts += [str(self.lut_encoding), str(self.lut_format), str(self.lut_filter),
                      "premult" if self.premultiplied else "straight"]
        # A scene given as a file path is named by its stem, so the id stays a file name.
        scene = Path(self.scene).stem if self.scene.endswith(".toml") else self.scene
        parts += [scene, f"{self.resolution[0]}x{self.resolution[1]}"]
        return ".".join(parts)

    def to_json(self) -> dict[str, object]:
        return asdict(self) | {"resolution": list(self.resolution)}

    @classmethod
    def from_json(cls, d: dict) -> Cell:
        kw = {a: d[a] if a in d else LATER_AXES[a] for a in AXES}
        kw["resolution"] = tuple(kw["resolution"])
        return cls(**kw)


def original_for(cell: Cell) -> str:
    """The ssao_reflect variant a cell is compared with: same sample count, same noise handling,
    highp. A LUT configuration with no such original is an error of the variant table, not a verdict."""
    shaders = catalog()
    v = cell.variant_info
    if cell.shader == "ssao_reflect":
        want = {k: x for k, x in v.defines.items() if k in ("SAMPLES", "NOISE_MODE")}
    else:
        want = {"SAMPLES": v.samples} if v.samples != shaders["ssao_reflect"].variants["default"].samples else {}
        if cell.lut_encoding and lutgen.ENCODINGS[cell.lut_encoding].mirror == "normalized":
            want["NOISE_MODE"] = 1
    for name, o in shaders["ssao_reflect"].variants.items():
        if o.defines == want and not o.fp16emu:
            return name
    raise LutaoError(f"cell {cell.id}: no ssao_reflect variant has the defines {want} to compare it with; "
                     "declare one in hlsl_src/variants.toml")


def _read(path: Path) -> dict:
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise LutaoError(f"{path}: cannot read the matrix declaration: {e}") from None
    for key, kind in (("defaults", dict), ("group", list)):
        if not isinstance(data.get(key), kind):
            raise LutaoError(f"{path}: needs a [{key}] table" if kind is dict else f"{path}: needs [[{key}]] entries")
    return tomlfile.check(data, "matrix", path)


def _check(c: Cell, path: Path) -> None:
    """Every axis value names something that exists, and the variant can read the LUT it is given."""
    where = f"{path}: cell {c.id}"
    if c.lut_encoding is None:
        return
    v = c.variant_info
    original_for(c)
    if c.lut_encoding not in v.lut_encodings:
        raise LutaoError(f"{where}: {c.shader}.{c.variant} decodes {', '.join(v.lut_encodings) or 'no LUT'} "
                         f"(variants.toml meta.lut_encodings), not {c.lut_encoding!r}")
    if c.lut_format not in lutgen.FORMATS:
        raise LutaoError(f"{where}: unknown lut_format {c.lut_format!r}; valid: {', '.join(lutgen.FORMATS)}")
    if c.lut_filter not in LUT_FILTERS:
        raise LutaoError(f"{where}: unknown lut_filter {c.lut_filter!r}; valid: {', '.join(LUT_FILTERS)}")


def _axes(g: dict, defaults: dict, full: dict, quick: bool) -> dict[str, list]:
    out = {}
    for a in AXES:
        if a in g:
            out[a] = g[a]
        elif not quick and a in full:
            out[a] = full[a]
        else:
            out[a] = defaults.get(a, [None])
    return out


def expand(quick: bool, path: Path | None = None) -> list[Cell]:
    """The cells of a matrix declaration (the union of its groups' cross products), in order."""
    path = path or MATRIX_FILE
    data = _read(path)
    shaders = catalog()
    cells: dict[str, Cell] = {}
    for g in data["group"]:
        if quick and not g.get("quick"):
            continue
        axes = _axes(g, data["defaults"], data.get("full", {}), quick)
        for combo in itertools.product(*(axes[a] for a in AXES)):
            kw = dict(zip(AXES, combo, strict=True))
            if kw["shader"] != "ssao_lut":
                kw.update(lut_encoding=None, lut_format=None, lut_filter=None, premultiplied=False)
            kw["resolution"] = tuple(kw["resolution"])
            kw["premultiplied"] = bool(kw["premultiplied"])
            sh = shaders.get(kw["shader"])
            if sh is None or kw["variant"] not in sh.variants:
                raise LutaoError(f"{path} names {kw['shader']}.{kw['variant']}, which variants.toml lacks")
            if kw["target"] not in targets.TARGETS:
                raise LutaoError(f"{path}: unknown target {kw['target']!r}; valid targets: {', '.join(targets.TARGETS)}")
            if kw["target"] not in sh.variants[kw["variant"]].targets:
                continue
            if kw["browser"] is not None and kw["browser"] not in BROWSERS:
                raise LutaoError(f"{path}: unknown browser {kw['browser']!r}; valid browsers: "
                                 f"{', '.join(BROWSERS)} (all Chromium: webgl1 takes es100, webgl2 es300, "
                                 "webgpu wgsl)")
            if kw["browser"] is not None and BROWSERS[kw["browser"]] != targets.get(kw["target"]).language:
                fits = [b for b, lang in BROWSERS.items() if lang == targets.get(kw["target"]).language]
                raise LutaoError(f"{path}: browser {kw['browser']!r} takes {BROWSERS[kw['browser']]} programs, not "
                                 f"target {kw['target']}'s; for {kw['target']} give browser "
                                 f"{' or '.join(repr(b) for b in fits) or '(none: no browser runs it)'}")
            c = Cell(**kw)
            _check(c, path)
            cells.setdefault(c.id, c)
    _check_scenes({c.scene for c in cells.values()}, path)
    if not cells:
        raise LutaoError(f"{path}: the {'quick ' if quick else ''}matrix has no cells"
                         + ("; no [[group]] says quick = true" if quick else "") + ": nothing would be tested")
    return list(cells.values())


def _check_scenes(names: set[str], path: Path) -> None:
    """Every scene a cell names loads (a misspelt name, or a scene file that does not check)."""
    from .. import scenes
    for n in sorted(names):
        try:
            scenes.load(n)
        except LutaoError as e:
            raise LutaoError(f"{path}: scene {n!r}: {e}") from None
