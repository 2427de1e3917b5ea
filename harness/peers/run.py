"""The peers on lutao's scenes: each scene rebuilt in the peer's engine and checked against lutao's
G-buffer, each peer's AO read back alone and scored by lutao's score, every entry timed in
interleaved rounds against the engine drawing the scene alone. I/O edge: the browser and files."""

from __future__ import annotations

import ast
import base64
import functools
import itertools
import operator
import statistics
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import scenes, tomlfile
from ..errors import LutaoError
from ..reference.ssao import decode_depth_bytes
from ..stages import score, verdict
from .scene_spec import heavy, spec

PEERS_FILE = Path(__file__).with_name("peers.toml")
ENGINE_BUNDLE = {"three": "threejs", "babylon": "babylonjs"}


@functools.cache
def config() -> dict:
    return tomlfile.load(PEERS_FILE, "peers")


def engines() -> tuple[str, ...]:
    """The engines lutao is measured in beside its peers: peers.toml's [[lutao]] entries, in order."""
    return tuple(dict.fromkeys(e["engine"] for e in config()["lutao"]))


@dataclass(frozen=True)
class Entry:
    """One thing drawn: a peer in one setting, or one of lutao's variants through its bundle."""
    name: str
    engine: str
    kind: str                    # the peer's name, or "lutao"
    setting: str                 # defaults | matched | preset | lutao
    settings: tuple = ()         # the peer's parameter values, (name, value) pairs
    variant: str | None = None

    def js(self, base: str | None) -> dict:
        return {"name": self.name, "kind": self.kind, "settings": dict(self.settings), "variant": self.variant,
                "base": base}


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


def evaluate(formula: str, names: dict[str, float]) -> float:
    """A matched setting's formula: numbers, the names given (R, SampleRange, ...), + - * /."""
    def ev(n: ast.AST) -> float:
        if isinstance(n, ast.Expression):
            return ev(n.body)
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)):
            return float(n.value)
        if isinstance(n, ast.Name) and n.id in names:
            return float(names[n.id])
        if isinstance(n, ast.BinOp) and type(n.op) in _OPS:
            return _OPS[type(n.op)](ev(n.left), ev(n.right))
        raise LutaoError(f"{PEERS_FILE}: formula {formula!r}: only numbers, {', '.join(names)} and + - * / are allowed")
    return ev(ast.parse(formula, mode="eval"))


def scene_names(scene: scenes.Scene, width: int, height: int) -> dict[str, float]:
    p = scenes.shader_params(scene, width, height)
    return {"R": scene.radius, "SampleRange": p["_SampleRange"], "Area": p["_Area"], "Falloff": p["_Falloff"]}


def _label(preset: dict) -> str:
    """A preset as its entry's name shows it: a string value alone (Performance), a true flag by its
    name (halfRes), a false one not at all, a number with its name (samples 8)."""
    parts = [v if isinstance(v, str) else k for k, v in preset.items() if isinstance(v, str) or v is True]
    return ", ".join(parts + [f"{k} {v:g}" for k, v in preset.items() if not isinstance(v, (str, bool))])


def presets(peer: dict, quick: bool = False) -> list[dict]:
    """A peer's own settings it runs at beside its defaults and matched radius: every combination of
    its `presets` lists (its `defaults` one left out: that is the matched entry), or only `fastest`."""
    if "presets" not in peer:
        return []
    if quick:
        return [dict(peer["fastest"])]
    keys = list(peer["presets"])
    combos = [dict(zip(keys, vals, strict=True)) for vals in itertools.product(*(peer["presets"][k] for k in keys))]
    return [c for c in combos if c != {k: peer["defaults"].get(k) for k in keys}]


