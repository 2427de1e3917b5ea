"""A shader package: several HLSL files of the user's own, each with its entry point, stage and
variants (defines of any value), a precision policy, and optionally pipelines and a contract, in one
schema-checked file `lutao.toml` (`lutao init DIR` writes a documented one). `lutao build --src DIR`
reads that file and nothing of lutao's own catalog or contract."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from .. import targets, tomlfile
from ..errors import LutaoError
from . import front
from .variants import Shader, Variant, check_define_values, check_utf8_source

FILE = "lutao.toml"

TEMPLATE = '''# A lutao shader package (`lutao build --src {dir} --out BUILD` builds it; schema:
# schema/package.schema.json in lutao). Every key below is one the schema knows; others are refused.

[package]
name = "{name}"
doc = "what these shaders are"
# highp: the shaders as written. mediump: every float operation marked RelaxedPrecision (glslang
# --relax-float-ops), as a GLES2 / Mali-400 device computes: SPIRV-Cross (es100, es300) then writes
# the temporaries it makes as mediump, but an expression it inlines keeps its operands' highp, and
# naga (es300-naga, WGSL) ignores the mark. Declare min16float in the HLSL for mediump storage.
precision = "highp"
# Which of lutao's targets to build (default: all): es100 (GLES2/WebGL 1), es300 (GLES3/WebGL 2, by
# SPIRV-Cross), es300-naga (the same by naga), wgsl (WebGPU), wgsl-unroll (loops unrolled).
# targets = ["es300", "wgsl"]

# One [[shader]] per entry point. `source` is relative to this folder; includes are searched here.
[[shader]]
name = "example"
source = "example.hlsl"
entry = "PSMain"          # the HLSL function
stage = "frag"            # frag or vert
# A fragment shader drawn with the vertex shader of another file names it (a VSMain/PSMain pair of
# one file needs nothing): vertex = "my_vs". Each file's loose globals stay its own $Global.
# Variants: the same source under other defines (int, float or bool values). `default` is built
# when no variant is given.
[shader.variants]
default = {{ defines = {{}} }}
# bright = {{ defines = {{ EXPOSURE = 1.5, HIGH_QUALITY = true }}, doc = "brighter" }}
'''

EXAMPLE = '''// The package's example shader: replace it with yours.
Texture2D Source;
SamplerState LinearClamp;
cbuffer Params { float Exposure; };
float4 PSMain(float4 pos : SV_Position, float2 uv : TEXCOORD0) : SV_Target
{
    return float4(Source.Sample(LinearClamp, uv).rgb * exp2(Exposure), 1.0);
}
'''


def init(folder: Path) -> list[Path]:
    """A documented package file (and an example shader when the folder has none) in `folder`."""
    from ..files import atomic_write
    if (folder / FILE).exists():
        raise LutaoError(f"{folder / FILE} already exists; edit it, or init another folder")
    if folder.exists() and not folder.is_dir():
        raise LutaoError(f"{folder} is a file; give a folder")
    own = sorted(folder.glob("*.hlsl"))
    text = TEMPLATE.format(dir=folder, name=folder.name or "shaders")
    if own:
        # The folder's own shaders instead of the example, each with the entry point it seems to have.
        text = text[:text.index("\n[[shader]]\n") + 1] + "".join(_entry_for(p) for p in own)
    written = [atomic_write(folder / FILE, text)]
    if not own:
        written.append(atomic_write(folder / "example.hlsl", EXAMPLE))
    return written


def _entry_for(path: Path) -> str:
    """A [[shader]] table for each entry point the file seems to have (a VSMain/PSMain pair is two,
    built as one program: driver_check.pairs links them)."""
    from .front import entry_points
    text = path.read_text(errors="replace")
    found = entry_points(text) or [("main", "frag")]
    stem = re.sub(r"\W", "_", path.stem)
    note = "" if entry_points(text) else "  # no entry point found: name it"
    return "".join(
        f'[[shader]]\nname = "{stem if len(found) == 1 else f"{stem}_{entry.lower()}"}"\nsource = "{path.name}"\n'
        f'entry = "{entry}"{note}\nstage = "{stage}"\n[shader.variants]\ndefault = {{ defines = {{}} }}\n\n'
        for entry, stage in found)


def catalog_files(folder: Path) -> tuple[Path, Path | None] | None:
    """(variant table, contract or None) of a package in lutao's catalog form (hlsl_src's), else None."""
    path = folder / FILE
    pkg = tomlfile.load(path, "package")["package"]
    if "catalog" not in pkg:
        return None
    files = [folder / pkg["catalog"], folder / pkg["contract"] if "contract" in pkg else None]
    for key, f in zip(("catalog", "contract"), files, strict=True):
        if f is not None and not f.is_file():
            raise LutaoError(f"{path}: its {key} {f.name} is not in {folder}")
    return files[0], files[1]  # type: ignore[return-value]


def load(folder: Path) -> tuple[dict[str, Shader], dict]:
    """The package's shaders (foreign: their own names and entry points) and its whole table."""
    path = folder / FILE
    data = tomlfile.load(path, "package")
    pkg = data["package"]
    if "catalog" in pkg:
        raise LutaoError(f"{path}: a package in lutao's catalog form ({pkg['catalog']}) is built by `lutao build "
                         f"--src {folder}`; `lutao matrix --src` takes [[shader]] packages (lutao's own programs run "
                         "with `lutao matrix`)")
    default_targets = tuple(pkg.get("targets", targets.TARGETS))
    shaders: dict[str, Shader] = {}
    for s in data["shader"]:
        if s["name"] in shaders:
            raise LutaoError(f"{path}: two [[shader]] entries are called {s['name']!r}")
        if not (folder / s["source"]).is_file():
            raise LutaoError(f"{path}: shader {s['name']}'s source {s['source']} is not in {folder}")
        check_utf8_source(folder / s["source"], f"{path}: shader {s['name']}'s source ")
        # A wrong entry point is bad input, said before anything is built (as --entry's).
        front.check_entry(folder / s["source"], s["entry"],
                          f"name the HLSL function with `entry` of shader {s['name']} in {path}")
        names = tuple(s.get("targets", default_targets))
        variants = {}
        for vname, v in (s.get("variants") or {"default": {}}).items():
            variants[vname] = Variant(s["name"], vname, dict(v.get("defines", {})), names, doc=v.get("doc", ""),
                                      meta={"foreign": True, "package": True, "entry": s["entry"],
                                            "precision": pkg.get("precision", "highp"),
                                            **({"vertex": s["vertex"]} if "vertex" in s else {})}, root=folder)
            check_define_values(variants[vname].defines, f"{path}: variant {s['name']}.{vname}")
        if "default" not in variants:
            raise LutaoError(f"{path}: shader {s['name']} has no `default` variant")
        shaders[s["name"]] = Shader(s["name"], s["source"], s["stage"], {}, variants, folder, s["entry"], True)
    for vs in [x for x in shaders.values() if x.stage == "vert"]:
        if any(fs.stage == "frag" and fs.source == vs.source for fs in shaders.values()):
            # A VSMain/PSMain pair of one file: each stage is compiled alone, so its bindings are
            # numbered alone (the vertex stage's cbuffer at 0 where the fragment stage has its
            # texture: WebGPU makes no pipeline). Its blocks become its own, as a two-file pair's.
            shaders[vs.name] = _own_blocks(vs)
    for s in data["shader"]:
        # A fragment shader names the vertex shader of another file it is drawn with.
        if "vertex" in s:
            vs = shaders.get(s["vertex"])
            if s["stage"] != "frag" or vs is None or vs.stage != "vert":
                raise LutaoError(f"{path}: shader {s['name']}'s vertex = {s['vertex']!r}: "
                                 + ("only a stage = \"frag\" shader names its vertex shader" if s["stage"] != "frag"
                                    else f"give the name of a [[shader]] with stage = \"vert\" (the package's: "
                                    f"{', '.join(n for n, x in shaders.items() if x.stage == 'vert') or 'none'})"))
            # Its blocks become its own (spirv.separate_stage_blocks): two files, two $Globals.
            shaders[vs.name] = _own_blocks(vs)
    return shaders, data


