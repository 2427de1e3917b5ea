"""Inputs that used to slip through (issue 19, part 3): each fed to the CLI as a user would, and each
must end in one clear message naming the file and exit 2 -- or in the correct behaviour -- with no
traceback and nothing already written lost."""

from __future__ import annotations

import os
import re
import resource
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import pytest

from harness.toolchain import build as build_mod

from .checkout import REPO_ROOT
from .conftest import HANG_CAP, lutao

SMALL = """
[defaults]
scene = ["crease"]
resolution = [[32, 32]]
[[group]]
quick = true
shader = ["ssao_reflect"]
variant = ["default"]
target = ["es300"]
"""


def _refused(res: subprocess.CompletedProcess, *needles: str) -> None:
    assert res.returncode == 2, (res.returncode, res.stdout[-500:], res.stderr[-2000:])
    assert "Traceback" not in res.stderr, res.stderr
    for n in needles:
        assert n in res.stderr, (n, res.stderr)


# ---- matrix declarations: typos and out-of-range values, refused before any cell runs ---------------

BAD_MATRIX = {
    "quick misspelt": ("quick = true", "quik = true", "'quik' was unexpected"),
    "resolution misspelt": ("resolution = [[32, 32]]", "resolutions = [[32, 32]]", "'resolutions' was unexpected"),
    "resolution of strings": ("[[32, 32]]", '[["a", "b"]]', "'a' is not of type 'integer'"),
    "resolution flat": ("[[32, 32]]", "[96]", "96 is not of type 'array'"),
    "resolution zero": ("[[32, 32]]", "[[0, 0]]", "0 is less than the minimum of 1"),
    "unknown scene": ('scene = ["crease"]', 'scene = ["creese"]', "unknown scene 'creese'"),
    "no quick group": ("quick = true", "quick = false", "has no cells"),
}


@pytest.mark.parametrize("case", sorted(BAD_MATRIX))
def test_a_bad_matrix_declaration_exits_2_before_any_cell(case: str, tmp_path: Path) -> None:
    old, new, needle = BAD_MATRIX[case]
    decl = tmp_path / "m.toml"
    decl.write_text(SMALL.replace(old, new))
    res = lutao("matrix", "--quick", "--no-progress", "--matrix", str(decl), "--out", str(tmp_path / "out"))
    _refused(res, "m.toml", needle)
    assert not (tmp_path / "out" / "results.jsonl").exists()


@pytest.mark.parametrize("args", [["--out", ""], ["--expectations", "no-such.toml"], ["--programs", "no-such-dir"]])
def test_bad_matrix_options_exit_2_before_any_cell(args: list[str], tmp_path: Path) -> None:
    decl = tmp_path / "m.toml"
    decl.write_text(SMALL)
    out = ["--out", str(tmp_path / "out")] if args[0] != "--out" else []
    res = lutao("matrix", "--quick", "--no-progress", "--matrix", str(decl), *out, *args, cwd=tmp_path)
    _refused(res)
    assert not (tmp_path / "out" / "results.jsonl").exists()


def test_a_relative_out_is_the_users_folder_not_the_repositorys(gl_ok: None, tmp_path: Path) -> None:
    decl = tmp_path / "m.toml"
    decl.write_text(SMALL)
    res = lutao("matrix", "--quick", "--no-progress", "--matrix", "m.toml", "--out", "relout", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "relout" / "results.jsonl").is_file()
    assert list((tmp_path / "relout" / "images").glob("*.png"))
    assert not (REPO_ROOT / "relout").exists()


def test_a_corrupt_manifest_is_named_before_any_cell(tmp_path: Path) -> None:
    root = tmp_path / "progs"
    for d in ("glsl_es", "wgsl"):
        (root / d).mkdir(parents=True)
        for f in (REPO_ROOT / d).iterdir():
            (root / d / f.name).write_bytes(f.read_bytes())
    (root / "glsl_es" / "manifest.json").write_text("{ not json")
    decl = tmp_path / "m.toml"
    decl.write_text(SMALL)
    res = lutao("matrix", "--quick", "--no-progress", "--matrix", str(decl), "--out", str(tmp_path / "out"),
                "--programs", str(root))
    _refused(res, "glsl_es/manifest.json", "not valid JSON")
    assert not (tmp_path / "out" / "results.jsonl").exists()
    _refused(lutao("cost", "--root", str(root), "--out", str(tmp_path / "cost")), "glsl_es/manifest.json")


# ---- other commands ---------------------------------------------------------------------------------

@pytest.mark.parametrize("args", [["build", "--jobs", "0"], ["build", "--jobs", "-3"], ["bake", "--seed", "-1"],
                                  ["bake", "--samples", "0"], ["export", "--engine", "webgl", "--out", ""]])
