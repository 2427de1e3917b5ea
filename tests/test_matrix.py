"""The conformance matrix: it catches planted bugs and hangs, resumes, and finds the paper's weaknesses."""

from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness import REPO_ROOT
from harness.matrix.cells import Cell, expand
from harness.matrix.record import read_records
from harness.matrix.runner import run_matrix

RES = (64, 64)


def _cell(variant: str = "default", target: str = "es300", enc: str | None = "paper", fmt: str | None = "rgba8",
          filt: str | None = "nearest", premult: bool = False, shader: str = "ssao_lut", res=RES) -> Cell:
    if shader == "ssao_reflect":
        enc = fmt = filt = None
    return Cell(shader, variant, target, enc, fmt, filt, premult, "crease", res)


def _by_id(out: Path) -> dict[str, dict]:
    return {r.id: r.to_json() for r in read_records(out / "results.jsonl")}


def planted(tmp_path: Path, rel: str, edit) -> Path:
    """A copy of the generated programs with one file changed, as `lutao matrix --programs` takes it."""
    root = tmp_path / "programs"
    for d in ("glsl_es", "wgsl"):
        shutil.copytree(REPO_ROOT / d, root / d)
    src = (root / rel).read_text()
    bad = edit(src)
    assert bad != src, f"the planted edit did not change {rel}"
    (root / rel).write_text(bad)
    return root


def test_quick_matrix_covers_every_axis_once() -> None:
    cells = expand(True)
    assert {c.target for c in cells} == {"es100", "es300", "es300-naga", "wgsl"}
    assert {c.algorithm for c in cells} == {"original", "lut"}
    assert {c.precision for c in cells} == {"highp", "mediump", "mediump-fp16emu"}
    assert {c.lut_format for c in cells if c.lut_format} == {"rgba8", "rgba4", "rgb5a1", "srgb8a8", "rgba16f", "rgba32f"}
    assert len(expand(False)) > 10 * len(cells)


def test_planted_sign_bug_fails_its_cell(gl_ok: None, tmp_path: Path) -> None:
    root = planted(tmp_path, "glsl_es/ssao_lut.es300.frag", lambda s: re.sub(r"sign\(dot\(", "-sign(dot(", s, count=1))
    run_matrix(tmp_path / "good", [_cell()], resume=False, progress=False)
    run_matrix(tmp_path / "bad", [_cell()], resume=False, progress=False, root=root)
    good, broken = _by_id(tmp_path / "good")[_cell().id], _by_id(tmp_path / "bad")[_cell().id]
    assert good["status"] == "pass", good.get("explanation")
    assert broken["shader_file"].startswith(str(root))
    assert broken["status"] == "fail" and "differ from the reference" in broken["explanation"]


def test_planted_hang_times_out_while_other_cells_finish(gl_ok: None, tmp_path: Path) -> None:
    # llvmpipe stops any loop after 65535 iterations per invocation, so no shader can hang it for
    # ever; this one runs 65535 iterations of eight fetches per pixel, over an hour on two cores.
    fetches = " ".join(f"acc += texture(_CameraDepthNormalsTexture, vec2(float(a) * 1e-5, {k}.0 / 8.0)).w;"
                       for k in range(8))
    root = planted(tmp_path, "glsl_es/ssao_reflect.es300.frag", lambda src: src.replace(
        "void main()\n{", "void main()\n{\n    float acc = 0.0;\n"
        f"    for (int a = 0; a < 100000000; a++) {{ {fetches} }}\n"
        "    if (acc == 12345.0) { discard; }", 1))
    out = tmp_path / "m"
    # The other cells (and the originals they are compared with) use programs the plant left alone.
    cells = [_cell(shader="ssao_reflect", res=(256, 256)), _cell(target="es100"),
             _cell(shader="ssao_reflect", target="es100")]
    t0 = time.monotonic()
    s = run_matrix(out, cells, resume=False, jobs=2, timeout=20, progress=False, root=root)
    recs = _by_id(out)
    assert recs[cells[0].id]["status"] == "timeout"
    assert recs[cells[1].id]["status"] == "pass" and recs[cells[2].id]["status"] == "pass"
    assert s.counts["timeout"] == 1 and time.monotonic() - t0 < 120
    junit = (out / "results.junit.xml").read_text()
    assert 'failures="1"' in junit and 'type="timeout"' in junit


