"""Each web bundle is a real npm package: `npm pack` makes a tarball that installs into an empty
project (offline, the engine a peer the user brings), its pure modules import under their export
names in Node, and the README's code type-checks against the bundle's own .d.ts with TypeScript
(pinned in harness/export's lock) -- a README that calls what the types do not declare fails."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from harness import npm

from . import bundle_pages as bp
from .checkout import REPO_ROOT
from .conftest import HANG_CAP

PACKAGES = {"webgl": "lutao-ao-webgl", "webgpu": "lutao-ao-webgpu", "threejs": "lutao-ao-three", "babylonjs": "lutao-ao-babylon"}
# What a user's page has in scope before the README's code, by engine (the README says what they are).
GLOBALS = {
    "webgl": "declare const gl: WebGL2RenderingContext; declare const canvas: HTMLCanvasElement;\n"
             "declare const depthTexture: WebGLTexture; declare const colorTexture: WebGLTexture;\n"
             "declare const camera: { near: number; far: number; fovY: number }; declare function drawScene(): void;\n",
    "webgpu": "declare const device: GPUDevice; declare const canvas: HTMLCanvasElement; declare const context: GPUCanvasContext;\n"
              "declare const format: GPUTextureFormat; declare const depthTexture: GPUTexture; declare const colorTexture: GPUTexture;\n"
              "declare const camera: { near: number; far: number; fovY: number }; declare function drawScene(): void;\n",
    "threejs": "import type * as THREE from 'three';\ndeclare const renderer: THREE.WebGLRenderer; "
               "declare const scene: THREE.Scene; declare const camera: THREE.PerspectiveCamera;\n",
    # The @babylonjs/core modules' own types, as an ES-module user has them.
    "babylonjs": "import type { Engine } from '@babylonjs/core/Engines/engine.js';\n"
                 "import type { Scene } from '@babylonjs/core/scene.js';\n"
                 "import type { Camera } from '@babylonjs/core/Cameras/camera.js';\n"
                 "declare const engine: Engine; declare const scene: Scene; declare const camera: Camera;\n",
}


def _types(engine: str) -> list[str]:
    # Babylon's declarations carry WebGPU types of their own, which @webgpu/types would redeclare.
    return ["babylonjs"] if engine == "babylonjs" else ["@webgpu/types"]


def _npm(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    res = subprocess.run(["npm", *args], cwd=cwd, capture_output=True, text=True, timeout=HANG_CAP)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return res


@pytest.fixture(scope="module")
def packed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = {}
    root = tmp_path_factory.mktemp("packages")
    for engine in PACKAGES:
        bundle = bp.export(root, engine)
        res = _npm("pack", "--silent", "--pack-destination", str(root), cwd=bundle)
        out[engine] = root / res.stdout.strip().splitlines()[-1]
        out[engine + ":bundle"] = bundle
    return out


@pytest.mark.parametrize("engine", sorted(PACKAGES))
def test_the_tarball_installs_into_an_empty_project_and_imports(packed: dict[str, Path], tmp_path: Path,
                                                                engine: str) -> None:
    pkg = json.loads((packed[engine + ":bundle"] / "package.json").read_text())
    assert pkg["name"] == PACKAGES[engine] and pkg["types"] and pkg["exports"]["."]["types"]
    if engine in ("threejs", "babylonjs"):
        peer = {"threejs": "three", "babylonjs": "@babylonjs/core"}[engine]
        tested = json.loads((REPO_ROOT / "harness" / "export" / "package.json").read_text())["dependencies"][peer]
        assert pkg["peerDependencies"][peer] == f"~{tested}"
    project = tmp_path / "app"
    project.mkdir()
    (project / "package.json").write_text('{"name": "app", "version": "1.0.0", "private": true, "type": "module"}\n')
    # Offline, and the peer not fetched: what the user's project brings is theirs.
    _npm("install", str(packed[engine]), "--offline", "--no-audit", "--no-fund", "--legacy-peer-deps", cwd=project)
    installed = project / "node_modules" / PACKAGES[engine]
    for f in pkg["files"]:
        assert (installed / f.rstrip("/")).exists(), f
    code = (f"const e = await import('{PACKAGES[engine]}/effect');"
            "const p = e.defaults(); e.checkParameters({ radius: 0.7 });"
            "let bad = false; try { e.checkParameters({ radius: -1 }); } catch { bad = true; }"
            "const c = JSON.parse(await (await import('node:fs/promises')).readFile("
            f"new URL(import.meta.resolve('{PACKAGES[engine]}/contract.json'))));"
            "console.log(JSON.stringify({ p, bad, ssao: c.ssao, steps: e.plan(p, 64, 48).map((s) => s.pass) }));")
    res = subprocess.run(["node", "--input-type=module", "-e", code], cwd=project, capture_output=True, text=True,
                         timeout=HANG_CAP)
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout)
    assert got["bad"] and got["p"]["radius"] == 0.5 and got["steps"] == ["encode", "ssao", "blur", "composite"]


@pytest.mark.parametrize("engine", sorted(PACKAGES))
def test_the_readme_code_type_checks_against_the_bundles_declarations(packed: dict[str, Path], tmp_path: Path,
                                                                      engine: str) -> None:
    modules = npm.node_modules()
    tsc = modules / "typescript" / "bin" / "tsc"
    project = tmp_path / "ts"
    shutil.copytree(packed[engine + ":bundle"], project / "lutao")
    (project / "node_modules").symlink_to(modules)
    readme = (project / "lutao" / "README.md").read_text()
    code = bp.readme_code(readme)
    if "```js properties" in readme:          # the properties block runs after the main code
        code += "\n" + bp.readme_code(readme, "properties")
    (project / "readme.ts").write_text(GLOBALS[engine] + code + "\nexport {};\n")
    (project / "tsconfig.json").write_text(json.dumps({"compilerOptions": {
        "target": "ES2022", "module": "ESNext", "moduleResolution": "bundler", "strict": True, "noEmit": True,
        "lib": ["ES2022", "DOM"], "types": _types(engine),
        "allowJs": False, "skipLibCheck": True}, "files": ["readme.ts"]}))
    res = subprocess.run(["node", str(tsc), "-p", "tsconfig.json"], cwd=project, capture_output=True, text=True,
                         timeout=HANG_CAP)
    assert res.returncode == 0, res.stdout[-3000:]
    if engine == "babylonjs":
        return      # Babylon's own declarations do not check without skipLibCheck (WebGPU names they lack)
    # The declarations themselves, every one, checked without skipLibCheck.
    decls = sorted(str(p.relative_to(project)) for p in (project / "lutao").glob("*.d.ts"))
    (project / "tsconfig.json").write_text(json.dumps({"compilerOptions": {
        "target": "ES2022", "module": "ESNext", "moduleResolution": "bundler", "strict": True, "noEmit": True,
        "lib": ["ES2022", "DOM"], "types": _types(engine),
        "skipLibCheck": False}, "files": decls}))
    res = subprocess.run(["node", str(tsc), "-p", "tsconfig.json"], cwd=project, capture_output=True, text=True,
                         timeout=HANG_CAP)
    assert res.returncode == 0, res.stdout[-3000:]


def test_a_readme_calling_what_the_types_do_not_declare_fails_the_check(packed: dict[str, Path], tmp_path: Path) -> None:
    """The type check can fail: a README that passes an unknown option is refused."""
    modules = npm.node_modules()
    tsc = modules / "typescript" / "bin" / "tsc"
    project = tmp_path / "ts"
    shutil.copytree(packed["webgl:bundle"], project / "lutao")
    (project / "node_modules").symlink_to(modules)
    code = bp.readme_code((project / "lutao" / "README.md").read_text()).replace("radius: 0.5", "radius: 0.5, gbufferFrom: 1")
    (project / "readme.ts").write_text(GLOBALS["webgl"] + code + "\nexport {};\n")
    (project / "tsconfig.json").write_text(json.dumps({"compilerOptions": {
        "target": "ES2022", "module": "ESNext", "moduleResolution": "bundler", "strict": True, "noEmit": True,
        "lib": ["ES2022", "DOM"], "skipLibCheck": True}, "files": ["readme.ts"]}))
    res = subprocess.run(["node", str(tsc), "-p", "tsconfig.json"], cwd=project, capture_output=True, text=True,
                         timeout=HANG_CAP)
    assert res.returncode != 0 and "gbufferFrom" in res.stdout


UMD = """/// <reference types="babylonjs" />
import { lutaoBabylon } from './lutao/lutao-babylon-umd.js';
declare const scene: BABYLON.Scene; declare const camera: BABYLON.Camera;
const { LutaoAORenderingPipeline } = lutaoBabylon(BABYLON);
const ao = new LutaoAORenderingPipeline('lutaoAO', scene, camera, { radius: 0.5 });
await ao.ready;
ao.radius = 0.8;
ao.output = LutaoAORenderingPipeline.OUTPUT.AO;
export {};
"""


@pytest.mark.parametrize("code", ["as written", "an unknown option"])
def test_the_babylon_script_tag_entry_type_checks_against_its_declarations(packed: dict[str, Path], tmp_path: Path,
                                                                           code: str) -> None:
    """lutao-babylon-umd.js (the README's last line: `lutaoBabylon(BABYLON)` on the babylonjs build):
    the same pipeline, typed on the BABYLON namespace; an option it does not take fails the check."""
    modules = npm.node_modules()
    project = tmp_path / "ts"
    shutil.copytree(packed["babylonjs:bundle"], project / "lutao")
    (project / "node_modules").symlink_to(modules)
    text = UMD if code == "as written" else UMD.replace("radius: 0.5", "radius: 0.5, totalStrength: 3")
    (project / "readme.ts").write_text(text)
    (project / "tsconfig.json").write_text(json.dumps({"compilerOptions": {
        "target": "ES2022", "module": "ESNext", "moduleResolution": "bundler", "strict": True, "noEmit": True,
        "lib": ["ES2022", "DOM"], "types": ["babylonjs"], "skipLibCheck": True}, "files": ["readme.ts"]}))
    res = subprocess.run(["node", str(modules / "typescript" / "bin" / "tsc"), "-p", "tsconfig.json"], cwd=project,
                         capture_output=True, text=True, timeout=HANG_CAP)
    if code == "as written":
        assert res.returncode == 0, res.stdout[-3000:]
    else:
        assert res.returncode != 0 and "totalStrength" in res.stdout, res.stdout[-3000:]
