"""`lutao`: a thin argparse layer over the library; every failure is one message and an exit code."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lutgen import cli as lutgen_cli

from .commands.bake import cmd_bake
from .commands.bench import cmd_bench, cmd_stability
from .commands.build import cmd_build, cmd_init
from .commands.cost import cmd_cost
from .commands.doctor import cmd_doctor
from .commands.export import cmd_export
from .commands.matrix import cmd_matrix, cmd_merge
from .commands.peers import cmd_peers
from .commands.report import cmd_report
from .commands.run import cmd_run
from .commands.scenes import cmd_scenes_export, cmd_score
from .errors import LutaoError
from .targets import TARGETS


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


def _bar(text: str) -> float:
    """An idiff bar (--fail, --warnpercent, ...): a finite number >= 0; NaN compares false with every
    difference, so a NaN bar would pass any image."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (0 <= v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return v


# Options that name files or folders: resolved against the folder the user ran lutao in, once, here,
# so every stage and worker process is given absolute paths.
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
    _check_folders(a)


# The folder options: --out is always a folder lutao writes; --root and --programs one it reads.
FOLDER_OPTIONS = {"out": "give a folder (created if missing)",
                  "root": "give the folder a `lutao build --out` wrote",
                  "programs": "give the folder a `lutao build --out` wrote"}


def _check_folders(a: argparse.Namespace) -> None:
    """A folder option that names a file or a broken link is refused by name before any work (not as
    "cannot write it (File exists)" or "manifest.json is missing" once the work is done)."""
    from .files import folder_problem
    for name, fix in FOLDER_OPTIONS.items():
        v = getattr(a, name, None)
        problem = folder_problem(v, f"--{name}", fix) if isinstance(v, str) else None
        if problem:
            raise LutaoError(problem)


class _Parser(argparse.ArgumentParser):
    """argparse, with the one case its message leaves a user stuck on: a value that starts with '-'."""

    def error(self, message: str):  # type: ignore[override]
        if message.endswith("expected one argument") and message.startswith("argument "):
            opt = message[len("argument "):].split(":")[0].split("/")[-1]
            message += (f" (a value that starts with '-' is read as an option: write it {opt}=VALUE)")
        super().error(message)


