"""The port oracle sees the smallest real port bugs: each planted, in a copy of the generated
ES 3.00 programs, must fail every quick-matrix cell that runs it -- and the same cells pass with the
committed programs (the quick matrix itself)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from harness import programs
from harness.matrix.cells import Cell, expand
from harness.matrix.record import Status, read_records
from harness.matrix.runner import run_matrix
from harness.stages import oracle
from harness.stages.compare import vs_reference
from harness.stages.verdict import port_status, thresholds

from .checkout import REPO_ROOT
from .conftest import copy_programs
from .conftest import plant as plant_in


def _once(pattern: str, repl: str):
    def edit(src: str) -> str:
        out, n = re.subn(pattern, repl, src, count=1)
        assert n == 1, f"plant {pattern!r} found nothing"
        return out
    return edit


def _with_file(name: str):
    text = (REPO_ROOT / "glsl_es" / name).read_text()
    return lambda src: text


def _either(*edits):
    """The first of `edits` whose pattern the file has (one plant over programs written differently)."""
    def edit(src: str) -> str:
        for e in edits[:-1]:
            try:
                return e(src)
            except AssertionError:
                pass
        return edits[-1](src)
    return edit


GTAO_OFFSET = _once(r"texture\(_CameraDepthNormalsTexture, (_\d+)\)\.zw",
                    r"texture(_CameraDepthNormalsTexture, \1 + vec2(1.0 / 96.0, 0.0)).zw")
# hbao reads a sample's depth and normal with one fetch, the first in its step loop.
HBAO_OFFSET = _once(r"(<= \d; \)\s*\{(?:\s*highp vec2 _\d+ = [^;]*;)+\s*highp vec4 _\d+ = texture\(_CameraDepthNormalsTexture, )"
                    r"(_\d+)\)", r"\1\2 + vec2(1.0 / 96.0, 0.0))")

# What a real port bug looks like, each at its smallest.
PLANTS = {
    # The loop starts at 1: one sample of sixteen never taken.
    "dropped sample": (("ssao_reflect.es300.frag", "ssao_lut.es300.frag"),
                       _once(r"for \(int (_\d+) = 0; \1 < 16; \)", r"for (int \1 = 1; \1 < 16; )")),
    # Every sample's occlusion 10% weaker.
    "10% weaker occlusion": (("ssao_reflect.es300.frag", "ssao_lut.es300.frag"),
                             _once(r"(_\d+) = (step\(.*\)) \+ \1;", r"\1 = 0.9 * (\2) + \1;")),
    # The occluder's depth fetched one texel (of 96) to the right.
    "one-texel G-buffer offset": (("ssao_reflect.es300.frag", "ssao_lut.es300.frag"),
                                  _once(r"texture\(_CameraDepthNormalsTexture, \(",
                                        "texture(_CameraDepthNormalsTexture, vec2(1.0 / 96.0, 0.0) + (")),
    # y negated for sign codes 0-1 instead of 2-3 of figure 6's decode.
    "wrong sign-code bit": (("ssao_lut.es300.frag",), _once(r"\(\((_\d+) / 2\) == 1\)", r"((\1 / 2) == 0)")),
    # The horizon-based method: the first step of every direction never taken.
    "hbao dropped step": (("hbao.es300.frag", "hbao.fast.es300.frag"),
                          _once(r"for \(int (_\d+) = 1; \1 <= (\d); \)", r"for (int \1 = 2; \1 <= \2; )")),
    # Its distance limit's fade (STEPS / R) 1% steep: where a sample's weight ends, 1% short of R (1 + 1/STEPS).
    "hbao distance limit": (("hbao.es300.frag", "hbao.fast.es300.frag"),
                            _once(r"(\d+\.0) / _Globals\._Area;", r"1.01 * \1 / _Globals._Area;")),
    # Its horizon samples one texel (of 96) to the right (the step loop's G-buffer fetch).
    "hbao one-texel offset": (("hbao.es300.frag", "hbao.fast.es300.frag"), HBAO_OFFSET),
    # The ground-truth AO's horizon samples one texel (of 96) to the right, on both sides.
    "gtao one-texel offset": (("gtao.es300.frag", "hbao.es300.frag"), _either(GTAO_OFFSET, HBAO_OFFSET)),
    # The binary16 emulation switched off: the highp program in its place.
    "fp16 emulation off": (("ssao_reflect.mediump_fp16emu.es300.frag", "ssao_lut.mediump_fp16emu.es300.frag"),
                           None),
}


def _cells_running(files: tuple[str, ...]) -> list[Cell]:
    """The quick cells whose fragment program is one of `files`, where a bug can show: not the
    premultiplied paper LUT, whose rays are all but zero (a blank frame every bug leaves blank). The
    phones' 1280x720 cells run the same programs and are left to the quick matrix itself."""
    out = []
    for c in expand(True):
        name = programs.stage_path(REPO_ROOT, c.shader, c.variant, c.target, "frag").name
        if name in files and not c.premultiplied and c.resolution[0] * c.resolution[1] <= 160 * 90:
            out.append(c)
    return out


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_a_planted_port_bug_fails_every_quick_cell_that_runs_it(plant: str, gl_ok: None, tmp_path: Path) -> None:
    files, edit = PLANTS[plant]
    root = copy_programs(tmp_path)
    for f in files:
        # The fp16-off plant puts the highp program of the same shader in the emulating one's place.
        plant_in(root, f"glsl_es/{f}", edit or _with_file(f.replace(".mediump_fp16emu", "")))
    cells = _cells_running(files)
    assert len(cells) >= 2
    out = tmp_path / "m"
    run_matrix(out, cells, resume=False, jobs=2, progress=False, root=root)
    recs = {r.id: r for r in read_records(out / "results.jsonl")}
    missed = [c.id for c in cells if recs[c.id].status is not Status.FAIL]
    assert not missed, f"{plant} passed {missed}"


