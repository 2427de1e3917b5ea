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


# --- results files: damaged, duplicated, NaN; a full disk at the lock -----------------------------

def _record_line(variant: str = "default") -> str:
    from harness.matrix.cells import Cell
    from harness.matrix.record import CellRecord, Status, dumps
    cell = Cell("ssao_lut", variant, "es300", "paper", "rgba8", "nearest", False, "crease", (96, 96))
    return dumps(CellRecord.of(cell, Status.PASS, verdict="faithful", metrics={"raw": {"mean": 0.01}}))


BINARY = b"\xff\xfe\x00 not text \x81\x82\n" + b"\x00" * 40 + b"\n"


def test_a_binary_results_file_is_named_by_merge_resume_and_report(tmp_path: Path, capsys) -> None:
    """NM10, NQ03, NR02."""
    shard = tmp_path / "shard"
    shard.mkdir()
    (shard / "results.jsonl").write_bytes(BINARY)
    (shard / "run.json").write_text(json.dumps({"matrix_sha256": "x", "matrix_cells": 1, "shard": [1, 1], "cells": []}))
    for d in ("r/matrix", "q"):
        (tmp_path / d).mkdir(parents=True)
        (tmp_path / d / "results.jsonl").write_bytes(BINARY)
    for cmd, args, where in (("merge", [shard, "--out", tmp_path / "m"], shard),
                             ("matrix", ["--quick", "--resume", "--no-progress", "--out", tmp_path / "q"], tmp_path / "q"),
                             ("report", ["--out", tmp_path / "r"], tmp_path / "r" / "matrix")):
        before = snapshot(where)
        code, _, err = run(capsys, cmd, *args)
        assert code == 2, (cmd, err)
        one_message(err, cmd, f"{where / 'results.jsonl'}:1", "damaged")
        assert (where / "results.jsonl").read_bytes() == BINARY
        assert {k: v for k, v in snapshot(where).items() if k in before} == before


def test_a_bom_and_crlf_results_file_reads(tmp_path: Path) -> None:
    """NQ04: an editor's BOM and line ends are not damage."""
    from harness.matrix.record import read_records
    p = tmp_path / "results.jsonl"
    p.write_bytes(b"\xef\xbb\xbf" + (_record_line() + "\r\n" + _record_line("s4") + "\r\n").encode())
    assert [r.cell.variant for r in read_records(p)] == ["default", "s4"]


def test_report_counts_a_duplicated_record_once_and_refuses_a_bare_nan(tmp_path: Path, capsys) -> None:
    """NR06, NR03."""
    (tmp_path / "matrix").mkdir()
    line = _record_line()
    (tmp_path / "matrix" / "results.jsonl").write_text(line + "\n" + line + "\n" + _record_line("s4") + "\n")
    code, _, err = run(capsys, "report", "--out", tmp_path)
    assert code == 0, err
    summary = (tmp_path / "summary.md").read_text()
    assert "2 cells" in summary and "3 cells" not in summary
    (tmp_path / "matrix" / "results.jsonl").write_text(line.replace('"mean": 0.01', '"mean": NaN') + "\n")
    before = snapshot(tmp_path)
    code, _, err = run(capsys, "report", "--out", tmp_path)
    assert code == 2
    one_message(err, "report", "results.jsonl:1", "bare NaN")
    assert snapshot(tmp_path) == before


class _FullLockFile:
    """The lock file on a full disk: opening works, the pid's write reaches ENOSPC at the flush."""

    def __init__(self, fh) -> None:
        self.fh = fh

    def __getattr__(self, name: str):
        return getattr(self.fh, name)

    def flush(self) -> None:
        import errno
        raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("cmd", ["merge", "matrix"])
def test_a_full_disk_at_the_out_lock_is_one_message(tmp_path: Path, capsys, monkeypatch, cmd: str) -> None:
    """NM09, NQ01."""
    from harness.matrix import runner
    real_open = Path.open

    def full_open(self: Path, *a, **kw):
        fh = real_open(self, *a, **kw)
        return _FullLockFile(fh) if self.name == runner.LOCK else fh
    monkeypatch.setattr(Path, "open", full_open)
    shard = tmp_path / "shard"
    shard.mkdir()
    # A whole (empty) shard: merge checks its shards before it makes --out and takes the lock.
    (shard / "run.json").write_text(json.dumps({"matrix_sha256": "x", "matrix_cells": 0, "shard": [1, 1], "cells": []}))
    args = [shard, "--out", tmp_path / "o"] if cmd == "merge" else ["--quick", "--no-progress", "--out", tmp_path / "o"]
    code, _, err = run(capsys, cmd, *args)
    assert code == 2
    one_message(err, cmd, str(tmp_path / "o" / runner.LOCK), "No space left on device", "free space")
    assert not (tmp_path / "o" / "results.jsonl").exists()


