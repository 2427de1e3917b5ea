"""`lutao cost`: every generated program a phone would run, compiled by the phone GPU's own Mesa
compiler (lima for the Note 2's Mali-400, ir3 --gpu 330 for the Note 3's Adreno 330); one cost.json
row per (program, target, compiler), the full disassembly kept beside it."""

from __future__ import annotations

import json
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


def compile_one(phone: Phone, target: str, shader: str, variant: str, root: Path = assets.ROOT) -> compilers.Compiled:
    frag = programs.stage_path(root, shader, variant, target, "frag")
    if phone.compiler == "lima":
        return compilers.lima(frag)
    vert = programs.stage_path(root, "fullscreen", "default", target, "vert")
    return compilers.ir3(vert, frag, phone.gpu_id)


def _check_files(root: Path) -> None:
    """Every program the manifests list is a file: a missing one is a broken build, not a finding
    about a phone's compiler, so the run is refused before any compile."""
    for phone in phones():
        for target in phone.targets:
            for shader, variant in [*phone_programs(target, root), ("fullscreen", "default")]:
                path = programs.stage_path(root, shader, variant, target, "frag" if shader != "fullscreen" else "vert")
                if not path.is_file():
                    what = "a folder" if path.is_dir() else "missing"
                    raise LutaoError(f"{path}: listed in {path.parent / 'manifest.json'} but {what}; rebuild the "
                                     f"folder with `lutao build --out {root}`")


def run(out: Path, root: Path = assets.ROOT, only: set[str] | None = None) -> list[dict]:
    """Rows for every phone, target and program; `only` limits it to these `shader.variant` names."""
    rows: list[dict] = []
    _check_files(root)
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)
    for phone in phones():
        for target in phone.targets:
            for shader, variant in phone_programs(target, root):
                name = f"{shader}.{variant}" if variant != "default" else shader
                if only is not None and name not in only and f"{shader}.{variant}" not in only:
                    continue
                row = {"variant": name, "shader": shader, "shader_variant": variant, "target": target,
                       "phone": phone.name, "device": phone.device, "gpu": phone.gpu, "gpu_id": phone.gpu_id}
                try:
                    c = compile_one(phone, target, shader, variant, root)
                except CompileError as e:
                    # A program this GPU's compiler cannot take is a finding, not the end of the run.
                    rows.append(row | {"compiler": phone.compiler, "error": str(e)})
                    continue
                rel = Path("disasm") / f"{phone.compiler}{'-' + phone.gpu_id if phone.gpu_id else ''}" / \
                    f"{name}.{target}.txt"
                cmdline = " ".join([Path(c.command[0]).name, *c.command[1:]])
                atomic_write(out / rel, f"$ {cmdline}\n{c.stdout}\n--- stderr ---\n{c.stderr}")
                rows.append(row | {**c.cost.row(), "disassembly": str(rel)})
    if not rows:
        raise LutaoError(f"no program matched {sorted(only or [])}; names are shader.variant as in "
                         "hlsl_src/variants.toml (ssao_lut, ssao_lut.s8, ...)")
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
