"""`lutao`: a thin argparse layer over the library; every failure is one message and an exit code."""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from lutgen import cli as lutgen_cli

from . import REPO_ROOT
from .errors import CompileError, LutaoError, ToolMissing, writing
from .targets import TARGETS


def cmd_build_single(a: argparse.Namespace) -> int:
    from .toolchain import single, variants
    if not a.out:
        raise LutaoError("--shader needs --out DIR: the outputs of a shader of your own go to a folder of your own")
    out = Path(a.out)
    single.check_out(out)
    defines = dict(variants.parse_define(d) for d in a.define or [])
    shaders = variants.single_file(Path(a.shader), a.entry or "main", a.stage, defines, a.target)
    res = single.build_single(shaders, out, a.keep_going)
    built = sorted(r["target"] for r in res.stages.values())
    print(f"built {Path(a.shader).name} ({a.entry or 'main'}, {a.stage}) for {', '.join(built) or 'no target'} into {out}")
    return _checked(res, out)


def cmd_build_package(a: argparse.Namespace, src: Path) -> int:
    from .toolchain import package, single
    for flag in ("entry", "define"):
        if getattr(a, flag) not in (None, False, []):
            raise LutaoError(f"--{flag} goes with --shader FILE.hlsl; in a package they are in {src / package.FILE}")
    if not a.out:
        raise LutaoError(f"--src {src} is a shader package: give --out DIR for its outputs")
    out = Path(a.out)
    single.check_out(out)
    shaders, data = package.load(src)
    if a.target:
        shaders = package.only_targets(shaders, a.target)
    if a.variant:
        shaders = package.only_variants(shaders, a.variant, src / package.FILE)
    res = single.build_single(shaders, out, a.keep_going, package=data["package"]["name"])
    n = sum(len(s.variants) for s in shaders.values())
    print(f"built {len(res.stages)} programs ({len(shaders)} shaders, {n} variants) of {src / package.FILE} into {out}")
    return _checked(res, out)


def _checked(res, out: Path) -> int:
    """The written manifests against this machine's drivers; exit 4 when a target failed (--keep-going)."""
    from .errors import RendererUnavailable
    from .toolchain import driver_check, single
    notes: list[str] = []
    try:
        problems = driver_check.check_folder(out, notes)
        for n in notes:
            print(n)
    except RendererUnavailable as e:
        print(f"manifests not checked against a driver here: {e}")
        problems = []
    else:
        print("manifests checked against the drivers: GL programs linked, WGSL bind groups built")
    if problems:
        raise CompileError("the manifest disagrees with the drivers:\n" + "\n".join(problems))
    for t, msg in res.failures.items():
        print(f"lutao build: {t} failed: {single.summary(msg)}", file=sys.stderr)
    return 4 if res.failures else 0


def cmd_build(a: argparse.Namespace) -> int:
    from .toolchain.build import build
    if a.shader:
        return cmd_build_single(a)
    from .toolchain import package
    src = Path(a.src) if a.src else REPO_ROOT / "hlsl_src"
    if not (src / package.FILE).is_file():
        hint = (f"; a folder in lutao's own form (a variants.toml) becomes one with a {package.FILE} of "
                f"`[package]` name, catalog = \"variants.toml\" (as hlsl_src/{package.FILE})"
                if (src / "variants.toml").is_file() else "")
        raise LutaoError(f"--src {src}: no {package.FILE} in it: `lutao init {src}` writes a documented one" + hint)
    files = package.catalog_files(src)
    if files is None:
        return cmd_build_package(a, src)
    for flag in ("entry", "define", "keep_going"):
        if getattr(a, flag) not in (None, False, []):
            raise LutaoError(f"--{flag.replace('_', '-')} goes with --shader FILE.hlsl or a [[shader]] package")
    t0 = time.perf_counter()
    res = build(Path(a.out) if a.out else REPO_ROOT, a.target, a.variant, use_cache=not a.no_cache, jobs=a.jobs,
                src_dir=src, catalog_file=files[0], contract_file=files[1])
    dt = time.perf_counter() - t0
    _checked_own(Path(a.out) if a.out else REPO_ROOT, {o.rel for o in res.outputs})
    validators = sorted({c["validator"] for o in res.outputs for c in o.checks if not c.get("skipped")})
    skipped = sorted({f"{c['validator']} ({c['skipped']})" for o in res.outputs for c in o.checks if c.get("skipped")})
    print(f"built {len(res.outputs)} shaders ({res.cached} from cache) into "
          f"{Path(a.out) if a.out else REPO_ROOT} in {dt:.2f} s; validated by {', '.join(validators)}; manifests "
          "checked against the programs' text, llvmpipe's active uniforms and wgpu's bind groups"
          + (f"; skipped: {'; '.join(skipped)}" if skipped else ""))
    return 0