def entries(scene: scenes.Scene, width: int, height: int, engines: tuple[str, ...] = ("three", "babylon"),
            quick: bool = False) -> list[Entry]:
    cfg = config()
    names = scene_names(scene, width, height)
    out = []
    for p in cfg["peer"]:
        if p["engine"] not in engines:
            continue
        out.append(Entry(f"{p['name']} (defaults)", p["engine"], p["name"], "defaults"))
        matched = {k: evaluate(f, names) for k, f in p["matched"].items()}
        out.append(Entry(f"{p['name']} (matched)", p["engine"], p["name"], "matched", tuple(sorted(matched.items()))))
        for pre in presets(p, quick):
            out.append(Entry(f"{p['name']} (matched, {_label(pre)})", p["engine"], p["name"], "preset",
                             tuple(sorted((matched | pre).items()))))
    for lu in cfg["lutao"]:
        if lu["engine"] not in engines:
            continue
        for v in lu["variants"][:2] if quick else lu["variants"]:
            out.append(Entry(f"lutao {v} ({lu['engine']})", lu["engine"], "lutao", "lutao", (), v))
        for st in lutao_settings(lu)[:1] if quick else lutao_settings(lu):
            v = st["variant"]
            rest = tuple(sorted((k, x) for k, x in st.items() if k not in ("variant", "source")))
            out.append(Entry(f"lutao {v} ({_label(dict(rest))}) ({lu['engine']})", lu["engine"], "lutao", "lutao",
                             rest, v))
    return out


def lutao_settings(lu: dict) -> list[dict]:
    """A [[lutao]] entry's own speed settings (peers.toml `settings`): each a variant its `variants`
    exports, drawn with the bundle's parameters (lutao-effect.js PARAMETERS) set as a user sets them."""
    out = list(lu.get("settings", []))
    for st in out:
        if st["variant"] not in lu["variants"]:
            raise LutaoError(f"{PEERS_FILE}: [[lutao]] {lu['engine']}: a setting names {st['variant']!r}, which its "
                             f"variants do not export; they are {', '.join(lu['variants'])}")
    return out


class Page:
    """The peers' page in the shared headless Chromium, with lutao's three.js and Babylon.js bundles
    exported beside it (the bundles a user would install)."""

    def __init__(self) -> None:
        from ..export import export
        from ..runners import browser
        self.tmp = tempfile.TemporaryDirectory(prefix="lutao-peers-")
        root = Path(self.tmp.name)
        for lu in config()["lutao"]:
            for v in lu["variants"]:
                export(ENGINE_BUNDLE[lu["engine"]], v, root / f"{lu['engine']}-{v}", None, True)
        s = browser.session()
        s.mount(root)
        self.page = s.browser.new_page()
        self.errors: list[str] = []
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(f"http://127.0.0.1:{s.server.server_address[1]}/peers/peers.html")
        self.page.wait_for_function("window.lutaoPeersReady === true", timeout=600_000)
        self.renderer = self.page.evaluate("(() => { const c = document.createElement('canvas').getContext('webgl2');"
                                           "const i = c.getExtension('WEBGL_debug_renderer_info');"
                                           "return c.getParameter(i ? i.UNMASKED_RENDERER_WEBGL : c.RENDERER); })()")

    def base(self, entry: Entry) -> str | None:
        return f"/bundle/{entry.engine}-{entry.variant}/" if entry.kind == "lutao" else None

    def call(self, fn: str, arg: dict) -> object:
        from playwright.sync_api import Error
        try:
            return self.page.evaluate(f"(a) => window.{fn}(a)", arg)
        except Error as e:
            raise LutaoError(f"peers page: {str(e).splitlines()[0]}") from None

    def close(self) -> None:
        self.page.close()
        self.tmp.cleanup()


def _decode(b64: str, w: int, h: int) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), np.float32).reshape(h, w, 4).copy()


