"""The rows of the 2026-12-19 campaign (../shared/bad-inputs-2026-12-19.md, issue 26) that the first
pass left `partial`, each fed as the campaign fed it: one `lutao <cmd>:` message that names the
input and what to do, the documented exit code, no traceback, and the scratch folder as it was.
Real compilers and renderers; a full disk is an ENOSPC raised at the write."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from .test_hardening import GRADE, one_message, run, snapshot


def _file(t: Path, name: str = "afile", text: str = "mine") -> Path:
    (t / name).write_text(text)
    return t / name


def _loop(t: Path) -> Path:
    (t / "loop1").symlink_to(t / "loop2")
    (t / "loop2").symlink_to(t / "loop1")
    return t / "loop1"


def _shader(t: Path, text: str = GRADE) -> Path:
    (t / "g.hlsl").write_text(text)
    return t / "g.hlsl"


def _package(t: Path, defines: str) -> Path:
    src = t / "pk"
    src.mkdir()
    (src / "grade.hlsl").write_text(GRADE.replace("Gain", "GAIN").replace("cbuffer Params { float GAIN; };\n", ""))
    (src / "lutao.toml").write_text('[package]\nname = "p"\n[[shader]]\nname = "grade"\nsource = "grade.hlsl"\n'
                                    f'entry = "main"\nstage = "frag"\n[shader.variants]\ndefault = {{ defines = '
                                    f'{{ {defines} }} }}\n')
    return src


def _utf16(t: Path) -> Path:
    (t / "g16.hlsl").write_bytes(b"\xff\xfe" + GRADE.encode("utf-16-le"))
    return t / "g16.hlsl"


def _matrix_loop(t: Path) -> Path:
    (t / "r").mkdir()
    (t / "r" / "matrix").symlink_to(t / "r" / "loop")
    (t / "r" / "loop").symlink_to(t / "r" / "matrix")
    return t / "r"


def _results_folder(t: Path) -> Path:
    (t / "r" / "matrix" / "results.jsonl").mkdir(parents=True)
    return t / "r"


# (row ids, the arguments made in a scratch folder, exit code, words of the message: "{t}" is the folder)
Row = tuple[str, Callable[[Path], list[object]], int, tuple[str, ...]]
ROWS: list[Row] = [
    # NaN, infinite and too-big defines: refused by lutao, by name, before glslang.
    ("NB11", lambda t: ["build", "--shader", _shader(t), "--define", "GAIN=1e999", "--out", t / "o"], 2,
     ("--define 'GAIN=1e999'", "infinite", "finite value")),
    ("NB12", lambda t: ["build", "--shader", _shader(t), "--define", "GAIN=nan", "--out", t / "o"], 2,
     ("--define 'GAIN=nan'", "NaN", "finite value")),
    ("NB14", lambda t: ["build", "--shader", _shader(t), "--define", "GAIN=99999999999999999999999", "--out", t / "o"],
     2, ("GAIN=99999999999999999999999", "32-bit int", "smaller value")),
    ("NP11", lambda t: ["build", "--src", _package(t, "GAIN = nan"), "--out", t / "o"], 2,
     ("lutao.toml: variant grade.default sets GAIN = nan", "finite value")),
    ("NP12", lambda t: ["build", "--src", _package(t, "GAIN = inf"), "--out", t / "o"], 2,
     ("lutao.toml: variant grade.default sets GAIN = inf", "infinite", "finite value")),
    ("NP13", lambda t: ["build", "--src", _package(t, "GAIN = 9223372036854775807"), "--out", t / "o"], 2,
     ("sets GAIN = 9223372036854775807", "32-bit int")),
    # --out a file or a link loop: named as such before any work, whatever the command.
    ("B08", lambda t: ["build", "--shader", _shader(t), "--out", _file(t)], 2,
     ("--out {t}/afile is a file, not a folder", "give a folder")),
    ("M14", lambda t: ["matrix", "--quick", "--out", _file(t)], 2, ("--out {t}/afile is a file", "give a folder")),
    ("MG10", lambda t: ["merge", t, "--out", _file(t)], 2, ("--out {t}/afile is a file", "give a folder")),
    ("O04", lambda t: ["cost", "--out", _file(t)], 2, ("--out {t}/afile is a file", "give a folder")),
    ("R08", lambda t: ["scenes", "export", "--out", _file(t)], 2, ("--out {t}/afile is a file", "give a folder")),
    ("NX10", lambda t: ["export", "--engine", "webgl", "--out", _loop(t)], 2,
     ("--out {t}/loop1 is a symbolic link loop", "remove the link")),
    ("NO02", lambda t: ["cost", "--root", _loop(t), "--out", t / "o"], 2,
     ("--root {t}/loop1 is a symbolic link loop", "lutao build --out")),
    # score: the image named for what it is; an empty --scene.
    ("C18", lambda t: ["score", t, "--scene", "crease"], 2, ("{t}: is a folder", "one image file")),
    ("NS10", lambda t: ["score", _loop(t), "--scene", "crease"], 2, ("loop1: is a symbolic link loop",)),
    ("NS07", lambda t: ["score", _file(t), "--scene", ""], 2, ("--scene is empty", "crease")),
    # bake -o: a folder, a link loop, a path under a file.
    ("K13", lambda t: ["bake", "-o", t], 2, ("{t} is a folder", "give a file name in it")),
    ("K13-loop", lambda t: ["bake", "-o", _loop(t)], 2, ("{t}/loop1 is a symbolic link loop",)),
    ("K13-file", lambda t: ["bake", "-o", _file(t) / "x.png"], 2, ("{t}/afile is a file, not a folder",)),
    # --shader: an empty --entry, a folder, a link loop, a UTF-16 file.
    ("NB06", lambda t: ["build", "--shader", _shader(t), "--entry", "", "--out", t / "o"], 2,
     ("--entry ''", "entry function")),
    ("NB02", lambda t: ["build", "--shader", t, "--out", t / "o"], 2, ("--shader {t}: is a folder", "--src")),
    ("NB21", lambda t: ["build", "--shader", _loop(t), "--out", t / "o"], 2, ("is a symbolic link loop",)),
    ("NB24", lambda t: ["build", "--shader", _utf16(t), "--out", t / "o"], 2, ("g16.hlsl: is saved as UTF-16",
                                                                                "save it as UTF-8")),
    # report: a link loop for matrix/, a folder for results.jsonl.
    ("NR05", lambda t: ["report", "--out", _matrix_loop(t)], 2, ("{t}/r/matrix is a symbolic link loop",)),
    ("NR08", lambda t: ["report", "--out", _results_folder(t)], 2,
     ("{t}/r/matrix/results.jsonl is a folder", "lutao matrix")),
    # matrix --resume / report: a damaged run.json, a `null` line.
    ("Q06", lambda t: ["matrix", "--quick", "--resume", "--out", _file(t, "run.json", "{bad") and t], 2,
     ("{t}/run.json: not the run.json lutao writes", "delete it", "new --out")),
    ("Q05", lambda t: ["report", "--out", _file(t, "results.jsonl", "null\n") and t], 2,
     ("results.jsonl:1: not a cell record (null)", "delete that line", "new --out")),
    # scenes export: a scene given twice is refused, not counted twice.
    ("E01", lambda t: ["scenes", "export", "--scene", "crease", "--scene", "crease", "--out", t / "o"], 2,
     ("--scene crease is given twice", "once")),
]


@pytest.mark.parametrize("row, args, code, needles", ROWS, ids=[r[0] for r in ROWS])
def test_a_partial_row_is_one_clear_message(tmp_path: Path, capsys, row: str, args, code: int,
                                            needles: tuple[str, ...]) -> None:
    argv = args(tmp_path)
    before = snapshot(tmp_path)
    links = sorted(str(p) for p in tmp_path.rglob("*") if p.is_symlink())
    got, out, err = run(capsys, *argv)
    assert got == code, (row, out, err)
    cmd = str(argv[0])
    one_message(err, cmd, *(n.replace("{t}", str(tmp_path)) for n in needles))
    # The run folder's lock (lutao matrix's OutLock, empty once its holder ends) is lutao's own.
    assert {k: v for k, v in snapshot(tmp_path).items() if not k.startswith(".lutao-matrix")} == before, row
    assert sorted(str(p) for p in tmp_path.rglob("*") if p.is_symlink()) == links
    assert not (tmp_path / "o").exists(), row


def test_define_limits_are_what_glslang_takes() -> None:
    """The largest values a shader literal holds still pass (glslang takes them: measured)."""
    from harness.toolchain import variants
    for text in ("GAIN=4294967295", "GAIN=-2147483648", "GAIN=3.4e38", "GAIN=-3.4e38", "GAIN=1e-50"):
        assert variants.parse_define(text)[0] == "GAIN"
    for text in ("GAIN=4294967296", "GAIN=-2147483649", "GAIN=3.5e38", "GAIN=-inf", "GAIN=NaN"):
        with pytest.raises(variants.LutaoError):
            variants.parse_define(text)


def test_score_help_and_readme_give_the_size_limit(capsys) -> None:
    from harness import score_cmd
    from harness.assets import REPO_ROOT
    with pytest.raises(SystemExit):
        from harness import cli
        cli.main(["score", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    limit = f"{score_cmd.MIN_SIDE} to {score_cmd.MAX_SIDE} pixels a side"
    assert limit in text
    row = next(ln for ln in (REPO_ROOT / "README.md").read_text().splitlines() if ln.startswith("| `score IMAGE"))
    assert limit in row


# --- X10b: a file lutao wrote into a bundle and the user edited since ------------------------------

def test_an_edited_bundle_file_is_not_overwritten_by_a_re_export(tmp_path: Path, capsys) -> None:
    """X10b: the marker records each written file's sha256; a re-export (--force or not, the same
    engine or another that would remove the file) refuses to replace an edit, by name."""
    b = tmp_path / "b"
    assert run(capsys, "export", "--engine", "webgl", "--out", b)[0] == 0
    marker = (b / ".lutao-bundle").read_text().splitlines()
    assert any(ln.endswith("  README.md") and len(ln.split()[0]) == 64 for ln in marker)
    assert run(capsys, "export", "--engine", "webgl", "--out", b)[0] == 0      # untouched: re-exported
    with open(b / "README.md", "a") as fh:
        fh.write("my note\n")
    before = snapshot(b)
    for extra in ([], ["--force"]):
        for engine in ("webgl", "webgpu"):
            code, _, err = run(capsys, "export", "--engine", engine, "--out", b, *extra)
            assert code == 2
            one_message(err, "export", "README.md changed since lutao exported it", "copy it elsewhere",
                        "--force does not replace")
            assert snapshot(b) == before
    (b / "README.md").unlink()          # the fix the message gives: lutao writes it anew
    assert run(capsys, "export", "--engine", "webgl", "--out", b)[0] == 0
    assert "my note" not in (b / "README.md").read_text()


def test_a_marker_without_hashes_still_re_exports(tmp_path: Path, capsys) -> None:
    """A bundle exported before the hashes (bare paths in its marker) is re-exported as before."""
    b = tmp_path / "b"
    assert run(capsys, "export", "--engine", "webgl", "--out", b)[0] == 0
    m = b / ".lutao-bundle"
    lines = m.read_text().splitlines()
    m.write_text("\n".join([lines[0], *(ln.split("  ", 1)[-1] for ln in lines[1:])]) + "\n")
    assert run(capsys, "export", "--engine", "webgl", "--out", b)[0] == 0
    assert os.path.getsize(m) > 0 and "  README.md" in m.read_text()


# --- bake: a read-only folder and a full disk name the real output and the reason ---------------

@pytest.mark.parametrize("cli_name", ["lutao", "lutgen"])
def test_a_read_only_folder_names_the_output_and_the_reason(tmp_path: Path, capsys, monkeypatch,
                                                            cli_name: str) -> None:
    """K01, G03: the staged temporary cannot be opened (EROFS raised at the open, as a read-only
    mount gives even root): the message names -o's file and the reason, not the temporary."""
    import builtins
    import errno

    from lutgen import io
    real_open = builtins.open

    def read_only(file, mode="r", *a, **k):
        if "w" in mode and str(file).startswith(str(tmp_path)):
            raise OSError(errno.EROFS, "Read-only file system", str(file))
        return real_open(file, mode, *a, **k)
    monkeypatch.setattr(io, "open", read_only, raising=False)
    out = tmp_path / "lut.png"
    code, err = _bake(capsys, cli_name, out)
    assert code == 2
    one_message(err, "bake", f"{out}: cannot write it (Read-only file system)", "nothing was written")
    assert ".tmp" not in err and list(tmp_path.iterdir()) == []


