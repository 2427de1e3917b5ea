"""A new user's page around an exported bundle, driven in headless Chromium: the README's code blocks
run verbatim on a scene the test builds with the engine's own geometry, and what the user would see
is judged (tests/test_bundle_readmes.py).

A page folder holds the bundle as `lutao/` (the README says to copy it there), the test's scene
module (it defines the globals the README's code uses, as a user's page would, and steps
requestAnimationFrame on the test's command) and `readme.js`: the README's ```js blocks, in order,
as they are written. The page lists the AO effects it made in `lutaoDebug.instances` (three.js and
Babylon.js: the scene records the passes added to a composer and the pipelines added to a manager;
WebGL and WebGPU: the page's import map sends the README's import of the bundle's module to a
recorder, which hands every export on and lists each effect createLutaoAO returns). No bundle keeps
a global of its own; this is how the test reads the G-buffer and the AO the user never sees.
"""

from __future__ import annotations

import base64
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness import npm, scenes
from harness.reference import ReferenceInputs
from harness.stages import compare, oracle, verdict
from harness.toolchain.variants import catalog

from .conftest import HANG_CAP, lutao

WEB = Path(__file__).with_name("web")


def readme_code(readme: str, block: str = "") -> str:
    """Every ```js block of a README, in order, as written; `block`: the blocks of one alternative path
    instead (```js own-render), which a README shows beside its main code."""
    tag = "js" + (f" {block}" if block else "")
    blocks = re.findall(rf"```{re.escape(tag)}\n(.*?)```", readme, re.S)
    assert blocks, f"the README has no ```{tag} code block"
    return "\n".join(blocks)


def export(tmp: Path, engine: str, *args: str) -> Path:
    out = tmp / f"bundle-{engine}"
    res = lutao("export", "--engine", engine, "--out", str(out), "--force", *args)
    assert res.returncode == 0, res.stderr
    return out


def readme_html(readme: str) -> str:
    """Every ```html block of a README (an import map, say): what the user puts in the page's head."""
    return "\n".join(re.findall(r"```html\n(.*?)```", readme, re.S))


# The raw APIs' modules, whose createLutaoAO the page records (their README imports it by this path).
RECORDED = {"webgl_scene.js": "lutao-webgl.js", "webgpu_scene.js": "lutao-webgpu.js"}
RECORDER = """// The test's recorder (tests/bundle_pages.py): the page's import map sends the README's import of
// the bundle's module here; every export is handed on, and each effect made is listed for the test.
export * from './lutao/{m}?recorded';
import {{ createLutaoAO as make }} from './lutao/{m}?recorded';
export async function createLutaoAO(...args) {{
  const ao = await make(...args);
  window.lutaoDebug.instances.push(ao);
  return ao;
}}
"""


def page_folder(tmp: Path, bundle: Path, scene: str, code: str | None = None, block: str = "") -> Path:
    """The user's page: the bundle copied in as `lutao/`, the engine's packages where npm puts them
    (`node_modules/`, the versions the lock pins), the scene, and the README's blocks as written."""
    page = tmp / "page"
    shutil.rmtree(page, ignore_errors=True)
    shutil.copytree(bundle, page / "lutao")
    (page / "node_modules").symlink_to(npm.node_modules())
    shutil.copy(WEB / scene, page / "scene.js")
    readme = (bundle / "README.md").read_text()
    head = readme_html(readme)
    if scene in RECORDED:
        (page / "record.js").write_text(RECORDER.format(m=RECORDED[scene]))
        head = (f'<script type="importmap">{{"imports": {{"./lutao/{RECORDED[scene]}": "./record.js"}}}}</script>'
                + head)
    (page / "readme.js").write_text(code if code is not None else readme_code(readme, block))
    # The scene first, done (its set-up may await an adapter), then the README's code.
    (page / "index.html").write_text(f'<!doctype html><html><head><meta charset="utf-8">{head}</head>'
                                     '<body style="margin:0"><script type="module">'
                                     "await import('./scene.js'); await import('./readme.js');"
                                     '</script></body></html>')
    return page


def _is_hint(text: str) -> bool:
    # Chromium's WebGL performance notes for the read-backs the test itself asks for.
    return "GL Driver Message (OpenGL, Performance" in text


