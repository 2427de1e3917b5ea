"""`lutao matrix` (lutao's conformance matrix, or a user's shader: conformance/) and `lutao merge`: the command's body over the library; cli.py only parses its options."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from ..errors import CompileError, LutaoError, ToolMissing, writing
from ..files import atomic_write


def _verdict(records: list, what: str, exp_file: str | None) -> int:
    """Exit 0 when every cell passed or is expected (expectations.toml), else 1 with the reasons."""
    from ..matrix import expectations
    outcome = expectations.judge(records, expectations.load(Path(exp_file)) if exp_file else None)
    for line in outcome.lines():
        print(line, file=sys.stderr)
    if outcome.expected:
        print(f"{what}: {len(outcome.expected)} cells ended as expectations.toml says")
    return 0 if outcome.clean else 1


def _resume_hint(a: argparse.Namespace) -> str:
    args = ["lutao matrix --resume", f"--out {Path(a.out or Path('out', 'matrix')).absolute()}"]
    args += ["--quick"] if a.quick else []
    args += [f"--matrix {Path(a.matrix).absolute()}"] if a.matrix else []
    args += [f"--shard {a.shard}"] if a.shard else []
    args += [f"--programs {Path(a.programs).absolute()}"] if a.programs else []
    return " ".join(args)


def _sigterm_is_interrupt() -> None:
    # CI systems cancel a job with SIGTERM: stop as cleanly as on Ctrl-C.
    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


def cmd_conformance(a: argparse.Namespace) -> int:
    """`lutao matrix --shader/--src/--programs BUILD` for shaders of the user's own."""
    import tempfile

    from ..conformance import inputs, run, shards
    from ..matrix.shards import parse_shard
    from ..toolchain import build as builder
    which = parse_shard(a.shard) if a.shard else None
    given = inputs.parse(a.input or [], a.uniform or [], a.sampler or [], a.size, a.mesh)
    expect = {}
    for e in a.expect or []:
        k, sep, v = e.rpartition("=")
        expect[k if sep else ""] = Path(v)
    out = Path(a.out or Path("out", "conformance").absolute())
    builder.check_out(out)
    if (out / "results.json").exists() and not a.force:
        raise LutaoError(f"{out} already holds a conformance run; give another --out, or --force to replace it")
    from ..matrix.runner import OutLock
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    # One run per --out, as lutao matrix's: a second run at once would replace the first's results.
    with OutLock(out, "lutao matrix (a conformance run)"), \
            tempfile.TemporaryDirectory(prefix="lutao-conformance-") as tmp, writing(out):
        build, fp16, unbuilt = (Path(a.programs), None, []) if a.programs else _conformance_build(a, out, Path(tmp))
        o = run.conformance(build, out, given, expect, a.model,
                            {k: getattr(a, k) for k in ("fail", "failpercent", "hardfail", "warn", "warnpercent")},
                            fp16, a.runtime, which, unbuilt)
        atomic_write(out / shards.JUNIT, shards.junit_xml(o.records))
    return _conformance_report(o, which)