def test_a_png_cut_short_by_a_full_disk_is_not_left_under_its_name(tmp_path: Path, monkeypatch) -> None:
    """NQ02: OpenImageIO's PNG writer reports success on ENOSPC; the staged file is checked before
    it is renamed into place. The full disk is /dev/full, where every write fails with ENOSPC."""
    import numpy as np

    from harness import files
    from harness.errors import OutputError
    from harness.stages.artifacts import save_png
    target = tmp_path / "images" / "cell.gpu.png"
    save_png(target, np.full((32, 32), 0.5))
    good = target.read_bytes()

    def to_dev_full(path: Path) -> Path:
        tmp = path.with_name(f".{path.stem}.full{path.suffix}")
        tmp.unlink(missing_ok=True)
        tmp.symlink_to("/dev/full")
        return tmp
    monkeypatch.setattr(files, "_tmp_for", to_dev_full)
    with pytest.raises(OutputError, match=r"cell\.gpu\.png: cannot write it .*free space"):
        save_png(target, np.full((32, 32), 0.25))
    assert target.read_bytes() == good and sorted(p.name for p in target.parent.iterdir()) == ["cell.gpu.png"]


# --- export: the marker, the user's files, one export at a time ------------------------------------

def test_a_marker_naming_a_path_outside_the_bundle_is_refused(tmp_path: Path, capsys) -> None:
    """NX05: a re-export removes what the marker lists; it lists only the bundle's own files."""
    b = tmp_path / "b"
    assert run(capsys, "export", "--engine", "webgl", "--out", b)[0] == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    for line in (str(victim), "../victim.txt"):
        marker = b / ".lutao-bundle"
        marker.write_text(marker.read_text().splitlines()[0] + "\n" + line + "\n")
        before = snapshot(b)
        code, _, err = run(capsys, "export", "--engine", "webgl", "--out", b)
        assert code == 2
        one_message(err, "export", f"{marker}:2", line, "not a file inside the bundle")
        assert victim.read_text() == "mine" and snapshot(b) == before


def test_force_never_replaces_the_users_own_files(tmp_path: Path, capsys) -> None:
    """NX06: --force adds the bundle beside what is there; a file of the user's under a name the
    bundle writes is refused by name."""
    b = tmp_path / "b"
    b.mkdir()
    for name in ("package.json", "README.md", "demo.html"):
        (b / name).write_text(f"my own {name}")
    before = snapshot(b)
    code, _, err = run(capsys, "export", "--engine", "threejs", "--out", b, "--force")
    assert code == 2
    one_message(err, "export", "README.md", "demo.html", "package.json", "did not write")
    assert snapshot(b) == before


def test_export_trailing_dot_variant_is_refused(tmp_path: Path, capsys) -> None:
    """NX03, NX02: "hbao." is not hbao's default; the valid list names every AO shader's variants."""
    code, _, err = run(capsys, "export", "--engine", "webgl", "--variant", "hbao.", "--out", tmp_path / "b")
    assert code == 2
    one_message(err, "export", "unknown variant 'hbao.'", "hbao.d8", "gtao", "ssao_lut.tiled")
    assert not (tmp_path / "b").exists()