def _checked_own(root: Path, rels: set[str]) -> None:
    """lutao's own manifests (written by its conventions) against each program's text and the
    drivers here, as a user's are; a mismatch fails the build (exit 4)."""
    from .errors import RendererUnavailable
    from .toolchain import driver_check
    notes: list[str] = []
    try:
        problems = driver_check.check_lutao_root(root, notes, rels)
    except RendererUnavailable as e:
        print(f"manifests not checked against a driver here: {e}")
        return
    for n in notes:
        print(n)
    if problems:
        raise CompileError("the manifest disagrees with the programs or the drivers:\n" + "\n".join(problems))


def cmd_init(a: argparse.Namespace) -> int:
    from .toolchain import package
    folder = Path(a.dir)
    with writing(folder):
        written = package.init(folder)
    print("wrote " + ", ".join(str(p) for p in written) +
          f"; edit {folder / package.FILE}, then: lutao build --src {folder} --out BUILD")
    return 0


def cmd_doctor(a: argparse.Namespace) -> int:
    from .doctor import check, report
    text, ok = report(check())
    print(text)
    return 0 if ok else 3


def cmd_bake(a: argparse.Namespace) -> int:
    from .bake_cmd import bake
    path = bake(a.output, a.encoding, a.format, a.seed, a.samples, a.noise_size)
    print(f"wrote {path}")
    return 0


def cmd_run(a: argparse.Namespace) -> int:
    from .run import run
    return run(Path(a.out))


def _verdict(records: list, what: str, exp_file: str | None) -> int:
    """Exit 0 when every cell passed or is expected (expectations.toml), else 1 with the reasons."""
    from .matrix import expectations
    outcome = expectations.judge(records, expectations.load(Path(exp_file)) if exp_file else None)
    for line in outcome.lines():
        print(line, file=sys.stderr)
    if outcome.expected:
        print(f"{what}: {len(outcome.expected)} cells ended as expectations.toml says")
    return 0 if outcome.clean else 1


def _resume_hint(a: argparse.Namespace) -> str:
    args = ["lutao matrix --resume", f"--out {a.out or REPO_ROOT / 'out' / 'matrix'}"]
    args += ["--quick"] if a.quick else []
    args += [f"--matrix {a.matrix}"] if a.matrix else []
    args += [f"--shard {a.shard}"] if a.shard else []
    args += [f"--programs {a.programs}"] if a.programs else []
    return " ".join(args)


def _sigterm_is_interrupt() -> None:
    # CI systems cancel a job with SIGTERM: stop as cleanly as on Ctrl-C.
    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


