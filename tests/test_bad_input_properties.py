"""Generated bad inputs for the newer command paths (issue 26): shader packages (lutao.toml as
tables and as damaged text), `lutao init` folder names, and argument lists for `lutao build --src`
and `lutao matrix --src`. Whatever is generated, lutao ends with exit 0, or with one `lutao <cmd>:`
message and exit 2, 3 or 4 (bad input, a missing tool, a shader that does not compile) -- never a
traceback (an exception out of harness.cli.main fails the example) and never a hang (every tool
call is under proc.TIMEOUT_S). The CLI runs in-process for speed, with real compilers; bounded:
few examples, no deadline (a compile takes what it takes)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from harness import cli

from .conftest import require

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow],
                    derandomize=True)

SHADER = """cbuffer Params { float Gain; };
#ifndef BIAS
#define BIAS 0
#endif
float4 main(float4 pos : SV_Position) : SV_Target
{
    return float4(0.25 * Gain + BIAS, 0.5, 0.75, 1.0);
}
"""


def cli_run(*args: object) -> tuple[int, str]:
    """`lutao ARGS` in this process: (exit code, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as e:                # argparse's refusals
            code = e.code if isinstance(e.code, int) else 2
    return code, err.getvalue()


def clean_end(cmd: str, code: int, err: str) -> None:
    assert "Traceback" not in err, err
    assert code in (0, 2, 3, 4) or (cmd == "matrix" and code == 1), (code, err)
    if code not in (0, 1):
        assert any(ln.startswith(f"lutao {cmd}:") for ln in err.splitlines()), err


# --- TOML -----------------------------------------------------------------------------------------

def toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return json.dumps(str(v))      # JSON's string escapes are TOML basic-string escapes


def toml_text(data: dict) -> str:
    lines = ["[package]"] + [f"{json.dumps(k)} = {toml_value(v)}" for k, v in data["package"].items()]
    for s in data.get("shader", []):
        lines.append("[[shader]]")
        lines += [f"{json.dumps(k)} = {toml_value(v)}" for k, v in s.items()]
    return "\n".join(lines) + "\n"


ODD = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=8)
NAME = st.one_of(st.sampled_from(["grade", "main", "a_b", "x-1", "default"]), ODD)
DEFINE_VALUE = st.one_of(st.integers(-2**70, 2**70), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                         ODD)
VARIANT = st.fixed_dictionaries({}, optional={"defines": st.dictionaries(st.one_of(st.sampled_from(["BIAS"]), ODD),
                                                                           DEFINE_VALUE, max_size=2),
                                             "doc": ODD})
SHADER_TABLE = st.fixed_dictionaries(
    {"name": NAME, "source": st.one_of(st.just("grade.hlsl"), ODD), "entry": st.one_of(st.just("main"), ODD),
     "stage": st.one_of(st.sampled_from(["frag", "vert"]), ODD)},
    optional={"variants": st.dictionaries(NAME, VARIANT, max_size=3),
              "targets": st.lists(st.sampled_from(["es300", "es100", "wgsl", "es200", ""]), max_size=2)})
PACKAGE = st.fixed_dictionaries(
    {"package": st.fixed_dictionaries({"name": NAME}, optional={
        "precision": st.sampled_from(["highp", "mediump", "lowp"]), "targets": st.just(["es300"]), "doc": ODD}),
     "shader": st.lists(SHADER_TABLE, max_size=2)})


@contextlib.contextmanager
def package_dir(text: str | bytes) -> contextlib.AbstractContextManager[Path]:
    with tempfile.TemporaryDirectory(prefix="lutao-prop-") as tmp:
        root = Path(tmp)
        (root / "pkg").mkdir()
        (root / "pkg" / "grade.hlsl").write_text(SHADER)
        f = root / "pkg" / "lutao.toml"
        f.write_bytes(text if isinstance(text, bytes) else text.encode())
        yield root


@SETTINGS
@given(PACKAGE)
def test_any_package_table_ends_cleanly(data: dict) -> None:
    with package_dir(toml_text(data)) as root:
        code, err = cli_run("build", "--src", root / "pkg", "--out", root / "out", "--target", "es300")
        clean_end("build", code, err)
        # Nothing is ever written outside --out (a variant named ../x, an absolute source).
        assert sorted(p.name for p in root.iterdir()) in (["pkg"], ["out", "pkg"])


VALID = toml_text({"package": {"name": "p"}, "shader": [{"name": "grade", "source": "grade.hlsl", "entry": "main",
                                                         "stage": "frag", "variants": {"default": {}, "b": {
                                                             "defines": {"BIAS": 1}}}}]})


