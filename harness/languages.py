"""The registry of output languages: what each one can express, so that lutao refuses a shader a
target cannot take in its own words ("GLSL ES 1.00 has no 3D textures") before a translator speaks
in its own ("'sampler3D' : Reserved word").

A target (targets.py) names its language; a language record says which texture kinds it has and
what a shader that needs another must do. Read from the SPIR-V the front end wrote, so it sees
exactly the textures the shader uses after preprocessing, whatever the HLSL spelled."""

from __future__ import annotations

import re
from dataclasses import dataclass

# SPIR-V OpTypeImage (Dim, Arrayed, MS) -> the HLSL type a user wrote.
KINDS = {("2D", "0", "0"): "Texture2D", ("2D", "1", "0"): "Texture2DArray", ("Cube", "0", "0"): "TextureCube",
         ("Cube", "1", "0"): "TextureCubeArray", ("3D", "0", "0"): "Texture3D", ("2D", "0", "1"): "Texture2DMS",
         ("2D", "1", "1"): "Texture2DMSArray", ("1D", "0", "0"): "Texture1D", ("1D", "1", "0"): "Texture1DArray",
         ("Buffer", "0", "0"): "Buffer"}


@dataclass(frozen=True)
class Language:
    name: str
    title: str
    textures: frozenset[str]          # the HLSL texture kinds it can sample
    integer_textures: bool            # Texture2D<int4>, <uint4>
    texture_note: str                 # what a shader needing another kind can do
    texel_fetch: bool = True          # Texture2D.Load / texelFetch
    lacks: frozenset[str] = frozenset()   # FEATURES it cannot express

    def refusals(self, spirv_text: str) -> list[str]:
        """One sentence per feature the module uses that this language cannot express: texture
        kinds, texel fetches, and the FEATURES it lacks."""
        out = []
        if not self.texel_fetch and re.search(r"= OpImageFetch ", spirv_text):
            out.append(f"{self.title} has no texel fetch (an HLSL Texture.Load or operator[]); {self.texture_note}")
        for name in sorted(self.lacks):
            hlsl, uses = FEATURES[name]
            if uses(spirv_text):
                out.append(f"{self.title} has no {name} ({hlsl}); {self.texture_note}")
        for name, kind, integer in textures_of(spirv_text):
            if kind not in self.textures:
                out.append(f"{self.title} has no {kind} ({name} is one); {self.texture_note}")
            elif integer and not self.integer_textures:
                out.append(f"{self.title} has no integer textures ({name} is a {kind} of integers); "
                           f"{self.texture_note}")
        return out


# Features some languages lack, as the front end's SPIR-V shows them: (the HLSL that asks for it,
# whether a disassembly uses it). Measured on glslang's own HLSL tests (bench/hlsl_corpus.py), where
# these were the translators' commonest refusals.
def _colour_outputs(text: str) -> bool:
    outs = set(re.findall(r"^\s*(%[\w.\-]+) = OpVariable %[\w.\-]+ Output", text, re.M))
    return bool(re.search(r"OpEntryPoint Fragment ", text)) and any(
        v in outs and int(loc) > 0 for v, loc in re.findall(r"OpDecorate (%[\w.\-]+) Location (\d+)", text))


FEATURES = {
    "flat (nointerpolation) inputs": ("a `nointerpolation` input, or an integer one",
                                      lambda t: re.search(r"OpDecorate %[\w.\-]+ Flat$", t, re.M) is not None),
    "clip or cull distances": ("SV_ClipDistance / SV_CullDistance",
                               lambda t: re.search(r"BuiltIn (?:Clip|Cull)Distance", t) is not None),
    "more than one colour output": ("SV_Target1 and above", _colour_outputs),
    "storage buffers": ("a StructuredBuffer, RWStructuredBuffer or ByteAddressBuffer",
                        lambda t: re.search(r"OpDecorate %[\w.\-]+ BufferBlock$|OpTypePointer StorageBuffer ", t, re.M)
                        is not None),
}