# The smallest bugs where the plants above do not reach: the mediump programs of every translator,
# the phones' 1280x720 cells and the premultiplied LUT. Each: the files it edits (glsl_es/ or wgsl/),
# the edit, and which quick cells must fail.
KERNEL_X099 = _once(r"0\.5381\d*", "0.532719")       # kernel[0].x x 0.99: a one-line port bug


def _mediump(c: Cell) -> bool:
    return c.precision != "highp"


def _phone_size(c: Cell) -> bool:
    return c.resolution == (1280, 720)


MEDIUMP_ORIGINALS = ("glsl_es/ssao_reflect.mediump.es100.frag", "glsl_es/ssao_reflect.mediump.es300.frag",
                     "glsl_es/ssao_reflect.mediump.es300-naga.frag", "wgsl/ssao_reflect.mediump.wgsl",
                     "wgsl/ssao_reflect.mediump.wgsl-unroll.wgsl", "glsl_es/ssao_reflect.mediump_fp16emu.es300.frag",
                     "wgsl/ssao_reflect.mediump_fp16emu.wgsl")
WIDER_PLANTS = {
    # A one-line port bug that moves 0.1-0.3% of pixels by exactly one sample, on every mediump
    # original whose rule can see it (thresholds.toml: the fp16-emulating builds' cannot).
    "kernel x0.99, mediump": (MEDIUMP_ORIGINALS[:5], KERNEL_X099, _mediump),
    # The emulating builds' loop counter starts at 1 (their loops are `for (;;)` / `loop`).
    "dropped sample, fp16 emulation": (MEDIUMP_ORIGINALS[5:], _once(r"\b([A-Za-z_]\w*) = 0(i?);", r"\1 = 1\2;"), _mediump),
    "kernel x0.99, 1280x720": (("glsl_es/ssao_reflect.es300.frag",), KERNEL_X099, _phone_size),
    "dropped sample, 1280x720": (("glsl_es/ssao_reflect.es300.frag", "glsl_es/ssao_lut.es300.frag"),
                                 PLANTS["dropped sample"][1], _phone_size),
    "wrong sign-code bit, 1280x720": (("glsl_es/ssao_lut.es300.frag",), PLANTS["wrong sign-code bit"][1], _phone_size),
    # The premultiplied paper LUT's rays are all but zero, but the occluder fetch still moves.
    "one-texel G-buffer offset, premultiplied": (("glsl_es/ssao_lut.es300.frag",),
                                                 PLANTS["one-texel G-buffer offset"][1], lambda c: c.premultiplied),
}


