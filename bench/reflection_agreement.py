"""Issue #30 (b): does the emitted program's own reflection (toolchain/reflect_emitted.py, what a
user's build records, read into a StageReflection by reflection.from_emitted) say what lutao's
catalog manifests say (the back ends' `reflect`, lutao's conventions), for every catalog program?

Compiles the catalog (no cache, nothing written), reflects each emitted program both ways and
compares them field by field with the committed manifest's stage: uniform names, HLSL members,
types, offsets, array and matrix layout, the block's name, binding and size, the loose struct,
textures (name, HLSL name, unit/binding, sampler binding, group) and the interface variables.

    .venv/bin/python bench/reflection_agreement.py [--json out.json] [--variant NAME ...]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness import targets  # noqa: E402
from harness.toolchain import package, pipeline, reflect_emitted  # noqa: E402
from harness.toolchain.back.naga import NagaGlslBackend, WgslBackend  # noqa: E402
from harness.toolchain.back.spirvcross import SpirvCrossBackend  # noqa: E402
from harness.toolchain.jobs import jobs_of  # noqa: E402
from harness.toolchain.reflection import StageReflection, Unrepresentable, from_emitted, read_manifest  # noqa: E402
from harness.toolchain.variants import HLSL_DIR, load, select  # noqa: E402

EMITTED: dict[tuple[str, str], dict] = {}


def _record(cls) -> None:
    own = cls.reflect

    def reflect(self, spv, text, shader, variant, file, what):
        r = own(self, spv, text, shader, variant, file, what)
        e = reflect_emitted.reflect(text, self.target, shader, spv, what)
        e.setdefault("entry_point", "main")
        EMITTED[(self.target.name, file)] = e | {
            "file": file, "shader": shader.name, "variant": variant.name, "target": self.target.name,
            "language": self.target.language, "stage": shader.stage, "defines": variant.defines}
        return r
    cls.reflect = reflect


def glsl_spelling(type_: str) -> str:
    """A WGSL type as GLSL (and SPIRV-Cross's reflection) spells it: f32 -> float, vec4<f32> -> vec4,
    vec2<i32> -> ivec2, mat4x4<f32> -> mat4; anything else as it is."""
    scalar = {"f32": "float", "i32": "int", "u32": "uint", "bool": "bool"}
    if type_ in scalar:
        return scalar[type_]
    m = re.fullmatch(r"vec([234])(?:<(f32|i32|u32|bool)>|([fiu]))", type_)
    if m:
        kind = m.group(2) or {"f": "f32", "i": "i32", "u": "u32"}[m.group(3)]
        return {"f32": "", "i32": "i", "u32": "u", "bool": "b"}[kind] + f"vec{m.group(1)}"
    m = re.fullmatch(r"mat([234])x([234])(?:<f32>|f)", type_)
    if m:
        return f"mat{m.group(1)}" if m.group(1) == m.group(2) else f"mat{m.group(1)}x{m.group(2)}"
    return type_


def _uniforms(s: StageReflection, meaning: bool) -> dict[str, tuple]:
    spell = glsl_spelling if meaning else (lambda t: t)
    return {u.member: (u.name, spell(u.type), u.offset, u.count, u.stride, u.matrix_order, u.matrix_stride)
            for u in s.uniforms}


def compare(cat: StageReflection, em: StageReflection, meaning: bool = False) -> list[str]:
    """Which fields differ, each as `field: catalog != emitted` (empty: they agree). `meaning`: not
    what only spelling or an unread field tells apart -- a WGSL type spelt as GLSL spells it, a WGSL
    uniform buffer's name (bound by its binding alone), a GL stage's SPIR-V bindings and group
    (naga's ES 3.00: GL binds a block by its point, a sampler by its unit)."""
    out = []
    wgsl = targets.get(cat.target).lang.family == "wgsl"
    fields = ["uniform_block", "uniform_block_binding", "uniform_block_size", "uniform_struct"]
    if meaning:
        fields.remove("uniform_block_binding" if not wgsl else "uniform_block")
        if not wgsl:
            cat = dataclasses.replace(cat, textures=[dataclasses.replace(t, group=None, sampler_binding=None)
                                                     for t in cat.textures])
    for f in fields:
        if getattr(cat, f) != getattr(em, f):
            out.append(f"{f}: {getattr(cat, f)!r} != {getattr(em, f)!r}")
    cu, eu = _uniforms(cat, meaning), _uniforms(em, meaning)
    if set(cu) != set(eu):
        out.append(f"uniform set: only catalog {sorted(set(cu) - set(eu))}, only emitted {sorted(set(eu) - set(cu))}")
    names = ("name", "type", "offset", "count", "stride", "matrix_order", "matrix_stride")
    for m in sorted(set(cu) & set(eu)):
        for k, a, b in zip(names, cu[m], eu[m], strict=True):
            if a != b:
                out.append(f"uniform.{k}: {m}: {a!r} != {b!r}")
    ct = sorted((t.hlsl_name, t.name, t.unit, t.group) for t in cat.textures)
    et = sorted((t.hlsl_name, t.name, t.unit, t.group) for t in em.textures)
    if ct != et:
        out.append(f"textures: {ct} != {et}")
    samplers = dict(em.meta.get("samplers", {}))     # type: ignore[arg-type]
    for t in cat.textures:
        if t.sampler_binding is not None and samplers.get(t.hlsl_name) != t.sampler_binding:
            out.append(f"sampler_binding: {t.hlsl_name}: {t.sampler_binding} != {samplers.get(t.hlsl_name)}")
    for f in ("inputs", "outputs"):
        a = sorted((i.name, i.location, i.type) for i in getattr(cat, f))
        b = sorted((i.name, i.location, i.type) for i in getattr(em, f))
        if a != b:
            out.append(f"{f}: {a} != {b}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write every disagreement here")
    ap.add_argument("--variant", action="append", help="only these variants (as lutao build --variant)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--meaning", action="store_true", help="compare meanings, not spellings (compare's `meaning`)")
    a = ap.parse_args()
    for cls in (SpirvCrossBackend, WgslBackend, NagaGlslBackend):
        _record(cls)
    catalog_file, _ = package.catalog_files(HLSL_DIR)
    shaders = load(catalog_file)
    compiled = pipeline.run(jobs_of(shaders, select(shaders, a.variant, None)), use_cache=False, workers=a.jobs)
    committed: dict[tuple[str, str], StageReflection] = {}
    for folder in targets.folders():
        for name, st in read_manifest(ROOT / folder / "manifest.json").stages.items():
            committed[(st.target, name)] = st
    rows: dict[str, list[str]] = {}
    by_field: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    stages = collections.Counter()
    for (target, file), e in sorted(EMITTED.items()):
        stages[target] += 1
        try:
            diff = compare(committed[(target, file)], from_emitted(e), a.meaning)
        except Unrepresentable as err:
            diff = [f"unrepresentable: {err}"]
        rows[f"{target}/{file}"] = diff
        for d in diff:
            by_field[target][d.split(":", 1)[0]] += 1
    for f in compiled.failures:
        print(f"failed: {f.job.key}: {f.message.splitlines()[0]}")
    print(f"{'target':12} {'stages':>6} {'agree':>6}  disagreements (field: stages)")
    for t in sorted(stages):
        agree = sum(1 for k, d in rows.items() if k.startswith(t + "/") and not d)
        print(f"{t:12} {stages[t]:6} {agree:6}  " + ", ".join(f"{k}: {n}" for k, n in by_field[t].most_common()))
    seen: set[str] = set()
    for k, d in rows.items():
        for x in d:
            kind = f"{k.split('/')[0]} {x.split(':', 1)[0]}"
            if kind not in seen:
                seen.add(kind)
                print(f"  e.g. {k}: {x[:300]}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
