"""`lutao cost`: every generated program a phone would run, compiled by the phone GPU's own Mesa
compiler (lima for the Note 2's Mali-400, ir3 --gpu 330 for the Note 3's Adreno 330); one cost.json
row per (program, target, compiler), the full disassembly kept beside it."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .. import assets, programs
from ..errors import CompileError, LutaoError, writing
from ..files import atomic_write
from . import compilers
from .model import Phone, phones

FILE = "cost.json"


def phone_programs(target: str, root: Path = assets.ROOT) -> list[tuple[str, str]]:
    """(shader, variant) of every fragment program built for `target`, without the harness's fp16
    emulation (a stand-in for a mediump GPU, not work a phone does)."""
    return sorted((s.shader, s.variant) for s in programs.stages(target, root).values()
                  if s.target == target and s.stage == "frag" and not s.fp16emu)


@dataclass(frozen=True)
class Entry:
    """One fragment program a phone runs, and the vertex stage it is linked with (ir3 links both)."""
    shader: str
    variant: str
    target: str
    frag: Path
    vert: Path | None            # None: lutao's full-screen vertex stage, written for `inputs`
    inputs: tuple = ()           # the fragment stage's varyings (a user's build)

    @property
    def name(self) -> str:
        return f"{self.shader}.{self.variant}" if self.variant != "default" else self.shader


def user_build(root: Path) -> bool:
    """Whether `root` is a build of the user's own shaders (`lutao build --shader/--src`)."""
    from ..toolchain.reflection import read_manifest
    path = root / "glsl_es" / "manifest.json"
    return path.is_file() and read_manifest(path).user


def entries(target: str, root: Path = assets.ROOT) -> list[Entry]:
    """Every fragment program of `target` under `root`: lutao's catalog (with its fullscreen vertex
    stage), or a user's build (a pair with its own vertex stage, a pass alone with lutao's)."""
    if not user_build(root):
        vert = programs.stage_path(root, "fullscreen", "default", target, "vert")
        return [Entry(sh, v, target, programs.stage_path(root, sh, v, target, "frag"), vert)
                for sh, v in phone_programs(target, root)]
    from ..toolchain import driver_check
    from ..toolchain.reflection import read_manifest
    stages = read_manifest(root / "glsl_es" / "manifest.json").entries
    out = []
    for f, st in sorted(stages.items()):
        if st.get("stage") != "frag" or st.get("target") != target:
            continue
        vname = driver_check.pair_of(st, stages)
        out.append(Entry(st["shader"], st["variant"], target, root / "glsl_es" / f,
                         root / "glsl_es" / vname if vname is not None else None, tuple(st.get("inputs", []))))
    return out


def compile_one(phone: Phone, e: Entry, scratch: Path) -> compilers.Compiled:
    if phone.compiler == "lima":
        return compilers.lima(e.frag)
    vert = e.vert
    if vert is None:
        # A user's pass alone: linked with the vertex stage lutao draws it with (its varyings' uv).
        from ..conformance.programs import gl_vertex
        from ..targets import get
        vert = scratch / f"{e.name}.{e.target}.vert"
        atomic_write(vert, gl_vertex(get(e.target).language, [dict(i) for i in e.inputs], e.frag))
    return compilers.ir3(vert, e.frag, phone.gpu_id)


def _check_files(root: Path) -> list[tuple[Phone, Entry]]:
    """Every program the manifests list is a file: a missing one is a broken build, not a finding
    about a phone's compiler, so the run is refused before any compile."""
    work = []
    for phone in phones():
        for target in phone.targets:
            for e in entries(target, root):
                for path in (e.frag, e.vert):
                    if path is not None and not path.is_file():
                        what = "a folder" if path.is_dir() else "missing"
                        raise LutaoError(f"{path}: listed in {path.parent / 'manifest.json'} but {what}; rebuild the "
                                         f"folder with `lutao build --out {root}`")
                work.append((phone, e))
    return work


def run(out: Path, root: Path = assets.ROOT, only: set[str] | None = None) -> list[dict]:
    """Rows for every phone, target and program; `only` limits it to these `shader.variant` names.
    `root` is lutao's catalog (the default), a `lutao build --out` of it, or a build of the user's
    own shaders (`lutao build --shader/--src`)."""
    import tempfile
    rows: list[dict] = []
    work = _check_files(root)
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="lutao-cost-") as scratch:
        for phone, e in work:
            if only is not None and e.name not in only and f"{e.shader}.{e.variant}" not in only:
                continue
            row = {"variant": e.name, "shader": e.shader, "shader_variant": e.variant, "target": e.target,
                   "phone": phone.name, "device": phone.device, "gpu": phone.gpu, "gpu_id": phone.gpu_id}
            try:
                c = compile_one(phone, e, Path(scratch))
            except CompileError as err:
                # A program this GPU's compiler cannot take is a finding, not the end of the run.
                rows.append(row | {"compiler": phone.compiler, "error": str(err)})
                continue
            rel = Path("disasm") / f"{phone.compiler}{'-' + phone.gpu_id if phone.gpu_id else ''}" / \
                f"{e.name}.{e.target}.txt"
            cmdline = " ".join([Path(c.command[0]).name, *c.command[1:]])
            atomic_write(out / rel, f"$ {cmdline}\n{c.stdout}\n--- stderr ---\n{c.stderr}")
            rows.append(row | {**c.cost.row(), "disassembly": str(rel)})
    if not rows:
        raise LutaoError(f"no program matched {sorted(only or [])}; names are shader.variant as in "
                         "hlsl_src/variants.toml (ssao_lut, ssao_lut.s8, ...) or your package's")
    atomic_write(out / FILE, json.dumps({"compilers": compilers.build_info(), "rows": rows}, indent=1) + "\n")
    atomic_write(out / "cost.md", table(rows) + "\n")
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| program | target | compiler (GPU) | instructions | texture fetches (dependent) | loops (trips) | "
             "registers | spills:fills | dynamic instructions | dynamic fetches |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['variant']} | {r['target']} | {r['compiler']} ({r['gpu']}) | does not compile: "
                         f"{r['error'].split(': ', 1)[-1]} | | | | | | |")
            continue
        trips = f" ({', '.join(map(str, r['trip_counts']))})" if r["trip_counts"] else ""
        dyn = "n/a: " + r["note"] if r["dynamic_instructions"] is None else str(r["dynamic_instructions"])
        lines.append(f"| {r['variant']} | {r['target']} | {r['compiler']} ({r['gpu']}) | {r['instructions']} | "
                     f"{r['texture_fetches']} ({r['dependent_fetches']}) | {r['loops']}{trips} | {r['registers']} | "
                     f"{r['spills']}:{r['fills']} | {dyn} | {r['dynamic_texture_fetches']} |")
    return "\n".join(lines)


def load(out: Path) -> list[dict]:
    p = out / FILE
    if not p.is_file():
        return []
    try:
        return json.loads(p.read_text())["rows"]
    except (ValueError, KeyError) as e:
        raise LutaoError(f"{p}: not a `lutao cost` result ({e}); run `lutao cost --out {out}` again") from None