def _conformance_build(a: argparse.Namespace, out: Path, tmp: Path) -> tuple[Path, Path | None, list[dict]]:
    """The user's shaders built for every target into out/build, their binary16-emulating twins
    into `tmp` where the package's policy is mediump, and each target that did not build (a row of
    the run: a target the shader cannot reach is left out with --target or the package's `targets`)."""
    from ..toolchain import build as builder
    from ..toolchain import front, package, variants
    if a.shader:
        defines = variants.parse_defines(a.define or [])
        entry = "main" if a.entry is None else a.entry
        if variants.stage_of(Path(a.shader), entry, a.stage) == "vert":
            raise LutaoError(f"--entry {entry} of {a.shader} is a vertex stage (it writes SV_Position): lutao matrix "
                             "draws fragment programs, with its own vertex stage; give the fragment entry point")
        shaders = variants.single_file(Path(a.shader), "main" if a.entry is None else a.entry, "frag", defines, a.target,
                                       precision=a.precision)
        front.check_entry(Path(a.shader), entry)
    else:
        shaders, _ = package.load(Path(a.src))
        if a.target:
            shaders = package.only_targets(shaders, a.target)
        if not any(s.stage == "frag" for s in shaders.values()):
            raise LutaoError(f"--src {a.src}: the package has no fragment shader; lutao matrix draws fragment "
                             "programs (with its own vertex stage): add one, or build the package with `lutao build`")
    build = out / "build"
    _forget_earlier_build(build)
    res = builder.build_package(shaders, build, keep_going=True)
    if not res.stages:
        # Nothing to draw: the build's reasons are the answer (exit 4), not a refusal of the inputs.
        raise CompileError("no program built, so there is nothing to draw:\n" + "\n".join(
            builder.by_cause({k: builder.summary(m) for k, m in res.failures.items()})))
    unbuilt = []
    for key, msg in res.failures.items():
        # --shader: the key is the target; a package's is shader.variant.target.
        s, v, t = key.rsplit(".", 2) if "." in key else (*next((sh.name, vn) for sh in shaders.values()
                                                               for vn in sh.variants), key)
        whole = f" (the whole error: {build / res.error_files[key]})" if key in res.error_files else ""
        unbuilt.append({"shader": s, "variant": v, "target": t, "reason": f"not built: {builder.summary(msg)}{whole}"})
    mediump = package.mediump_twins(shaders)
    if not mediump:
        return build, None, unbuilt
    fres = builder.build_package(mediump, tmp / "fp16emu", keep_going=True)
    for t, msg in fres.failures.items():
        print(f"no fp16-emulating build for {t}: {builder.summary(msg)}")
    return build, tmp / "fp16emu", unbuilt


def _forget_earlier_build(build: Path) -> None:
    """An earlier run's manifests in `build` (a folder it built for other targets would otherwise
    keep its manifest, and its programs would be drawn again). Only lutao's own manifests of a
    user's build are removed; nothing else there is touched."""
    import json
    for m in build.glob("*/manifest.json"):
        try:
            mine = json.loads(m.read_text()).get("generator") in ("lutao build --shader", "lutao build --src")
        except (OSError, ValueError, AttributeError):
            mine = False
        if mine:
            m.unlink()


