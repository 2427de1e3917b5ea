"""Nothing lost, nothing silent: exit codes, checked inputs, atomic files, one run per folder, workers
that die with their run, retries, shards that merge -- each found defect reproduced, then fixed."""

from __future__ import annotations

import json
import os
import random
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lutgen
from harness import scenes, tools
from harness.errors import LutaoError
from harness.matrix import expectations, shards
from harness.matrix.cells import Cell, expand
from harness.matrix.record import CellRecord, Status, dumps, latest, read_records
from harness.matrix.runner import START_FAILURES, OutLock, Runner, _exit_text, run_matrix
from harness.stages.compare import compare
from harness.toolchain import variants
from harness.toolchain.build import build

from .checkout import REPO_ROOT
from .conftest import HANG_CAP, hang_size, planted, slow

SMALL = """
[defaults]
scene = ["crease"]
resolution = [[48, 48]]
lut_format = ["rgba8"]
lut_filter = ["nearest"]
premultiplied = [false]
[[group]]
quick = true
shader = ["ssao_lut"]
variant = ["default", "tiled"]
lut_encoding = ["paper", "normalized"]
target = ["es100", "es300"]
"""
# One cell, run with the slow shader of conftest.slow at a calibrated size (_hanging).
HANG = """
[defaults]
scene = ["crease"]
resolution = [[48, 48]]
[[group]]
quick = true
shader = ["ssao_reflect"]
variant = ["default"]
target = ["es300"]
"""
VOLATILE = ("duration_s", "images", "attempts", "log", "shader_file")


def _decl(tmp_path: Path, text: str = SMALL) -> Path:
    p = tmp_path / "small.toml"
    p.write_text(text)
    return p


def _cli(*args: str, cmd: str = "matrix") -> list[str]:
    extra = ["--no-progress", "--jobs", "1"] if cmd == "matrix" else []
    return [sys.executable, "-m", "harness.cli", cmd, *extra, *args]


def _run(*args: str, cmd: str = "matrix", env: dict | None = None, timeout: float = HANG_CAP
         ) -> subprocess.CompletedProcess:
    return subprocess.run(_cli(*args, cmd=cmd), cwd=REPO_ROOT, capture_output=True, text=True, env=env,
                          timeout=timeout)


def _stable(out: Path) -> dict[str, dict]:
    return {r.id: {k: v for k, v in r.to_json().items() if k not in VOLATILE}
            for r in latest(read_records(out / "results.jsonl")).values()}


def _workers_of(out: Path) -> list[int]:
    """Live matrix workers writing into `out`, found by their command line."""
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmd = (proc / "cmdline").read_bytes().split(b"\0")
            stat = (proc / "stat").read_text()
        except OSError:
            continue
        if b"harness.matrix.worker" in cmd and str(out).encode() in cmd and ") Z " not in stat:
            pids.append(int(proc.name))
    return pids


# --- exit codes ------------------------------------------------------------------------------------

def _rec(status: Status, renderer: str = "llvmpipe (LLVM 15)") -> CellRecord:
    c = Cell("ssao_lut", "default", "es300", "paper", "rgba4", "linear_mips", False, "crease", (96, 96))
    return CellRecord.of(c, status, renderer=renderer)


def test_expectations_accept_known_gaps_and_catch_both_surprises() -> None:
    gap = expectations.Expectation(("ssao_lut.*.rgba4.linear_mips.*",), Status.FAIL, "llvmpipe", "unmodelled")
    assert expectations.judge([_rec(Status.FAIL)], (gap,)).clean
    assert not expectations.judge([_rec(Status.FAIL)], ()).clean                         # nobody expected it
    assert not expectations.judge([_rec(Status.FAIL, "NVIDIA H100")], (gap,)).clean       # another renderer
    now_passes = expectations.judge([_rec(Status.PASS)], (gap,))
    assert not now_passes.clean and "EXPECTED fail, GOT pass" in now_passes.lines()[0]
    assert expectations.judge([_rec(Status.UNSUPPORTED)], ()).clean


def test_the_committed_expectations_parse() -> None:
    for e in expectations.load():
        assert e.cells and e.why