def _bake(capsys, cli_name: str, out: Path, *args: str) -> tuple[int, str]:
    if cli_name == "lutao":
        code, _, err = run(capsys, "bake", "-o", out, *args)
        return code, err
    from lutgen import cli as lutgen_cli
    code = lutgen_cli.main(["bake", "-o", str(out), *args])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err.replace("lutgen bake:", "lutao bake:")


@pytest.mark.parametrize("row, cli_name, fmt, old", [("F01", "lutao", "rgba32f", True), ("F02", "lutao", "rgba8", True),
                                                     ("F03", "lutgen", "rgba8", True), ("F04", "lutao", "rgba8", False)])
def test_a_full_disk_while_baking_says_so_and_keeps_the_old_lut(tmp_path: Path, capsys, monkeypatch, row: str,
                                                                 cli_name: str, fmt: str, old: bool) -> None:
    """F01-F04: the staged file is /dev/full, where every write fails with ENOSPC (OpenImageIO's
    writers report success there): "the image came out incomplete: is the disk full?", the old LUT
    byte for byte, no temporary left."""
    from lutgen import io
    out = tmp_path / f"lut{io.suffix_for(fmt)}"
    if old:
        out.write_bytes(b"the old LUT")

    def to_dev_full(path: Path) -> Path:
        tmp = path.with_name(f".{path.stem}.full{path.suffix}")
        tmp.unlink(missing_ok=True)
        tmp.symlink_to("/dev/full")
        return tmp
    monkeypatch.setattr(io, "_tmp_for", to_dev_full)
    code, err = _bake(capsys, cli_name, out, "--format", fmt)
    assert code == 2, err
    one_message(err, "bake", f"{out}: cannot write it", "free space", f"the old {out.name} is kept" if old
                else "nothing was written")
    assert "No space left on device" in err or "is the disk full?" in err
    assert ".full" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ([out.name] if old else [])
    if old:
        assert out.read_bytes() == b"the old LUT"