@SETTINGS
@given(st.integers(0, len(VALID)), st.integers(0, 12), st.binary(max_size=6))
def test_damaged_package_text_ends_cleanly(at: int, cut: int, junk: bytes) -> None:
    raw = VALID.encode()
    with package_dir(raw[:at] + junk + raw[at + cut:]) as root:
        code, err = cli_run("build", "--src", root / "pkg", "--out", root / "out", "--target", "es300")
        clean_end("build", code, err)


# --- argument lists -------------------------------------------------------------------------------

FLAG_VALUES = {
    "--target": st.sampled_from(["es300", "es100", "wgsl", "es200", "", "es300-naga"]),
    "--variant": st.one_of(st.sampled_from(["grade", "grade.b", "grade.default", "grade.", "grade.nosuch", "b"]), ODD),
    "--define": st.one_of(st.sampled_from(["BIAS=1", "BIAS=nan", "BIAS", "BIAS=", "BAD NAME=1"]), ODD),
    "--entry": st.one_of(st.just("main"), ODD),
    "--jobs": st.one_of(st.integers(-3, 4).map(str), ODD),
}
BUILD_ARGS = st.lists(st.one_of(
    st.sampled_from(list(FLAG_VALUES)).flatmap(lambda f: FLAG_VALUES[f].map(lambda v: [f, v])),
    st.sampled_from([["--keep-going"], ["--no-cache"], ["--shader", "PKG/grade.hlsl"]])), max_size=3)


def _expand(parts: list[list[str]], root: Path) -> list[str]:
    return [a.replace("PKG", str(root / "pkg")) for p in parts for a in p]


@SETTINGS
@given(BUILD_ARGS)
def test_any_build_src_arguments_end_cleanly(parts: list[list[str]]) -> None:
    with package_dir(VALID) as root:
        code, err = cli_run("build", "--src", root / "pkg", "--out", root / "out", *_expand(parts, root))
        clean_end("build", code, err)


@SETTINGS
@given(st.one_of(ODD.filter(lambda s: "/" not in s and s not in (".", "..")), st.sampled_from(["", " ", "a b", "ü"])))
def test_any_init_folder_name_ends_cleanly(name: str) -> None:
    with tempfile.TemporaryDirectory(prefix="lutao-prop-") as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            code, err = cli_run("init", name)
        finally:
            os.chdir(cwd)
        clean_end("init", code, err)
        if code == 0:       # a package was written inside the scratch folder, and builds its checks
            assert any((Path(tmp) / name / "lutao.toml").is_file() for _ in [0])
        else:
            assert os.listdir(tmp) == [] or name.strip() != ""


@pytest.fixture(scope="module")
def gl() -> None:
    from harness.runners import gl
    require(gl.context, "moderngl over EGL")


MATRIX_VALUES = {
    "--uniform": st.one_of(st.sampled_from(["Gain=1", "Gain=nan", "Gain=1,2", "Gain=a", "Nope=1", "Gain="]), ODD),
    "--size": st.one_of(st.sampled_from(["16x16", "0x0", "8x4", "abc", "16x16x16"]), ODD),
    "--fail": st.one_of(st.sampled_from(["0.1", "nan", "-1", "inf", "1e400"]), ODD),
    "--warnpercent": st.sampled_from(["5", "nan", "-0"]),
    "--expect": st.sampled_from(["grade.nosuch=x.png", "x.png"]),
    "--sampler": st.one_of(st.sampled_from(["S=linear", "S=cubic"]), ODD),
    "--input": st.sampled_from(["Scene=missing.png", "Scene"]),
}
MATRIX_ARGS = st.lists(st.sampled_from(list(MATRIX_VALUES)).flatmap(lambda f: MATRIX_VALUES[f].map(lambda v: [f, v])),
                       max_size=3)


@settings(SETTINGS, max_examples=15)
@given(MATRIX_ARGS)
def test_any_matrix_src_arguments_end_cleanly(gl: None, parts: list[list[str]]) -> None:
    with package_dir(VALID) as root:
        flags = [p[0] for p in parts]
        base = [] if "--uniform" in flags else ["--uniform", "Gain=1"]
        base += [] if "--size" in flags else ["--size", "16x16"]
        code, err = cli_run("matrix", "--src", root / "pkg", "--runtime", "gl", "--out", root / "out",
                            *base, *_expand(parts, root))
        clean_end("matrix", code, err)
