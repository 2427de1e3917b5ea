"""lutao as a user installs it (issue 27): the two wheels in a fresh virtual environment, every
command run from an empty folder, no file of the checkout opened (the environment's audit hook)."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from .conftest import Installed


def _ok(res, what: str) -> None:
    assert res.returncode == 0, f"{what}: exit {res.returncode}\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    assert "Traceback" not in res.stderr, res.stderr[-3000:]


def test_the_wheel_carries_every_data_file_and_no_node_modules(installed: Installed) -> None:
    [wheel] = sorted((installed.root / "dist").glob("lutao-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    for must in ("harness/_assets/hlsl_src/ssao_lut.hlsl", "harness/_assets/hlsl_src/lutao.toml",
                 "harness/_assets/glsl_es/manifest.json", "harness/_assets/wgsl/manifest.json",
                 "harness/_assets/schema/package.schema.json", "harness/_assets/scripts/mesa_tools/build.sh",
                 "harness/export/web/lutao-three.js", "harness/export/web/lutao-bundle.d.ts",
                 "harness/export/package-lock.json", "harness/runners/browser_page/index.html",
                 "harness/peers/web/peers.js", "harness/toolchain/gles2_appendix_a.conf"):
        assert must in names, must
    assert not [n for n in names if "node_modules" in n]
    from .checkout import REPO_ROOT
    for folder in ("glsl_es", "wgsl", "hlsl_src", "schema"):
        committed = {p.name for p in (REPO_ROOT / folder).iterdir() if p.is_file()}
        assert committed == {n.rsplit("/", 1)[1] for n in names if n.startswith(f"harness/_assets/{folder}/")}, folder


def test_the_installed_lutao_reads_its_own_copy(installed: Installed) -> None:
    res = installed.lutao("doctor")
    assert "Traceback" not in res.stderr
    code = "import harness, harness.assets as a; print(harness.__file__); print(a.ROOT); print(a.REPO_ROOT)"
    import subprocess
    out = subprocess.run([str(installed.python), "-c", code], capture_output=True, text=True, cwd=installed.home,
                         check=True).stdout.split()
    assert out[0].startswith(str(installed.venv)) and out[1].startswith(str(installed.venv)), out
    assert out[2] == "None"


def test_a_checkout_file_opened_by_the_installed_lutao_is_caught(installed: Installed) -> None:
    """The guard itself can fail: a process of the environment that reads the checkout dies."""
    import subprocess

    from .checkout import REPO_ROOT
    res = subprocess.run([str(installed.python), "-c", f"open({str(REPO_ROOT / 'README.md')!r}).read()"],
                         capture_output=True, text=True, cwd=installed.home)
    assert res.returncode != 0 and "opened a file of the checkout" in res.stderr


def test_a_users_package_goes_through_init_build_matrix_export_bake_score(installed: Installed, gl_ok: None,
                                                                          wgpu_ok: None, tmp_path: Path) -> None:
    home = tmp_path
    _ok(installed.lutao("init", "shaders", cwd=home), "init")
    _ok(installed.lutao("build", "--src", "shaders", "--out", "build", cwd=home), "build --src")
    assert (home / "build" / "glsl_es" / "manifest.json").is_file() and (home / "build" / "wgsl").is_dir()
    res = installed.lutao("build", "--out", "catalog", "--target", "es300", "--variant", "ssao_lut.default",
                          "--variant", "fullscreen.default", cwd=home)
    _ok(res, "build of lutao's packaged catalog")
    res = installed.lutao("build", cwd=home)
    assert res.returncode == 2 and "give --out DIR" in res.stderr, res.stderr
    from harness.stages import artifacts
    artifacts.save_png(home / "scene.png", np.tile(np.linspace(0, 1, 32, dtype=np.float32)[None, :, None], (32, 1, 3)))
    res = installed.lutao("matrix", "--src", "shaders", "--out", "conf", "--runtime", "gl", "--runtime", "wgpu",
                          *_inputs(home / "build"), cwd=home)
    _ok(res, "matrix --src")
    results = json.loads((home / "conf" / "results.json").read_text())
    assert len(results["records"]) == 5 and all(r["status"] == "pass" for r in results["records"]), results
    for engine in ("webgl", "webgpu", "threejs", "babylonjs", "unity"):
        _ok(installed.lutao("export", "--engine", engine, "--out", f"bundle-{engine}", cwd=home), f"export {engine}")
        assert any((home / f"bundle-{engine}").iterdir())
    _ok(installed.lutao("bake", cwd=home), "bake")
    assert (home / "lut_paper_rgba8.png").is_file()
    artifacts.save_png(home / "blank.png", np.ones((96, 96), np.float32))
    res = installed.lutao("score", "blank.png", "--scene", "crease", "--json", cwd=home)
    _ok(res, "score")
    assert json.loads(res.stdout)["score"] > 0
    # Nothing but what the user named was written.
    assert sorted(p.name for p in home.iterdir()) == sorted(
        ["shaders", "build", "catalog", "scene.png", "conf", "blank.png", "lut_paper_rgba8.png"]
        + [f"bundle-{e}" for e in ("webgl", "webgpu", "threejs", "babylonjs", "unity")])


def _inputs(build: Path) -> list[str]:
    """--input for every texture the package's programs sample and --uniform for every value they read."""
    man = json.loads((build / "glsl_es" / "manifest.json").read_text())
    names = sorted({s["texture"] for st in man["stages"].values() for s in st["samplers"]})
    counts = {"float": 1, "vec2": 2, "vec3": 3, "vec4": 4}
    uniforms = {u["member"] or u["name"]: counts[u["type"]] for st in man["stages"].values() for u in st["uniforms"]}
    return ([a for n in names for a in ("--input", f"{n}=scene.png")]
            + [a for n, c in sorted(uniforms.items()) for a in ("--uniform", f"{n}={','.join(['0.75'] * c)}")])