def render(page: Page, scene: scenes.Scene, res: tuple[int, int], entry: Entry, fov_offset: float = 0.0,
           colour: tuple[float, float, float] | None = None,
           heavy_cfg: dict | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """An entry's image (H, W, 4) (row 0 = bottom) and, for lutao's entries, the G-buffer its engine
    made. `fov_offset` plants a wrong camera in the engine's scene, `colour` paints every surface (the
    tests' checks that the geometry check can fail and that only the AO is read back); `heavy_cfg`
    draws the scene made heavy (scene_spec.heavy), as it is timed."""
    sp = heavy(scene, *res, heavy_cfg) if heavy_cfg else spec(scene, *res)
    sp["camera"]["fov_y"] += fov_offset
    if colour is not None:
        sp["colour"] = list(colour)
    r = page.call("lutaoPeerRender", {"spec": sp, "entry": entry.js(page.base(entry)), "engine": entry.engine})
    ao = _decode(r["ao"], *res)
    g = _decode(r["gbuffer"], *res) if r.get("gbuffer") else None
    return ao, g


def geometry_error(engine_gbuffer: np.ndarray, scene: scenes.Scene, res: tuple[int, int]) -> dict[str, float]:
    """How far the engine's rebuild of the scene is from lutao's ray-cast G-buffer: the share of pixels
    where one has geometry and the other not, and over the rest the mean |depth| difference (in units
    of far) and the mean angle between the normals (degrees), both decoded from the DepthNormals bytes."""
    mine = np.round(np.clip(engine_gbuffer, 0, 1) * 255).astype(np.uint8)
    ref = scenes.gbuffer(scene, *res)
    sky = np.array([128, 128, 255, 255], np.uint8)
    has_mine, has_ref = ~np.all(mine == sky, axis=-1), ref.mask
    both = has_mine & has_ref
    d = np.abs(decode_depth_bytes(mine) - decode_depth_bytes(ref.encoded))[both]

    def normals(g: np.ndarray) -> np.ndarray:
        enc = g[..., :2].astype(np.float64) / 255.0 * 3.5554 - 1.7777
        s = 2.0 / (np.sum(enc * enc, axis=-1, keepdims=True) + 1.0)
        return np.concatenate([enc * s, s - 1.0], axis=-1)
    cos = np.clip(np.sum(normals(mine) * normals(ref.encoded), axis=-1), -1, 1)[both]
    return {"coverage_mismatch_percent": 100.0 * float(np.mean(has_mine != has_ref)),
            "depth_mean": float(d.mean()), "normal_mean_degrees": float(np.degrees(np.arccos(cos)).mean())}


def ao_of(img: np.ndarray) -> np.ndarray:
    """The AO an entry shows: its red channel, clamped to [0, 1] (every display mode used writes grey)."""
    return np.clip(img[..., 0].astype(np.float64), 0.0, 1.0)


def score_of(ao: np.ndarray, scene: scenes.Scene, res: tuple[int, int]) -> dict[str, float]:
    g = scenes.gbuffer(scene, *res)
    gt = score.ground_truth(scene, *res)
    s = score.score(ao, gt.ao, gt.stderr, g.encoded, gt.mask, verdict.thresholds()["vs_original"]["blur_size"])
    return {"score": s.score, "mean_abs": s.mean_abs, "bias": s.bias}


def time_entries(page: Page, sp: dict, engine: str, chosen: list[Entry], rounds: int, frames: int) -> dict[str, dict]:
    """Each entry's frame time less the engine's scene alone, per interleaved round, on the scene spec
    `sp` (scene_spec.spec, or scene_spec.heavy); medians. The page times the peers in batches
    (Chromium's live-context limit), each beside the scene alone and lutao's entries: a peer's
    `paired` holds the frame times of those, from its own batch's rounds."""
    got = page.call("lutaoPeerTime", {"spec": sp, "engine": engine, "rounds": rounds, "frames": frames,
                                      "entries": [e.js(page.base(e)) for e in chosen]})
    batches = got["batches"]
    every: dict[str, list[float]] = {}
    scene_of: dict[str, list[float]] = {}
    for b in batches:
        for name, ms in b.items():
            every.setdefault(name, []).extend(ms)
            if name != "scene":
                scene_of.setdefault(name, []).extend(b["scene"])
    base = every["scene"]
    out = {"scene alone": {"ms_median": statistics.median(base), "ms": base}}
    mine = [e.name for e in chosen if e.kind == "lutao"]
    for e in chosen:
        diff = [a - b for a, b in zip(every[e.name], scene_of[e.name], strict=True)]
        out[e.name] = {"ms_median": statistics.median(diff), "frame_ms_median": statistics.median(every[e.name]),
                       "ms": diff, "frame_ms": list(every[e.name])}
        if e.kind != "lutao":
            b = next(b for b in batches if e.name in b)
            out[e.name]["frame_ms"] = list(b[e.name])
            out[e.name]["paired"] = {m: list(b[m]) for m in mine}
    return out