def test_bad_numbers_and_empty_paths_exit_2(args: list[str], tmp_path: Path) -> None:
    _refused(lutao(*args, cwd=tmp_path))


@pytest.fixture
def read_only_folder(tmp_path: Path):
    """A folder no write can land in: a read-only tmpfs where this process may mount one (root, as in
    CI here), else a folder without write permission (any other user)."""
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:
        res = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)], capture_output=True, text=True)
        if res.returncode != 0:
            pytest.fail(f"as root, a read-only tmpfs could not be mounted: {res.stderr}")
        try:
            yield ro
        finally:
            subprocess.run(["umount", str(ro)], check=True)
        return
    ro.chmod(0o500)
    try:
        yield ro
    finally:
        ro.chmod(0o700)


def test_lutgen_refuses_a_negative_seed_and_a_read_only_folder(tmp_path: Path, read_only_folder: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "lutgen", "bake", "--seed", "-1"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=HANG_CAP)
    _refused(res, "--seed")
    for cmd in ([sys.executable, "-m", "lutgen", "bake"], [sys.executable, "-m", "harness.cli", "bake"]):
        res = subprocess.run([*cmd, "-o", str(read_only_folder / "lut.png")], capture_output=True, text=True,
                             cwd=REPO_ROOT, timeout=HANG_CAP)
        _refused(res, str(read_only_folder / "lut.png"), "cannot write it")


def test_export_into_a_file_is_refused(tmp_path: Path) -> None:
    f = tmp_path / "file.txt"
    f.write_text("mine")
    _refused(lutao("export", "--engine", "webgl", "--out", str(f)), "is a file")
    assert f.read_text() == "mine"


