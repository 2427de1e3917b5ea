"""The quick matrix covers what users run: every program an exported bundle ships (the default AO
variant, harness/export/choices.json, and its companion passes, bundle.py) is a quick cell on every
target a bundle carries, judged against its NumPy model, and a one-line bug of a real port's size
planted in each one's committed output fails that cell."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from harness import export, programs
from harness.matrix.cells import Cell, expand
from harness.matrix.record import Status, read_records
from harness.matrix.runner import run_matrix
from harness.stages import passes

from .checkout import REPO_ROOT
from .conftest import copy_programs, plant

# The engines whose bundles carry lutao's generated programs (Unity's carries the HLSL itself).
WEB_ENGINES = ("webgl", "webgpu", "threejs", "babylonjs")


def _bundled(tmp_path: Path) -> set[str]:
    """program keys (shader.variant.target) of every web bundle of the default export."""
    keys: set[str] = set()
    for engine in WEB_ENGINES:
        out = tmp_path / engine
        export.export(engine, export.default_variant(), out)
        keys |= set(json.loads((out / "contract.json").read_text())["programs"])
    return keys


def _quick_by_program() -> dict[str, list[Cell]]:
    out: dict[str, list[Cell]] = {}
    for c in expand(True):
        if c.browser is None:
            out.setdefault(f"{c.shader}.{c.variant}.{c.target}", []).append(c)
    return out


def test_every_program_a_bundle_ships_is_a_quick_cell(tmp_path: Path) -> None:
    shipped = _bundled(tmp_path)
    assert "hbao.d8.es300" in shipped and "gbuffer_encode.from_depth.wgsl" in shipped, sorted(shipped)
    quick = _quick_by_program()
    assert not sorted(shipped - set(quick)), "bundled programs no quick cell draws"
    # Each companion pass is judged against its own model, not waved through.
    for key in shipped:
        shader = key.split(".")[0]
        if passes.is_pass(shader):
            assert all(c.resolution[0] * c.resolution[1] <= 96 * 96 for c in quick[key]), key


def _once(pattern: str, repl: str):
    """An edit that replaces the first match of `pattern` (a regex) and insists there is one."""
    def edit(src: str) -> str:
        out, n = re.subn(pattern, repl, src, count=1)
        assert n == 1, f"no match for {pattern!r}"
        return out
    return edit


# One plant per committed file in a round: (what it is, the file under the programs' root, the edit).
# A file holds at most one plant of a round, so every plant is drawn by its own cell and by no other.
PLANTS: dict[str, tuple[str, object]] = {
    # hbao.d8, the default export: 8 directions x 4 steps
    "hbao.d8: one direction of eight dropped": (
        "glsl_es/hbao.d8.es300.frag", _once(r"for \(int (_\d+) = 0; \1 < 8;", r"for (int \1 = 1; \1 < 8;")),
    "hbao.d8: 1 / DIRECTIONS 1% off": (
        "glsl_es/hbao.d8.es100.frag", _once(r"\* 0\.125 \+ 1\.0, 0\.0, 1\.0\)", "* 0.12625 + 1.0, 0.0, 1.0)")),
    # The distance limit's fade (STEPS / R) 1% steep: R (1 + 1/STEPS), where a sample's weight ends, 1% short.
    "hbao.d8: the distance limit 1% short": ("wgsl/hbao.d8.wgsl", _once(r"\(8192f / ", "(8273.92f / ")),
    # gbuffer_encode.from_depth: the neighbours that rebuild the normal
    "from_depth: the left neighbour read two texels away": (
        "glsl_es/gbuffer_encode.from_depth.es300.frag",
        _once(r"= scrPos - (_\d+);", r"= scrPos - 2.0 * \1;")),
    "from_depth: the right neighbour read two texels away": (
        "glsl_es/gbuffer_encode.from_depth.es100.frag", _once(r"= scrPos \+ (_\d+);", r"= scrPos + 2.0 * \1;")),
    "from_depth: the farther neighbour taken (Closer's test inverted)": (
        "wgsl/gbuffer_encode.from_depth.wgsl", _once(r"\(abs\((_e\d+)\.z\) < abs\((_e\d+)\.z\)\)",
                                                      r"(abs(\1.z) > abs(\2.z))")),
    "from_depth_flipped: the right neighbour read two texels away": (
        "wgsl/gbuffer_encode.from_depth_flipped.wgsl", _once(r"= \((_e\d+) \+ (_e\d+)\);", r"= (\1 + 2f * \2);")),
    # gbuffer_encode with normals given
    "gbuffer_encode: normal x and y swapped": (
        "glsl_es/gbuffer_encode.es300.frag", _once(r"\((_\d+)\.xy / vec2\(", r"(\1.yx / vec2(")),
    "gbuffer_encode: the logarithmic depth's exp2(d z) - 1 as - 1.01": (
        "glsl_es/gbuffer_encode.es100.frag", _once(r"\) - 1\.0\) \* _Globals\._ZBufferParams\.x\)",
                                                    ") - 1.01) * _Globals._ZBufferParams.x)")),
    "gbuffer_encode: the stereographic scale 1% off": (
        "wgsl/gbuffer_encode.wgsl", _once(r"0\.5625246f, 0\.5625246f", "0.5681498f, 0.5681498f")),
    "gbuffer_encode.flipped: n.y not negated": (
        "wgsl/gbuffer_encode.flipped.wgsl", _once(r"-\((_e\d+)\.y\), ", r"\1.y, ")),
    # ssao_blur: 4 x 4 depth-aware taps
    "ssao_blur: a column of taps dropped (the loop one short)": (
        "glsl_es/ssao_blur.es300.frag", _once(r"for \(int (_\d+) = -2; \1 < 2; \)", r"for (int \1 = -1; \1 < 2; )")),
    "ssao_blur: one tap's AO dropped": (
        "glsl_es/ssao_blur.es100.frag", _once(r"texture2D\(_AOTex, _\d+\)\.x \* _\d+ \+ \(", "(")),
    "ssao_blur: BLUR_SIGMA 1% off": ("wgsl/ssao_blur.wgsl", _once(r"\(0\.02f \*", "(0.0202f *")),
    # ssao_upsample: joint bilateral 2x
    "ssao_upsample: each tap's depth read at the pixel, not at the tap": (
        "glsl_es/ssao_upsample.es300.frag", _once(r"texture\(_CameraDepthNormalsTexture, _\d+ \+ \(_Globals\._AOTexelSize\.xy \* 0\.125\)\)\.zw",
                                                  "texture(_CameraDepthNormalsTexture, scrPos).zw")),
    "ssao_upsample: a bilinear weight 1% off": (
        "glsl_es/ssao_upsample.es100.frag", _once(r"\(\(1\.0 - (_\d+)\.x\)", r"((1.01 - \1.x)")),
    "ssao_upsample: the taps one low-resolution texel right": (
        "wgsl/ssao_upsample.wgsl", _once(r"\+ vec2<f32>\(0\.5f, 0\.5f\)\)", "+ vec2<f32>(1.5f, 0.5f))")),
    # ao_composite
    "ao_composite: colour channels swapped": (
        "glsl_es/ao_composite.es300.frag", _once(r"(_\d+)\.xyz \* (_\d+)", r"\1.zyx * \2")),
    "ao_composite: the intensity exponent 1% off": (
        "glsl_es/ao_composite.es100.frag", _once(r"max\(_Globals\._AOParams\.x, 0\.0\)",
                                                 "max(_Globals._AOParams.x * 1.01, 0.0)")),
    "ao_composite: AO read from g": (
        "wgsl/ao_composite.wgsl", _once(r"clamp\((_e\d+)\.x, 0f, 1f\)", r"clamp(\1.y, 0f, 1f)")),
    "ao_composite.flipped: AO read unflipped": (
        "wgsl/ao_composite.flipped.wgsl", _once(r"vec2<f32>\((_e\d+)\.x, \(1f - \1\.y\)\)", r"\1")),
}

# A second round on the default export's AO program, in a copy of its own: samples dropped. One of
# 32 (es100 unrolls the loops: direction 0's farthest step reads its third step's texel again) is
# the smallest image-changing sample bug hbao.d8 can have: 6.7% of pixels more than 1e-3 off on crease
# at 96x96 (llvmpipe, the calibrated hbao of issue 28; before it, 0.17%), where the bar allows 0.1%.
PLANTS_HBAO: dict[str, tuple[str, object]] = {
    "hbao.d8: one sample of 32 dropped (direction 0's farthest step reads its third)": (
        "glsl_es/hbao.d8.es100.frag", _once(r"(_CameraParams\.zw \+ \(_\d+ \* )1\.0\);", r"\g<1>0.75);")),
    "hbao.d8: the nearest step of each direction dropped": (
        "glsl_es/hbao.d8.es300.frag", _once(r"for \(int (_\d+) = 1; \1 <= 4; \)", r"for (int \1 = 2; \1 <= 4; )")),
    "hbao.d8: the farthest step of each direction dropped (the steps loop one short)": (
        "wgsl/hbao.d8.wgsl", _once(r"if \((_e\d+) <= 4i\)", r"if (\1 <= 3i)")),
    # In this round for its file (round one plants wgsl/ssao_upsample.wgsl too). The bug the taps on
    # texel edges let through before the tap's eighth-texel offset: each tap's depth from the
    # G-buffer texel across the edge (the other one float32's rounding could pick then).
    "ssao_upsample: each tap's depth from the G-buffer texel across the edge": (
        "wgsl/ssao_upsample.wgsl", _once(r"(_e\d+\.xy \* )0\.125f\)", r"\g<1>-0.125f)")),
}
ROUNDS = (PLANTS, PLANTS_HBAO)


def _cells_of(rel: str) -> list[Cell]:
    name = Path(rel).name
    return [c for c in expand(True) if c.browser is None
            and programs.stage_path(REPO_ROOT, c.shader, c.variant, c.target, "frag").name == name]


def test_the_plants_are_one_per_file_and_each_file_is_drawn() -> None:
    for plants in ROUNDS:
        files = [f for f, _ in plants.values()]
        assert len(files) == len(set(files))
        for what, (f, _) in plants.items():
            assert _cells_of(f), what


def test_a_planted_bug_in_each_bundled_program_fails_its_quick_cell(gl_ok: None, wgpu_ok: None,
                                                                    tmp_path: Path) -> None:
    """Each round's plants at once in a copy of its own (one per file), and the quick cells that draw
    those files, each of which passes on an unplanted copy."""
    clean = copy_programs(tmp_path / "clean")
    roots, planted = [], {}
    for n, plants in enumerate(ROUNDS):
        root = copy_programs(tmp_path / f"round{n}")
        for f, edit in plants.values():
            plant(root, f, edit)
        roots.append(root)
        planted[n] = {what: _cells_of(f) for what, (f, _) in plants.items()}
    cells = list({c.id: c for p in planted.values() for cs in p.values() for c in cs}.values())
    run_matrix(tmp_path / "good", cells, resume=False, jobs=2, progress=False, root=clean)
    good = {r.id: r for r in read_records(tmp_path / "good" / "results.jsonl")}
    wrong = {c.id: good[c.id].explanation or good[c.id].status.value for c in cells if good[c.id].status is not Status.PASS}
    assert not wrong, wrong
    assert all(good[c.id].shader_file.startswith(str(clean)) for c in cells)
    for n, root in enumerate(roots):
        round_cells = list({c.id: c for cs in planted[n].values() for c in cs}.values())
        run_matrix(tmp_path / f"bad{n}", round_cells, resume=False, jobs=2, progress=False, root=root)
        bad = {r.id: r for r in read_records(tmp_path / f"bad{n}" / "results.jsonl")}
        missed = {what: {c.id: bad[c.id].status.value for c in cs if bad[c.id].status is not Status.FAIL}
                  for what, cs in planted[n].items()}
        assert not any(missed.values()), {k: v for k, v in missed.items() if v}
        for cs in planted[n].values():
            for c in cs:
                assert bad[c.id].shader_file.startswith(str(root)), c.id


@pytest.mark.parametrize("shader", passes.PASSES)
def test_every_pass_has_bars(shader: str) -> None:
    from harness.stages import verdict
    t = verdict.pass_thresholds(shader)
    assert t["fail"] <= 1e-3 and t["fail_percent"] <= 1.0 and t["mean"] <= 1e-4 and t.get("proven"), t
