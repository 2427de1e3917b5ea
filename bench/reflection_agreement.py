"""Issue #30 (b): does the emitted program's own reflection (toolchain/reflect_emitted.py, what a
user's build records, read into a StageReflection by reflection.from_emitted) say what lutao's
catalog manifests say (lutao's conventions, the back ends' own `reflect` until issue #30 (b) made
the catalog's stages of the emitted reflection: reflection.catalog_stage), for every catalog program?

Compiles the catalog (no cache, nothing written), takes each emitted program's reflection as the
build makes it, and compares it (as a user's entry reads: from_emitted) field by field with the
committed manifest's stage: uniform names, HLSL members,
types, offsets, array and matrix layout, the block's name, binding and size, the loose struct,
textures (name, HLSL name, unit/binding, sampler binding, group) and the interface variables.

    .venv/bin/python bench/reflection_agreement.py [--json out.json] [--variant NAME ...]

Two tables: as written, and by meaning (compare's `meaning`: what only spelling or an unread
field tells apart left out).
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness import targets  # noqa: E402
from harness.toolchain import package, pipeline, reflection  # noqa: E402
from harness.toolchain.jobs import jobs_of  # noqa: E402
from harness.toolchain.reflection import (  # noqa: E402
    StageReflection,
    Unrepresentable,
    from_emitted,
    glsl_spelling,
    read_manifest,
)
from harness.toolchain.variants import HLSL_DIR, load, select  # noqa: E402

EMITTED: dict[tuple[str, str], dict] = {}
BUILT: dict[tuple[str, str], StageReflection] = {}


def _record() -> None:
    """Keep each catalog stage's emitted reflection (and the stage the build makes of it)."""
    own = reflection.catalog_stage

    def catalog_stage(entry, module, textures, meta, fp16emu):
        st = own(entry, module, textures, meta, fp16emu)
        EMITTED[(entry["target"], entry["file"])] = entry
        BUILT[(entry["target"], entry["file"])] = st
        return st
    reflection.catalog_stage = catalog_stage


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


def _table(committed: dict[tuple[str, str], StageReflection], meaning: bool) -> dict[str, list[str]]:
    """Print one table (stages per target, how many agree, the stages each field tells apart) and
    one example of each disagreement; return every stage's disagreements."""
    rows: dict[str, list[str]] = {}
    by_field: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    stages: collections.Counter = collections.Counter()
    for (target, file), e in sorted(EMITTED.items()):
        if (target, file) not in committed:
            continue       # built now, not in the manifests on disk (a variant added since)
        stages[target] += 1
        try:
            diff = compare(committed[(target, file)], from_emitted(e), meaning)
        except Unrepresentable as err:
            diff = [f"unrepresentable: {err}"]
        rows[f"{target}/{file}"] = diff
        for field in {d.split(":", 1)[0] for d in diff}:
            by_field[target][field] += 1
    print(f"\n{'by meaning' if meaning else 'as written'}:\n{'target':12} {'stages':>6} {'agree':>6}  "
          "disagreements (field: stages)")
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
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write every disagreement here")
    ap.add_argument("--variant", action="append", help="only these variants (as lutao build --variant)")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    _record()
    catalog_file, _ = package.catalog_files(HLSL_DIR)
    shaders = load(catalog_file)
    compiled = pipeline.run(jobs_of(shaders, select(shaders, a.variant, None)), use_cache=False, workers=a.jobs)
    committed: dict[tuple[str, str], StageReflection] = {}
    for folder in targets.folders():
        for name, st in read_manifest(ROOT / folder / "manifest.json").stages.items():
            committed[(st.target, name)] = st
    for f in compiled.failures:
        print(f"failed: {f.job.key}: {f.message.splitlines()[0]}")
    every = {}
    for meaning in (False, True):
        rows = _table(committed, meaning)
        every["by meaning" if meaning else "as written"] = rows
    # What the build writes (catalog_stage: the emitted reflection and the catalog's facts) is the
    # committed stage itself.
    same = sum(1 for k, st in BUILT.items() if k in committed and
               {**st.to_json(), "sha256": ""} == {**committed[k].to_json(), "sha256": ""})
    print(f"\ncatalog_stage (what lutao build writes): {same} of {sum(1 for k in BUILT if k in committed)} "
          "stages equal to the committed manifests'")
    if a.json:
        Path(a.json).write_text(json.dumps(every, indent=1, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