@pytest.mark.timing
def test_peers_quick_from_the_installed_lutao(installed: Installed, browser_ok: None, tmp_path: Path) -> None:
    """`lutao peers --quick` as a user runs it: the engines' npm packages come from the lock the wheel
    ships, installed into the user's cache (harness/npm.py), the pages from the wheel."""
    from harness.peers import run
    res = installed.lutao("peers", "--quick", "--out", "peers", cwd=tmp_path)
    _ok(res, "peers --quick")
    out = tmp_path / "peers"
    data = json.loads((out / "peers.json").read_text())
    kinds = {r["kind"] for r in data["rows"]}
    assert {p["name"] for p in run.config()["peer"]} | {"lutao"} == kinds
    for r in data["rows"]:
        assert set(r["scores"]) == set(data["scenes"]) and r["ms_median"] > 0, r["entry"]
    assert not data["geometry_failed"] and len(data["claims"]) == 2
    assert "ahead of every peer?" in (out / "peers.md").read_text()
    assert (out / "peers-three.png").is_file() and (out / "peers-babylon.png").is_file()
    assert "ahead of every peer" in res.stdout


def test_doctor_warns_of_a_tool_version_lutao_is_not_tested_with(tmp_path: Path) -> None:
    """A naga of another version in lutao's tools folder is found first and flagged with the tested one."""
    import os

    from .conftest import lutao
    fake = tmp_path / "cache" / "lutao" / "tools" / "bin" / "naga"
    fake.parent.mkdir(parents=True)
    fake.write_text("#!/bin/sh\necho 29.0.0\n")
    fake.chmod(0o755)
    res = lutao("doctor", env=os.environ | {"XDG_CACHE_HOME": str(tmp_path / "cache")})
    line = next(ln for ln in res.stdout.splitlines() if " naga " in f" {ln} ")
    assert line.startswith("warn") and "29.0.0" in line and "tested with 30.0.1" in line, res.stdout


def test_lutaos_own_matrix_and_report_from_the_installed_lutao(installed: Installed, gl_ok: None, wgpu_ok: None,
                                                               tmp_path: Path) -> None:
    """Two cells of lutao's own matrix on its packaged programs (worker processes of the installed
    environment, under the same audit hook), then the report, all under --out."""
    (tmp_path / "tiny.toml").write_text('[defaults]\nscene = ["crease"]\nresolution = [[32, 32]]\nlut_format = ["rgba8"]\n'
                                        'lut_filter = ["nearest"]\npremultiplied = [false]\n\n[full]\nscene = ["crease"]\n'
                                        'resolution = [[32, 32]]\n\n[[group]]\nquick = true\nshader = ["ssao_lut"]\n'
                                        'variant = ["default"]\nlut_encoding = ["paper"]\ntarget = ["es300", "wgsl"]\n')
    res = installed.lutao("matrix", "--matrix", "tiny.toml", "--out", "run/matrix", "--no-progress", cwd=tmp_path)
    _ok(res, "matrix --matrix")
    recs = [json.loads(ln) for ln in (tmp_path / "run" / "matrix" / "results.jsonl").read_text().splitlines()]
    cells = [r for r in recs if "status" in r]
    assert len(cells) == 2 and all(r["status"] == "pass" for r in cells), cells
    assert all(r["shader_file"].startswith(("glsl_es/", "wgsl/")) for r in cells)
    _ok(installed.lutao("report", "--out", "run", cwd=tmp_path), "report")
    assert (tmp_path / "run" / "report.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "tiny.toml"]