def _conformance_report(o, which: tuple[int, int] | None) -> int:
    from ..conformance import shards
    for r in o.records:
        line = f"{r['status']:>12}  {r['key']}"
        print(line + (f": {r['reason']}" if r.get("reason") and r["status"] != "pass" else "")
              + (f" (note: {r['note']})" if r.get("note") else ""))
    counts: dict[str, int] = {}
    for r in o.records:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    part = f" (shard {which[0]}/{which[1]})" if which else ""
    print(f"conformance{part}: {len(o.records)} programs: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(f"results: {o.results}")
    bad = shards.failing(o.records)
    if o.records and all(r["status"] == "skipped" for r in o.records):
        raise ToolMissing("no runtime could draw the programs here: " + o.records[0].get("reason", ""))
    if o.records and not any(r["status"] in ("pass", "warn", "fail") for r in o.records):
        # Nothing drawn was judged (every program unsupported or unbuilt): never a passing run.
        print("lutao matrix: no program was judged; the reasons are above", file=sys.stderr)
        return 1
    return 1 if bad else 0


def cmd_matrix(a: argparse.Namespace) -> int:
    from .. import assets, programs, tools
    if sum(bool(x) for x in (a.shader, a.src, a.programs)) > 1:
        raise LutaoError("--shader FILE.hlsl, --src DIR and --programs BUILD each name what to draw: give one of them")
    if a.shader or a.src or _foreign_build(a.programs):
        return cmd_conformance(a)
    for flag in ("input", "uniform", "sampler", "expect", "model", "entry", "define", "target", "size", "runtime"):
        if getattr(a, flag):
            raise LutaoError(f"--{flag} goes with a shader of your own: --shader FILE.hlsl, --src DIR or --programs BUILD")
    from ..matrix import expectations, shards
    from ..matrix.cells import expand
    from ..matrix.runner import run_matrix
    if a.resume and a.force:
        raise LutaoError("--resume keeps the cells already run and --force replaces the run: give one of them")
    every = expand(a.quick, Path(a.matrix) if a.matrix else None)
    which = shards.parse_shard(a.shard) if a.shard else (1, 1)
    cells = shards.shard(every, *which)
    tools.versions()        # every record names the tools; a missing one stops the run before it starts
    out = Path(a.out or Path("out", "matrix").absolute())
    t0 = time.perf_counter()
    root = Path(a.programs) if a.programs else assets.ROOT
    # What the run reads at its end or in every cell is checked before the first cell runs.
    if a.programs and not root.is_dir():
        raise LutaoError(f"--programs {root}: no such folder; give a `lutao build --out` folder")
    programs.check_root(root)
    if a.expectations:
        expectations.load(Path(a.expectations))
    _sigterm_is_interrupt()
    info = shards.run_info(every, cells, which) | {"resume": _resume_hint(a)}
    try:
        s = run_matrix(out, cells, a.resume, a.jobs, a.timeout, progress=not a.no_progress, root=root,
                       force=a.force, retries=a.retries, run_info=info)
    except KeyboardInterrupt:
        print(f"lutao matrix: interrupted; what finished is in {out / 'results.jsonl'}. Continue with:\n  "
              f"{_resume_hint(a)}", file=sys.stderr)
        return 130
    counts = ", ".join(f"{k} {v}" for k, v in s.counts.items() if v)
    part = f" (shard {which[0]}/{which[1]} of {len(every)})" if which[1] > 1 else ""
    print(f"matrix: {len(cells)} cells{part} ({s.skipped} already done, {s.ran} run) in "
          f"{time.perf_counter() - t0:.1f} s: {counts}\nresults: {s.results}\njunit: {s.junit}")
    return _verdict(s.records, "matrix", a.expectations)


def _foreign_build(programs: str | None) -> bool:
    """Whether --programs is a build of the user's own shaders (its manifests say so)."""
    import json
    if not programs:
        return False
    for f in ("glsl_es", "wgsl"):
        p = Path(programs) / f / "manifest.json"
        try:
            if json.loads(p.read_text()).get("generator", "").startswith(("lutao build --shader", "lutao build --src")):
                return True
        except (OSError, ValueError, AttributeError):
            continue
    return False


def _merge_conformance(a: argparse.Namespace, out: Path, checked) -> int:
    """The shards of one conformance run (`lutao matrix --src DIR --shard I/N`) as one run."""
    from ..conformance import shards
    merged = shards.merge([Path(d) for d in a.folders], out, checked)
    bad = shards.failing(merged["records"])
    for r in bad:
        print(f"{r['status']:>12}  {r['key']}: {r.get('reason', '')}", file=sys.stderr)
    print(f"merged {len(a.folders)} conformance shards: {len(merged['records'])} programs into {out / shards.RESULTS}; "
          f"junit: {out / shards.JUNIT}")
    return 1 if bad else 0


def cmd_merge(a: argparse.Namespace) -> int:
    from ..conformance import shards as cshards
    from ..matrix import shards
    from ..matrix.runner import OutLock
    from ..matrix.shards import merge
    from ..report import render
    out = Path(a.out)
    if a.expectations:
        # Read before anything is merged: a bad file must not leave a merged run behind it.
        from ..matrix import expectations
        expectations.load(Path(a.expectations))
    conformance = [(Path(d) / cshards.RESULTS).is_file() for d in a.folders]
    if any(conformance) and not all(conformance):
        raise LutaoError("give either conformance shards (results.json: `lutao matrix --src/--shader --shard`) or "
                         "matrix shards (results.jsonl: `lutao matrix --shard`), not both")
    done = out / (cshards.RESULTS if all(conformance) else "results.jsonl")
    if done.exists() and not a.force:
        raise LutaoError(f"{out} already holds results; merge into another --out, or pass --force")
    # The shards are checked (once) before --out is made: a refused merge leaves no folder or lock.
    folders = [Path(d) for d in a.folders]
    if all(conformance) and a.expectations:
        raise LutaoError("--expectations goes with lutao's own matrix; a conformance run's policy is in its package")
    checked = cshards.check(folders) if all(conformance) else shards.check(folders)
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    if all(conformance):
        with OutLock(out), writing(out):
            return _merge_conformance(a, out, checked)
    with OutLock(out):
        records = merge(folders, out, checked)
    page, _ = render(out)
    print(f"merged {len(a.folders)} shards: {len(records)} cells into {out / 'results.jsonl'}; report: {page}")
    return _verdict(records, "merge", a.expectations)