SMALL = """
[defaults]
scene = ["crease"]
resolution = [[64, 64]]
lut_format = ["rgba8"]
lut_filter = ["nearest"]
premultiplied = [false]
[[group]]
quick = true
shader = ["ssao_lut"]
variant = ["default", "tiled"]
lut_encoding = ["paper", "normalized"]
target = ["es100", "es300"]
"""

STABLE = ("duration_s",)


def _strip(recs: dict[str, dict]) -> dict[str, dict]:
    return {k: {f: v for f, v in r.items() if f not in STABLE} for k, r in recs.items()}


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "harness.cli", "matrix", "--no-progress", "--jobs", "1", *args]


def test_killed_run_resumes_to_the_same_results(gl_ok: None, tmp_path: Path) -> None:
    decl = tmp_path / "small.toml"
    decl.write_text(SMALL)
    whole, part = tmp_path / "whole", tmp_path / "part"
    subprocess.run(_cli("--quick", "--matrix", str(decl), "--out", str(whole)), check=True, cwd=REPO_ROOT,
                   capture_output=True, timeout=300)
    p = subprocess.Popen(_cli("--quick", "--matrix", str(decl), "--out", str(part)), cwd=REPO_ROOT,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if len(read_records(part / "results.jsonl")) >= 3:
            break
        time.sleep(0.05)
    import os
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    done_before = len(read_records(part / "results.jsonl"))
    assert 3 <= done_before < 8, "the run was not interrupted part-way"
    res = subprocess.run(_cli("--quick", "--resume", "--matrix", str(decl), "--out", str(part)), cwd=REPO_ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert f"({done_before} already done" in res.stdout
    a, b = _strip(_by_id(whole)), _strip(_by_id(part))
    assert sorted(a) == sorted(b) and len(a) == 8
    for k in a:
        a[k].pop("images"), b[k].pop("images")
        assert a[k] == b[k], k


def test_paper_encoding_weaknesses_are_found_by_the_run(gl_ok: None, tmp_path: Path) -> None:
    """rgba4, rgb5a1, premultiplication and LINEAR filtering break the alpha sign code.

    Nothing here says how much: the reference model predicts each configuration (status pass means
    the GPU computed what the model predicted) and the verdict against the original algorithm shows
    the damage, on the same renderer, against a baseline that is faithful."""
    res = (160, 90)   # the tile is not pixel-aligned vertically: LINEAR blends neighbouring codes
    base = _cell("tiled", enc="normalized", res=res)
    weak = [_cell("tiled", enc="normalized", fmt="rgba4", res=res), _cell("tiled", enc="normalized", fmt="rgb5a1", res=res),
            _cell("tiled", enc="normalized", premult=True, res=res), _cell("tiled", enc="normalized", filt="linear", res=res)]
    robust = _cell("biased", enc="biased", premult=True, res=res)
    biased_linear = _cell("biased", enc="biased", filt="linear", res=res)
    out = tmp_path / "m"
    run_matrix(out, [base, *weak, robust, biased_linear], resume=False, jobs=2, progress=False)
    recs = _by_id(out)
    assert recs[base.id]["status"] == "pass" and recs[base.id]["verdict"] == "faithful"
    base_err = recs[base.id]["metrics"]["vs_original"]["mean"]
    for c in weak:
        r = recs[c.id]
        assert r["status"] == "pass", (c.id, r.get("explanation"))      # predicted by the model
        assert r["verdict"] != "faithful", c.id                          # and confirmed as damage
        assert r["metrics"]["vs_original"]["mean"] > 3 * base_err + 0.01, c.id
    # The biased encoding (alpha = 1) survives premultiplication. LINEAR blends unrelated rays in
    # any encoding, so it is no cure there: the run measures it, the test only checks the model.
    assert recs[robust.id]["verdict"] == "faithful"
    assert recs[biased_linear.id]["status"] == "pass" and recs[biased_linear.id]["verdict"] != "faithful"


def test_two_runs_give_identical_images(gl_ok: None, wgpu_ok: None, tmp_path: Path) -> None:
    cells = [_cell(), _cell(target="wgsl"), _cell(shader="ssao_reflect", target="es100")]
    run_matrix(tmp_path / "a", cells, resume=False, jobs=2, progress=False)
    run_matrix(tmp_path / "b", cells, resume=False, jobs=2, progress=False)
    a, b = _by_id(tmp_path / "a"), _by_id(tmp_path / "b")
    for c in cells:
        assert a[c.id]["status"] == "pass"
        assert a[c.id]["image_sha256"] == b[c.id]["image_sha256"], c.id


def test_records_carry_every_field_the_issue_lists(gl_ok: None, tmp_path: Path) -> None:
    run_matrix(tmp_path, [_cell()], resume=False, progress=False)
    r = read_records(tmp_path / "results.jsonl")[0].to_json()
    for k in ("cell", "algorithm", "variant", "target", "runtime", "renderer", "precision", "lut_format",
              "lut_filter", "premultiplied", "scene", "resolution", "status", "verdict", "metrics", "images",
              "shader_sha256", "tool_versions", "profile"):
        assert k in r, k
    assert set(r["metrics"]) >= {"vs_reference", "vs_original", "vs_ground_truth"}
    for m in r["metrics"].values():
        assert {"mean", "rms", "max", "fail_percent", "psnr"} <= set(m)
    for p in r["images"].values():
        assert (tmp_path / p).is_file()
    assert r["profile"] == ["adreno330", "webgl2"]
    json.dumps(r)


def test_an_earlier_results_file_is_kept_aside(gl_ok: None, tmp_path: Path) -> None:
    (tmp_path / "results.jsonl").write_text('{"cell": "x", "status": "pass"}\n')
    run_matrix(tmp_path, [_cell()], resume=False, progress=False)
    assert (tmp_path / "results.jsonl.prev").read_text() == '{"cell": "x", "status": "pass"}\n'


def test_unsupported_format_is_a_reason_not_a_pass(wgpu_ok: None, tmp_path: Path) -> None:
    run_matrix(tmp_path, [_cell(target="wgsl", fmt="rgba4")], resume=False, progress=False)
    r = read_records(tmp_path / "results.jsonl")[0].to_json()
    assert r["status"] == "unsupported" and "rgba4" in r["explanation"]


@pytest.mark.parametrize("bad", ["--quick --matrix /nonexistent.toml"])
def test_bad_matrix_file_is_a_clear_error(bad: str, tmp_path: Path) -> None:
    res = subprocess.run(_cli(*bad.split(), "--out", str(tmp_path)), cwd=REPO_ROOT, capture_output=True, text=True)
    assert res.returncode != 0 and "Traceback" not in res.stderr and "nonexistent.toml" in res.stderr


def test_a_cell_that_errors_is_a_crash_and_the_run_goes_on(gl_ok: None, tmp_path: Path) -> None:
    bad = Cell("ssao_reflect", "default", "es300", None, None, None, False, "no-such-scene", RES)
    good = _cell(shader="ssao_reflect")
    s = run_matrix(tmp_path, [bad, good], resume=False, jobs=1, progress=False)
    recs = _by_id(tmp_path)
    assert recs[bad.id]["status"] == "crash" and "no-such-scene" in recs[bad.id]["explanation"]
    assert recs[good.id]["status"] == "pass" and s.counts["crash"] == 1