def cmd_conformance(a: argparse.Namespace) -> int:
    """`lutao matrix --shader/--src/--programs BUILD` for shaders of the user's own."""
    import tempfile

    from .conformance import inputs, run
    from .toolchain import package, single, variants
    given = inputs.parse(a.input or [], a.uniform or [], a.sampler or [], a.size)
    expect = {}
    for e in a.expect or []:
        k, sep, v = e.rpartition("=")
        expect[k if sep else ""] = Path(v)
    out = Path(a.out or REPO_ROOT / "out" / "conformance")
    single.check_out(out)
    if (out / "results.json").exists() and not a.force:
        raise LutaoError(f"{out} already holds a conformance run; give another --out, or --force to replace it")
    with tempfile.TemporaryDirectory(prefix="lutao-conformance-") as tmp, writing(out):
        fp16 = None
        if a.programs:
            build = Path(a.programs)
        else:
            if a.shader:
                defines = dict(variants.parse_define(d) for d in a.define or [])
                shaders = variants.single_file(Path(a.shader), a.entry or "main", a.stage, defines, a.target,
                                               precision=a.precision)
            else:
                shaders, _ = package.load(Path(a.src))
                if a.target:
                    shaders = package.only_targets(shaders, a.target)
            build = out / "build"
            res = single.build_single(shaders, build, keep_going=True)
            for t, msg in res.failures.items():
                print(f"not built for {t}: {single.summary(msg)}")
            mediump = package.mediump_twins(shaders)
            if mediump:
                fp16 = Path(tmp) / "fp16emu"
                fres = single.build_single(mediump, fp16, keep_going=True)
                for t, msg in fres.failures.items():
                    print(f"no fp16-emulating build for {t}: {single.summary(msg)}")
        o = run.conformance(build, out, given, expect, a.model,
                            {k: getattr(a, k) for k in ("fail", "failpercent", "hardfail", "warn", "warnpercent")},
                            fp16, a.runtime)
    for r in o.records:
        line = f"{r['status']:>12}  {r['key']}"
        print(line + (f": {r['reason']}" if r.get("reason") and r["status"] != "pass" else ""))
    counts: dict[str, int] = {}
    for r in o.records:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    print(f"conformance: {len(o.records)} programs: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(f"results: {o.results}")
    bad = [r for r in o.records if r["status"] in ("fail", "render_error", "unjudged")]
    if all(r["status"] == "skipped" for r in o.records):
        raise ToolMissing("no runtime could draw the programs here: " + o.records[0].get("reason", ""))
    return 1 if bad else 0


def cmd_matrix(a: argparse.Namespace) -> int:
    from . import programs, tools
    if a.shader or a.src or _foreign_build(a.programs):
        return cmd_conformance(a)
    for flag in ("input", "uniform", "sampler", "expect", "model", "entry", "define", "target", "size", "runtime"):
        if getattr(a, flag):
            raise LutaoError(f"--{flag} goes with a shader of your own: --shader FILE.hlsl, --src DIR or --programs BUILD")
    from .matrix import expectations, shards
    from .matrix.cells import expand
    from .matrix.runner import run_matrix
    every = expand(a.quick, Path(a.matrix) if a.matrix else None)
    which = shards.parse_shard(a.shard) if a.shard else (1, 1)
    cells = shards.shard(every, *which)
    tools.versions()        # every record names the tools; a missing one stops the run before it starts
    out = Path(a.out or REPO_ROOT / "out" / "matrix")
    t0 = time.perf_counter()
    root = Path(a.programs) if a.programs else REPO_ROOT
    # What the run reads at its end or in every cell is checked before the first cell runs.
    if a.programs and not root.is_dir():
        raise LutaoError(f"--programs {root}: no such folder; give a `lutao build --out` folder")
    programs.check_root(root)
    if a.expectations:
        expectations.load(Path(a.expectations))
    _sigterm_is_interrupt()
    try:
        s = run_matrix(out, cells, a.resume, a.jobs, a.timeout, progress=not a.no_progress, root=root,
                       force=a.force, retries=a.retries, run_info=shards.run_info(every, cells, which))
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


def cmd_merge(a: argparse.Namespace) -> int:
    from .matrix.runner import OutLock
    from .matrix.shards import merge
    from .report import render
    out = Path(a.out)
    if (out / "results.jsonl").exists() and not a.force:
        raise LutaoError(f"{out} already holds results; merge into another --out, or pass --force")
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    with OutLock(out):
        records = merge([Path(d) for d in a.folders], out)
    page, _ = render(out)
    print(f"merged {len(a.folders)} shards: {len(records)} cells into {out / 'results.jsonl'}; report: {page}")
    return _verdict(records, "merge", a.expectations)


def cmd_scenes_export(a: argparse.Namespace) -> int:
    from . import scenes
    from .scenes.export import export
    names = a.scene or scenes.list_scenes()
    w, h = parse_resolution(a.resolution)
    files = [f for n in names for f in export(scenes.load(n), w, h, Path(a.out))]
    print(f"exported {len(names)} scenes at {w}x{h}: {len(files)} files in {a.out}")
    return 0


def cmd_score(a: argparse.Namespace) -> int:
    from .score_cmd import run
    print(run(a.image, a.scene, parse_resolution(a.resolution) if a.resolution else None, a.json))
    return 0


def parse_resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
        if w < 1 or h < 1 or w * h > 4096 * 4096:
            raise ValueError
    except ValueError:
        raise LutaoError(f"--resolution {text!r}: give WxH, each >= 1, at most 4096x4096, e.g. 1280x720") from None
    return w, h


def cmd_report(a: argparse.Namespace) -> int:
    from .report import render
    page, summary = render(Path(a.out))
    print(f"report: {page}\nsummary: {summary}")
    return 0


def cmd_bench(a: argparse.Namespace) -> int:
    from .bench import bench
    recs = bench.run(Path(a.out), quick=a.quick)
    for r in recs:
        if "ms_median" in r:
            tq = "-" if r["timer_query_ms"] is None else f"{r['timer_query_ms']:.1f}"
            print(f"{r['runtime']:5} {r['resolution'][0]}x{r['resolution'][1]:<5} {r['variant']:26} "
                  f"{r['ms_median']:8.1f} ms (min {r['ms_min']:.1f}, max {r['ms_max']:.1f}; GPU timer {tq} ms) "
                  f"x{r['fetch_bound_ratio']:.2f} of fetch floor, error vs GT {r.get('error_vs_ground_truth', float('nan')):.3f}")
        else:
            print(f"{r['runtime']} {r.get('variant', '')}: {r['status']}: {r['explanation']}")
    from .bench.chart import fastest_at_original_accuracy, speedup_text
    for d in fastest_at_original_accuracy([r for r in recs if "ms_median" in r], bench.config()["score_tolerance"]):
        res = "x".join(map(str, d["resolution"]))
        bm = d["best_mean"]
        print(f"{d['runtime']:5} {res:9} fastest at the original's accuracy on every scene: "
              + (f"{d['best']} {speedup_text(d['speedup'])}" if d["best"] else
                 f"none; fastest {d['fastest']} {speedup_text(d['fastest_speedup'])} at score {d['fastest_score']:.3f} "
                 f"against {d['original_score']:.3f}")
              + (f"; at the mean score: {bm['variant']} {speedup_text(bm['speedup'])}" if bm else ""))
    print(f"bench: {Path(a.out) / 'bench.json'}, {Path(a.out) / 'pareto.png'}, {Path(a.out) / 'claims.md'}")
    return 0


def cmd_export(a: argparse.Namespace) -> int:
    from .export import default_variant, export
    variant = a.variant or default_variant()
    files = export(a.engine, variant, Path(a.out), a.lut_encoding, a.force)
    print(f"exported {a.engine} bundle of {variant}: {len(files)} files in {a.out} (README.md first)")
    return 0


def cmd_peers(a: argparse.Namespace) -> int:
    from .peers import compare
    out = Path(a.out)
    data = compare.measure(a.quick, progress=lambda line: print(line, flush=True))
    files = compare.write(data, out)
    for c in compare.claim(data):
        print(f"{c['engine']}: {c['lutao']} ahead of every peer? " + ("yes" if c["ahead_of_every_peer"] else
                                                                     "no: " + "; ".join(c["reasons"])))
    print("peers: " + ", ".join(str(f) for f in files))
    return 1 if data["geometry_failed"] else 0


def cmd_cost(a: argparse.Namespace) -> int:
    from .phones import compilers, cost
    out = Path(a.out)
    rows = cost.run(out, Path(a.root) if a.root else REPO_ROOT, set(a.program) if a.program else None)
    for r in rows:
        if "error" in r:
            print(f"{r['compiler']:4} {r['gpu']:12} {r['target']:5} {r['variant']:28} does not compile: "
                  f"{r['error'].split(': ', 1)[-1]}")
            continue
        dyn = "n/a" if r["dynamic_instructions"] is None else r["dynamic_instructions"]
        print(f"{r['compiler']:4} {r['gpu']:12} {r['target']:5} {r['variant']:28} {r['instructions']:5} instr "
              f"{r['texture_fetches']:3} fetches {r['loops']} loops {r['spills']}:{r['fills']} spills:fills "
              f"dynamic {dyn}")
    print(f"cost: {out / cost.FILE}, {out / 'cost.md'}, disassembly in {out / 'disasm'} "
          f"({compilers.build_info()})")
    return 0


def cmd_stability(a: argparse.Namespace) -> int:
    from .bench import stability
    data = stability.run(Path(a.out), quick=a.quick)
    for s in data:
        print(f"{s['name']:10} boundary ({s['metric']} > {s['threshold']}): {s['boundary']}")
    print(f"stability: {Path(a.out) / 'stability.json'}, {Path(a.out) / 'stability.png'}")
    return 0


def _count(least: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if v < least:
            raise argparse.ArgumentTypeError(f"must be >= {least}, got {v}")
        return v
    return parse


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (0 < v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds > 0, got {text}")
    return v


# Options that name files or folders: resolved against the folder the user ran lutao in, once, here,
# since matrix workers run with the repository as their working folder.
PATH_OPTIONS = ("out", "src", "matrix", "programs", "expectations", "root", "image", "folders", "output", "shader")


def _resolve_paths(a: argparse.Namespace) -> None:
    for name in PATH_OPTIONS:
        v = getattr(a, name, None)
        if v is None:
            continue
        for text in (v if isinstance(v, list) else [v]):
            if not str(text).strip():
                flag = name if name in ("image", "folders") else f"--{name}"
                raise LutaoError(f"{flag} is empty: give a file or folder")
        absolute = [str(Path(t).expanduser().absolute()) for t in (v if isinstance(v, list) else [v])]
        setattr(a, name, absolute if isinstance(v, list) else absolute[0])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="lutao", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)

    b = sub.add_parser("build", help="generate and validate GLSL ES 1.00/3.00 and WGSL from hlsl_src/")
    b.add_argument("--target", action="append", help=", ".join(TARGETS) + " (repeatable)")
    b.add_argument("--variant", action="append", help="variant name or shader.variant (repeatable)")
    b.add_argument("--out", help="output root (default: the repository; writes glsl_es/ and wgsl/ under it)")
    b.add_argument("--src", help="canonical sources (default: hlsl_src/), or a shader package of your own: a folder "
                   "with a lutao.toml (`lutao init DIR`), built into --out")
    b.add_argument("--no-cache", action="store_true", help="ignore the content-hash cache")
    b.add_argument("--jobs", type=_count(1), help="parallel builds (>= 1; default: CPU count)")
    b.add_argument("--shader", help="one HLSL file of your own, no TOML: every target's output and a manifest in --out")
    b.add_argument("--entry", help="with --shader: the HLSL entry function (default: main)")
    b.add_argument("--stage", default="frag", help="with --shader: frag or vert (default: frag)")
    b.add_argument("--define", action="append", help="with --shader: NAME=VALUE (int, float, true/false; repeatable)")
    b.add_argument("--keep-going", action="store_true",
                   help="with --shader or a package: write what builds, keep each failing target's source and error "
                   "beside it, exit 4")
    b.set_defaults(fn=cmd_build)

    ini = sub.add_parser("init", help="write a documented shader package file (lutao.toml) and an example shader "
                         "into a folder, for `lutao build --src DIR --out BUILD`")
    ini.add_argument("dir", help="the package folder (created if missing)")
    ini.set_defaults(fn=cmd_init)

    d = sub.add_parser("doctor", help="check every external tool and runtime")
    d.set_defaults(fn=cmd_doctor)

    k = sub.add_parser("bake", help="bake the reflection LUT to an image file (the options of `lutgen bake`)",
                       description="Without -o the file goes to out/ under the repository.")
    lutgen_cli.add_bake_arguments(k)
    k.set_defaults(fn=cmd_bake)

    m = sub.add_parser("matrix", help="run the conformance matrix")
    m.add_argument("--quick", action="store_true", help="every target, algorithm, precision and format once")
    m.add_argument("--resume", action="store_true",
                   help="keep the cells already in results.jsonl; rerun crashed and timed-out ones (--retries)")
    m.add_argument("--retries", type=_count(0), default=1, help="reruns of a crash or timeout on --resume (default 1)")
    m.add_argument("--force", action="store_true", help="replace a finished run in --out (it moves to .prev)")
    m.add_argument("--shard", help="I/N: run the I-th of N balanced shares of the cells (merge with `lutao merge`)")
    m.add_argument("--out", help="the run's folder (default out/matrix; out/conformance for a shader of your own)")
    m.add_argument("--matrix", help="another matrix declaration (default: harness/matrix/matrix.toml)")
    m.add_argument("--jobs", type=_count(1), default=2, help="worker processes (>= 1)")
    m.add_argument("--timeout", type=_seconds, default=60.0, help="seconds per cell (> 0)")
    m.add_argument("--programs", help="generated shaders to test: a `lutao build --out` folder (default: the "
                   "repository's committed glsl_es/ and wgsl/)")
    m.add_argument("--expectations", help="known outcomes (default: harness/matrix/expectations.toml)")
    m.add_argument("--no-progress", action="store_true")
    own = m.add_argument_group("a shader of your own (conformance/: every target drawn here and judged)")
    own.add_argument("--shader", help="an HLSL file: built for every target it can reach, then drawn")
    own.add_argument("--entry", help="its entry point (default main)")
    own.add_argument("--stage", choices=("frag",), default="frag", help="only fragment shaders are drawn")
    own.add_argument("--define", action="append", metavar="K=V")
    own.add_argument("--target", action="append", metavar="T")
    own.add_argument("--precision", choices=("highp", "mediump"), default="highp",
                     help="mediump: also draw binary16-rounded builds and judge them with the mediump bars")
    own.add_argument("--src", help="a shader package (a folder with lutao.toml): every fragment shader x variant")
    own.add_argument("--input", action="append", metavar="NAME=IMAGE", help="the image for texture NAME")
    own.add_argument("--uniform", action="append", metavar="K=V[,V...]", help="a constant's value")
    own.add_argument("--sampler", action="append", metavar="NAME=FILTER[,WRAP]",
                     help="a sampler's state: linear|nearest, clamp|repeat (default linear,clamp)")
    own.add_argument("--size", metavar="WxH", help="the output's size (default: the first input image's)")
    own.add_argument("--expect", action="append", metavar="[SHADER.VARIANT=]IMAGE", help="a golden image")
    own.add_argument("--model", help="a NumPy model: a name registered under lutao.models, or module:function")
    own.add_argument("--runtime", action="append", metavar="R",
                     help="only these runtimes (gl, wgpu, webgl1, webgl2, webgpu; default: every one that runs a target)")
    for k in ("fail", "failpercent", "hardfail", "warn", "warnpercent"):
        own.add_argument(f"--{k}", type=float, help=f"idiff's {k} for --expect and --model (default: thresholds.toml)")
    m.set_defaults(fn=cmd_matrix)

    mg = sub.add_parser("merge", help="merge `lutao matrix --shard` folders into one run and report")
    mg.add_argument("folders", nargs="+", help="the shards' --out folders, every shard exactly once")
    mg.add_argument("--out", required=True, help="the merged run's folder")
    mg.add_argument("--force", action="store_true", help="replace a run already in --out")
    mg.add_argument("--expectations", help="known outcomes (default: harness/matrix/expectations.toml)")
    mg.set_defaults(fn=cmd_merge)

    sc = sub.add_parser("scenes", help="the minimal scenes")
    scs = sc.add_subparsers(dest="scenes_cmd", required=True)
    ex = scs.add_parser("export", help="every scene's inputs as files: DepthNormals PNG, depth and normals EXR, "
                        "camera and shader parameters JSON")
    ex.add_argument("--out", required=True)
    ex.add_argument("--scene", action="append", help="scene name (repeatable; default: all)")
    ex.add_argument("--resolution", default="96x96", help="WxH (default 96x96)")
    ex.set_defaults(fn=cmd_scenes_export)

    so = sub.add_parser("score", help="score an AO image against ground truth and the original on a scene")
    so.add_argument("image", help="AO in the first channel, 1 = unoccluded, top row first (as `scenes export` writes)")
    so.add_argument("--scene", required=True)
    so.add_argument("--resolution", help="WxH the image must have (default: the image's own)")
    so.add_argument("--json", action="store_true", help="one JSON object; `score` is the headline, lower is better")
    so.set_defaults(fn=cmd_score)

    bn = sub.add_parser("bench", help="frame time of each variant on each renderer against its accuracy")
    bn.add_argument("--quick", action="store_true", help="the main variants at 1920x1080 only")
    bn.add_argument("--out", default=str(REPO_ROOT / "out"))
    bn.set_defaults(fn=cmd_bench)

    xp = sub.add_parser("export", help="a self-contained bundle for an engine: webgl, webgpu, threejs, babylonjs, unity")
    xp.add_argument("--engine", required=True, help="webgl | webgpu | threejs | babylonjs | unity")
    xp.add_argument("--variant", help="the AO program, shader[.variant] (default: the most accurate one measured not "
                    "slower than the original in the browser, harness/export/choices.json); ssao_lut (the paper's), "
                    "ssao_lut.tiled, ssao_reflect, hbao.fast, ...")
    xp.add_argument("--lut-encoding", help="the LUT bake (default: the variant's first, variants.toml)")
    xp.add_argument("--out", required=True)
    xp.add_argument("--force", action="store_true", help="replace a non-empty folder that holds no bundle")
    xp.set_defaults(fn=cmd_export)

    pe = sub.add_parser("peers", help="three.js GTAOPass/SSAOPass, N8AO, Babylon.js SSAO2/SSAO beside lutao's bundles: "
                        "scored on every scene, timed in interleaved rounds, in headless Chromium")
    pe.add_argument("--quick", action="store_true", help="two scenes, two lutao variants")
    pe.add_argument("--out", default=str(REPO_ROOT / "out"))
    pe.set_defaults(fn=cmd_peers)

    co = sub.add_parser("cost", help="compile every program a phone runs with Mesa's Mali-400 (lima) and "
                        "Adreno 330 (ir3) compilers: instructions, fetches, loops, registers, spills")
    co.add_argument("--out", default=str(REPO_ROOT / "out" / "cost"))
    co.add_argument("--program", action="append", metavar="SHADER[.VARIANT]",
                    help="only these programs (repeatable), e.g. ssao_reflect, ssao_lut.s8")
    co.add_argument("--root", help="a `lutao build --out` folder instead of the committed outputs")
    co.set_defaults(fn=cmd_cost)

    st = sub.add_parser("stability", help="sweep the conditions under which methods break")
    st.add_argument("--quick", action="store_true")
    st.add_argument("--out", default=str(REPO_ROOT / "out"))
    st.set_defaults(fn=cmd_stability)

    rp = sub.add_parser("report", help="HTML + Markdown report from the matrix (and bench, stability) results")
    rp.add_argument("--out", default=str(REPO_ROOT / "out"), help="the run folder (holds matrix/results.jsonl)")
    rp.set_defaults(fn=cmd_report)

    r = sub.add_parser("run", help="the main job: build, bake, quick matrix, report")
    r.add_argument("--out", default=str(REPO_ROOT / "out"))
    r.set_defaults(fn=cmd_run)

    a = p.parse_args(argv)
    try:
        _resolve_paths(a)
        return a.fn(a)
    except LutaoError as e:
        # Only domain errors become a message; anything else is a bug and keeps its traceback.
        print(f"lutao {a.cmd}: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print(f"lutao {a.cmd}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
