"""lutao in a user's CI (issue 27): the templates in docs/ci/, their steps run here job by job from
the installed wheel on a small package of the user's, and the merged conformance run equal to one
unsharded run; the drift check fails on a changed generated file."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from harness.conformance import shards
from harness.errors import LutaoError
from harness.stages import artifacts

from .checkout import REPO_ROOT
from .conftest import HANG_CAP, Installed

CI = REPO_ROOT / "docs" / "ci"
VARIANTS = '''
[shader.variants]
default = { defines = {} }
warm = { defines = { WARM = 1 } }
cool = { defines = { WARM = 0, COOL = 1 } }
dim = { defines = { DIM = 1 } }
doubled = { defines = { DIM = 1, WARM = 1 } }
'''
SHADER = '''// A grade of the user's own, five variants of it.
#ifndef WARM
#define WARM 0
#endif
#ifndef COOL
#define COOL 0
#endif
#ifndef DIM
#define DIM 0
#endif
Texture2D Source;
SamplerState LinearClamp;
cbuffer Params { float Exposure; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    float3 c = Source.Sample(LinearClamp, uv).rgb * exp2(Exposure);
#if WARM
    c *= float3(1.1, 1.0, 0.9);
#endif
#if COOL
    c *= float3(0.9, 1.0, 1.1);
#endif
#if DIM
    c *= 0.5;
#endif
    return float4(c, 1.0);
}
'''


def _repo(installed: Installed, root: Path) -> Path:
    """A user's repository: a package (lutao init, then five variants), its generated shaders committed,
    the template's scene image, and the CI script where the templates expect it."""
    repo = root / "repo"
    repo.mkdir()
    assert installed.lutao("init", "shaders", cwd=repo).returncode == 0
    toml = (repo / "shaders" / "lutao.toml").read_text()
    (repo / "shaders" / "lutao.toml").write_text(toml.split("[shader.variants]")[0] + VARIANTS.lstrip())
    (repo / "shaders" / "example.hlsl").write_text(SHADER)
    rng = np.random.default_rng(7)
    img = np.clip(np.linspace(0, 1, 48)[None, :, None] * 0.8 + rng.random((48, 48, 3)) * 0.2, 0, 1)
    artifacts.save_png(repo / "ci" / "scene.png", img.astype(np.float32))
    shutil.copy(CI / "lutao-ci.sh", repo / "ci" / "lutao-ci.sh")
    res = installed.lutao("build", "--src", "shaders", "--out", "generated", cwd=repo)
    assert res.returncode == 0, res.stderr
    return repo