def test_re_exporting_keeps_the_users_own_files(tmp_path: Path) -> None:
    out = tmp_path / "bundle"
    assert lutao("export", "--engine", "webgl", "--out", str(out)).returncode == 0
    (out / "my-notes.md").write_text("mine")
    (out / "assets").mkdir()
    (out / "assets" / "x.bin").write_bytes(b"\x01")
    res = lutao("export", "--engine", "webgl", "--variant", "ssao_lut.tiled", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert (out / "my-notes.md").read_text() == "mine" and (out / "assets" / "x.bin").read_bytes() == b"\x01"
    # --force into a folder that holds no bundle adds the bundle beside what is there.
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("keep")
    _refused(lutao("export", "--engine", "webgl", "--out", str(other)), "holds no lutao bundle")
    assert lutao("export", "--engine", "webgl", "--out", str(other), "--force").returncode == 0
    assert (other / "keep.txt").read_text() == "keep" and (other / "README.md").is_file()


def _fsize_limit(limit: int):
    def apply() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_report_on_a_full_disk_keeps_the_old_report(gl_ok: None, tmp_path: Path) -> None:
    decl = tmp_path / "m.toml"
    decl.write_text(SMALL)
    assert lutao("matrix", "--quick", "--no-progress", "--matrix", str(decl), "--out",
                 str(tmp_path / "run" / "matrix")).returncode == 0
    assert lutao("report", "--out", str(tmp_path / "run")).returncode == 0
    page = tmp_path / "run" / "report.html"
    before = page.read_bytes()
    res = subprocess.run([sys.executable, "-m", "harness.cli", "report", "--out", str(tmp_path / "run")], cwd=REPO_ROOT,
                         capture_output=True, text=True, preexec_fn=_fsize_limit(len(before) // 3), timeout=HANG_CAP)
    _refused(res, "report.html")
    assert page.read_bytes() == before
    assert not [p.name for p in page.parent.iterdir() if ".tmp" in p.name]


@pytest.mark.parametrize(("content", "needle"), [("nope", "not valid JSON"), ('{"a": 1}', "not a `lutao bench` result")])
def test_report_names_a_corrupt_bench_file(gl_ok: None, tmp_path: Path, content: str, needle: str) -> None:
    decl = tmp_path / "m.toml"
    decl.write_text(SMALL)
    assert lutao("matrix", "--quick", "--no-progress", "--matrix", str(decl), "--out",
                 str(tmp_path / "run" / "matrix")).returncode == 0
    (tmp_path / "run" / "bench.json").write_text(content)
    _refused(lutao("report", "--out", str(tmp_path / "run")), "bench.json", needle)


def test_a_full_disk_leaves_no_temporary_junit(tmp_path: Path) -> None:
    from harness.errors import OutputError
    from harness.matrix.cells import Cell
    from harness.matrix.junit import write_junit
    from harness.matrix.record import CellRecord, Status
    recs = [CellRecord.of(Cell("ssao_reflect", "default", "es300", None, None, None, False, "crease", (8, 8)),
                          Status.FAIL, explanation="x" * 10000)]
    target = tmp_path / "results.junit.xml"
    pid = os.fork()
    if pid == 0:     # the full disk in a child, so the test process keeps its own limit
        _fsize_limit(2000)()
        try:
            write_junit(recs, target)
            os._exit(0)
        except OutputError:
            os._exit(7)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 7
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ---- score ----------------------------------------------------------------------------------------

def _png(path: Path, rgba: np.ndarray) -> None:
    spec = oiio.ImageSpec(rgba.shape[1], rgba.shape[0], rgba.shape[2], "uint8")
    spec.attribute("oiio:UnassociatedAlpha", 1)
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec) and out.write_image(rgba) and out.close()


def test_score_reads_the_ao_of_an_rgba_png_with_alpha_0_as_written(tmp_path: Path) -> None:
    from harness.score_cmd import read_ao
    rgba = np.zeros((16, 16, 4), np.uint8)   # the smallest image score takes
    rgba[..., :3] = 200
    _png(tmp_path / "ao.png", rgba)
    assert np.allclose(read_ao(tmp_path / "ao.png"), 200 / 255)      # not premultiplied to black


def test_score_refuses_values_outside_0_1(tmp_path: Path) -> None:
    p = tmp_path / "ao.exr"
    buf = oiio.ImageBuf(np.full((16, 16, 1), 2.5, np.float32))
    assert buf.write(str(p))
    _refused(lutao("score", str(p), "--scene", "crease"), "ao.exr", "an AO image is in [0, 1]")


# ---- the build cache ------------------------------------------------------------------------------

def _src_copy(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    src.mkdir()
    for f in (REPO_ROOT / "hlsl_src").iterdir():
        (src / f.name).write_bytes(f.read_bytes())
    return src


def test_an_edited_nested_include_is_not_built_from_the_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from harness import cache
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    src = _src_copy(tmp_path)
    # A header of its own, included from an include: the top-level file does not change.
    (src / "extra.h").write_text("#define LUTAO_EXTRA 0.0\n")
    common = src / "ssao_common.hlsli"
    common.write_text('#include "extra.h"\n' + common.read_text())
    kw = {"target_names": ["es300"], "variants": ["ssao_reflect.default"], "src_dir": src}
    first = build_mod.build(tmp_path / "a", **kw)
    again = build_mod.build(tmp_path / "b", **kw)
    assert first.cached == 0 and again.cached == 1
    (src / "extra.h").write_text("#define LUTAO_EXTRA 0.0\n// edited\n")
    assert build_mod.build(tmp_path / "c", **kw).cached == 0


def test_no_cache_neither_reads_nor_writes_the_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from harness import cache
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    build_mod.build(tmp_path / "a", target_names=["es300"], variants=["ssao_reflect.default"], use_cache=False)
    assert not (tmp_path / "cache" / "build").exists() or not list((tmp_path / "cache" / "build").iterdir())


# ---- every output through files.py ----------------------------------------------------------------

PLAIN_WRITE = re.compile(r"\.(write_text|write_bytes)\(|\.open\([^)]*[\"']w|\bopen\([^)]*[\"']w|savefig\(|savez")


def test_no_output_is_written_in_place() -> None:
    """An output written straight to its name is half a file after a full disk or a kill: every
    write goes through files.atomic_write/atomic_path (or harness/cache.py's locked entries), or
    says on its line that it writes a staged temporary."""
    offenders = []
    for p in sorted((REPO_ROOT / "harness").rglob("*.py")):
        if p.name in ("files.py",):
            continue
        for i, line in enumerate(p.read_text().splitlines(), 1):
            if PLAIN_WRITE.search(line) and "tmp" not in line and "# staged" not in line:
                offenders.append(f"{p.relative_to(REPO_ROOT)}:{i}: {line.strip()}")
    assert not offenders, "\n".join(offenders)


def test_a_define_out_of_its_range_does_not_build(tmp_path: Path) -> None:
    """A variant's define is the source's to judge: each enumerated define has an #error guard beside
    its #ifndef default, so NOISE_MODE = 7 is a compile error naming it, not a silent third mode."""
    src = _src_copy(tmp_path)
    vt = src / "variants.toml"
    vt.write_text(vt.read_text().replace("remap = { defines = { NOISE_MODE = 1 }", "remap = { defines = { NOISE_MODE = 7 }", 1))
    res = lutao("build", "--src", str(src), "--out", str(tmp_path / "out"), "--variant", "ssao_reflect.remap",
                "--target", "es300")
    assert res.returncode == 4 and "NOISE_MODE must be 0" in res.stderr and "Traceback" not in res.stderr, res.stderr
