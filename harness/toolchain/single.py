"""`lutao build --shader FILE.hlsl --entry NAME`: any HLSL file through the same toolchain, no TOML.

Every target the shader can legally reach is written under --out with a manifest whose reflection is
read from the generated programs themselves (reflect_text.py): the names a driver reports. With
--keep-going a target that fails leaves its error, and its generated source where there is one,
beside the outputs, and the others are still written; without it one failure writes nothing."""

from __future__ import annotations

import hashlib
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from .. import languages, targets, tools
from ..errors import CompileError, LutaoError
from ..files import atomic_write
from . import front, precision, reflect_text, spirv, validate
from .back import backend_for
from .build import tools_for
from .proc import run
from .reflection import spirv_reflect
from .variants import Shader

MANIFEST_VERSION = 1


@dataclass
class Result:
    written: list[Path] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)      # target -> the error
    stages: dict[str, dict] = field(default_factory=dict)       # file -> reflection


def _reflect(text: str, target: targets.Target, shader: Shader, spv: Path, what: str) -> dict:
    if target.language == "wgsl":
        r = reflect_text.wgsl(text, shader.stage)
    else:
        r = reflect_text.glsl(text, shader.stage)
        r["entry_point"] = "main"     # GLSL's entry point is always main; HLSL's name is `hlsl_entry`
        r["incompatibilities"] = reflect_text.incompatibilities(target.language, r)
        _combined_origins(r["samplers"], module := spirv_reflect(spv, what))
        for b in r["uniform_blocks"]:
            _block_layout(b, module, target)
        _matrix_orders(r["uniforms"], module, target)
        return r
    module = spirv_reflect(spv, what)
    names = {b["name"] for b in r["bindings"]}
    for b in r["bindings"]:
        if b["kind"] == "uniform_buffer" and "members" in b:
            _block_layout(b, module, target)
        if b["kind"] in ("texture", "sampler"):
            b["hlsl"] = hlsl_name(b["name"], names)
    return r


def matrix_order(target: targets.Target, row_major: bool) -> str:
    """How a target's code reads a matrix uniform, as what the uploaded columns are: `rows` (the
    HLSL matrix row after row) or `columns` (column after column). glslang makes each HLSL row a
    SPIR-V column and marks the member RowMajor (HLSL's default column_major packing), ColMajor
    under `row_major`. naga follows the decoration's memory order; SPIRV-Cross's ES 3.00 reads a
    struct member as the SPIR-V matrix itself, its ES 1.00 swaps the product for a RowMajor one
    (no transpose() there). Measured with a non-symmetric matrix: tests/test_hlsl_uniforms.py."""
    if target.translator == "spirv-cross" and target.language == "es300":
        return "rows"
    return "columns" if row_major else "rows"


def _matrix_orders(uniforms: list[dict], module: dict, target: targets.Target) -> None:
    """Each matrix uniform of a GL struct with the order its upload takes (matrix_order)."""
    members = {m["name"]: m for t in module.get("types", {}).values() for m in t.get("members", [])}
    for u in uniforms:
        if u["type"].startswith("mat") and u["member"] in members:
            u["matrix_order"] = matrix_order(target, bool(members[u["member"]].get("row_major")))


