"""The harness's walls: one target registry, one typed record, the variant table's promises kept,
and the layering rules (no runner reads the oracle, no function grows past a screen)."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from harness import targets
from harness.errors import LutaoError
from harness.matrix import execute
from harness.matrix.cells import Cell, expand
from harness.matrix.profiles import profiles_for, shippable
from harness.matrix.record import SCHEMA, CellRecord, Status, dumps, parse, read_records
from harness.toolchain import kernels_src, variants
from harness.toolchain.build import build

from .checkout import REPO_ROOT

COPY = targets.Target("es300-copy", "glsl_copy", "es300", "spirv-cross", "gl", "struct", "vert", "frag",
                      doc="a test's second GLSL ES 3.00 target")


@pytest.fixture
def extra_target(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setitem(targets.TARGETS, COPY.name, COPY)
    variants.catalog.cache_clear()
    yield COPY
    variants.catalog.cache_clear()


def test_a_new_target_record_is_built_run_and_reported(gl_ok: None, extra_target: targets.Target,
                                                       tmp_path: Path) -> None:
    res = build(tmp_path, target_names=[COPY.name], variants=["default"], use_cache=False)
    assert res.outputs and all(o.rel.startswith("glsl_copy/") for o in res.outputs)
    frag = tmp_path / COPY.output_name("ssao_lut", "default", "frag")
    assert frag.is_file() and frag.name == "ssao_lut.es300-copy.frag"
    decl = tmp_path / "m.toml"
    decl.write_text('[defaults]\nscene = ["crease"]\nresolution = [[48, 48]]\nlut_format = ["rgba8"]\n'
                    'lut_filter = ["nearest"]\npremultiplied = [false]\n'
                    '[[group]]\nquick = true\nshader = ["ssao_lut"]\nvariant = ["default"]\n'
                    'lut_encoding = ["paper"]\ntarget = ["es300-copy"]\n')
    [cell] = expand(True, decl)
    assert cell.runtime == "gl"
    rec = execute.run_cell(cell, tmp_path / "out", root=tmp_path)
    assert rec.status is Status.PASS, rec.explanation
    assert rec.shader_file == str(frag)
    assert rec.profile == ["adreno330", "webgl2"]           # es300 profiles, from the record's language
    assert [r.cell for r in shippable([rec])["webgl2"]] == [cell.id]


def test_an_unknown_target_is_refused_by_every_reader(tmp_path: Path) -> None:
    with pytest.raises(LutaoError, match="unknown target 'es200'"):
        targets.get("es200")
    decl = tmp_path / "m.toml"
    decl.write_text('[defaults]\nscene = ["crease"]\nresolution = [[48, 48]]\n'
                    '[[group]]\nshader = ["ssao_reflect"]\nvariant = ["default"]\ntarget = ["es200"]\n')
    with pytest.raises(LutaoError, match=r"m.toml: unknown target 'es200'"):
        expand(False, decl)


def _record() -> CellRecord:
    cell = Cell("ssao_lut", "default", "es300", "paper", "rgba8", "nearest", False, "crease", (96, 96))
    return CellRecord.of(cell, Status.FAIL, explanation="why", profile=profiles_for(cell), verdict="broken",
                         metrics={"vs_reference": {"mean": 0.5, "psnr": float("inf")}}, duration_s=1.5)


def test_record_round_trips_through_one_line_of_strict_json() -> None:
    rec = _record()
    line = dumps(rec)
    assert "Infinity" not in line and "\n" not in line
    back = parse(line, "here")
    assert back.cell == rec.cell and back.status is Status.FAIL and back.precision == "highp"
    assert back.metrics["vs_reference"] == {"mean": 0.5, "psnr": None}     # strict JSON: inf -> null
    assert dumps(back) == line
    assert json.loads(line)["schema"] == SCHEMA


@pytest.mark.parametrize(("line", "message"), [
    ('{"cell": "x", "status": "pass"}', "schema None"),
    ("42", "not a cell record"),
    ('{"schema": 999, "cell": "x"}', "schema 999"),
    (f'{{"schema": {SCHEMA}, "cell": "x", "status": "pass"}}', "without shader"),
])
def test_a_foreign_record_is_a_clear_error(line: str, message: str) -> None:
    with pytest.raises(LutaoError, match=message):
        parse(line, "results.jsonl:3")


def test_a_record_whose_axes_do_not_make_its_id_is_refused() -> None:
    d = json.loads(dumps(_record()))
    d["scene"] = "steps"
    with pytest.raises(LutaoError, match="its axes make"):
        parse(json.dumps(d), "here")


def test_torn_last_line_is_ignored_but_a_torn_middle_line_is_not(tmp_path: Path) -> None:
    good = dumps(_record())
    p = tmp_path / "results.jsonl"
    p.write_text(good + "\n" + good[:40])
    assert len(read_records(p)) == 1
    p.write_text(good[:40] + "\n" + good + "\n")
    with pytest.raises(LutaoError, match=r"results.jsonl:1"):
        read_records(p)


def test_status_failures_are_what_ci_must_see() -> None:
    assert {s for s in Status if s.is_failure} == {Status.FAIL, Status.COMPILE_ERROR, Status.RENDER_ERROR,
                                                   Status.ERROR, Status.CRASH, Status.TIMEOUT}


def _variants_with(tmp_path: Path, old: str, new: str) -> Path:
    text = variants.VARIANTS_FILE.read_text()
    assert old in text
    p = tmp_path / "variants.toml"
    p.write_text(text.replace(old, new, 1))
    for f in variants.HLSL_DIR.glob("*.hlsl*"):
        (tmp_path / f.name).write_text(f.read_text())
    return p


def test_variant_meta_must_match_the_decode_it_compiles(tmp_path: Path) -> None:
    p = _variants_with(tmp_path, 'biased = { defines = { LUT_ADDRESSING = 1, SIGN_DECODE = 1 }, meta = { lut_decode = "biased"',
                       'biased = { defines = { LUT_ADDRESSING = 1, SIGN_DECODE = 1 }, meta = { lut_decode = "alpha"')
    with pytest.raises(LutaoError, match="compiles SIGN_DECODE=1"):
        variants.load(p)


def test_variant_meta_may_only_list_encodings_its_decode_reads(tmp_path: Path) -> None:
    p = _variants_with(tmp_path, 'lut_decode = "signed", lut_encodings = ["signed"]',
                       'lut_decode = "signed", lut_encodings = ["signed", "paper"]')
    with pytest.raises(LutaoError, match="'paper' is decoded by 'alpha'"):
        variants.load(p)


def test_matrix_refuses_a_lut_the_variant_does_not_decode(tmp_path: Path) -> None:
    decl = tmp_path / "m.toml"
    decl.write_text('[defaults]\nscene = ["crease"]\nresolution = [[48, 48]]\nlut_format = ["rgba8"]\n'
                    'lut_filter = ["nearest"]\npremultiplied = [false]\n'
                    '[[group]]\nshader = ["ssao_lut"]\nvariant = ["signed"]\nlut_encoding = ["paper"]\n'
                    'target = ["es300"]\n')
    with pytest.raises(LutaoError, match=r"cell ssao_lut\.signed\.es300\.paper.*decodes signed"):
        expand(False, decl)


def test_defaults_come_from_the_hlsl_sources() -> None:
    d = variants.source_defaults()
    assert d["SAMPLES"] == 16 and d["NOISE_SIZE"] == 16 and d["SIGN_DECODE"] == 0
    assert variants.catalog()["ssao_lut"].variants["s8"].samples == 8
    assert variants.catalog()["ssao_lut"].variants["mediump_fp16emu"].precision == "mediump-fp16emu"


def test_build_refuses_a_stale_kernel_include(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    stale = tmp_path / "kernels.hlsli"
    stale.write_text(kernels_src.render().replace("0.5381", "0.5382", 1))
    with pytest.raises(LutaoError, match=kernels_src.REGENERATE):
        kernels_src.check(stale)
    kernels_src.check()       # the committed one is lutgen's


def test_compare_runs_sees_a_changed_metric(tmp_path: Path) -> None:
    a = json.loads(dumps(_record()))
    b = json.loads(json.dumps(a))
    b["metrics"]["vs_reference"]["mean"] = 0.5000001
    for name, d in (("a", a), ("b", b)):
        (tmp_path / name).write_text(json.dumps(d) + "\n")
    script = REPO_ROOT / "bench" / "compare_runs.py"
    same = subprocess.run([sys.executable, script, tmp_path / "a", tmp_path / "a"], capture_output=True, text=True)
    changed = subprocess.run([sys.executable, script, tmp_path / "a", tmp_path / "b"], capture_output=True, text=True)
    assert same.returncode == 0 and "0 differences" in same.stdout
    assert changed.returncode == 1 and "vs_reference.mean: 0.5 -> 0.5000001" in changed.stdout


# --- layering ------------------------------------------------------------------------------------

def _modules(*folders: str) -> list[Path]:
    return [p for f in folders for p in sorted((REPO_ROOT / f).rglob("*.py"))]


def test_no_runner_imports_the_oracle() -> None:
    for p in _modules("harness/runners"):
        tree = ast.parse(p.read_text())
        names = [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
        names += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        assert not [n for n in names if "reference" in n], p


# argparse set-ups are tables, not logic.
LONG_ALLOWED = {("harness/cli.py", "main")}


def test_no_function_is_longer_than_a_screen() -> None:
    long = []
    for p in _modules("harness", "lutgen"):
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and n.end_lineno - n.lineno + 1 > 60:
                rel = str(p.relative_to(REPO_ROOT))
                if (rel, n.name) not in LONG_ALLOWED:
                    long.append(f"{rel}:{n.lineno} {n.name} ({n.end_lineno - n.lineno + 1} lines)")
    assert not long, long


def test_target_names_live_in_the_registry_only() -> None:
    # Languages (es100/es300/wgsl) are a target's property; the second translator's target name
    # must not be tested for anywhere but in its record.
    for p in _modules("harness"):
        if p.name != "targets.py":
            assert '"es300-naga"' not in p.read_text(), p


def test_the_cli_turns_domain_errors_into_messages_and_lets_bugs_show(monkeypatch: pytest.MonkeyPatch,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    from harness import cli, doctor

    def bad_input() -> list:
        raise LutaoError("scene.toml: radius must be > 0")
    monkeypatch.setattr(doctor, "check", bad_input)
    assert cli.main(["doctor"]) == 2
    assert capsys.readouterr().err.strip() == "lutao doctor: scene.toml: radius must be > 0"

    def bug() -> list:
        raise ValueError("an off-by-one in the harness")
    monkeypatch.setattr(doctor, "check", bug)
    with pytest.raises(ValueError, match="off-by-one"):
        cli.main(["doctor"])


# --- Mali-400 can compile what it is given ------------------------------------------------------------

GUARDED = """#version 100
#ifdef GL_FRAGMENT_PRECISION_HIGH
precision highp float;
#else
precision mediump float;
#endif
void main() { gl_FragColor = vec4(1.0); }
"""


def test_unguarded_highp_is_found_and_a_guarded_one_is_not() -> None:
    from harness.toolchain import validate
    assert validate.unguarded_highp(GUARDED) == []
    bad = GUARDED.replace("void main()", "uniform highp float u;\nvoid main()")
    assert validate.unguarded_highp(bad) == ["line 7: uniform highp float u;"]
    assert validate.unguarded_highp("#version 100\nprecision highp float;\n") == ["line 2: precision highp float;"]


def test_mali400_refuses_a_fragment_shader_with_unguarded_highp(tmp_path: Path) -> None:
    from .conftest import planted
    cell = Cell("ssao_reflect", "mediump", "es100", None, None, None, False, "crease", (96, 96))
    assert "mali400" in profiles_for(cell) and "webgl1" in profiles_for(cell)
    root = planted(tmp_path, "glsl_es/ssao_reflect.mediump.es100.frag",
                   lambda s: s.replace("precision mediump float;", "precision highp float;"))
    assert profiles_for(cell, root) == []


def test_no_committed_mediump_es100_fragment_asks_for_highp() -> None:
    from harness.toolchain import validate
    files = sorted((REPO_ROOT / "glsl_es").glob("*mediump*.es100.frag"))
    assert files
    for f in files:
        assert validate.unguarded_highp(f.read_text()) == [], f.name


def test_a_lut_cell_without_an_original_to_compare_with_is_refused(monkeypatch: pytest.MonkeyPatch,
                                                                    tmp_path: Path) -> None:
    originals = variants.catalog()["ssao_reflect"].variants
    monkeypatch.delitem(originals, "s4_remap")
    decl = tmp_path / "m.toml"
    decl.write_text('[defaults]\nscene = ["crease"]\nresolution = [[48, 48]]\nlut_format = ["rgba8"]\n'
                    'lut_filter = ["nearest"]\npremultiplied = [false]\n'
                    '[[group]]\nshader = ["ssao_lut"]\nvariant = ["s4"]\nlut_encoding = ["corrected"]\n'
                    'target = ["es300"]\n')
    with pytest.raises(LutaoError, match=r"no ssao_reflect variant has the defines \{'SAMPLES': 4, 'NOISE_MODE': 1\}"):
        expand(False, decl)