def test_matrix_exits_1_on_an_unexpected_failure_and_0_when_clean(gl_ok: None, tmp_path: Path) -> None:
    one = SMALL.replace('variant = ["default", "tiled"]', 'variant = ["default"]').replace(
        'lut_encoding = ["paper", "normalized"]', 'lut_encoding = ["paper"]').replace(
        'target = ["es100", "es300"]', 'target = ["es300"]')
    decl = _decl(tmp_path, one)
    clean = _run("--quick", "--matrix", str(decl), "--out", str(tmp_path / "a"))
    assert clean.returncode == 0, clean.stderr
    root = planted(tmp_path, "glsl_es/ssao_lut.es300.frag", lambda src: src.replace("sign(dot(", "-sign(dot(", 1))
    bad = _run("--quick", "--matrix", str(decl), "--out", str(tmp_path / "b"), "--programs", str(root))
    assert bad.returncode == 1 and "UNEXPECTED fail: ssao_lut.default.es300" in bad.stderr
    known = tmp_path / "known.toml"
    known.write_text('[[expect]]\ncells = ["ssao_lut.default.es300.*"]\nstatus = "fail"\nrenderer = ""\n'
                     'why = "a planted sign bug"\n')
    ok = _run("--quick", "--matrix", str(decl), "--out", str(tmp_path / "c"), "--programs", str(root),
              "--expectations", str(known))
    assert ok.returncode == 0 and "1 cells ended as expectations.toml says" in ok.stdout


def test_a_missing_tool_exits_3_before_any_cell_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    env = os.environ | {"PATH": str(tmp_path)}      # no glslangValidator, no spirv-cross
    res = _run("--quick", "--out", str(tmp_path / "m"), env=env)
    assert res.returncode == 3 and "not found" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "m" / "results.jsonl").exists()


@pytest.mark.parametrize("args", [["--jobs", "0"], ["--jobs", "-2"], ["--timeout", "0"], ["--timeout", "nan"],
                                  ["--timeout", "inf"], ["--retries", "-1"], ["--shard", "3/2"], ["--shard", "0/2"]])
def test_bad_numbers_are_refused_at_once(args: list[str], tmp_path: Path) -> None:
    res = _run("--quick", "--out", str(tmp_path), *args)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "results.jsonl").exists()


# --- inputs checked at their boundary ------------------------------------------------------------------

def test_a_nan_reference_is_a_failing_pixel() -> None:
    a = np.full((4, 4), 0.5, np.float32)
    b = a.copy()
    b[0, 0] = np.nan
    assert compare(a, b, 0.07, 0.002)["fail_percent"] == pytest.approx(100 / 16)
    both = a.copy()
    both[0, 0] = np.nan
    assert compare(both, b, 0.07, 0.002)["fail_percent"] == pytest.approx(100 / 16)
    assert compare(both, b, 0.07, 0.002, mask=~np.isnan(b))["fail_percent"] == 0.0   # masked out: not judged