def _block_layout(block: dict, module: dict, target: targets.Target) -> None:
    """Each member's byte offset (and an array's stride) and the block's size, from the emitted
    module's own layout (what the runtime's buffer must hold): the module's block whose members are
    these. The size is rounded up to 16: a WGSL uniform struct's size is a multiple of its alignment
    and GL's block data size a multiple of a vec4, which the SPIR-V block's end (28 for
    `float3 + float`) is not; wgpu refuses a binding smaller than the struct."""
    def hlsl(name: str, members: dict) -> str:
        # naga renames a member that ends in a digit (`Mix2` -> `Mix2_`), keeping it apart from its own
        # numbered names; the HLSL name is what a user sets.
        base = name.rsplit(".", 1)[-1]
        return base if base in members or not base.endswith("_") else base[:-1]

    for ubo in module.get("ubos", []):
        members = {m["name"]: m for m in module["types"][ubo["type"]].get("members", [])}
        if {hlsl(m["name"], members) for m in block["members"]} <= set(members):
            block["size"] = -(-ubo["block_size"] // 16) * 16
            for m in block["members"]:
                src = members[hlsl(m["name"], members)]
                if src["name"] != m["name"].rsplit(".", 1)[-1]:
                    m["member"] = src["name"]
                m["offset"] = src["offset"]
                if "array_stride" in src:
                    m["stride"] = src["array_stride"]
                if "matrix_stride" in src:
                    m["matrix_stride"] = src["matrix_stride"]
                    m["matrix_order"] = matrix_order(target, bool(src.get("row_major")))
            return


def hlsl_name(name: str, names: set[str]) -> str:
    """The HLSL name of a texture or sampler: lutao's naga path splits an HLSL `sampler2D X` (one
    combined image-sampler in SPIR-V) into X_image and X_sampler, and both are X."""
    for own, other in (("_image", "_sampler"), ("_sampler", "_image")):
        if name.endswith(own) and name[: -len(own)] + other in names:
            return name[: -len(own)]
    return name


def _combined_origins(samplers: list[dict], module: dict) -> None:
    """Which HLSL texture and sampler each GLSL sampler is: SPIRV-Cross names a combined pair
    `SPIRV_Cross_Combined<texture><sampler>`, from the module's separate images and samplers; naga
    names one by its texture's binding, `_group_<set>_binding_<binding>_<stage>` (its sampler is not
    in the name); a sampler2D declared as such keeps its own name for both."""
    images, smps = module.get("separate_images", []), module.get("separate_samplers", [])
    pairs: dict[str, tuple[str, str | None]] = {
        f"SPIRV_Cross_Combined{i['name']}{s['name']}": (i["name"], s["name"]) for i in images for s in smps}
    # Texture2D.Load has no sampler: SPIRV-Cross pairs the image with a dummy of its own.
    pairs.update({f"SPIRV_Cross_Combined{i['name']}SPIRV_Cross_DummySampler": (i["name"], None) for i in images})
    names = {i["name"] for i in images} | {s["name"] for s in smps}
    for i in images:
        for st in ("fs", "vs"):
            pairs[f"_group_{i.get('set', 0)}_binding_{i.get('binding', 0)}_{st}"] = (hlsl_name(i["name"], names), None)
    for smp in samplers:
        smp["texture"], smp["sampler"] = pairs.get(smp["name"], (smp["name"], smp["name"]))


def _one(shader: Shader, vname: str, t: str, base: Path, tmp: Path) -> tuple[str, str, dict]:
    """(file name, text, reflection) of one target; raises CompileError with what failed."""
    v = shader.variants[vname]
    target = targets.get(t)
    what = f"{shader.path} ({shader.entry}, {vname}, {t})"
    backend = backend_for(target)
    spv = tmp / f"{t}.spv"
    backend.prepare(base, spv, v, what)
    name = Path(target.output_name(shader.name, vname, shader.stage)).name
    staged = tmp / t / name
    staged.parent.mkdir(exist_ok=True)
    text = backend.translate(spv, shader, v, staged, what)
    staged.write_text(text)     # staged: the validators read it here
    try:
        checks = validate.validate(staged, target)
    except CompileError as e:
        raise _Failed(str(e), name, text) from None
    policy = v.meta.get("precision", "highp")
    refl = _reflect(text, target, shader, spv, what) | {
        "file": name, "target": t, "language": target.language, "stage": shader.stage, "hlsl_entry": shader.entry,
        "source": shader.source, "shader": shader.name, "variant": vname, "defines": v.defines,
        "precision_policy": policy, "sha256": hashlib.sha256(text.encode()).hexdigest(),
        # What the translators lowered themselves (min16float, a default statement): the conformance
        # run fails any lowered declaration of the file beyond these (harness/toolchain/precision.py).
        "lowered_precision": precision.record(text, target.language, policy, shader.stage),
        "validated_by": sorted({c.validator for c in checks if not getattr(c, "skipped", None)})}
    if "vertex" in v.meta:
        refl["vertex_shader"] = v.meta["vertex"]      # the pair it is drawn with (driver_check.pairs)
    return name, text, refl


class _Failed(Exception):
    def __init__(self, message: str, name: str | None = None, text: str | None = None):
        super().__init__(message)
        self.name, self.text = name, text


def _refusal(t: str, used: str, invalid: str | None) -> str | None:
    """lutao's sentence for what target `t` cannot take of the front end's module, or None."""
    target = targets.get(t)
    language = languages.get(target.language)
    refused = language.refusals(used, target.translator)
    if not refused and invalid:
        # Every translator reads the module through spirv-opt, which refuses it in its own words;
        # what the user can do is the same for every target.
        refused = [f"glslang wrote SPIR-V that spirv-val rejects ({invalid}), so no translator can take it to "
                   f"{language.title}: rewrite that part of the HLSL (glslang's limit, not the target's)"]
    return refused[0] if refused else None


def build_single(shaders: dict[str, Shader], out: Path, keep_going: bool = False,
                 package: str | None = None) -> Result:
    """Every variant of every shader for each of its targets, into `out`, with one manifest per
    output folder. `package`: the lutao.toml the shaders came from (None: `--shader`)."""
    jobs = [(s, vn) for s in shaders.values() for vn in s.variants]
    tool_names = {n for s, vn in jobs for t in s.variants[vn].targets for n in tools_for(targets.get(t))}
    versions = tools.versions(tuple(sorted(tool_names)))
    res = Result()
    files: dict[str, str] = {}
    folders: set[str] = set()
    with tempfile.TemporaryDirectory(prefix="lutao-single-") as tmp:
        for shader, vname in jobs:
            v = shader.variants[vname]
            tmpd = Path(tmp) / f"{shader.name}.{vname}"
            tmpd.mkdir()
            base = tmpd / "base.spv"
            front.compile_hlsl(shader, v, base)          # the front end failing fails every target
            used = spirv.disassemble(base, f"{shader.path} ({shader.entry}, {vname})")
            invalid = front_invalid(base, f"{shader.path} ({shader.entry}, {vname})")
            for t in v.targets:
                folder = targets.get(t).folder
                folders.add(folder)
                key = t if package is None else f"{shader.name}.{vname}.{t}"
                try:
                    # What the target's language cannot express is refused in lutao's words first.
                    refused = _refusal(t, used, invalid)
                    if refused:
                        raise CompileError(f"{shader.path} ({shader.entry}, {vname}, {t}): {refused}")
                    name, text, refl = _one(shader, vname, t, base, tmpd)
                except (_Failed, CompileError) as e:
                    # The error names the staged file; the user has it under --out, where it is kept.
                    res.failures[key] = str(e).replace(str(tmpd / t), str(out / folder)).replace(str(tmpd), str(out))
                    if not keep_going:
                        continue
                    stem = Path(targets.get(t).output_name(shader.name, vname, shader.stage)).name
                    files[f"{folder}/{stem}.error.txt"] = res.failures[key] + "\n"
                    if isinstance(e, _Failed) and e.text is not None:
                        files[f"{folder}/{stem}.failed"] = e.text
                    continue
                if f"{folder}/{name}" in files:
                    raise LutaoError(f"{shader.path}: two outputs would be {out / folder / name}; rename a shader or variant")
                files[f"{folder}/{name}"] = text
                res.stages[f"{folder}/{name}"] = refl
    if res.failures and not keep_going:
        raise CompileError("build failed; nothing was written (--keep-going writes what builds):\n" +
                           "\n".join(f"{t}: {msg}" for t, msg in res.failures.items()))
    for folder in sorted(folders):
        mine = {k.split("/", 1)[1]: r for k, r in res.stages.items() if k.startswith(folder + "/")}
        failed = {k: summary(m) for k, m in res.failures.items() if targets.get(k.rsplit(".", 1)[-1]).folder == folder}
        head: dict = ({"generator": "lutao build --shader", "source": str(jobs[0][0].path), "entry": jobs[0][0].entry,
                       "stage": jobs[0][0].stage} if package is None else
                      {"generator": "lutao build --src", "package": package})
        files[f"{folder}/manifest.json"] = json.dumps(
            {"manifest_version": MANIFEST_VERSION, **head, "tools": versions, "stages": mine, "failed": failed},
            indent=1, sort_keys=True) + "\n"
    for rel, text in sorted(files.items()):
        res.written.append(atomic_write(out / rel, text))
    return res


def front_invalid(spv: Path, what: str) -> str | None:
    """spirv-val's first complaint about the front end's module, or None: glslang writes invalid
    SPIR-V for a few HLSL constructs (a bool output, an AppendStructuredBuffer's counter, an atomic
    on a uint buffer with an int value), which every translator's spirv-opt step then refuses."""
    try:
        run("spirv-val", [str(spv)], what=what)
    except CompileError as e:
        lines = [ln.strip() for ln in str(e).splitlines()[1:] if ln.strip()]
        return lines[0].removeprefix("error: ").split(": ", 1)[-1] if lines else "invalid"
    return None


def summary(message: str) -> str:
    """The line of a tool's error that says what is wrong (glslang's first ERROR), else the first."""
    lines = message.splitlines()
    return next((ln.strip() for ln in lines if "ERROR" in ln or "error:" in ln), lines[0] if lines else "")[:300]


def check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise LutaoError(f"--out {out} is a file; give a folder")