def main(argv: list[str] | None = None) -> int:
    p = _Parser(prog="lutao", description=__doc__)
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
    b.add_argument("--stage", choices=("frag", "vert"),
                   help="with --shader: frag or vert (default: what the entry point is: vert when it writes SV_Position)")
    b.add_argument("--define", action="append", help="with --shader: NAME=VALUE (int, float, true/false; repeatable)")
    b.add_argument("--keep-going", action="store_true",
                   help="write what builds (a package, --shader or lutao's catalog), keep each failing target's source and error "
                   "beside it, exit 4")
    b.add_argument("--check", action="store_true",
                   help="build into a temporary folder and compare with what --out holds (committed outputs): "
                   "exit 1 naming every file that differs, is missing or is stale; --out is not touched")
    b.set_defaults(fn=cmd_build)

    ini = sub.add_parser("init", help="write a documented shader package file (lutao.toml) and an example shader "
                         "into a folder, for `lutao build --src DIR --out BUILD`")
    ini.add_argument("dir", help="the package folder (created if missing)")
    ini.set_defaults(fn=cmd_init)

    d = sub.add_parser("doctor", help="check every external tool and runtime")
    d.set_defaults(fn=cmd_doctor)

    k = sub.add_parser("bake", help="bake the reflection LUT to an image file (the options of `lutgen bake`)",
                       description="Without -o the file goes to the current folder.")
    lutgen_cli.add_bake_arguments(k)
    k.set_defaults(fn=cmd_bake)

    m = sub.add_parser("matrix", help="run the conformance matrix")
    m.add_argument("--quick", action="store_true", help="every target, algorithm, precision and format once")
    m.add_argument("--resume", action="store_true",
                   help="keep the cells already in results.jsonl; rerun crashed and timed-out ones (--retries)")
    m.add_argument("--retries", type=_count(0), default=1, help="reruns of a crash or timeout on --resume (default 1)")
    m.add_argument("--force", action="store_true", help="replace a finished run in --out (lutao's own matrix moves it to .prev; a "
                   "conformance run of your shaders is replaced)")
    m.add_argument("--shard", help="I/N: run the I-th of N balanced shares of the cells, or with --src/--shader/--programs of "
                   "the shader variants (merge the --out folders with `lutao merge`)")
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
    own.add_argument("--stage", choices=("frag",), help="--shader draws a fragment entry point (with lutao's own vertex stage); a vertex + fragment "
                     "pair is drawn from a package (--src)")
    own.add_argument("--define", action="append", metavar="K=V")
    own.add_argument("--target", action="append", metavar="T")
    own.add_argument("--precision", choices=("highp", "mediump"), default="highp",
                     help="mediump: also draw binary16-rounded builds and judge them with the mediump bars")
    own.add_argument("--src", help="a shader package (a folder with lutao.toml): every fragment shader x variant")
    own.add_argument("--input", action="append", metavar="NAME=IMAGE",
                     help="the image for texture NAME; a TextureCube's six faces (+X,-X,+Y,-Y,+Z,-Z), a "
                     "Texture2DArray's layers or a Texture3D's slices comma-separated")
    own.add_argument("--uniform", action="append", metavar="K=V[,V...]", help="a constant's value")
    own.add_argument("--sampler", action="append", metavar="NAME=FILTER[,WRAP]",
                     help="a sampler's state: linear|nearest, clamp|repeat (default linear,clamp)")
    own.add_argument("--mesh", metavar="grid|quad|FILE.obj",
                     help="what a vertex + fragment pair of the build is drawn with (default: grid, 16x16 cells over "
                     "[-1,1]^2 with POSITION, TEXCOORD0, NORMAL, COLOR and TANGENT; an OBJ gives v, vt, vn)")
    own.add_argument("--size", metavar="WxH", help="the output's size (default: that of the first --input by name)")
    own.add_argument("--expect", action="append", metavar="[SHADER.VARIANT=]IMAGE", help="a golden image")
    own.add_argument("--model", help="a NumPy model: a name registered under lutao.models, or module:function")
    own.add_argument("--runtime", action="append", metavar="R",
                     help="only these runtimes (gl, wgpu, webgl1, webgl2, webgpu; default: every one that runs a target)")
    for k in ("fail", "failpercent", "hardfail", "warn", "warnpercent"):
        own.add_argument(f"--{k}", type=_bar, help=f"idiff's {k} for --expect and --model (default: thresholds.toml)")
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
    so.add_argument("image", help="AO in the first channel, 1 = unoccluded, top row first (as `scenes export` writes); "
                    "16 to 4096 pixels a side (score_cmd.MIN_SIDE, MAX_SIDE), else refused before any work")
    so.add_argument("--scene", required=True)
    so.add_argument("--resolution", help="WxH the image must have (default: the image's own)")
    so.add_argument("--json", action="store_true", help="one JSON object; `score` is the headline, lower is better")
    so.set_defaults(fn=cmd_score)

    bn = sub.add_parser("bench", help="frame time of each variant on each renderer against its accuracy")
    bn.add_argument("--quick", action="store_true", help="the main variants at 1920x1080 only")
    bn.add_argument("--out", default="out")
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
    pe.add_argument("--out", default="out")
    pe.set_defaults(fn=cmd_peers)

    co = sub.add_parser("cost", help="compile every program a phone runs with Mesa's Mali-400 (lima) and "
                        "Adreno 330 (ir3) compilers: instructions, fetches, loops, registers, spills")
    co.add_argument("--out", default="out/cost")
    co.add_argument("--program", action="append", metavar="SHADER[.VARIANT]",
                    help="only these programs (repeatable), e.g. ssao_reflect, ssao_lut.s8")
    co.add_argument("--root", help="a `lutao build --out` folder instead of the committed outputs, or a build of "
                    "your own shaders (`lutao build --shader/--src --out DIR`)")
    co.set_defaults(fn=cmd_cost)

    st = sub.add_parser("stability", help="sweep the conditions under which methods break")
    st.add_argument("--quick", action="store_true")
    st.add_argument("--out", default="out")
    st.set_defaults(fn=cmd_stability)

    rp = sub.add_parser("report", help="HTML + Markdown report from the matrix (and bench, stability) results")
    rp.add_argument("--out", default="out", help="the run folder (holds matrix/results.jsonl)")
    rp.set_defaults(fn=cmd_report)

    r = sub.add_parser("run", help="the main job: build, bake, quick matrix, report")
    r.add_argument("--out", default="out")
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
