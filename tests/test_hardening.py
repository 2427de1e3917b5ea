"""The bad inputs of the 2026-12-19 campaign (../shared/bad-inputs-2026-12-19.md, issue 26) on the
newer paths -- packages, --shader, the conformance run, export, merge, report, score: each ends in
one `lutao <cmd>:` message naming the input and what to do, the documented exit code (bad input 2,
a shader that does not compile 4), no traceback, no hang, and the user's files untouched. The CLI
runs in-process (harness.cli.main) with real compilers and renderers; a full disk is an ENOSPC
raised at the write, and a concurrent run is a lock the test itself holds."""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import pytest

from harness import cli

from .conftest import require


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """`lutao ARGS` in this process: (exit code, stdout, stderr); argparse's refusals exit 2 too."""
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as e:
        code = int(e.code or 0)
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def one_message(err: str, cmd: str, *needles: str) -> None:
    """The refusal is one `lutao CMD:` line (argparse's own ends its usage with `lutao CMD: error:`)
    that holds every needle."""
    lines = [ln for ln in err.splitlines() if ln.startswith(f"lutao {cmd}:")]
    assert len(lines) == 1, err
    for n in needles:
        assert n in lines[0], (n, err)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


GRADE = """cbuffer Params { float Gain; };
float4 main(float4 pos : SV_Position) : SV_Target
{
    return float4(0.25 * Gain, 0.5, 0.75, 1.0);
}
"""

NAN = """cbuffer Params { float Zero; };
float4 main(float4 pos : SV_Position) : SV_Target
{
    return float4(Zero / Zero, 0.5, 0.5, 1.0);
}
"""


def package(folder: Path, variants: str, source: str = GRADE) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "grade.hlsl").write_text(source)
    (folder / "lutao.toml").write_text('[package]\nname = "p"\n[[shader]]\nname = "grade"\nsource = "grade.hlsl"\n'
                                       f'entry = "main"\nstage = "frag"\n[shader.variants]\n{variants}\n')
    return folder


# --- tracebacks ---------------------------------------------------------------------------------

def test_latin1_in_the_shader_and_a_non_utf8_file_beside_it_build(tmp_path: Path, capsys) -> None:
    """NB22, NB23: glslang takes any bytes in a comment, and so does lutao's scan for defines."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "grade.hlsl").write_bytes(b"// Auteur: Ren\xe9 M\xfcller\n" + GRADE.encode())
    (src / "other.hlsl").write_bytes(b"\xff\xfe\x00garbage \x81\x82\n#ifndef K\n#define K 3\n")
    code, _, err = run(capsys, "build", "--shader", src / "grade.hlsl", "--target", "es300", "--out", tmp_path / "o")
    assert code == 0, err
    assert (tmp_path / "o" / "glsl_es" / "manifest.json").is_file()


@pytest.mark.parametrize("name", ["../../x/PWNED", "a.b", "has space"])
def test_a_variant_name_that_makes_odd_file_names_is_refused(tmp_path: Path, capsys, name: str) -> None:
    """NP05, NP10: a variant's name becomes part of file names; only [A-Za-z0-9_-]+ is taken."""
    src = package(tmp_path / "pkg", f'default = {{}}\n"{name}" = {{}}')
    before = snapshot(tmp_path)
    code, _, err = run(capsys, "build", "--src", src, "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "build", str(src / "lutao.toml"), name)
    assert snapshot(tmp_path) == before and not (tmp_path / "o").exists() and not (tmp_path / "x").exists()


# --- hangs --------------------------------------------------------------------------------------

@pytest.mark.parametrize("how", ["shader", "package"])
def test_a_shader_that_includes_itself_is_refused_before_glslang(tmp_path: Path, capsys, monkeypatch, how: str) -> None:
    """NB19, NP25: glslang recurses without end on it; lutao refuses the cycle and leaves no
    lutao-single-* folder behind."""
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    src = package(tmp_path / "pkg", "default = {}", '#include "grade.hlsl"\n' + GRADE)
    args = ["--shader", src / "grade.hlsl"] if how == "shader" else ["--src", src]
    code, _, err = run(capsys, "build", *args, "--target", "es300", "--out", tmp_path / "o")
    assert code == 4
    one_message(err, "build", "grade.hlsl -> grade.hlsl", "#include cycle", "#ifndef")
    assert list(scratch.iterdir()) == [] and not (tmp_path / "o").exists()


def test_an_include_cycle_under_a_guard_is_not_refused(tmp_path: Path) -> None:
    from harness.toolchain import front
    (tmp_path / "a.hlsli").write_text('#ifndef A_H\n#define A_H\n#include "b.hlsli"\n#endif\n')
    (tmp_path / "b.hlsli").write_text('// b\n#include "a.hlsli"\n')
    (tmp_path / "main.hlsl").write_text('#include "a.hlsli"\n' + GRADE)
    front.check_includes(tmp_path / "main.hlsl", tmp_path)
    (tmp_path / "a.hlsli").write_text('#include "b.hlsli"\n')
    with pytest.raises(front.CompileError, match=r"a.hlsli -> b.hlsli -> a.hlsli"):
        front.check_includes(tmp_path / "main.hlsl", tmp_path)


# --- silent acceptances -------------------------------------------------------------------------

def test_a_define_given_twice_is_refused(tmp_path: Path, capsys) -> None:
    """NB15."""
    (tmp_path / "g.hlsl").write_text(GRADE)
    code, _, err = run(capsys, "build", "--shader", tmp_path / "g.hlsl", "--define", "GAIN=2", "--define", "GAIN=3",
                       "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "build", "--define GAIN is given twice", "once")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("flag, a, b", [("--uniform", "Gain=1", "Gain=2"), ("--input", "Scene=a.png", "Scene=b.png"),
                                        ("--sampler", "S=linear", "S=nearest")])