def test_a_second_export_into_a_busy_folder_is_refused(tmp_path: Path, capsys) -> None:
    """NX14: the test holds the folder's lock as a first export would."""
    import fcntl
    import os
    b = tmp_path / "b"
    b.mkdir()
    fd = os.open(b, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        code, _, err = run(capsys, "export", "--engine", "webgl", "--out", b)
    finally:
        os.close(fd)
    assert code == 2
    one_message(err, "export", str(b), "another lutao export")
    assert list(b.iterdir()) == []


def test_a_second_conformance_run_into_a_busy_out_is_refused(tmp_path: Path, capsys) -> None:
    """NK3: the test holds the --out lock as a first run would."""
    from harness.matrix.runner import OutLock
    (tmp_path / "g.hlsl").write_text(GRADE)
    out = tmp_path / "o"
    out.mkdir()
    with OutLock(out, "lutao matrix (a conformance run)"):
        code, _, err = run(capsys, "matrix", "--shader", tmp_path / "g.hlsl", "--uniform", "Gain=1", "--size", "16x16",
                           "--out", out)
    assert code == 2
    one_message(err, "matrix", str(out), "another lutao matrix (a conformance run)", "another --out")
    assert not (out / "results.json").exists() and not (out / "build").exists()


# --- score ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("side", [1, 15, 4097])
def test_score_refuses_an_image_too_small_or_too_large_before_any_work(tmp_path: Path, capsys, side: int) -> None:
    """NS02, NS03: the size is read from the header; the limits are named."""
    import numpy as np

    from harness.scenes.export import write_image
    img = tmp_path / "ao.png"
    write_image(img, np.full((side, 16 if side > 16 else side, 1), 200, dtype=np.uint8), "uint8")
    code, _, err = run(capsys, "score", img, "--scene", "crease")
    assert code == 2
    one_message(err, "score", str(img), "16 to 4096 pixels a side")


def test_an_unwritable_data_cache_says_so_once(tmp_path: Path, capsys, monkeypatch) -> None:
    """NS12, ND01: LUTAO_DATA_CACHE naming a file turns caching off with one warning line."""
    from harness import cache
    bad = tmp_path / "a-file"
    bad.write_text("")
    monkeypatch.setenv(cache.ENV, str(bad))
    monkeypatch.setattr(cache, "_warned", set())
    for _ in range(2):
        assert cache.arrays("oracle", "k", lambda: {"x": __import__("numpy").zeros(2)})["x"].shape == (2,)
    err = capsys.readouterr().err
    assert err.count("warning") == 1 and f"{cache.ENV}={bad}" in err and "writable folder" in err


# --- outputs refused before any work --------------------------------------------------------------

@pytest.mark.parametrize("cmd", ["peers", "run", "stability"])
@pytest.mark.parametrize("bad", ["file", "loop", "read-only"])
def test_a_bad_out_is_refused_before_any_work(tmp_path: Path, capsys, cmd: str, bad: str) -> None:
    """NE01, NE02, U01, U02, N04: refused at the start (each of these runs for minutes first)."""
    import os
    out = tmp_path / "out"
    if bad == "file":
        out.write_text("mine")
    elif bad == "loop":
        out.symlink_to(out)
    else:
        if os.geteuid() == 0:
            pytest.skip("root writes into a read-only folder")
        out.mkdir()
        out.chmod(0o500)
    code, _, err = run(capsys, cmd, "--quick", "--out", out) if cmd != "run" else run(capsys, cmd, "--out", out)
    assert code == 2
    one_message(err, cmd, f"--out {out}", {"file": "is a file", "loop": "symbolic link loop",
                                           "read-only": "cannot write"}[bad])
    if bad == "file":
        assert out.read_text() == "mine"


@pytest.mark.parametrize("cmd", ["init", "export"])
def test_a_symlink_loop_is_named_as_such(tmp_path: Path, capsys, cmd: str) -> None:
    """NI07, NX10: not "File exists"."""
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    args = [loop] if cmd == "init" else ["--engine", "webgl", "--out", loop]
    code, _, err = run(capsys, cmd, *args)
    assert code == 2
    one_message(err, cmd, str(loop), "symbolic link loop")


def test_a_killed_writers_staged_images_are_swept_at_the_next_run(tmp_path: Path) -> None:
    """K2tmp: SIGKILL leaves images/.*.tmpPID.png; the next run into the folder removes it (the
    writer's process is gone), and nothing else."""
    import os
    import subprocess
    import sys

    from harness.matrix import runner
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True)
    images = tmp_path / "images"
    images.mkdir()
    stale = images / f".ssao_lut.default.gpu.tmp{int(dead.stdout)}.png"
    live = images / f".ssao_lut.s4.gpu.tmp{os.getpid()}.png"
    for p in (stale, live, images / "ssao_lut.default.gpu.png", images / "my.tmp.notes"):
        p.write_bytes(b"x")
    runner._sweep_temporaries(images)
    assert sorted(p.name for p in images.iterdir()) == sorted([live.name, "ssao_lut.default.gpu.png", "my.tmp.notes"])