@dataclass
class Page:
    """One loaded page: frames stepped on command, pixels and the effect's images read back."""
    page: object
    errors: list[str]

    def js(self, expr: str, arg: object = None) -> object:
        return self.page.evaluate(expr, arg)

    def step(self) -> None:
        # The scene steps requestAnimationFrame itself; Playwright's own polling must not use it.
        n = self.js("lutaoTest.step()")
        assert n >= 1, "the README's code asked for no animation frame"
        self.check_errors()

    def check_errors(self) -> None:
        assert not self.errors, self.errors[:3]

    def canvas(self) -> np.ndarray:
        """The frame the user sees, (H, W, 4) uint8, row 0 = bottom."""
        px = self.js("lutaoTest.pixels()")
        return np.asarray(px["data"], np.uint8).reshape(px["height"], px["width"], 4)

    def image(self, name: str, instance: int = 0) -> np.ndarray:
        """One of the effect's images (gbuffer, ao, ao_full, ao_blurred), (H, W, 4) float32, row 0 = bottom."""
        r = self.js("""async ([name, i]) => {
            const x = await lutaoDebug.instances[i].read(name);
            const b = new Uint8Array(x.data.buffer, x.data.byteOffset, x.data.byteLength);
            let s = '';
            for (let k = 0; k < b.length; k += 8192) s += String.fromCharCode(...b.subarray(k, k + 8192));
            return [x.width, x.height, btoa(s)];
        }""", [name, instance])
        w, h, b64 = r
        return np.frombuffer(base64.b64decode(b64), np.float32).reshape(h, w, 4).copy()

    def close(self) -> None:
        self.page.close()


def open_page(folder: Path, query: str = "", viewport: tuple[int, int] = (320, 240)) -> Page:
    from harness.runners import browser
    s = browser.session()
    s.mount(folder)
    p = s.browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    errors: list[str] = []
    p.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    p.on("console", lambda m: errors.append(f"console {m.type}: {m.text}")
         if m.type in ("error", "warning") and not _is_hint(m.text) else None)
    p.add_init_script("for (const e of ['error', 'unhandledrejection']) "
                      "window.addEventListener(e, () => { window.lutaoPageFailed = true; });")
    p.goto(f"http://127.0.0.1:{s.server.server_address[1]}/bundle/index.html{query}")
    # Polled by interval: the scene has taken requestAnimationFrame over.
    p.wait_for_function("(window.lutaoDebug && lutaoDebug.instances.length > 0 && window.lutaoTest && "
                        "lutaoTest.pending() > 0) || window.lutaoPageFailed === true",
                        timeout=HANG_CAP * 1000, polling=50)
    page = Page(p, errors)
    page.check_errors()
    return page


# ---- what the user must see --------------------------------------------------------------------

SKY = np.array([128, 128, 255, 255], np.uint8)


def gbuffer_bytes(g: np.ndarray) -> np.ndarray:
    return np.round(np.clip(g, 0, 1) * 255).astype(np.uint8)


def gbuffer_of(g: np.ndarray, fmt: str = "byte") -> np.ndarray:
    """The glue's G-buffer as the reference model reads it: bytes from an RGBA8 one, the float32
    values themselves from a float one (`fmt`: the effect's gbufferFormat)."""
    return gbuffer_bytes(g) if fmt == "byte" else g.astype(np.float32)


