"""The last `partial` rows of the 2026-12-19 campaign (issue 26): each fed as the campaign fed it,
answered by one `lutao <cmd>:` message naming the input and what to do, the documented exit code,
no traceback, and the user's files as they were."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from .checkout import REPO_ROOT
from .test_hardening import _record_line, one_message, run, snapshot


def test_r04_a_negative_resolution_is_told_how_to_write_it(tmp_path: Path, capsys) -> None:
    """R04: argparse reads `-16x16` as an option; the message says to write --resolution=VALUE,
    and that spelling reaches lutao's own size check."""
    code, _, err = run(capsys, "scenes", "export", "--resolution", "-16x16", "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "scenes export", "--resolution: expected one argument", "write it --resolution=VALUE")
    code, _, err = run(capsys, "scenes", "export", "--resolution=-16x16", "--out", tmp_path / "o")
    assert code == 2
    one_message(err, "scenes", "--resolution '-16x16'", "each >= 1")
    assert not (tmp_path / "o").exists()


def _catalog_copy(t: Path) -> Path:
    root = t / "build"
    for folder in ("glsl_es", "wgsl"):
        shutil.copytree(REPO_ROOT / folder, root / folder)
    return root


@pytest.mark.parametrize("row", ["O09", "NO03"])
def test_cost_refuses_a_build_whose_listed_program_is_missing_or_a_folder(tmp_path: Path, capsys, row: str) -> None:
    """O09 (a listed .frag deleted), NO03 (a folder in its place): a broken build, refused before any
    compile, not a row per phone saying the program 'does not compile'."""
    root = _catalog_copy(tmp_path)
    victim = root / "glsl_es" / "ssao_lut.es100.frag"
    victim.unlink()
    if row == "NO03":
        victim.mkdir()
    before = snapshot(tmp_path)
    code, _, err = run(capsys, "cost", "--root", root, "--out", tmp_path / "c")
    assert code == 2
    one_message(err, "cost", str(victim), "a folder" if row == "NO03" else "missing",
                f"lutao build --out {root}")
    assert snapshot(tmp_path) == before and not (tmp_path / "c").exists()


def test_no04_run_still_names_a_users_build_for_what_it_is(tmp_path: Path, capsys) -> None:
    """NO04: `lutao cost --root` costs a user's build (tests/test_phones.py), and every reader reads
    its manifests (one reader, issue #30); a loader of lutao's own programs on it names the program
    it lacks and what to do, not 'not a lutao manifest (TypeError ...)'."""
    from harness import programs
    from harness.errors import LutaoError

    from .test_hardening import GRADE
    (tmp_path / "x.hlsl").write_text(GRADE)
    assert run(capsys, "build", "--shader", tmp_path / "x.hlsl", "--out", tmp_path / "b")[0] == 0
    assert {s.target for s in programs.stages("es300", tmp_path / "b").values()} >= {"es300"}
    with pytest.raises(LutaoError) as e:
        programs.load("ssao_reflect", "default", "es300", tmp_path / "b")
    msg = str(e.value)
    assert "a `lutao build --shader` build of your own shaders" in msg and "ssao_reflect.default" in msg
    assert "lutao build --out DIR" in msg and "lutao matrix --programs" in msg and "TypeError" not in msg


def _shard(t: Path, name: str, info: dict, results: str | None) -> Path:
    d = t / name
    d.mkdir()
    (d / "run.json").write_text(json.dumps(info))
    if results is not None:
        (d / "results.jsonl").write_text(results)
    return d


def _info(shard: int, resume: str | None) -> dict:
    line = json.loads(_record_line())
    info = {"matrix_sha256": "x", "matrix_cells": 2, "shard": [shard, 2], "cells": [line["cell"]]}
    return info | ({"resume": resume} if resume else {})


def test_mg8_merge_gives_the_whole_resume_command_of_an_unfinished_shard(tmp_path: Path, capsys) -> None:
    """MG8: a shard whose last line was cut short; the hint is the command that ran it, with its
    --out and every option that chose its cells (run.json keeps it)."""
    cmd = f"lutao matrix --resume --out {tmp_path / 's2'} --quick --shard 2/2"
    _shard(tmp_path, "s1", _info(1, None), _record_line() + "\n")
    s2 = _shard(tmp_path, "s2", _info(2, cmd), _record_line()[:40])
    before = snapshot(tmp_path)
    code, _, err = run(capsys, "merge", tmp_path / "s1", s2, "--out", tmp_path / "m")
    assert code == 2
    one_message(err, "merge", str(s2), f"`{cmd}`")
    assert snapshot(tmp_path) == before


def test_mg8_a_shard_without_its_command_still_names_its_out(tmp_path: Path, capsys) -> None:
    """A run.json from before the command was kept: the hint names the shard's folder and says which
    options it must repeat."""
    _shard(tmp_path, "s1", _info(1, None), _record_line() + "\n")
    s2 = _shard(tmp_path, "s2", _info(2, None), "")
    code, _, err = run(capsys, "merge", tmp_path / "s1", s2, "--out", tmp_path / "m")
    assert code == 2
    one_message(err, "merge", f"lutao matrix --resume --out {s2} --shard 2/2", "--quick/--matrix/--programs")


def test_the_matrix_keeps_the_command_that_resumes_it(tmp_path: Path, capsys, monkeypatch) -> None:
    """What MG8's hint comes from: a matrix run writes its own resume command, absolute paths and
    all, into run.json (a --matrix file with no cells is refused before any cell runs)."""
    from harness.matrix import runner
    seen: dict = {}

    def fake_run(out, cells, resume, *a, run_info, **kw):   # records what the CLI would write
        seen.update(run_info)
        raise KeyboardInterrupt
    monkeypatch.setattr(runner, "run_matrix", fake_run)
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "matrix", "--quick", "--shard", "1/3", "--out", "rel", "--no-progress")
    assert code == 130
    assert seen["resume"] == f"lutao matrix --resume --out {tmp_path / 'rel'} --quick --shard 1/3"
    assert seen["resume"] in err