def test_a_mesa_tools_variable_is_named_when_the_compiler_is_not_there(monkeypatch, tmp_path: Path) -> None:
    """NO05, ND04: LUTAO_CACHE (or LUTAO_MESA_TOOLS) pointing nowhere reads as "not built" unless named."""
    from harness.errors import ToolMissing
    from harness.phones import compilers
    monkeypatch.setenv("LUTAO_MESA_TOOLS", str(tmp_path / "nowhere"))
    compilers.tools_dir.cache_clear()
    try:
        with pytest.raises(ToolMissing, match=f"LUTAO_MESA_TOOLS={tmp_path}/nowhere points: unset it"):
            compilers.executable("lima_compiler")
    finally:
        compilers.tools_dir.cache_clear()


def test_the_bench_claims_say_not_measured_for_a_missing_error_value() -> None:
    """The bench's LUT-on-HBAO line printed "nan" where a row has no error against ground truth."""
    from harness.bench import chart
    row = {"runtime": "gl", "renderer": "llvmpipe", "resolution": [64, 64], "ms_median": 2.0}
    said, _ = chart._lut_on_hbao([{**row, "variant": "hbao", "error_vs_ground_truth": 0.1234},
                                  {**row, "variant": "hbao-lut", "ms_median": 1.0}])
    assert said and "nan" not in " ".join(said) and "score 0.123 -> not measured" in " ".join(said)