def world_positions(gbuf: np.ndarray, eye, at, fov_y: float, near: float, far: float,
                    ortho: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World position and world normal of each pixel, rebuilt from the DepthNormals G-buffer and the
    camera, and the mask of pixels where something was drawn. `far`: the G-buffer's depth unit (the
    AO's far). A G-buffer of bytes or of floats (gbuffer_of). `ortho`: an orthographic camera's
    (half width, half height): parallel rays from the image plane through the eye."""
    from harness.reference.common import decode_depth
    from harness.reference.precision import PRECISIONS
    h, w = gbuf.shape[:2]
    cam = scenes.Camera(np.asarray(eye, float), np.asarray(at, float), fov_y or 50.0, near, far)
    if ortho is not None:
        right, up, back = cam.basis()
        x = ((np.arange(w) + 0.5) / w * 2 - 1) * ortho[0]
        y = ((np.arange(h) + 0.5) / h * 2 - 1) * ortho[1]
        xx, yy = np.meshgrid(x, y)
        origin = cam.position + xx[..., None] * right + yy[..., None] * up
        dirs, zscale = np.broadcast_to(-back, (h, w, 3)), np.ones((h, w))
    else:
        origin = cam.position
        dirs, zscale = scenes.scene.camera_rays(cam, w, h)
    if gbuf.dtype == np.uint8:
        mask = ~np.all(gbuf == SKY, axis=-1)
        enc = gbuf.astype(np.float64) / 255.0
    else:
        mask = ~np.all(gbuf == np.array([0.5, 0.5, 1.0, 1.0], np.float32), axis=-1)
        enc = gbuf.astype(np.float64)
    depth = decode_depth(PRECISIONS["float32"], enc)
    t = depth * far / zscale
    return origin + dirs * t[..., None], mask


def region_means(ao: np.ndarray, pos: np.ndarray, mask: np.ndarray, regions: dict) -> dict[str, float]:
    """Mean AO over each region: a predicate on world positions (x, y, z arrays)."""
    out = {}
    for name, pred in regions.items():
        m = mask & pred(pos[..., 0], pos[..., 1], pos[..., 2])
        assert m.sum() >= 20, f"region {name} has {int(m.sum())} pixels: the test's scene or camera moved"
        out[name] = float(ao[m].mean())
    return out


def blockiness(ao: np.ndarray, mask: np.ndarray, blocks: int = 16) -> float:
    """How much more the AO jumps across the boundaries of a blocks x blocks grid stretched over the
    frame -- the paper's LUT addressing, one 16x16 tile over the whole screen -- than between any
    other neighbouring pixels: 1 for AO without that structure."""
    h, w = ao.shape
    ratios = []
    for axis, n in ((1, w), (0, h)):
        d = np.abs(np.diff(ao, axis=axis))
        both = mask[:, 1:] & mask[:, :-1] if axis == 1 else mask[1:] & mask[:-1]
        edges = np.zeros(n - 1, bool)
        for k in range(1, blocks):
            edges[round(k * n / blocks) - 1] = True
        sel = edges[None, :] if axis == 1 else edges[:, None]
        on = both & sel
        off = both & ~sel
        ratios.append(float(d[on].mean() / max(d[off].mean(), 1e-9)))
    return max(ratios)


def ortho_of(camera: dict) -> tuple[float, float] | None:
    """An orthographic camera's (half width, half height) from the page's lutaoTest.camera, else None."""
    if not camera.get("orthographic"):
        return None
    return ((camera["right"] - camera["left"]) / 2, (camera["top"] - camera["bottom"]) / 2)


def model_check(gbuf_bytes: np.ndarray, ao: np.ndarray, program: str, camera: dict, radius: float,
                bias: float = 0.02) -> tuple[str, str, dict]:
    """The effect's AO against lutao's reference model of the same program on the same G-buffer, by
    the port thresholds (thresholds.toml, SwiftShader's row): what `lutao matrix` would say."""
    shader, _, variant = program.partition(".")
    v = catalog()[shader].variants[variant or "default"]
    h, w = gbuf_bytes.shape[:2]
    params = scenes.camera_params(camera["near"], camera["far"], camera.get("fovY"), radius, w, h, bias, v.noise_size,
                                  ortho_of(camera))
    rinp = ReferenceInputs(gbuf_bytes, v.noise_bytes(), params, w, h)
    lut = None
    if v.lut_encodings:
        from harness.stages import inputs
        # The bundle's LUT: the variant's first encoding, rgba8 (rgba16f for a signed decode), NEAREST.
        fmt = "rgba16f" if v.meta.get("lut_decode") == "signed" else "rgba8"
        spec = inputs.LutSpec(v.lut_encodings[0], fmt, "nearest", False)
        lut = inputs.lut_for(spec, v.samples, "SwiftShader", "webgl2", v.noise_size).returned
    ref = oracle.reference(v, rinp, lut)
    th = verdict.thresholds()["vs_reference"]
    t = th[ref.rule] | {"warn": th["warn"]}
    m = compare.vs_reference(ao, ref.lo, ref.hi, ref.ambiguous, t, ref.gap_mean, v.samples)
    status, why = verdict.port_status(m, ao, ref.rule, [], None, "SwiftShader", "es300", shader)
    return status, why, m

