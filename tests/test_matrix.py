"""The conformance matrix: it catches planted bugs and hangs, resumes, and finds the paper's weaknesses."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from harness.errors import LutaoError
from harness.matrix.cells import Cell, expand
from harness.matrix.record import read_records
from harness.matrix.runner import Runner, run_matrix
from harness.targets import TARGETS

from .checkout import REPO_ROOT
from .conftest import HANG_CAP, hang_size, planted, slow

RES = (64, 64)


def _cell(variant: str = "default", target: str = "es300", enc: str | None = "paper", fmt: str | None = "rgba8",
          filt: str | None = "nearest", premult: bool = False, shader: str = "ssao_lut", res=RES) -> Cell:
    if shader == "ssao_reflect":
        enc = fmt = filt = None
    return Cell(shader, variant, target, enc, fmt, filt, premult, "crease", res)


def _by_id(out: Path) -> dict[str, dict]:
    return {r.id: r.to_json() for r in read_records(out / "results.jsonl")}


def test_quick_matrix_covers_every_axis_once() -> None:
    cells = expand(True)
    assert {c.target for c in cells} == set(TARGETS)
    # The AO algorithms, and the passes every bundle ships beside them (tests/test_matrix_coverage.py).
    assert {c.algorithm for c in cells} == {"original", "lut", "hbao", "gtao", "gbuffer_encode", "ssao_blur",
                                            "ssao_upsample", "ao_composite"}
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
    assert broken["status"] == "fail" and "from every answer the highp model allows" in broken["explanation"]


class _FakeRunner(Runner):
    """The real runner driving tests/fake_worker.py: its deadlines, kills and replacements alone."""

    def worker_command(self) -> list[str]:
        return [sys.executable, "-m", "tests.fake_worker", str(self.out), str(self.root), str(os.getpid())]


def _fake(scene: str) -> Cell:
    return Cell("ssao_reflect", "default", "es300", None, None, None, False, scene, (96, 96))


def _run_fake(tmp_path: Path, scenes: list[str], timeout: float, **kw) -> dict[str, dict]:
    cells = [_fake(s) for s in scenes]
    out = tmp_path / "m"
    _FakeRunner(out, jobs=2, timeout=timeout, progress=False, **kw).run(cells)
    return {r.cell.scene: r.to_json() for r in read_records(out / "results.jsonl")}


@pytest.mark.timing
def test_a_render_that_spins_times_out_by_cpu_while_other_cells_finish(tmp_path: Path) -> None:
    recs = _run_fake(tmp_path, ["fake-hang-render", "fake-pass", "fake-pass2"], timeout=0.5)
    assert recs["fake-hang-render"]["status"] == "timeout"
    assert "render stage used" in recs["fake-hang-render"]["explanation"]
    assert "CPU s" in recs["fake-hang-render"]["explanation"]
    assert recs["fake-pass"]["status"] == recs["fake-pass2"]["status"] == "pass"


@pytest.mark.timing
def test_cpu_spent_outside_the_render_stage_is_not_a_hang(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Six render deadlines of CPU in the oracle stage (the model, the floors, the ground truth): a
    # slow cell, not a hung one.
    monkeypatch.setenv("FAKE_WORKER_BUSY", "3")
    recs = _run_fake(tmp_path, ["fake-busy-oracle"], timeout=0.5)
    assert recs["fake-busy-oracle"]["status"] == "pass", recs["fake-busy-oracle"]["explanation"]


@pytest.mark.timing
def test_a_worker_that_hangs_idle_meets_the_wall_clock_cap(tmp_path: Path) -> None:
    recs = _run_fake(tmp_path, ["fake-idle-render", "fake-pass"], timeout=60, wall_factor=0.0, wall_floor=1.0)
    assert recs["fake-idle-render"]["status"] == "timeout"
    assert "wall-clock" in recs["fake-idle-render"]["explanation"] and "render" in recs["fake-idle-render"]["explanation"]
    assert recs["fake-pass"]["status"] == "pass"


@pytest.mark.timing
def test_a_worker_that_dies_mid_render_is_a_crash_and_is_replaced(tmp_path: Path) -> None:
    recs = _run_fake(tmp_path, ["fake-crash", "fake-pass", "fake-pass2"], timeout=60)
    assert recs["fake-crash"]["status"] == "crash" and "SIGSEGV" in recs["fake-crash"]["explanation"]
    assert recs["fake-pass"]["status"] == recs["fake-pass2"]["status"] == "pass"


@pytest.mark.timing
def test_planted_hang_times_out_while_other_cells_finish(gl_ok: None, tmp_path: Path) -> None:
    """The same with the real worker and llvmpipe: a shader that runs twenty render deadlines of CPU
    (calibrated in CPU time) times out; healthy cells beside it pass, however busy the machine, since
    neither their model, floors and ground truth nor the load count against the deadline."""
    root = planted(tmp_path, "glsl_es/ssao_reflect.es300.frag", slow)
    timeout = 4.0
    side = hang_size(root, timeout)
    out = tmp_path / "m"
    # The other cells (and the originals they are compared with) use programs the plant left alone.
    cells = [_cell(shader="ssao_reflect", res=(side, side)), _cell(target="es100"),
             _cell(shader="ssao_reflect", target="es100")]
    s = run_matrix(out, cells, resume=False, jobs=2, timeout=timeout, progress=False, root=root)
    recs = _by_id(out)
    assert recs[cells[0].id]["status"] == "timeout", (side, recs[cells[0].id]["status"])
    assert "render stage used" in recs[cells[0].id]["explanation"]
    assert recs[cells[1].id]["status"] == "pass" and recs[cells[2].id]["status"] == "pass"
    assert s.counts["timeout"] == 1
    junit = (out / "results.junit.xml").read_text()
    assert 'failures="1"' in junit and 'type="timeout"' in junit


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
    # LINEAR blends neighbouring rays in any encoding: measurable damage, which the noise floor
    # then weighs (it is within what another noise seed does to the original on this scene).
    assert recs[biased_linear.id]["status"] == "pass"
    assert recs[biased_linear.id]["metrics"]["vs_original"]["mean"] > 3 * base_err + 0.01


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
    comparisons = {"vs_reference", "vs_original", "vs_original_blurred", "vs_ground_truth"}
    assert set(r["metrics"]) >= comparisons | {"vs_original_floor"}
    for k in comparisons:
        assert {"mean", "rms", "max", "fail_percent", "psnr"} <= set(r["metrics"][k])
    assert {"bias", "score", "correlation_blurred", "mean_abs_blurred"} <= set(r["metrics"]["vs_ground_truth"])
    floor = r["metrics"]["vs_original_floor"]
    assert floor["seeds"] == 8 and len(floor["raw"]) == len(floor["blurred"]) == 8
    assert set(r["verdicts"]) == {"raw", "blurred"}
    assert {"original_twin", "blurred", "original_blurred"} <= set(r["images"])
    for p in r["images"].values():
        assert (tmp_path / p).is_file()
    assert r["profile"] == ["adreno330", "webgl2"]
    json.dumps(r)


def test_a_finished_run_is_refused_then_kept_aside_with_force(gl_ok: None, tmp_path: Path) -> None:
    run_matrix(tmp_path, [_cell()], resume=False, progress=False)
    first = (tmp_path / "results.jsonl").read_text()
    with pytest.raises(LutaoError, match=r"already holds a matrix run.*--resume.*--force"):
        run_matrix(tmp_path, [_cell()], resume=False, progress=False)
    assert (tmp_path / "results.jsonl").read_text() == first
    run_matrix(tmp_path, [_cell()], resume=False, progress=False, force=True)
    assert (tmp_path / "results.jsonl.prev").read_text() == first


def test_unsupported_format_is_a_reason_not_a_pass(wgpu_ok: None, tmp_path: Path) -> None:
    run_matrix(tmp_path, [_cell(target="wgsl", fmt="rgba4")], resume=False, progress=False)
    r = read_records(tmp_path / "results.jsonl")[0].to_json()
    assert r["status"] == "unsupported" and "rgba4" in r["explanation"]


def test_a_harness_bug_in_a_cell_is_an_error_not_retried_and_the_run_goes_on(gl_ok: None, tmp_path: Path) -> None:
    bad = Cell("ssao_reflect", "default", "es300", None, None, None, False, "no-such-scene", RES)
    good = _cell(shader="ssao_reflect")
    s = run_matrix(tmp_path, [bad, good], resume=False, jobs=1, progress=False)
    recs = _by_id(tmp_path)
    assert recs[bad.id]["status"] == "error" and "no-such-scene" in recs[bad.id]["explanation"]
    assert "a bug in lutao" in recs[bad.id]["explanation"] and "Traceback" in recs[bad.id]["log"]
    assert recs[good.id]["status"] == "pass" and s.counts["error"] == 1
    # --resume retries what the renderer may do differently next time (crash, timeout), not a bug.
    assert run_matrix(tmp_path, [bad, good], resume=True, progress=False).ran == 0


def test_a_program_that_cannot_be_drawn_is_a_render_error_and_one_the_driver_rejects_a_compile_error(
        gl_ok: None, tmp_path: Path) -> None:
    root = planted(tmp_path, "glsl_es/ssao_reflect.es300.frag", lambda src: src.replace("void main()", "void main(", 1))
    (root / "glsl_es" / "ssao_lut.es300.frag").unlink()
    broken, missing = _cell(shader="ssao_reflect"), _cell()
    run_matrix(tmp_path / "m", [broken, missing], resume=False, jobs=1, progress=False, root=root)
    recs = _by_id(tmp_path / "m")
    assert recs[broken.id]["status"] == "compile_error", recs[broken.id]["explanation"]
    assert "rejected the program" in recs[broken.id]["explanation"]
    assert recs[missing.id]["status"] == "render_error" and "is missing" in recs[missing.id]["explanation"]


def test_the_quick_matrix_is_clean_on_the_renderers_its_bars_were_measured_on(gl_ok: None, wgpu_ok: None,
                                                                              tmp_path: Path) -> None:
    """`lutao matrix --quick` exits 0: every cell passes or ends as expectations.toml says. Its bars
    and expectations were measured on Mesa's llvmpipe and lavapipe; elsewhere they are to be measured."""
    from harness.stages import render
    if "llvmpipe" not in render.renderer("gl"):
        pytest.skip(f"thresholds and expectations are measured for Mesa llvmpipe, not {render.renderer('gl')}")
    res = subprocess.run([sys.executable, "-m", "harness.cli", "matrix", "--quick", "--no-progress",
                          "--out", str(tmp_path)], cwd=REPO_ROOT, capture_output=True, text=True, timeout=HANG_CAP)
    assert res.returncode == 0, res.stdout + res.stderr


def test_records_written_before_the_browser_axis_still_read() -> None:
    from harness.matrix import record
    from harness.matrix.cells import expand
    cell = next(c for c in expand(True) if c.browser == "webgl2")
    native = next(c for c in expand(True) if c.browser is None)
    for c in (cell, native):
        line = record.dumps(record.CellRecord.of(c, record.Status.PASS))
        assert record.parse(line, "x").cell == c
    old = json.loads(record.dumps(record.CellRecord.of(native, record.Status.PASS)))
    del old["browser"]
    assert record.parse(json.dumps(old), "old").cell.browser is None
    bad = json.loads(record.dumps(record.CellRecord.of(cell, record.Status.PASS)))
    del bad["browser"]            # a browser cell's id names its runtime: without it the id disagrees
    with pytest.raises(LutaoError, match="its axes make"):
        record.parse(json.dumps(bad), "bad")