def _own_blocks(vs: Shader) -> Shader:
    """A pair's vertex stage whose uniform blocks are its own (`_vs` names, bindings from 16:
    spirv.separate_stage_blocks), filled with the same named values as the fragment stage's."""
    return dataclasses.replace(vs, variants={
        n: dataclasses.replace(v, meta=v.meta | {"paired_vertex": True}) for n, v in vs.variants.items()})


def only_targets(shaders: dict[str, Shader], names: list[str]) -> dict[str, Shader]:
    """The package restricted to `--target`s (each a known target; shaders that list none of them drop)."""
    for t in names:
        targets.get(t)
    out = {}
    for s in shaders.values():
        vs = {n: dataclasses.replace(v, targets=tuple(t for t in v.targets if t in names)) for n, v in s.variants.items()}
        if any(v.targets for v in vs.values()):
            out[s.name] = dataclasses.replace(s, variants=vs)
    if not out:
        raise LutaoError(f"no shader of the package is built for {', '.join(names)}")
    return out


def only_variants(shaders: dict[str, Shader], names: list[str], path: Path) -> dict[str, Shader]:
    """The package restricted to `--variant`s: a shader name, or shader.variant."""
    out: dict[str, Shader] = {}
    for n in names:
        sname, _, vname = n.partition(".")
        if sname not in shaders or (vname and vname not in shaders[sname].variants):
            known = ", ".join(f"{s.name}.{v}" for s in shaders.values() for v in s.variants)
            raise LutaoError(f"--variant {n}: {path} has no such shader or variant (it has {known})")
        s = out.get(sname, dataclasses.replace(shaders[sname], variants={}))
        s.variants.update({vname: shaders[sname].variants[vname]} if vname else shaders[sname].variants)
        out[sname] = s
    return out


def mediump_twins(shaders: dict[str, Shader]) -> dict[str, Shader]:
    """For each fragment variant under the mediump policy, the same variant rounded to binary16 at
    every relaxed operation (spirv.quantize_relaxed): what a fp16 GPU computes, drawn on a desktop
    driver that ignores mediump. Only on the targets that carry the emulation (not unrolled ones)."""
    out = {}
    for s in shaders.values():
        if s.stage != "frag":
            continue
        vs = {n: dataclasses.replace(v, fp16emu=True, targets=tuple(t for t in v.targets if not targets.get(t).unroll))
              for n, v in s.variants.items() if v.meta.get("precision") == "mediump"}
        vs = {n: v for n, v in vs.items() if v.targets}
        if vs:
            out[s.name] = dataclasses.replace(s, variants=vs)
    return out
