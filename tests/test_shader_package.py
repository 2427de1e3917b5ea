"""Shader packages (issue 22, its second part): `lutao init DIR` writes a documented lutao.toml that
builds as written; a package of other people's shaders (two files, an include, variants of float and
bool defines, per-shader targets, a precision policy) builds with `lutao build --src DIR --out OUT`
into programs and manifests the drivers here confirm, and nothing of lutao's own catalog leaks in;
a malformed package is refused by file and key, writing nothing."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from harness.toolchain import driver_check

from .checkout import REPO_ROOT
from .conftest import Installed, lutao

SHADERS = Path(__file__).with_name("shaders")

PACKAGE = '''[package]
name = "post"
precision = "{precision}"

[[shader]]
name = "tonemap"
source = "tonemap.hlsl"
entry = "PSMain"
stage = "frag"
targets = ["es300", "wgsl"]
[shader.variants]
default = {{ defines = {{ EXPOSURE_BIAS = 0.5 }} }}

[[shader]]
name = "bloom"
source = "bloom.hlsl"
entry = "FragUpsample"
stage = "frag"
[shader.variants]
default = {{}}
hq = {{ defines = {{ HIGH_QUALITY = true }}, doc = "three taps" }}
'''


def _package(root: Path, precision: str = "highp", text: str | None = None) -> Path:
    root.mkdir(parents=True)
    for f in ("tonemap.hlsl", "tonemap_common.h", "bloom.hlsl"):
        shutil.copy(SHADERS / f, root / f)
    (root / "lutao.toml").write_text(text if text is not None else PACKAGE.format(precision=precision))
    return root


def _files(out: Path) -> set[str]:
    return {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}


def test_init_writes_a_package_that_builds_as_written(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    pkg, out = tmp_path / "mine", tmp_path / "build"
    res = lutao("init", str(pkg))
    assert res.returncode == 0, res.stderr
    assert (pkg / "lutao.toml").is_file() and (pkg / "example.hlsl").is_file()
    res = lutao("build", "--src", str(pkg), "--out", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    names = {"example.es100.frag", "example.es300.frag", "example.es300-naga.frag", "example.wgsl",
             "example.wgsl-unroll.wgsl", "manifest.json"}
    assert {Path(f).name for f in _files(out)} == names        # nothing of lutao's own catalog
    assert driver_check.check(out) == []
    again = lutao("init", str(pkg))
    assert again.returncode != 0 and "already exists" in again.stderr and "Traceback" not in again.stderr


def test_a_package_of_other_peoples_shaders_builds_every_variant(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    out = tmp_path / "build"
    res = lutao("build", "--src", str(_package(tmp_path / "post")), "--out", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    files = _files(out)
    # Per-shader targets: tonemap asked for es300 and wgsl only (its loop is not GLSL ES 1.00).
    assert {f for f in files if "tonemap" in f} == {"glsl_es/tonemap.es300.frag", "wgsl/tonemap.wgsl"}
    assert {"glsl_es/bloom.hq.es100.frag", "wgsl/bloom.hq.wgsl", "glsl_es/bloom.es300-naga.frag"} <= files
    man = {f: json.loads((out / f / "manifest.json").read_text()) for f in ("glsl_es", "wgsl")}
    assert man["wgsl"]["package"] == "post" and man["wgsl"]["failed"] == {}
    hq, plain = man["wgsl"]["stages"]["bloom.hq.wgsl"], man["wgsl"]["stages"]["bloom.wgsl"]
    assert hq["defines"] == {"HIGH_QUALITY": True} and hq["entry_point"] == "FragUpsample"
    # The variant's define reached the code: three taps of BloomLow against one.
    taps = [(out / "wgsl" / f).read_text().count("textureSample(BloomLow") for f in ("bloom.hq.wgsl", "bloom.wgsl")]
    assert taps == [3, 1] and plain["defines"] == {}
    assert driver_check.check(out) == []


def test_the_precision_policy_reaches_spirv_cross_and_not_naga(tmp_path: Path) -> None:
    outs = {}
    for p in ("highp", "mediump"):
        outs[p] = tmp_path / f"build-{p}"
        res = lutao("build", "--src", str(_package(tmp_path / p, p)), "--out", str(outs[p]), "--target", "es300",
                    "--target", "es300-naga")
        assert res.returncode == 0, res.stdout + res.stderr
    text = {p: (o / "glsl_es" / "tonemap.es300.frag").read_text() for p, o in outs.items()}
    assert "mediump int" not in text["highp"] and "mediump" in text["mediump"].split("precision mediump float;")[1]
    man = json.loads((outs["mediump"] / "glsl_es" / "manifest.json").read_text())
    assert man["stages"]["tonemap.es300.frag"]["precision_policy"] == "mediump"
    # naga drops RelaxedPrecision, as the template says: its program is the same under both policies.
    naga = [(o / "glsl_es" / "bloom.es300-naga.frag").read_text() for o in outs.values()]
    assert naga[0].split("\n", 2)[2] == naga[1].split("\n", 2)[2]


def test_keep_going_in_a_package_keeps_the_failing_targets_error(tmp_path: Path) -> None:
    text = PACKAGE.format(precision="highp").replace('targets = ["es300", "wgsl"]', 'targets = ["es100", "es300"]')
    out = tmp_path / "build"
    res = lutao("build", "--src", str(_package(tmp_path / "post", text=text)), "--out", str(out), "--keep-going")
    assert res.returncode == 4 and "tonemap.default.es100 failed" in res.stderr, res.stdout + res.stderr
    assert "trip count is known only at run time" in (out / "glsl_es" / "tonemap.es100.frag.error.txt").read_text()
    assert (out / "glsl_es" / "tonemap.es300.frag").is_file()
    man = json.loads((out / "glsl_es" / "manifest.json").read_text())
    assert "tonemap.default.es100" in man["failed"]
    bare = lutao("build", "--src", str(tmp_path / "post"), "--out", str(tmp_path / "none"))
    assert bare.returncode != 0 and not (tmp_path / "none").exists()


BAD = {
    "unknown key": (lambda t: t.replace('precision = "highp"', 'precision = "highp"\nprecison = 1'), "precison"),
    "missing entry": (lambda t: t.replace('entry = "FragUpsample"\n', ""), "'entry' is a required property"),
    "string define": (lambda t: t.replace("HIGH_QUALITY = true", 'HIGH_QUALITY = "yes"'), "HIGH_QUALITY"),
    "bad stage": (lambda t: t.replace('stage = "frag"', 'stage = "pixel"', 1), "pixel"),
    "unknown target": (lambda t: t.replace('"es300", "wgsl"', '"es300", "metal"'), "metal"),
    "missing source": (lambda t: t.replace('source = "bloom.hlsl"', 'source = "glow.hlsl"'), "glow.hlsl is not in"),
    "two names": (lambda t: t.replace('name = "bloom"', 'name = "tonemap"'), "two [[shader]] entries"),
    "no default": (lambda t: t.replace("default = {}\n", ""), "no `default` variant"),
    "wrong entry": (lambda t: t.replace('entry = "FragUpsample"', 'entry = "FragUp"'), "`entry` of shader bloom"),
    "not toml": (lambda t: t.replace("[package]", "[package"), "lutao.toml"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_malformed_package_is_refused_by_file_and_key(tmp_path: Path, case: str) -> None:
    edit, needle = BAD[case]
    pkg = _package(tmp_path / "post", text=edit(PACKAGE.format(precision="highp")))
    out = tmp_path / "build"
    res = lutao("build", "--src", str(pkg), "--out", str(out))
    assert res.returncode != 0 and "Traceback" not in res.stderr, res.stderr
    assert needle in res.stderr and "lutao" in res.stderr.splitlines()[0], res.stderr
    assert not out.exists()                                  # nothing half-written


def test_package_options_are_checked(tmp_path: Path) -> None:
    pkg = _package(tmp_path / "post")
    no_out = lutao("build", "--src", str(pkg))
    assert no_out.returncode != 0 and "--out" in no_out.stderr
    define = lutao("build", "--src", str(pkg), "--out", str(tmp_path / "b"), "--define", "X=1")
    assert define.returncode != 0 and "lutao.toml" in define.stderr
    variant = lutao("build", "--src", str(pkg), "--out", str(tmp_path / "b"), "--variant", "bloom.nope")
    assert variant.returncode != 0 and "bloom.hq" in variant.stderr and not (tmp_path / "b").exists()
    only = lutao("build", "--src", str(pkg), "--out", str(tmp_path / "c"), "--variant", "bloom.hq", "--target", "wgsl")
    assert only.returncode == 0, only.stderr
    assert _files(tmp_path / "c") == {"wgsl/bloom.hq.wgsl", "wgsl/manifest.json"}
    plain = lutao("build", "--src", str(tmp_path), "--out", str(tmp_path / "d"))
    assert plain.returncode != 0 and "lutao init" in plain.stderr


def test_the_readme_package_example_builds_verbatim(gl_ok: None, wgpu_ok: None, installed: Installed,
                                                    tmp_path: Path) -> None:
    """README's worked package, its files taken from the README's blocks as written, builds with the
    README's command run by the installed wheel's `lutao`, as a user runs it; the names it promises
    are in the manifests; without its `targets` line the vertex shader fails ES 1.00 as the README says."""
    import re
    import shlex

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    sec = readme.split("## Your own shaders: a package", 1)[1].split("\n## ", 1)[0]
    (tmp_path / "myfx").mkdir()
    toml = re.search(r"```toml\n(.*?)```", sec, re.S).group(1)
    (tmp_path / "myfx" / "lutao.toml").write_text(toml)
    for block in re.findall(r"```hlsl\n(.*?)```", sec, re.S):
        (tmp_path / block.splitlines()[0].removeprefix("// ")).write_text(block)
    cmd = shlex.split(re.search(r"```sh\nlutao (.*?)\n```", sec, re.S).group(1))
    r = installed.lutao(*cmd, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    es = json.loads((tmp_path / "build/myfx/glsl_es/manifest.json").read_text())["stages"]
    assert set(es) == {"grade.es100.frag", "grade.es300.frag", "grade.warm.es100.frag", "grade.warm.es300.frag",
                       "quad.es300.vert"}
    assert "_Grade.Lift" in {u["name"] for u in es["grade.es300.frag"]["uniforms"]}
    assert es["grade.warm.es300.frag"]["defines"] == {"GAIN": 1.25, "WARM": True}
    assert {s["precision_policy"] for s in es.values()} == {"mediump"}
    (tmp_path / "myfx" / "lutao.toml").write_text(re.sub(r'targets = \["es300", "wgsl"\].*\n', "", toml))
    r = installed.lutao(*[("build/other" if a == "build/myfx" else a) for a in cmd], cwd=tmp_path)
    assert r.returncode == 4 and "quad.default.es100" in r.stderr and "has no unsigned integers" in r.stderr, r.stderr
    assert not (tmp_path / "build/other").exists()


def test_the_readme_conformance_run_works_verbatim(gl_ok: None, wgpu_ok: None, installed: Installed,
                                                   tmp_path: Path) -> None:
    """README's `lutao matrix --src myfx` command, as written and run by the installed wheel's
    `lutao`, on the README's package and a photo of the user's own (here: seeded noise over a gradient)."""
    import re
    import shlex

    import numpy as np
    import OpenImageIO as oiio

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    pkg = readme.split("## Your own shaders: a package", 1)[1].split("\n## ", 1)[0]
    (tmp_path / "myfx").mkdir()
    (tmp_path / "myfx" / "lutao.toml").write_text(re.search(r"```toml\n(.*?)```", pkg, re.S).group(1))
    for block in re.findall(r"```hlsl\n(.*?)```", pkg, re.S):
        (tmp_path / block.splitlines()[0].removeprefix("// ")).write_text(block)
    rng = np.random.default_rng(5)
    y, x = np.mgrid[0:40, 0:56]
    photo = np.stack([x / 56, y / 40, 0.5 + 0.0 * x, 1.0 + 0.0 * x], -1) * 0.8 + rng.uniform(0, 0.2, (40, 56, 4))
    assert oiio.ImageBuf(photo.astype(np.float32)).write(str(tmp_path / "photo.png"), "uint8")
    sec = readme.split("## Your own shaders: the conformance run", 1)[1].split("\n## ", 1)[0]
    cmd = shlex.split(re.search(r"```sh\nlutao (.*?)\n```", sec, re.S).group(1))
    r = installed.lutao(*cmd, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    recs = json.loads((tmp_path / "out/myfx/results.json").read_text())["records"]
    # Every fragment variant on every target the package lists, and its mediump twins.
    assert {(x["variant"], x["target"], x["precision"]) for x in recs} >= {
        ("default", "es100", "mediump"), ("warm", "wgsl", "highp"), ("warm", "wgsl", "mediump-fp16emu")}
    assert all(x["status"] in ("pass", "warn") for x in recs) and any(x["status"] == "pass" for x in recs)


def _own_copy(tmp_path: Path) -> Path:
    # Named as the repository's folder: each program's header names its source as folder/file.
    src = tmp_path / "hlsl_src"
    shutil.copytree(REPO_ROOT / "hlsl_src", src)
    return src


def test_lutaos_own_shaders_are_one_package_built_byte_identical(tmp_path: Path) -> None:
    """hlsl_src/lutao.toml is what `lutao build` reads; a copy of the folder builds through it into
    exactly the committed programs and manifests."""
    src, out = _own_copy(tmp_path), tmp_path / "out"
    r = lutao("build", "--src", str(src), "--out", str(out), "--no-cache")
    assert r.returncode == 0, r.stderr
    programs = [p for f in ("glsl_es", "wgsl") for p in (REPO_ROOT / f).iterdir() if p.name != "manifest.json"]
    assert f"{len(programs)} built now checked against their text" in r.stdout
    for folder in ("glsl_es", "wgsl"):
        mine = sorted(p.name for p in (out / folder).iterdir())
        assert mine == sorted(p.name for p in (REPO_ROOT / folder).iterdir())
        for name in mine:
            assert (out / folder / name).read_bytes() == (REPO_ROOT / folder / name).read_bytes(), name


def test_a_catalog_package_reads_its_own_catalog_and_contract(tmp_path: Path) -> None:
    src = _own_copy(tmp_path)
    # A variant the repository does not have (a KeyError traceback before packages) builds, and the
    # package's own contract describes it.
    vt = (src / "variants.toml").read_text()
    (src / "variants.toml").unlink()
    (src / "mine.toml").write_text(vt.replace("[shaders.ao_composite.variants]",
                                              "[shaders.ao_composite.variants]\nsecond = { defines = {} }", 1))
    (src / "lutao.toml").write_text((src / "lutao.toml").read_text().replace('"variants.toml"', '"mine.toml"'))
    out = tmp_path / "out"
    r = lutao("build", "--src", str(src), "--out", str(out), "--variant", "ao_composite.second", "--variant",
              "fullscreen.default", "--target", "es300")
    assert r.returncode == 0, r.stderr
    man = json.loads((out / "glsl_es" / "manifest.json").read_text())
    assert "ao_composite.second.es300" in man["programs"] and man["pipelines"]
    # Without a contract (it is optional) the manifests carry the stages only.
    (src / "lutao.toml").write_text("\n".join(ln for ln in (src / "lutao.toml").read_text().splitlines()
                                              if not ln.startswith("contract")) + "\n")
    r = lutao("build", "--src", str(src), "--out", str(tmp_path / "bare"), "--variant", "ao_composite.second",
              "--variant", "fullscreen.default", "--target", "es300")
    assert r.returncode == 0, r.stderr
    bare = json.loads((tmp_path / "bare" / "glsl_es" / "manifest.json").read_text())
    assert "programs" not in bare and "ao_composite.second.es300.frag" in bare["stages"]


@pytest.mark.parametrize("case", ["no_package_file", "missing_catalog", "both_forms"])
def test_a_wrong_catalog_package_is_refused_by_name(tmp_path: Path, case: str) -> None:
    src = _own_copy(tmp_path)
    if case == "no_package_file":
        (src / "lutao.toml").unlink()
        want = "catalog = \\\"variants.toml\\\""
    elif case == "missing_catalog":
        (src / "variants.toml").unlink()
        want = "its catalog variants.toml is not in"
    else:
        (src / "lutao.toml").write_text((src / "lutao.toml").read_text() + '\n[[shader]]\nname = "x"\nsource = "x.hlsl"\n'
                                        'entry = "main"\nstage = "frag"\n')
        want = "lutao.toml"
    r = lutao("build", "--src", str(src), "--out", str(tmp_path / "out"))
    assert r.returncode == 2 and want.replace("\\", "") in r.stderr.replace("\\", "") and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("plant", ["uniform_name", "sampler_name", "wgsl_binding", "input_name", "wgsl_member"])
def test_lutaos_own_manifest_is_checked_against_its_programs(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                             plant: str) -> None:
    """The manifest lutao writes by its conventions, with one entry planted wrong, is caught by the
    check every `lutao build` runs (the program's own text, then the drivers)."""
    root = tmp_path / "root"
    for d in ("glsl_es", "wgsl"):
        shutil.copytree(REPO_ROOT / d, root / d)
    folder = "wgsl" if plant.startswith("wgsl") else "glsl_es"
    mp = root / folder / "manifest.json"
    man = json.loads(mp.read_text())
    name = "ssao_lut.wgsl" if folder == "wgsl" else "ssao_lut.es300.frag"
    st = man["stages"][name]
    if plant == "uniform_name":
        st["uniforms"][1]["name"] = "_Globals._SampleRang"
    elif plant == "sampler_name":
        st["textures"][0]["name"] = "_CameraDepthNormals"
    elif plant == "wgsl_binding":
        st["textures"][1]["unit"] += 1
    elif plant == "wgsl_member":
        st["uniforms"][0]["member"] = "_ProjectionParam"
    else:
        st["inputs"][0]["name"] = "uv"
    mp.write_text(json.dumps(man))
    problems = driver_check.check(root)
    assert problems and all(name in p for p in problems), problems
    clean = tmp_path / "clean"
    for d in ("glsl_es", "wgsl"):
        shutil.copytree(REPO_ROOT / d, clean / d)
    assert driver_check.check(clean) == []


def test_init_in_a_folder_of_shaders_lists_them_with_their_entry_points(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    pkg = tmp_path / "fx"
    pkg.mkdir()
    shutil.copy(SHADERS / "bloom.hlsl", pkg)
    shutil.copy(SHADERS / "lod_fetch.hlsl", pkg)
    assert lutao("init", str(pkg)).returncode == 0
    text = (pkg / "lutao.toml").read_text()
    assert 'entry = "FragUpsample"' in text and 'entry = "Main"' in text and not (pkg / "example.hlsl").exists()
    r = lutao("build", "--src", str(pkg), "--out", str(tmp_path / "out"))
    # lod_fetch's ES 1.00 build needs an extension: listed, and the build still succeeds.
    assert r.returncode == 0, r.stdout + r.stderr