def test_nm03_a_shards_results_file_that_is_a_folder_is_named(tmp_path: Path, capsys) -> None:
    """NM03: not 'no record for 2 of its cells ... --resume' (which would resume into a folder)."""
    s1 = _shard(tmp_path, "s1", _info(1, None), None)
    (s1 / "results.jsonl").mkdir()
    s2 = _shard(tmp_path, "s2", _info(2, None), _record_line() + "\n")
    code, _, err = run(capsys, "merge", s1, s2, "--out", tmp_path / "m")
    assert code == 2
    one_message(err, "merge", f"{s1 / 'results.jsonl'}: not a file", "move it away")
    assert not (tmp_path / "m").exists()


@pytest.mark.parametrize("field, value, needle", [
    ("metrics", [1, 2], "its 'metrics' is a list, not an object"),
    ("metrics", {"raw": 0.5}, "its metrics['raw'] is a number, not an object"),
    ("images", "a.png", "its 'images' is a string, not an object"),
    ("explanation", {"a": 1}, "its 'explanation' is an object, not a string"),
])
def test_p04_a_record_of_the_wrong_shape_is_named_by_file_and_line(tmp_path: Path, capsys, field: str, value,
                                                                  needle: str) -> None:
    """P04: was a traceback, then a generic message naming no file or line."""
    (tmp_path / "matrix").mkdir()
    good = _record_line()
    bad = json.loads(_record_line("s4"))
    bad[field] = value
    (tmp_path / "matrix" / "results.jsonl").write_text(good + "\n" + json.dumps(bad) + "\n")
    before = snapshot(tmp_path)
    code, _, err = run(capsys, "report", "--out", tmp_path)
    assert code == 2
    one_message(err, "report", f"{tmp_path / 'matrix' / 'results.jsonl'}:2", needle, "delete that line")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("browser, target, needles", [
    ("firefox", "es300", ("unknown browser 'firefox'", "valid browsers: webgl1, webgl2, webgpu")),
    ("webgl1", "es300", ("browser 'webgl1' takes es100 programs, not target es300's", "give browser 'webgl2'")),
])
def test_t_bad_browser_names_the_valid_ones(tmp_path: Path, capsys, browser: str, target: str,
                                           needles: tuple[str, ...]) -> None:
    """T_bad_browser: was "browser 'firefox' runs webgl1 = es100, ..., not es300"."""
    toml = tmp_path / "m.toml"
    toml.write_text('[defaults]\nscene = ["crease"]\nresolution = [[96, 96]]\nlut_format = ["rgba8"]\n'
                    'lut_filter = ["nearest"]\npremultiplied = [false]\n'
                    f'[[group]]\nshader = ["ssao_lut"]\nvariant = ["default"]\nlut_encoding = ["paper"]\n'
                    f'target = ["{target}"]\nbrowser = ["{browser}"]\n')
    code, _, err = run(capsys, "matrix", "--matrix", toml, "--out", tmp_path / "o", "--no-progress")
    assert code == 2
    one_message(err, "matrix", str(toml), *needles)
    assert not (tmp_path / "o").exists()