def _run(installed: Installed, repo: Path, line: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    e = os.environ | env | {"PATH": f"{installed.venv / 'bin'}{os.pathsep}{os.environ['PATH']}",
                            "PYTHONPATH": "", "PYTHONNOUSERSITE": "1"}
    return subprocess.run(["sh", "-c", line], cwd=repo, env=e, capture_output=True, text=True, timeout=HANG_CAP)


def _github_steps() -> tuple[dict[str, str], list[tuple[str, str]]]:
    """The workflow's env and its lutao steps, job by job, the job matrix expanded as GitHub does."""
    wf = yaml.safe_load((CI / "github-actions.yml").read_text())
    steps = []
    for name, job in wf["jobs"].items():
        values = job.get("strategy", {}).get("matrix", {}).get("shard", [None])
        for v in values:
            for s in job["steps"]:
                run = s.get("run", "")
                if "lutao-ci.sh" in run:
                    steps.append((f"{name}[{v}]" if v else name, run.replace("${{ matrix.shard }}", str(v))))
    return {k: str(v) for k, v in wf["env"].items()}, steps


def test_the_github_template_runs_job_by_job_and_its_merge_is_the_unsharded_run(
        installed: Installed, gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    repo = _repo(installed, tmp_path)
    env, steps = _github_steps()
    assert [n for n, _ in steps] == ["drift", "shard[1]", "shard[2]", "shard[3]", "shard[4]", "merge"], steps
    for name, line in steps:
        res = _run(installed, repo, line, env)
        assert res.returncode == 0, f"{name}: {line}\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}"
        assert "Traceback" not in res.stderr
    merged = json.loads((repo / "lutao-out" / "merged" / "results.json").read_text())
    args = env["LUTAO_ARGS"].split()
    res = installed.lutao("matrix", "--src", "shaders", "--out", "full", *args, cwd=repo)
    assert res.returncode == 0, res.stderr
    full = json.loads((repo / "full" / "results.json").read_text())
    assert len(full["records"]) == 5 * 5           # five variants x five targets, gl and wgpu
    assert shards.comparable(merged["records"]) == shards.comparable(full["records"])
    for r in merged["records"]:                     # every image was carried into the merged folder
        assert Path(r["images"]["exr"]).is_relative_to(repo / "lutao-out" / "merged") and Path(r["images"]["exr"]).is_file()
    junit = (repo / "lutao-out" / "merged" / "junit.xml").read_text()
    assert junit.count("<testcase ") == 25 and 'failures="0"' in junit
    # Five variants dealt over four jobs: every job drew something.
    counts = [len(json.loads((repo / "lutao-out" / f"shard-{i}" / "results.json").read_text())["records"])
              for i in range(1, 5)]
    assert sum(counts) == 25 and min(counts) > 0, counts


def test_a_shard_dealt_no_variant_merges_and_a_foreign_renderer_is_refused(tmp_path: Path) -> None:
    """More jobs than shader variants: a shard that drew nothing (no renderers) agrees with the
    others; a shard drawn on another renderer does not."""
    groups = ["a.default", "b.default"]

    def shard(i: int, n: int, renderers: dict) -> Path:
        mine = shards.select(groups, i, n)
        recs = [{"key": f"{g}.es300", "shader": g.split(".")[0], "target": "es300", "status": "pass"} for g in mine]
        d = tmp_path / f"s{i}of{n}-{'-'.join(renderers.values())}"
        d.mkdir()
        (d / "results.json").write_text(json.dumps({"inputs": {}, "uniforms": {}, "samplers": {}, "renderers": renderers,
                                                    "records": recs, "shard": shards.info(groups, mine, (i, n))}))
        return d
    gl = {"gl": "llvmpipe"}
    merged = shards.merge([shard(1, 3, gl), shard(2, 3, gl), shard(3, 3, {})], tmp_path / "m")
    assert [r["key"] for r in merged["records"]] == ["a.default.es300", "b.default.es300"] and merged["renderers"] == gl
    with pytest.raises(LutaoError, match="drew on other-gpu for gl"):
        shards.merge([shard(1, 2, gl), shard(2, 2, {"gl": "other-gpu", "x": "y"})], tmp_path / "m2")


def test_a_merge_refuses_a_missing_or_doubled_shard(installed: Installed, gl_ok: None, wgpu_ok: None,
                                                    tmp_path: Path) -> None:
    repo = _repo(installed, tmp_path)
    env, _ = _github_steps()
    for i in (1, 2):
        assert _run(installed, repo, f"sh ci/lutao-ci.sh shard {i} 3", env).returncode == 0
    res = _run(installed, repo, "sh ci/lutao-ci.sh merge", env)
    assert res.returncode == 2 and "3/3 are missing" in res.stderr, res.stderr
    shutil.copytree(repo / "lutao-out" / "shard-1", repo / "lutao-out" / "shard-3")
    res = _run(installed, repo, "sh ci/lutao-ci.sh merge", env)
    assert res.returncode == 2 and "given twice" in res.stderr, res.stderr
    assert not (repo / "lutao-out" / "merged" / "results.json").exists()


def test_the_drift_check_fails_on_a_changed_stale_or_missing_generated_file(installed: Installed,
                                                                           tmp_path: Path) -> None:
    repo = _repo(installed, tmp_path)
    env, _ = _github_steps()
    assert _run(installed, repo, "sh ci/lutao-ci.sh check", env).returncode == 0
    gen = repo / "generated" / "glsl_es"
    one = gen / "example.warm.es300.frag"
    before = {p: p.read_bytes() for p in sorted(gen.iterdir())}
    one.write_text(one.read_text() + "\n")     # one byte: a hand edit, an editor's newline
    (gen / "old.es300.frag").write_text("void main() {}\n")
    (gen / "example.es100.frag").unlink()
    res = _run(installed, repo, "sh ci/lutao-ci.sh check", env)
    assert res.returncode == 1, res.stderr
    assert f"differs: {one}" in res.stderr and "stale:" in res.stderr and "missing:" in res.stderr
    assert one.read_bytes() != before[one] and not (gen / "example.es100.frag").exists()   # --out untouched


def test_the_gitlab_template_and_the_hook_call_the_same_steps() -> None:
    gl = yaml.safe_load((CI / "gitlab-ci.yml").read_text())
    assert gl["lutao-shard"]["parallel"] >= 2
    assert gl["lutao-shard"]["script"] == 'sh ci/lutao-ci.sh shard "$CI_NODE_INDEX" "$CI_NODE_TOTAL"'
    assert gl["lutao-drift"]["script"] == "sh ci/lutao-ci.sh check"
    assert gl["lutao-merge"]["script"] == "sh ci/lutao-ci.sh merge"
    assert gl["lutao-merge"]["artifacts"]["reports"]["junit"] == "lutao-out/merged/junit.xml"
    hook = yaml.safe_load((CI / "pre-commit-config.yaml").read_text())["repos"][0]["hooks"][0]
    assert re.fullmatch(r"lutao build --check --src \S+ --out \S+", hook["entry"])
