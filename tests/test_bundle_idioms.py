"""The engines' idioms, as a test of the README's code: each three.js and Babylon.js README's main
code, then its ```js properties block (`aoPass.radius = 0.8`, `ao.output = ...OUTPUT.AO`), run
verbatim in the user's scene in headless Chromium, inside an app's post chain (ACES tone mapping and
bloom after the AO, placed as the README says). The AO must then be the model's at radius 0.8 and
the canvas the AO alone, untouched by the chain (and touched when the README's placement is not
followed); an unknown property write (`ao.totalStrength = 3`, SSAO2's name;
`aoPass.samples = 16`, GTAOPass's) must throw naming the property and the valid ones, a value out of
range must throw and change nothing, and the OUTPUT enum must be frozen and name exactly the modes
the contract has. The Babylon page loads no `babylonjs` script: the bundle imports @babylonjs/core.
The bundles' own modules are also read for what they must not do: read or write a global, touch a
Babylon member that is `_`-prefixed (private). A planted bug of each kind -- a setter that drops
the value, the guard removed, the enum naming another mode, the output mode not passed to the
composite, a global instance list, a private Babylon member -- fails it. The raw WebGL / WebGPU
modules are read the same way, and on the README's page three more effects made by the module
itself add no global and grow none (the page's own instance list comes from its recorder)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from . import bundle_pages as bp
from .test_bundle_readmes import REGIONS, THREE_REGIONS, _judge

pytestmark = pytest.mark.timing

ENGINES = {
    # engine: (scene, the class's name in the README, an unknown property a peer's user would write)
    "threejs": ("three_scene.js", "LutaoAOPass", "samples"),
    "babylonjs": ("babylon_scene.js", "LutaoAORenderingPipeline", "totalStrength"),
}


@pytest.fixture(scope="module")
def bundles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("idioms")
    return {e: bp.export(tmp, e) for e in ENGINES}


# The app's own post chain around the README's code, as a real app has it: tone mapping (ACES) and
# bloom after the AO. three.js: set on the renderer before, a bloom pass put right after the AO pass
# (the README's properties block then turns the passes after it off); Babylon.js: a
# DefaultRenderingPipeline made before lutao's (the README: make lutao's last for the AO view), or
# after it (`late`: the chain then changes the view, which the test must see).
THREE_BEFORE = """import { ACESFilmicToneMapping, Vector2 } from 'three';
import { UnrealBloomPass } from 'three/addons/postprocessing/UnrealBloomPass.js';
renderer.toneMapping = ACESFilmicToneMapping;
"""
THREE_AFTER_MAIN = "composer.insertPass(new UnrealBloomPass(new Vector2(256, 256), 0.8, 0.4, 0.5), composer.passes.indexOf(aoPass) + 1);\n"
BABYLON_CHAIN = """import { DefaultRenderingPipeline } from '@babylonjs/core/PostProcesses/RenderPipeline/Pipelines/defaultRenderingPipeline.js';
import { ImageProcessingConfiguration } from '@babylonjs/core/Materials/imageProcessingConfiguration.js';
const chain = new DefaultRenderingPipeline('chain', true, scene, [camera]);
chain.bloomEnabled = true; chain.bloomWeight = 0.8; chain.imageProcessingEnabled = true;
chain.imageProcessing.toneMappingEnabled = true;
chain.imageProcessing.toneMappingType = ImageProcessingConfiguration.TONEMAPPING_ACES;
"""


def page_code(readme: str, engine: str, late: bool = False) -> str:
    """The README's main code and its properties block inside the app's post chain (above)."""
    main, props = bp.readme_code(readme), bp.readme_code(readme, "properties")
    if engine == "threejs":
        if late:          # the README's step that takes the passes after it off, left out
            props = "\n".join(line for line in props.splitlines() if not line.startswith("for "))
        return THREE_BEFORE + main + "\n" + THREE_AFTER_MAIN + props
    return (main + "\n" + BABYLON_CHAIN if late else BABYLON_CHAIN + main) + "\n" + props


def _check(tmp_path: Path, bundle: Path, engine: str, late: bool = False) -> dict:
    scene, cls, unknown = ENGINES[engine]
    code = page_code((bundle / "README.md").read_text(), engine, late)
    page = bp.open_page(bp.page_folder(tmp_path, bundle, scene, code=code))
    try:
        if engine == "babylonjs":
            assert page.js("typeof window.BABYLON") == "undefined", "the page loaded Babylon's UMD build"
        page.step()
        said = page.js(f"""async () => {{
            const a = lutaoDebug.instances[0];
            const {{ {cls} }} = await import('./lutao/{"lutao-three.js" if engine == "threejs" else "lutao-babylon.js"}');
            const out = {{ params: a.parameters, frozen: Object.isFrozen({cls}.OUTPUT), modes: Object.values({cls}.OUTPUT),
                          valid: a.contract.effect.parameters.output.values }};
            try {{ a.{unknown} = 3; out.unknown = 'no error'; }} catch (e) {{ out.unknown = e.message; }}
            out.unknownKept = Object.prototype.hasOwnProperty.call(a, '{unknown}');
            try {{ a.radius = -1; out.range = 'no error'; }} catch (e) {{ out.range = e.message; }}
            out.radiusAfter = a.radius;
            return out;
        }}""")
        assert said["params"]["radius"] == 0.8 and said["params"]["output"] == "ao", said
        assert said["frozen"] and sorted(said["modes"]) == sorted(said["valid"]), said
        assert unknown in said["unknown"] and "radius" in said["unknown"], said      # names it and the valid ones
        assert not said["unknownKept"], said
        assert "radius" in said["range"] and said["radiusAfter"] == 0.8, said
        # The AO is the model's at the radius the property set.
        program = page.js("lutaoDebug.instances[0].contract.ssao")
        figures = _judge(page, program, 0.8, THREE_REGIONS if engine == "threejs" else REGIONS)
        # The canvas shows the AO alone (grey), the blurred AO's values, past the app's tone mapping and bloom.
        ao = page.image("ao_blurred")[..., 0].astype(np.float64)
        want = np.round(ao * 255)
        canvas = page.canvas()[..., :3].astype(np.float64)
        off = float(np.abs(canvas[..., 0] - want).max())
        assert off <= 1.0, f"the canvas is not the AO view: {off} of 255 away"
        assert np.array_equal(canvas[..., 0], canvas[..., 1]) and np.array_equal(canvas[..., 0], canvas[..., 2])
        page.check_errors()
        return figures
    finally:
        page.close()


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_the_readmes_properties_and_output_enum_work_as_written(browser_ok: None, bundles: dict[str, Path],
                                                                tmp_path: Path, engine: str) -> None:
    print(engine, _check(tmp_path, bundles[engine], engine))


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_the_apps_chain_after_the_ao_changes_its_view_unless_the_readme_says_how(browser_ok: None, tmp_path: Path,
                                                                                bundles: dict[str, Path],
                                                                                engine: str) -> None:
    """The check above can see a washed-out AO view: without the README's step (three.js: the passes
    after the AO pass left on; Babylon.js: the app's pipeline made after lutao's) it fails."""
    with pytest.raises(AssertionError, match="the canvas is not the AO view"):
        _check(tmp_path, bundles[engine], engine, late=True)


# Each a bug the idioms could have, planted in the exported bundle (file, text, replacement): the
# test above must fail on it, in each engine.
PLANTS = {
    "a property setter that drops the value": ("lutao-effect.js", "set: (v) => setParameters({ [k]: v })", "set: () => {}"),
    "the guard on unknown properties removed": ("lutao-effect.js", "      if (!(key in target)) {\n",
                                                "      if (false) {\n"),
    "OUTPUT.AO naming the composited mode": ("lutao-effect.js", "Object.freeze({ AO: 'ao',",
                                             "Object.freeze({ AO: 'composited',"),
    "the output mode not passed to the composite": ("lutao-effect.js", "OUTPUTS[params.output]", "OUTPUTS.composited"),
}
RUNS = [(e, n) for e in sorted(ENGINES) for n in sorted(PLANTS)]


@pytest.mark.parametrize(("engine", "name"), RUNS, ids=[f"{e}: {n}" for e, n in RUNS])
def test_a_planted_idiom_bug_fails_the_test(browser_ok: None, bundles: dict[str, Path], tmp_path: Path,
                                            engine: str, name: str) -> None:
    from playwright.sync_api import Error as PageError
    f, old, new = PLANTS[name]
    bundle = tmp_path / "planted"
    shutil.copytree(bundles[engine], bundle)
    text = (bundle / f).read_text()
    assert text.count(old) == 1, (name, "the plant's text is not in the glue")
    (bundle / f).write_text(text.replace(old, new))
    with pytest.raises((AssertionError, PageError)):
        _check(tmp_path, bundle, engine)


# ---- what the modules must not do -------------------------------------------------------------------

# A global read or written (the window, globalThis, a debug registry) and a `_`-prefixed camelCase
# member of anything (the engines' private API: _currentRenderTarget, _readTexturePixels,
# _prePassEffectConfiguration, _gl; `_PascalCase` names are the shaders' HLSL uniforms and textures,
# _ZBufferParams, _SampleTex). A bare BABYLON global would throw on the test's page, which has none.
# Comments are not code.
FORBIDDEN = {"a global": re.compile(r"\b(globalThis|window|lutaoDebug)\b"),
             "a private member": re.compile(r"\.\s*_[a-z]\w*")}
MODULES = {"threejs": ("lutao-three.js",), "babylonjs": ("lutao-babylon.js", "lutao-babylon-umd.js")}


def _code(text: str) -> str:
    # Line comments and block comments out; string contents kept (an import path is code).
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(re.sub(r"(^|\s)//.*$", "", line) for line in text.splitlines())


def violations(text: str) -> list[str]:
    """What a bundle module does that it must not: (what, line) for each use."""
    out = []
    for n, line in enumerate(_code(text).splitlines(), 1):
        for what, rx in FORBIDDEN.items():
            if rx.search(line):
                out.append(f"{what}, line {n}: {line.strip()}")
    return out


@pytest.mark.parametrize("engine", sorted(MODULES))
def test_the_bundles_modules_use_no_global_and_no_private_engine_member(bundles: dict[str, Path], engine: str) -> None:
    for m in (*MODULES[engine], "lutao-effect.js", "lutao-bundle.js", "lutao-uniforms.js"):
        assert violations((bundles[engine] / m).read_text()) == [], m
    if engine == "babylonjs":
        # The README's import is the ES-module build, on @babylonjs/core only.
        esm = _code((bundles[engine] / "lutao-babylon.js").read_text())
        imports = re.findall(r"^import .*?from '([^']+)'|^import '([^']+)'", esm, re.M)
        sources = sorted({a or b for a, b in imports})
        assert sources and all(s.startswith("@babylonjs/core/") or s.startswith("./") for s in sources), sources


@pytest.mark.parametrize("planted", [
    "globalThis.lutaoDebug?.instances?.push(self);",
    "const B = globalThis.BABYLON;",
    "const t = engine._currentRenderTarget;",
    "pp._prePassEffectConfiguration = cfg;",
    "const px = engine._readTexturePixels(t, w, h);",
    "window.lutaoDebug = { instances: [] };",
])
def test_the_module_check_finds_each_planted_use(planted: str) -> None:
    assert violations(f"// a comment: globalThis._x\nconst ok = 1;\n{planted}\n") != []
    assert violations("// globalThis._x\nconst slots = {}; if ('_SampleTex' in slots) f();\n") == []


# ---- the raw APIs' modules: no global, none growing per instance ---------------------------------

RAW = {"webgl": ("webgl_scene.js", "lutao-webgl.js", "gl, { width: 64, height: 48 }"),
       "webgpu": ("webgpu_scene.js", "lutao-webgpu.js", "device, { width: 64, height: 48, format }")}


@pytest.fixture(scope="module")
def raw_bundles(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("raw-idioms")
    return {e: bp.export(tmp, e) for e in RAW}


@pytest.mark.parametrize("engine", sorted(RAW))
def test_the_raw_apis_modules_use_no_global(raw_bundles: dict[str, Path], engine: str) -> None:
    for m in (RAW[engine][1], "lutao-effect.js", "lutao-bundle.js", "lutao-uniforms.js"):
        assert violations((raw_bundles[engine] / m).read_text()) == [], m


def _globals_grown(tmp_path: Path, bundle: Path, engine: str) -> dict:
    """Three more effects made on the README's page by the bundle's own module (a URL the page's
    recorder does not stand in front of): the global names added, and the page's own instance list."""
    scene, module, args = RAW[engine]
    page = bp.open_page(bp.page_folder(tmp_path, bundle, scene), "?w=64&h=48")
    try:
        page.step()
        return page.js(f"""async () => {{
            const m = await import('./lutao/{module}?direct');
            const names = new Set(Object.getOwnPropertyNames(globalThis));
            const listed = lutaoDebug.instances.length;
            const made = [];
            for (let i = 0; i < 3; i++) made.push(await m.createLutaoAO({args}));
            for (const a of made) a.dispose();
            return {{ added: Object.getOwnPropertyNames(globalThis).filter((n) => !names.has(n)),
                      listed: lutaoDebug.instances.length - listed }};
        }}""")
    finally:
        page.close()


@pytest.mark.parametrize("engine", sorted(RAW))
def test_no_global_grows_per_instance(browser_ok: None, raw_bundles: dict[str, Path], tmp_path: Path,
                                      engine: str) -> None:
    grown = _globals_grown(tmp_path, raw_bundles[engine], engine)
    assert grown == {"added": [], "listed": 0}, grown


@pytest.mark.parametrize("engine", sorted(RAW))
def test_a_planted_global_instance_list_fails_both_checks(browser_ok: None, raw_bundles: dict[str, Path],
                                                          tmp_path: Path, engine: str) -> None:
    """The registry the modules used to keep, planted back: the static check and the page both see it."""
    bundle = tmp_path / "planted"
    shutil.copytree(raw_bundles[engine], bundle)
    f = bundle / RAW[engine][1]
    old = "  return effect.guarded(api, 'the AO effect');\n"
    assert f.read_text().count(old) == 1
    f.write_text(f.read_text().replace(old, "  const ao = effect.guarded(api, 'the AO effect');\n"
                                            "  globalThis.lutaoDebug?.instances?.push(ao);\n  return ao;\n"))
    assert violations(f.read_text()) != []
    assert _globals_grown(tmp_path, bundle, engine)["listed"] == 3