@pytest.mark.parametrize("plant", sorted(WIDER_PLANTS))
def test_a_planted_bug_fails_the_mediump_phone_and_premultiplied_cells(plant: str, gl_ok: None, wgpu_ok: None,
                                                                       tmp_path: Path) -> None:
    files, edit, which = WIDER_PLANTS[plant]
    root = copy_programs(tmp_path)
    for f in files:
        plant_in(root, f, edit)
    names = {Path(f).name for f in files}
    cells = [c for c in expand(True) if which(c)
             and programs.stage_path(REPO_ROOT, c.shader, c.variant, c.target, "frag").name in names]
    assert cells, plant
    out = tmp_path / "m"
    run_matrix(out, cells, resume=False, jobs=2, progress=False, root=root)
    recs = {r.id: r for r in read_records(out / "results.jsonl")}
    missed = {c.id: recs[c.id].explanation or recs[c.id].status.value for c in cells
              if recs[c.id].status is not Status.FAIL}
    assert not missed, f"{plant} passed {missed}"


def _ref(rule: str, lo: float, hi: float, gap: float | None = None) -> oracle.Reference:
    import numpy as np
    z = np.zeros((10, 10), np.float32)
    return oracle.Reference(z + lo, z + lo, z + hi, z.astype(bool), "float32", rule, gap_mean=gap)


def _judge(img_value: float, ref: oracle.Reference) -> tuple[str, str]:
    import numpy as np
    th = thresholds()["vs_reference"]
    t = th[ref.rule] | {"warn": th["warn"]}
    img = np.full((10, 10), img_value, np.float32)
    m = vs_reference(img, ref.lo, ref.hi, ref.ambiguous, t, ref.gap_mean)
    return port_status(m, img, ref.rule, [], None)


def test_each_rule_accepts_what_its_models_allow_and_no_more() -> None:
    assert _judge(0.5, _ref("highp", 0.5, 0.5))[0] == "pass"
    assert _judge(0.5 + 2e-3, _ref("highp", 0.5, 0.5))[0] == "fail"            # a 1/500 of AO is a bug here
    assert _judge(0.52, _ref("highp", 0.5, 0.53))[0] == "pass"                 # inside the jittered range
    assert _judge(0.52, _ref("mediump", 0.5, 0.53))[0] == "pass"
    assert _judge(0.51, _ref("fp16emu", 0.5, 0.5, gap=0.03))[0] == "pass"      # a third of the way to float32
    status, why = _judge(0.53, _ref("fp16emu", 0.5, 0.5, gap=0.03))            # as far as float32: no emulation
    assert status == "fail" and "does not compute at binary16" in why


def test_a_cell_the_model_cannot_determine_fails() -> None:
    import numpy as np
    ref = _ref("highp", 0.5, 0.5)
    ref.ambiguous = np.ones((10, 10), bool)
    status, why = _judge(0.5, ref)
    assert status == "fail" and "cannot judge" in why


def test_the_noise_floor_is_each_seed_rendered_alone_and_cached_once(tmp_path: Path, monkeypatch) -> None:
    import numpy as np

    import lutgen
    from harness import cache
    from harness.reference import ReferenceInputs, render_reflect
    from harness.stages import inputs
    from harness.stages.score import blur
    from harness.toolchain.variants import catalog
    monkeypatch.setenv(cache.ENV, str(tmp_path))
    v = catalog()["ssao_reflect"].variants["default"]
    si = inputs.scene_inputs("steps", 48, 32)
    f = oracle.noise_floor(v, si, 3, 16)
    for k in range(4):      # threads must not mix seeds up or share a buffer
        alone = render_reflect(ReferenceInputs(si.gbuffer.encoded, lutgen.noise_bytes(si.noise_size, k),
                                               dict(si.params), 48, 32), v.defines, "float32")
        assert np.array_equal(f.images[k], alone.astype(np.float32))
        assert np.array_equal(f.blurred[k], blur(alone.astype(np.float32), si.gbuffer.encoded, 16).astype(np.float32))
    assert not np.array_equal(f.images[0], f.images[1])
    assert len(list((tmp_path / "noise_floor").glob("*.npz"))) == 1
    again = oracle.noise_floor(v, si, 3, 16)
    assert np.array_equal(again.images, f.images)