LANGUAGES: dict[str, Language] = {lang.name: lang for lang in (
    Language("es100", "GLSL ES 1.00 (GLES2, WebGL 1)", frozenset({"Texture2D", "TextureCube"}), False,
             "build it for es300 and wgsl only (`--target`, or a package's `targets`), or give ES 1.00 a 2D atlas",
             texel_fetch=False, lacks=frozenset(FEATURES)),
    Language("es300", "GLSL ES 3.00 (GLES3, WebGL 2)",
             frozenset({"Texture2D", "TextureCube", "Texture3D", "Texture2DArray"}), True,
             "GLES 3.1/3.2 features are not targeted: build it for the wgsl targets only",
             lacks=frozenset({"clip or cull distances", "storage buffers"})),
    Language("wgsl", "WGSL (WebGPU)",
             frozenset({"Texture2D", "TextureCube", "Texture3D", "Texture2DArray", "TextureCubeArray",
                        "Texture2DMS", "Texture1D"}), True,
             "WebGPU cannot express it: build the shader for the GLSL targets only, or rewrite that part",
             lacks=frozenset({"clip or cull distances"})),
)}


def get(name: str) -> Language:
    from .errors import CompileError
    try:
        return LANGUAGES[name]
    except KeyError:
        # A build failure of the target that names it, not of the whole run.
        raise CompileError(f"no backend for language {name!r}: lutao writes {', '.join(LANGUAGES)} "
                         "(a new language needs a Language record here and a back end in toolchain/back/)") from None


def textures_of(text: str) -> list[tuple[str, str, bool]]:
    """(variable name, HLSL kind, integer-valued) of every image variable in a module's disassembly."""
    names = dict(re.findall(r'OpName (%[\w.\-]+) "([^"]*)"', text))
    scalar = {m.group(1): m.group(2) for m in re.finditer(r"^\s*(%[\w.\-]+) = (OpTypeFloat|OpTypeInt)\b", text, re.M)}
    images = {}
    for m in re.finditer(r"^\s*(%[\w.\-]+) = OpTypeImage (%[\w.\-]+) (\w+) \d+ (\d+) (\d+) (\d+)", text, re.M):
        tid, sampled, dim, arrayed, ms = m.group(1), m.group(2), m.group(3), m.group(4), m.group(5)
        images[tid] = (KINDS.get((dim, arrayed, ms), f"a {dim} image"), scalar.get(sampled) == "OpTypeInt")
    for m in re.finditer(r"^\s*(%[\w.\-]+) = OpTypeSampledImage (%[\w.\-]+)", text, re.M):
        if m.group(2) in images:
            images[m.group(1)] = images[m.group(2)]
    ptrs = {m.group(1): images[m.group(2)] for m in re.finditer(
        r"^\s*(%[\w.\-]+) = OpTypePointer UniformConstant (%[\w.\-]+)", text, re.M) if m.group(2) in images}
    out = []
    for m in re.finditer(r"^\s*(%[\w.\-]+) = OpVariable (%[\w.\-]+) UniformConstant", text, re.M):
        if m.group(2) in ptrs:
            kind, integer = ptrs[m.group(2)]
            out.append((names.get(m.group(1), m.group(1)), kind, integer))
    return out


def kind_of(glsl_or_wgsl_type: str) -> str:
    """The HLSL texture kind of a sampler type as GLSL ES or WGSL declares it."""
    t = glsl_or_wgsl_type.strip()
    for pat, kind in ((r"[iu]?sampler2DArray(Shadow)?|texture_(depth_)?2d_array\b.*", "Texture2DArray"),
                      (r"[iu]?sampler2D(Shadow)?|texture_(depth_)?2d\b.*", "Texture2D"),
                      (r"[iu]?samplerCube(Shadow)?|texture_(depth_)?cube\b.*", "TextureCube"),
                      (r"[iu]?sampler3D|texture_3d\b.*", "Texture3D")):
        if re.fullmatch(pat, t):
            return kind
    return t