BAD_SCENES = {
    "radius 0": ("radius = 0.5", "radius = 0.0", r"ssao\.radius: 0\.0 is less than or equal to the minimum of 0"),
    "radius negative": ("radius = 0.5", "radius = -1.0", r"ssao\.radius: -1\.0 is less than"),
    "radius past far": ("radius = 0.5", "radius = 20.0", "radius must lie in"),
    "camera inside the box": ("position = [1.6, 1.4, 2.4]", "position = [-0.6, 0.2, -0.6]", "inside this box"),
    "zero normal": ("normal = [0.0, 1.0, 0.0]", "normal = [0.0, 0.0, 0.0]", "zero vector"),
    "camera == target": ("target = [-0.4, 0.3, -0.4]", "target = [1.6, 1.4, 2.4]", "same point"),
    "far < near": ("far = 10.0", "far = 0.05", "0 < near < far"),
    "fov 0": ("fov_y = 55.0", "fov_y = 0.0", r"camera\.fov_y: 0\.0 is less than or equal"),
    "fov 180": ("fov_y = 55.0", "fov_y = 180.0", r"camera\.fov_y: 180\.0 is greater than or equal"),
    "primitives misspelt": ("[[primitive]]", "[[primitives]]", r"'primitives' was unexpected"),
    "unknown camera key": ("near = 0.1", "near = 0.1\nfocus = 2.0", r"camera: Additional properties .*'focus'"),
    "sphere centre misspelt": ("[[primitive]]\ntype = \"box\"", "[[primitive]]\ntype = \"sphere\"\ncentre = "
                               "[0.0, 2.0, 0.0]\nradius = 0.2\n[[primitive]]\ntype = \"box\"", r"'centre' was unexpected"),
    "no primitive at all": ("type = \"", "kind = \"", r"'type' is a required property"),
    "looking straight down": ("target = [-0.4, 0.3, -0.4]", "target = [1.6, -1.0, 2.4]", "straight up or down"),
    "camera on a plane": ("position = [1.6, 1.4, 2.4]", "position = [1.6, 0.0, 2.4]", "on this plane"),
    "camera inside a sphere": ("[[primitive]]\ntype = \"box\"", "[[primitive]]\ntype = \"sphere\"\ncenter = "
                               "[1.6, 1.4, 2.4]\nradius = 0.5\n[[primitive]]\ntype = \"box\"", "inside this sphere"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_a_degenerate_scene_is_refused_naming_the_file(case: str, tmp_path: Path) -> None:
    old, new, message = BAD_SCENES[case]
    text = (scenes.scene.SCENE_DIR / "crease.toml").read_text()
    assert old in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(LutaoError, match=message) as e:
        scenes.load(p)
    assert str(p) in str(e.value)


def test_a_define_the_source_does_not_read_is_refused(tmp_path: Path) -> None:
    text = variants.VARIANTS_FILE.read_text().replace("s4 = { defines = { SAMPLES = 4 }", "s4 = { defines = { SAMPELS = 4 }", 1)
    p = tmp_path / "variants.toml"
    p.write_text(text)
    for f in variants.HLSL_DIR.glob("*.hlsl*"):
        (tmp_path / f.name).write_text(f.read_text())
    with pytest.raises(LutaoError, match=r"sets SAMPELS, which ssao_reflect\.hlsl does not read"):
        variants.load(p)


@pytest.mark.parametrize(("old", "new", "message"), [
    ('target = ["es100", "es300"]', 'target = ["es200"]', "unknown target 'es200'"),
    ('lut_filter = ["nearest"]', 'lut_filter = ["cubic"]', "unknown lut_filter 'cubic'"),
    ("[defaults]", "[nodefaults]", r"needs a \[defaults\] table"),
    ("[[group]]", "[[grop]]", r"needs \[\[group\]\] entries"),
])
def test_a_bad_matrix_declaration_is_refused_naming_the_file(old: str, new: str, message: str, tmp_path: Path) -> None:
    decl = _decl(tmp_path, SMALL.replace(old, new))
    with pytest.raises(LutaoError, match=message):
        expand(True, decl)
    res = _run("--quick", "--matrix", str(decl), "--out", str(tmp_path / "m"))
    assert res.returncode == 2 and "small.toml" in res.stderr and "Traceback" not in res.stderr


def test_a_build_that_selects_nothing_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(LutaoError, match="selects nothing"):
        build(tmp_path, target_names=["es100"], variants=["mediump_fp16emu"])


def test_an_es100_build_does_not_need_naga(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    real = tools.find

    def without_naga(name: str) -> str | None:
        return None if name == "naga" else real(name)
    monkeypatch.setattr(tools, "find", without_naga)
    monkeypatch.setattr(tools, "version", tools.version.__wrapped__)
    res = build(tmp_path, target_names=["es100"], variants=["ssao_reflect.default"], use_cache=False)
    assert [o.rel for o in res.outputs] == ["glsl_es/ssao_reflect.es100.frag"]


def test_a_kernel_that_overflows_is_refused() -> None:
    with pytest.raises(lutgen.LutgenError, match="not finite"):
        lutgen.bake_lut(lutgen.noise_texture(4, 0), np.full((2, 3), 1e308), "paper")


def test_a_lut_that_overflows_half_is_not_written(tmp_path: Path) -> None:
    lut = lutgen.bake_lut(lutgen.noise_texture(4, 0), lutgen.PAPER_KERNEL, "signed") * 1e5
    with pytest.raises(lutgen.LutgenError, match="overflows rgba16f"):
        lutgen.write(tmp_path / "l.exr", lut, "rgba16f")
    assert not list(tmp_path.iterdir())


def test_a_scene_given_as_a_path_names_its_cells_by_file_stem() -> None:
    c = Cell("ssao_reflect", "default", "es300", None, None, None, False, "/some/where/room.toml", (8, 8))
    assert c.id == "ssao_reflect.default.es300.room.8x8"


def test_a_crash_names_the_signal() -> None:
    assert _exit_text(-signal.SIGSEGV) == "killed by SIGSEGV" and _exit_text(3) == "exit 3"


# --- files -------------------------------------------------------------------------------------------

def _limit_file_size(limit: int):
    def apply() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)     # a write past the limit fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_bake_on_a_full_disk_fails_and_keeps_the_good_lut(tmp_path: Path) -> None:
    good = tmp_path / "lut.png"
    res = _run("-o", str(good), cmd="bake")
    assert res.returncode == 0, res.stderr
    before = good.read_bytes()
    res = subprocess.run(_cli("-o", str(good), "--seed", "7", cmd="bake"), cwd=REPO_ROOT, capture_output=True,
                         text=True, preexec_fn=_limit_file_size(len(before) // 2))
    assert res.returncode == 2 and "lut.png" in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert good.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lut.png"]       # no temporaries left behind


# --- one run per folder, retries, interrupts ------------------------------------------------------------

@pytest.mark.timing
def test_a_second_run_into_a_busy_folder_is_refused(tmp_path: Path) -> None:
    tmp_path.mkdir(exist_ok=True)
    with OutLock(tmp_path):
        res = _run("--quick", "--out", str(tmp_path))
    assert res.returncode == 2 and f"pid {os.getpid()}" in res.stderr and "another lutao matrix" in res.stderr


def test_resume_retries_a_crash_and_keeps_the_first_attempt(gl_ok: None, tmp_path: Path) -> None:
    c = Cell("ssao_reflect", "default", "es300", None, None, None, False, "crease", (48, 48))
    crashed = CellRecord.of(c, Status.CRASH, explanation="worker died (killed by SIGSEGV) during the cell")
    (tmp_path / "results.jsonl").write_text(dumps(crashed) + "\n")
    s = run_matrix(tmp_path, [c], resume=True, progress=False)
    [rec] = s.records
    assert rec.status is Status.PASS and rec.attempts[0]["status"] == "crash"
    assert len(read_records(tmp_path / "results.jsonl")) == 2           # the attempt is still on file
    # A second resume keeps the pass; with --retries 0 a crash is final.
    assert run_matrix(tmp_path, [c], resume=True, progress=False).ran == 0
    (tmp_path / "results.jsonl").write_text(dumps(crashed) + "\n")
    assert run_matrix(tmp_path, [c], resume=True, progress=False, retries=0).records[0].status is Status.CRASH


def _hanging(tmp_path: Path) -> tuple[Path, Path]:
    """A matrix of one cell that cannot finish within a minute here (calibrated), and its programs."""
    root = planted(tmp_path, "glsl_es/ssao_reflect.es300.frag", slow)
    side = hang_size(root, 60.0, margin=1.0)     # a minute of work at the default deadline
    return _decl(tmp_path, HANG.replace("[[48, 48]]", f"[[{side}, {side}]]")), root


def _wait_for(pred, seconds: float = HANG_CAP) -> bool:
    """Until `pred()` holds: an event, polled; `seconds` is a cap against a hung run, not a margin."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def _stage_lines(out: Path, stage: str) -> int:
    """How many times the workers of the run in `out` reported entering `stage` (worker.py logs
    each stage to its log file as it begins)."""
    n = 0
    for log in (out / "logs").glob("worker-*.log"):
        try:
            n += sum(1 for line in log.read_text(errors="replace").splitlines()
                     if line.startswith("lutao-worker ") and line.endswith(f": {stage}"))
        except OSError:
            pass
    return n


def _rendering(out: Path) -> bool:
    return _stage_lines(out, "render") > 0


@pytest.mark.timing
def test_workers_die_when_their_run_is_killed(gl_ok: None, tmp_path: Path) -> None:
    decl, root = _hanging(tmp_path)
    out = tmp_path / "m"
    p = subprocess.Popen(_cli("--quick", "--matrix", str(decl), "--out", str(out), "--programs", str(root)),
                         cwd=REPO_ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert _wait_for(lambda: _rendering(out)), "no worker began the draw"   # inside the minute-long draw now
    assert p.poll() is None
    p.kill()                                           # SIGKILL the run alone, not its process group
    p.wait()
    assert _wait_for(lambda: not _workers_of(out)), f"workers outlived their run: {_workers_of(out)}"


@pytest.mark.timing
def test_ctrl_c_stops_workers_writes_junit_and_says_how_to_resume(gl_ok: None, tmp_path: Path) -> None:
    decl, root = _hanging(tmp_path)
    out = tmp_path / "m"
    p = subprocess.Popen(_cli("--quick", "--matrix", str(decl), "--out", str(out), "--programs", str(root)),
                         cwd=REPO_ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert _wait_for(lambda: _rendering(out)), "no worker began the draw"
    assert p.poll() is None
    p.send_signal(signal.SIGINT)
    # An ignored Ctrl-C fails below however long it takes: the run would end the cell and exit 1, not 130.
    _, err = p.communicate(timeout=HANG_CAP)
    assert p.returncode == 130 and "lutao matrix --resume" in err and f"--out {out}" in err
    assert (out / "results.junit.xml").is_file()
    assert _wait_for(lambda: not _workers_of(out))


# Where a kill lands, each an event of the run: while its worker starts (no cell begun yet), in the
# middle of a cell (its inputs stage has begun), or just after a record is appended.
KILL_POINTS = ("start", "mid-cell", "after-record")


@pytest.mark.timing
def test_ten_random_kills_and_resumes_lose_nothing(gl_ok: None, tmp_path: Path) -> None:
    # 48 cells. Each kill waits for an event of the run, then kills at once; one run consumes at most
    # the cells finished before its event plus the one in flight, so ten kills use at most 30 cells
    # and the run cannot finish before the tenth, however fast or slow this machine is.
    decl = _decl(tmp_path, SMALL.replace('scene = ["crease"]', 'scene = ["crease", "steps", "contact"]')
                 .replace("[[48, 48]]", "[[48, 48], [96, 96]]"))
    whole = tmp_path / "whole"
    assert _run("--quick", "--matrix", str(decl), "--out", str(whole)).returncode == 0
    part, results = tmp_path / "part", tmp_path / "part" / "results.jsonl"
    rng = random.Random(11)
    for kill in range(10):
        args = ["--quick", "--matrix", str(decl), "--out", str(part)] + (["--resume"] if part.exists() else [])
        before, begun = len(read_records(results)), _stage_lines(part, "inputs")
        where = KILL_POINTS[kill % 3] if kill < 3 else rng.choice(KILL_POINTS)
        event = {"start": lambda: bool(_workers_of(part)),
                 "mid-cell": lambda b=begun: _stage_lines(part, "inputs") > b,
                 "after-record": lambda n=before: len(read_records(results)) > n}[where]
        p = subprocess.Popen(_cli(*args), cwd=REPO_ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        assert _wait_for(lambda p=p, event=event: event() or p.poll() is not None)
        assert p.poll() is None, f"the run finished before kill {kill + 1} ({where})"
        p.kill()                                         # the run alone: its workers must follow it
        p.wait()
        assert _wait_for(lambda: not _workers_of(part)), "workers outlived a killed run"
        # No JUnit from an earlier run sits beside results it no longer describes.
        assert not (part / "results.junit.xml").exists()
    res = _run("--quick", "--resume", "--matrix", str(decl), "--out", str(part))
    assert res.returncode == 0, res.stderr
    assert _stable(part) == _stable(whole)
    junit = (part / "results.junit.xml").read_text()
    assert junit.count("<testcase ") == len(_stable(whole)) == 48


# --- shards ------------------------------------------------------------------------------------------

def test_shards_partition_the_full_matrix_and_balance_its_cost() -> None:
    cells = expand(False)
    for n in (2, 3, 7):
        parts = [shards.shard(cells, i, n) for i in range(1, n + 1)]
        ids = [c.id for p in parts for c in p]
        assert sorted(ids) == sorted(c.id for c in cells) and len(set(ids)) == len(ids)
        costs = [sum(shards.cost(c) for c in p) for p in parts]
        # Dealt most expensive first: shards differ by less than one cell.
        assert max(costs) - min(costs) <= max(shards.cost(c) for c in cells), costs
        assert parts == [shards.shard(cells, i, n) for i in range(1, n + 1)]      # deterministic


def test_sharded_runs_merge_to_the_unsharded_run(gl_ok: None, tmp_path: Path) -> None:
    decl = _decl(tmp_path)
    assert _run("--quick", "--matrix", str(decl), "--out", str(tmp_path / "whole")).returncode == 0
    for n in (2, 3):
        dirs = [tmp_path / f"s{n}-{i}" for i in range(1, n + 1)]
        for i, d in enumerate(dirs, 1):
            res = _run("--quick", "--matrix", str(decl), "--out", str(d), "--shard", f"{i}/{n}")
            assert res.returncode == 0, res.stderr
        merged = tmp_path / f"merged{n}"
        res = _run(*map(str, dirs), "--out", str(merged), cmd="merge")
        assert res.returncode == 0, res.stderr
        assert _stable(merged) == _stable(tmp_path / "whole")
        assert (merged / "report.html").is_file() and (merged / "results.junit.xml").is_file()
        first = read_records(merged / "results.jsonl")[0]
        assert (merged / first.images["gpu"]).is_file()
    two = [tmp_path / "s2-1", tmp_path / "s2-2"]
    res = _run(str(two[0]), "--out", str(tmp_path / "bad1"), cmd="merge")
    assert res.returncode == 2 and "every shard of one split exactly once" in res.stderr
    res = _run(str(two[0]), str(two[0]), "--out", str(tmp_path / "bad2"), cmd="merge")
    assert res.returncode == 2 and "exactly once" in res.stderr
    res = _run(str(two[0]), str(tmp_path / "s3-2"), "--out", str(tmp_path / "bad3"), cmd="merge")
    assert res.returncode == 2, res.stderr
    # A shard with a record from other tools.
    recs = (two[1] / "results.jsonl").read_text().splitlines()
    d = json.loads(recs[0])
    d["tool_versions"]["naga"] = "29.0.0"
    (two[1] / "results.jsonl").write_text("\n".join([json.dumps(d), *recs[1:]]) + "\n")
    res = _run(*map(str, two), "--out", str(tmp_path / "bad4"), cmd="merge")
    assert res.returncode == 2 and "different tool versions" in res.stderr
    # A shard that did not finish.
    (two[1] / "results.jsonl").write_text("\n".join(recs[1:]) + "\n")
    res = _run(*map(str, two), "--out", str(tmp_path / "bad5"), cmd="merge")
    assert res.returncode == 2 and "no record for 1 of its cells" in res.stderr \
        and "lutao matrix --resume --out " in res.stderr and "--shard 2/2" in res.stderr


class _FlakyStart(Runner):
    """Workers that exit before saying `ready` for the first `fails` spawns, then real ones."""

    def __init__(self, out: Path, fails: int):
        super().__init__(out, jobs=1, timeout=120, progress=False)
        self.fails, self.spawns = fails, 0

    def worker_command(self) -> list[str]:
        self.spawns += 1
        if self.spawns <= self.fails:
            return [sys.executable, "-c", "import sys; print('no GPU here', file=sys.stderr); sys.exit(3)"]
        return super().worker_command()


def _small_cells(tmp_path: Path, n: int) -> list[Cell]:
    return expand(True, _decl(tmp_path))[:n]


@pytest.mark.timing
def test_workers_that_cannot_start_end_the_run_with_a_crash_per_cell(tmp_path: Path) -> None:
    cells = _small_cells(tmp_path, 3)
    r = _FlakyStart(tmp_path / "m", fails=10**6)
    assert r.run(cells) == len(cells)
    assert r.spawns == START_FAILURES              # no endless respawning
    recs = read_records(tmp_path / "m" / "results.jsonl")
    assert [x.status for x in recs] == [Status.CRASH] * len(cells)
    assert all("failed to start (exit 3" in x.explanation and "no GPU here" in x.log for x in recs)


@pytest.mark.timing
def test_fewer_start_failures_than_the_limit_do_not_stop_the_run(gl_ok: None, tmp_path: Path) -> None:
    cells = _small_cells(tmp_path, 2)
    r = _FlakyStart(tmp_path / "m", fails=START_FAILURES - 1)
    assert r.run(cells) == len(cells)
    recs = read_records(tmp_path / "m" / "results.jsonl")
    assert {x.id for x in recs} == {c.id for c in cells}
    assert all(x.status is not Status.CRASH for x in recs), [x.explanation for x in recs]
