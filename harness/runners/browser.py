"""The browser as a renderer: headless Chromium (the Debian package, driven by Playwright for Python;
no browser download) draws a program through the exported bundles' own JavaScript modules
(harness/export/web/) on WebGL 1, WebGL 2 or WebGPU -- SwiftShader on a machine without a GPU -- and
hands the float pixels back. One browser per process, started on first use."""

from __future__ import annotations

import atexit
import base64
import functools
import http.server
import os
import shutil
import sys
import threading
from pathlib import Path

import numpy as np

from .. import npm, runtimes
from ..errors import LutaoError, RendererUnavailable, ToolMissing
from .common import DrawInputs, Program, TextureInput

RUNTIMES = runtimes.BROWSER      # harness/runtimes.py
CHROMIUM = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
INSTALL = ("apt-get install chromium; the engines' npm packages (three.js, Babylon.js, N8AO) need npm "
           "(apt-get install nodejs npm) and are installed on first use into lutao's cache")
# Headless, software rendering by SwiftShader where there is no GPU, WebGPU on, and none of the
# background networking a closed network refuses. ANGLE on Vulkan (SwiftShader's): with ANGLE's GL
# path, configuring a WebGPU canvas context destroys the device ("A valid external Instance
# reference no longer exists"), which Babylon.js's WebGPUEngine always does.
ARGS = ["--no-sandbox", "--headless=new", "--use-angle=vulkan", "--use-vulkan=swiftshader",
        "--enable-unsafe-swiftshader", "--enable-unsafe-webgpu", "--enable-features=Vulkan",
        "--use-webgpu-adapter=swiftshader",
        "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
        "--disable-quic", "--disable-default-apps"]
HARNESS = Path(__file__).resolve().parents[1]
# /node_modules/ is set when a session starts: the shipped lock's packages in the user's cache (npm.py).
ROOTS = {"/web/": HARNESS / "export" / "web", "/page/": Path(__file__).with_name("browser_page"),
         "/peers/": HARNESS / "peers" / "web"}


def chromium() -> str:
    path = os.environ.get("LUTAO_CHROMIUM") or next((p for p in CHROMIUM if Path(p).is_file()), None) \
        or shutil.which("chromium")
    if not path:
        raise RendererUnavailable(f"Chromium not found. Install it with `{INSTALL}`.")
    return path


def _browser_env() -> dict[str, str]:
    """ANGLE's Vulkan back end takes the first Vulkan driver it finds -- lavapipe here, which gives no
    WebGL 2 context through ANGLE -- so it is pointed at the SwiftShader that Chromium ships."""
    env = dict(os.environ)
    # /usr/bin/chromium is Debian's launcher script; the browser and its ICD live in /usr/lib/chromium.
    for d in (Path(chromium()).resolve().parent, Path("/usr/lib/chromium")):
        if (d / "vk_swiftshader_icd.json").is_file():
            env["VK_ICD_FILENAMES"] = str(d / "vk_swiftshader_icd.json")
            break
    return env


class _Handler(http.server.SimpleHTTPRequestHandler):
    def translate_path(self, path: str) -> str:
        path = path.split("?", 1)[0]
        for prefix, root in ROOTS.items():
            if path.startswith(prefix):
                return str(root / path[len(prefix):])
        return str(ROOTS["/page/"] / "index.html")

    def end_headers(self) -> None:
        self.send_header("Cache-Control", "no-store")
        super().end_headers()

    def log_message(self, *args: object) -> None:
        pass