def test_an_input_uniform_or_sampler_given_twice_is_refused(tmp_path: Path, capsys, flag: str, a: str, b: str) -> None:
    """NC43, NC44."""
    (tmp_path / "g.hlsl").write_text(GRADE)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", flag, a, flag, b, "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "matrix", f"{flag} {a.split('=')[0]} is given twice")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["nan,0,0", "inf", "-inf", "1,nan"])
def test_a_nan_or_infinite_uniform_is_refused(tmp_path: Path, capsys, value: str) -> None:
    """NC07, NC08."""
    (tmp_path / "g.hlsl").write_text(GRADE)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", "--uniform", f"Gain={value}",
                       "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "matrix", "--uniform", "finite")


@pytest.mark.parametrize("flag", ["--fail", "--hardfail", "--failpercent", "--warn", "--warnpercent"])
@pytest.mark.parametrize("value", ["nan", "inf", "-1"])
def test_a_nan_infinite_or_negative_bar_is_refused(tmp_path: Path, capsys, flag: str, value: str) -> None:
    """NC27, NC28, NC31."""
    (tmp_path / "g.hlsl").write_text(GRADE)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", f"{flag}={value}", "--out", tmp_path / "o")
    assert code == 2
    assert "finite number >= 0" in err and flag in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("cmd", ["build", "matrix"])
def test_shader_with_src_is_refused(tmp_path: Path, capsys, cmd: str) -> None:
    """NB27."""
    src = package(tmp_path / "pkg", "default = {}")
    code, _, err = run(capsys, cmd, "--shader", src / "grade.hlsl", "--src", src, "--out", tmp_path / "o")
    assert code == 2
    one_message(err, cmd, "--shader", "--src", "give one")
    assert not (tmp_path / "o").exists()


def test_init_of_an_empty_path_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    """NI05: '' is not the current folder."""
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "init", "")
    assert code == 2
    one_message(err, "init", "empty", "lutao init")
    assert list(tmp_path.iterdir()) == []


# --- NaN outputs and user models (drawn on llvmpipe) --------------------------------------------

@pytest.fixture(scope="module")
def gl() -> None:
    from harness.runners import gl
    require(gl.context, "moderngl over EGL")


def test_a_nan_output_fails_every_program_and_results_json_is_strict(gl: None, tmp_path: Path, capsys) -> None:
    """NC36, NC07: NaN against NaN is no difference, but a NaN image is never a pass."""
    (tmp_path / "nan.hlsl").write_text(NAN)
    code, out, err = run(capsys, "matrix", "--shader", tmp_path / "nan.hlsl", "--uniform", "Zero=0", "--size", "16x16",
                         "--runtime", "gl", "--out", tmp_path / "o")
    assert code == 1, out + err
    text = (tmp_path / "o" / "results.json").read_text()

    def refuse(c: str) -> float:
        raise AssertionError(f"results.json holds a bare {c}")
    recs = json.loads(text, parse_constant=refuse)["records"]
    assert recs and all(r["status"] == "fail" and "NaN or infinite" in r["reason"] for r in recs)
    assert all(r["checks"]["finite"]["nan_pixels"] == 16 * 16 for r in recs)


def raising_model(inputs, uniforms, width, height, defines):
    raise RuntimeError("the model's own bug")


def endless_model(inputs, uniforms, width, height, defines):
    while True:
        pass


@pytest.mark.parametrize("model, needle", [("os:system", "TypeError"),
                                           ("tests.test_hardening:raising_model", "RuntimeError: the model's own bug"),
                                           ("tests.test_hardening:endless_model", "was stopped")])
def test_a_user_model_that_fails_is_one_message(gl: None, tmp_path: Path, capsys, monkeypatch, model: str,
                                               needle: str) -> None:
    """NC24, NC33: the model runs in a worker process under a time limit; its failure names it."""
    from harness.conformance import models
    monkeypatch.setattr(models, "TIMEOUT_S", 1.0)    # the endless model never ends: no margin is measured
    (tmp_path / "g.hlsl").write_text(GRADE)
    code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", "--uniform", "Gain=1", "--size", "16x16",
                       "--runtime", "gl", "--model", model, "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "matrix", f"--model {model}", needle)


def test_strict_json_has_no_nan() -> None:
    from harness.conformance import judge
    assert judge.strict({"a": [math.nan, 1.0, (math.inf,)], "b": {"c": -math.inf}}) == {"a": [None, 1.0, [None]],
                                                                                       "b": {"c": None}}