class _Session:
    """Playwright, one Chromium, one page on a loopback server (WebGPU needs a secure context)."""

    def __init__(self) -> None:
        try:
            from playwright.sync_api import Error, sync_playwright
        except ImportError as e:
            raise ToolMissing(f"Playwright for Python is missing ({e}); run `bash scripts/setup.sh`") from None
        self.error = Error
        try:
            ROOTS["/node_modules/"] = npm.node_modules()
        except ToolMissing as e:
            # WebGL and WebGPU pages need no npm package; a three.js page then fails to load its modules.
            print(f"lutao: the engines' npm packages are not available: {e}", file=sys.stderr)
            ROOTS["/node_modules/"] = npm.folder() / "node_modules"
        self.server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
        threading.Thread(target=self.server.serve_forever, daemon=True).start()
        self.pw = sync_playwright().start()
        try:
            self.browser = self.pw.chromium.launch(executable_path=chromium(), headless=True, args=ARGS,
                                                   env=_browser_env())
        except Error as e:
            self.pw.stop()
            raise LutaoError(f"Chromium ({chromium()}) did not start: {str(e).splitlines()[0]}") from None
        self.page = self.browser.new_page()
        self.console: list[str] = []
        self.page.on("console", lambda m: self.console.append(m.text))
        self.page.goto(f"http://127.0.0.1:{self.server.server_address[1]}/page/index.html")
        # A cap against a page that never loads, not a margin: a healthy page is ready in seconds.
        self.page.wait_for_function("window.lutaoReady === true", timeout=600_000)

    def mount(self, folder: Path) -> str:
        """Serve `folder` (an exported bundle) at /bundle/; returns that path."""
        ROOTS["/bundle/"] = Path(folder)
        return "/bundle/"

    def call(self, fn: str, arg: object) -> object:
        try:
            return self.page.evaluate(f"(a) => window.{fn}(a)", arg)
        except self.error as e:
            msg = str(e).splitlines()[0].removeprefix("Error: ").removeprefix("Page.evaluate: ")
            raise LutaoError(f"browser: {msg}") from None

    def close(self) -> None:
        try:
            self.browser.close()
            self.pw.stop()
        finally:
            self.server.shutdown()


@functools.cache
def session() -> _Session:
    s = _Session()
    atexit.register(s.close)
    return s


@functools.cache
def renderer_string(runtime: str) -> str:
    """The page's own renderer string (WEBGL_debug_renderer_info, the WebGPU adapter's info) and the
    browser's version (the user agent string reports only the major version)."""
    s = session()
    return f"{s.call('lutaoRenderer', runtime)} (Chromium {s.browser.version})"


def _texture(name: str, t: TextureInput) -> dict:
    from ..stages.inputs import Unsupported
    if t.srgb or t.internal_format is not None or t.mips:
        raise Unsupported(f"{name}: the browser runner uploads rgba8/rgb8/rgba16f/rgba32f without mipmaps or sRGB")
    data = t.data if t.data.ndim == 3 else t.data[..., None]
    if data.dtype == np.uint8:
        fmt = {4: "rgba8", 3: "rgb8"}.get(data.shape[2])
    else:
        pad = np.zeros((*data.shape[:2], 4), dtype=data.dtype)
        pad[..., 3] = 1
        pad[..., :data.shape[2]] = data
        data = pad
        fmt = {np.dtype(np.float16): "rgba16f", np.dtype(np.float32): "rgba32f"}.get(data.dtype)
    if fmt is None:
        raise Unsupported(f"{name}: {data.dtype} with {data.shape[2]} channels has no browser upload")
    dtype = {np.dtype(np.uint8): "uint8", np.dtype(np.float16): "float16", np.dtype(np.float32): "float32"}[data.dtype]
    return {"name": name, "width": data.shape[1], "height": data.shape[0], "format": fmt, "dtype": dtype,
            "data": base64.b64encode(np.ascontiguousarray(data).tobytes()).decode(),
            "sampler": {"filter": t.filter, "wrap": t.wrap}}


def render(program: Program, inputs: DrawInputs, runtime: str, contract: dict) -> np.ndarray:
    """(H, W, 4) float32, row 0 = bottom, drawn through the bundle module of `runtime`."""
    if runtime not in RUNTIMES:
        raise LutaoError(f"unknown browser runtime {runtime!r}; valid: {', '.join(RUNTIMES)}")
    used = {t.hlsl_name for t in program.frag.textures}
    arg = {"runtime": runtime, "program": contract, "sources": {"vertex": program.vert_src, "fragment": program.frag_src},
           "textures": [_texture(n, t) for n, t in inputs.textures.items() if n in used],
           "uniforms": {k: (list(v) if isinstance(v, tuple) else float(v)) for k, v in inputs.uniforms.items()},
           "width": inputs.width, "height": inputs.height}
    out = session().call("lutaoRender", arg)
    return np.frombuffer(base64.b64decode(str(out)), dtype=np.float32).reshape(inputs.height, inputs.width, 4).copy()


class BrowserRunner:
    """What stages.render wants of a runtime: its renderer's name and one draw."""

    def __init__(self, runtime: str) -> None:
        self.runtime = runtime

    def renderer_string(self) -> str:
        return renderer_string(self.runtime)

    def render(self, program: Program, inputs: DrawInputs) -> np.ndarray:
        if program.contract is None:
            raise LutaoError(f"{program.frag.file}: its manifest has no `programs` entry; run `lutao build`")
        return render(program, inputs, self.runtime, program.contract)
