"""The registry of output languages: what each one can express, so that lutao refuses a shader a
target cannot take in its own words ("GLSL ES 1.00 has no 3D textures") before a translator speaks
in its own ("'sampler3D' : Reserved word").

A target (targets.py) names its language; a language record says which texture kinds it has and
what a shader that needs another must do. Read from the SPIR-V the front end wrote, so it sees
exactly the textures the shader uses after preprocessing, whatever the HLSL spelled."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field

# SPIR-V OpTypeImage (Dim, Arrayed, MS) -> the HLSL type a user wrote.
KINDS = {("2D", "0", "0"): "Texture2D", ("2D", "1", "0"): "Texture2DArray", ("Cube", "0", "0"): "TextureCube",
         ("Cube", "1", "0"): "TextureCubeArray", ("3D", "0", "0"): "Texture3D", ("2D", "0", "1"): "Texture2DMS",
         ("2D", "1", "1"): "Texture2DMSArray", ("1D", "0", "0"): "Texture1D", ("1D", "1", "0"): "Texture1DArray",
         ("Buffer", "0", "0"): "Buffer"}


@dataclass(frozen=True)
class Feature:
    """Something a shader can ask for that some target cannot give: the HLSL that asks for it, and
    whether a module's disassembly (the front end's SPIR-V) uses it. One rule each, read by every
    target: a Language lists the features it lacks, a translator the ones it cannot carry."""
    hlsl: str
    uses: Callable[[str], bool]
    # Per language, what it has instead that lutao does not target (an extension, a later version).
    why_not: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Limit:
    """A feature the target's language has but a translator cannot carry there (its own limit, not
    the language's): the sentence names the translator, and what to do instead."""
    translator: str       # targets.Target.translator
    languages: frozenset[str]
    feature: str          # a FEATURES key
    why: str              # what the translator does with it
    advice: str
    # Where the translator trips on less than the feature's use (naga on a declaration alone).
    uses: Callable[[str], bool] | None = None
    # False where the language has no such feature but a translator can drop it soundly (a hint).
    has: bool = True


@dataclass(frozen=True)
class Language:
    name: str
    title: str
    textures: frozenset[str]          # the HLSL texture kinds it can sample
    integer_textures: bool            # Texture2D<int4>, <uint4>
    texture_note: str                 # what else a shader needing another kind can do (after build_instead)
    texel_fetch: bool = True          # Texture2D.Load / texelFetch
    lacks: frozenset[str] = frozenset()   # FEATURES it cannot express
    # How its programs are read and run. `glsl`: reflected from GLSL declarations (reflect_text.glsl),
    # validated by glslang, linked by a GL driver, its uniforms set by name or std140 offset; `wgsl`:
    # reflected from WGSL bindings (reflect_text.wgsl), validated by naga (and tint where present),
    # bind groups built by wgpu, its uniforms written into buffers at the reflected offsets.
    family: str = "glsl"
    version: int | None = None        # the GLSL `#version` (100: attribute/varying, no layout locations)
    # GLSL ES 1.00's Appendix A limits (loops with constant bounds, indexing by loop index), which
    # glslang checks under a config of its own; and the GLES2 fragment rule that highp is optional.
    appendix_a: bool = False
    optional_fragment_highp: bool = False

    @property
    def validator_tools(self) -> tuple[str, ...]:
        """The tools that validate its programs (the build needs them for any target of it)."""
        return ("naga",) if self.family == "wgsl" else ("glslangValidator",)

    def refusals(self, spirv_text: str, translator: str | None = None) -> list[str]:
        """One sentence per feature the module uses that this language cannot express (texture
        kinds, texel fetches, the FEATURES it lacks), then those the target's translator cannot
        carry into it (LIMITS)."""
        out = []
        if not self.texel_fetch and re.search(r"= OpImageFetch ", spirv_text):
            out.append(f"{self.title} has no texel fetch (an HLSL Texture.Load or operator[]); "
                       + build_instead(targets_where(lambda lang: lang.texel_fetch), "sample it at the texel's centre"))
        for name in sorted(self.lacks):
            feature = FEATURES[name]
            if feature.uses(spirv_text):
                out.append(f"{self.title} has no {name} ({feature.hlsl}){feature.why_not.get(self.name, '')}; "
                           + build_instead(_elsewhere(name, spirv_text), "rewrite that part"))
        for name, kind, integer in textures_of(spirv_text):
            if kind not in self.textures:
                out.append(f"{self.title} has no {kind} ({name} is one); "
                           + build_instead(targets_where(lambda lang, k=kind: k in lang.textures), self.texture_note))
            elif integer and not self.integer_textures:
                out.append(f"{self.title} has no integer textures ({name} is a {kind} of integers); "
                           + build_instead(targets_where(lambda lang, k=kind: k in lang.textures and lang.integer_textures),
                                           self.texture_note))
        for lim in LIMITS:
            if (lim.translator == translator and self.name in lim.languages
                    and not (lim.feature in self.lacks and FEATURES[lim.feature].uses(spirv_text))
                    and (lim.uses or FEATURES[lim.feature].uses)(spirv_text)):
                # Where the language lacks the feature but the shader does not use it (an SV_Coverage
                # output never written), the translator still trips on its declaration.
                has = ", which has it" if lim.feature not in self.lacks and lim.has else ""
                out.append(f"{TRANSLATORS.get(translator, translator)} cannot carry {lim.feature} "
                           f"({FEATURES[lim.feature].hlsl}) into {self.title}{has}: {lim.why} "
                           f"(the translator's limit, not the language's); {lim.advice}, or "
                           + build_instead(_elsewhere(lim.feature, spirv_text)))
        return out


def build_instead(names: list[str], otherwise: str | None = None) -> str:
    """The one phrase of every refusal that says which of lutao's targets (targets.TARGETS, by name)
    to build instead, and how; `otherwise`, what else the user can do. No target: rewrite it."""
    if not names:
        return "no target lutao writes can take it: rewrite that part without it"
    return (f"build it for {', '.join(names)} only (`--target`, or a package's `targets`)"
            + (f", or {otherwise}" if otherwise else ""))


def targets_where(has: Callable[[Language], bool]) -> list[str]:
    """The names of lutao's targets whose language `has` what a refused shader needs."""
    from . import targets
    return [t.name for t in targets.TARGETS.values() if t.language in LANGUAGES and has(LANGUAGES[t.language])]


def _elsewhere(name: str, spirv_text: str) -> list[str]:
    """The targets whose language has the feature and whose translator carries it there."""
    from . import targets
    # A target whose translator trips on any of the shader's features is no way out either (an
    # array of separate textures is SPIRV-Cross's limit where it is naga's binding array).
    return [t.name for t in targets.TARGETS.values()
            if t.language in LANGUAGES and name not in LANGUAGES[t.language].lacks and not any(
                lim.translator == t.translator and t.language in lim.languages and lim.feature not in
                LANGUAGES[t.language].lacks and (lim.uses or FEATURES[lim.feature].uses)(spirv_text) for lim in LIMITS)]


# The detectors read the front end's SPIR-V disassembly (what the shader uses after preprocessing,
# whatever the HLSL spelled). Measured on glslang's own HLSL tests (bench/hlsl_corpus.py): each is
# one of the translators' refusals there, said in lutao's words.
_ID = r"%[\w.\-]+"


def _defs(text: str) -> dict[str, tuple[str, str]]:
    """Each result id: (its opcode, the rest of its line)."""
    return {m.group(1): (m.group(2), m.group(3)) for m in re.finditer(
        rf"^[ \t]*({_ID}) = (Op\w+)[ \t]*(.*)$", text, re.M)}     # [ \t]: never across a line


def _builtin(text: str, builtin: str, used: bool = True) -> bool:
    """A variable decorated with the builtin; with used, one the code loads or stores (SPIRV-Cross
    drops an HLSL output parameter that is never written)."""
    ids = re.findall(rf"OpDecorate ({_ID}) BuiltIn {builtin}$", text, re.M)
    return any(not used or re.search(rf"^\s*(?:%[\w.\-]+ = )?Op(?:Load|Store|AccessChain|InBoundsAccessChain) "
                                     rf"(?:%[\w.\-]+ )?{re.escape(i)}\b", text, re.M) for i in ids)


def _coverage_output(text: str) -> bool:
    """An SV_Coverage output, written or not (naga reads an input one)."""
    outs = set(re.findall(rf"^\s*({_ID}) = OpVariable {_ID} Output", text, re.M))
    return any(i in outs for i in re.findall(rf"OpDecorate ({_ID}) BuiltIn SampleMask$", text, re.M))


def _colour_outputs(text: str) -> bool:
    outs = set(re.findall(rf"^\s*({_ID}) = OpVariable {_ID} Output", text, re.M))
    return bool(re.search(r"OpEntryPoint Fragment ", text)) and any(
        v in outs and int(loc) > 0 for v, loc in re.findall(rf"OpDecorate ({_ID}) Location (\d+)", text))


def _cbuffer_bools(text: str) -> bool:
    """HLSL `bool`s in a cbuffer and no other uint: glslang stores each as a 32-bit uint member,
    loaded from the block and only ever compared with 0 (`OpINotEqual`), never computed with."""
    defs = _defs(text)
    uints = {i for i, (op, rest) in defs.items() if op == "OpTypeInt" and rest.split()[1:2] == ["0"]}
    uints |= {i for i, (op, rest) in defs.items() if op == "OpTypeVector" and rest.split()[0] in uints}
    ptrs = {i for i, (op, rest) in defs.items() if op == "OpTypePointer" and rest.split()[1:2] and rest.split()[1] in uints}
    if any(defs[i][1].split()[0] != "Uniform" for i in ptrs):
        return False
    loads = set()
    for i, (op, rest) in defs.items():
        args = rest.split()
        if op == "OpLoad" and args and args[0] in uints:
            loads.add(i)
        elif args and args[0] in uints and op not in ("OpConstant", "OpConstantComposite", "OpTypeVector", "OpTypeStruct"):
            return False
    uses = [(op, rest.split()[1:]) for op, rest in defs.values()]
    return bool(loads) and all(op == "OpINotEqual" for op, args in uses if set(args) & loads)


def _unsigned(text: str) -> bool:
    """A uint value the shader computes with or stores (a constant alone is glslang's own index; a
    cbuffer's bool, stored as a uint, is said as a bool)."""
    if _cbuffer_bools(text):
        return False
    defs = _defs(text)
    uints = {i for i, (op, rest) in defs.items() if op == "OpTypeInt" and rest.split()[1:2] == ["0"]}
    uints |= {i for i, (op, rest) in defs.items() if op == "OpTypeVector" and rest.split()[0] in uints}
    for op, rest in defs.values():
        if op in ("OpConstant", "OpConstantComposite", "OpTypeInt", "OpTypeVector", "OpTypeArray",
                  "OpTypeRuntimeArray", "OpTypeImage"):
            continue
        args = rest.split()
        if op in ("OpTypeStruct", "OpTypePointer") and set(args) & uints:
            return True
        if args and args[0] in uints:
            return True
    return False


def _resource_arrays(text: str, kinds: tuple[str, ...]) -> bool:
    """An array of (kinds: images, samplers, blocks) bound as one variable: a binding array."""
    defs = _defs(text)
    blocks = set(re.findall(rf"OpDecorate ({_ID}) (?:Block|BufferBlock)$", text, re.M))

    def kind(tid: str) -> str:
        op, _ = defs.get(tid, ("", ""))
        if op in ("OpTypeImage", "OpTypeSampledImage"):
            return "image"
        if op == "OpTypeSampler":
            return "sampler"
        return "block" if tid in blocks else ""
    arrays = {i for i, (op, rest) in defs.items() if op in ("OpTypeArray", "OpTypeRuntimeArray")
              and kind(rest.split()[0]) in kinds}
    return any(op == "OpTypePointer" and rest.split()[1] in arrays for op, rest in defs.values())


def _dynamic_sampler_index(text: str) -> bool:
    """An array of textures indexed by a value that is not a constant (GLSL ES 3.00 allows only
    constant integral expressions there)."""
    defs = _defs(text)
    arrays = {i for i, (op, rest) in defs.items() if op == "OpTypeArray"
              and defs.get(rest.split()[0], ("",))[0] in ("OpTypeImage", "OpTypeSampledImage", "OpTypeSampler")}
    ptrs = {i for i, (op, rest) in defs.items() if op == "OpTypePointer" and rest.split()[1] in arrays}
    variables = {i for i, (op, rest) in defs.items() if op == "OpVariable" and rest.split()[0] in ptrs}
    for op, rest in defs.values():
        args = rest.split()
        if op in ("OpAccessChain", "OpInBoundsAccessChain") and len(args) > 2 and args[1] in variables:
            if defs.get(args[2], ("",))[0] not in ("OpConstant", "OpSpecConstant"):
                return True
    return False


def _arrays_of_arrays(text: str, in_block: bool = False) -> bool:
    """An array whose elements are arrays; with in_block, one that a uniform block's member is."""
    defs = _defs(text)
    arrays = {i for i, (op, _) in defs.items() if op in ("OpTypeArray", "OpTypeRuntimeArray")}
    nested = {i for i, (op, rest) in defs.items() if op in ("OpTypeArray", "OpTypeRuntimeArray")
              and rest.split()[0] in arrays}
    if not in_block:
        return bool(nested)
    blocks = set(re.findall(rf"OpDecorate ({_ID}) Block$", text, re.M))
    return any(set(defs[b][1].split()) & nested for b in blocks if b in defs)


def _nested_runtime_arrays(text: str) -> bool:
    """An unsized array whose element holds another (WGSL allows one only as a buffer's last member)."""
    defs = _defs(text)
    runtime = {i for i, (op, _) in defs.items() if op == "OpTypeRuntimeArray"}
    holders = runtime | {i for i, (op, rest) in defs.items() if op == "OpTypeStruct" and set(rest.split()) & runtime}
    return any(i in runtime and rest.split()[0] in holders for i, (op, rest) in defs.items())


def _non_square(text: str, uniform_only: bool = False) -> bool:
    """A matrix whose column count differs from its column size (float4x2); with uniform_only, one
    that a struct member with a MatrixStride holds (a cbuffer's)."""
    defs = _defs(text)
    vec = {i: int(rest.split()[1]) for i, (op, rest) in defs.items() if op == "OpTypeVector"}
    mats = {i for i, (op, rest) in defs.items() if op == "OpTypeMatrix"
            and vec.get(rest.split()[0]) not in (None, int(rest.split()[1]))}
    if not uniform_only:
        return bool(mats)
    return any(m in mats for m, _ in _strided_matrices(text, defs))


def _strided_matrices(text: str, defs: dict[str, tuple[str, str]]) -> list[tuple[str, int]]:
    """(matrix type, MatrixStride) of each struct member with a MatrixStride (a cbuffer's matrix)."""
    out = []
    for st, n, stride in re.findall(rf"OpMemberDecorate ({_ID}) (\d+) MatrixStride (\d+)", text):
        if defs.get(st, ("", ""))[0] == "OpTypeStruct" and int(n) < len(defs[st][1].split()):
            out.append((_unarray(defs, defs[st][1].split()[int(n)]), int(stride)))
    return out


def _unarray(defs: dict[str, tuple[str, str]], tid: str) -> str:
    while defs.get(tid, ("",))[0] in ("OpTypeArray", "OpTypeRuntimeArray"):
        tid = defs[tid][1].split()[0]
    return tid


def _read_write_wide(text: str) -> bool:
    """An RWTexture the shader both reads and writes whose format is not one of WebGPU's read_write
    formats (r32float, r32sint, r32uint): `tex[c] += 1` on an RWTexture2D<float4>."""
    wide = set(re.findall(rf"^[ \t]*({_ID}) = OpTypeImage {_ID} \w+ \d+ \d+ \d+ 2 (?!R32f$|R32i$|R32ui$)\w+$", text, re.M))
    ptrs = {p for p, t in re.findall(rf"^[ \t]*({_ID}) = OpTypePointer UniformConstant ({_ID})$", text, re.M) if t in wide}
    variables = {v for v, p in re.findall(rf"^[ \t]*({_ID}) = OpVariable ({_ID}) UniformConstant$", text, re.M) if p in ptrs}
    loaded = {x: v for x, v in re.findall(rf"^[ \t]*({_ID}) = OpLoad {_ID} ({_ID})$", text, re.M) if v in variables}
    read = {loaded[x] for x in re.findall(rf"= OpImageRead {_ID} ({_ID}) ", text) if x in loaded}
    written = {loaded[x] for x in re.findall(rf"OpImageWrite ({_ID}) ", text) if x in loaded}
    return bool(read & written)


def _colour_output_types(text: str) -> set[str]:
    """The kinds of a fragment shader's user colour outputs that it writes: 'int' (an integer one),
    'narrow' (a float with fewer than 4 components), 'float4'."""
    if not re.search(r"OpEntryPoint Fragment ", text):
        return set()
    defs = _defs(text)
    builtins = set(re.findall(rf"OpDecorate ({_ID}) BuiltIn ", text))
    out = set()
    for v, (op, rest) in defs.items():
        a = rest.split()
        if op != "OpVariable" or len(a) < 2 or a[1] != "Output" or v in builtins:
            continue
        # An output never written is dropped by SPIRV-Cross (`int main() { S t; return t.s; }`).
        if not re.search(rf"^[ \t]*(?:OpStore|{_ID} = Op(?:In[Bb]ounds)?AccessChain {_ID}) {re.escape(v)}\b", text, re.M):
            continue
        t = defs.get(a[0], ("", ""))[1].split()[-1:]          # the pointer's pointee
        top, trest = defs.get(t[0], ("", "")) if t else ("", "")
        comp, n = (trest.split()[0], int(trest.split()[1])) if top == "OpTypeVector" else (t[0] if t else "", 1)
        scalar = defs.get(comp, ("", ""))[0]
        if scalar == "OpTypeInt":
            out.add("int")
        elif scalar == "OpTypeFloat":
            out.add("float4" if n == 4 else "narrow")
    return out


def _varying_arrays(text: str) -> bool:
    """A user (non-builtin) input or output whose type is an array: `float4 w[2] : TEXCOORD0`."""
    defs = _defs(text)
    builtins = set(re.findall(rf"OpDecorate ({_ID}) BuiltIn ", text))
    for v, (op, rest) in defs.items():
        a = rest.split()
        if op == "OpVariable" and len(a) >= 2 and a[1] in ("Input", "Output") and v not in builtins:
            pointee = defs.get(a[0], ("", ""))[1].split()[-1:]
            if pointee and defs.get(pointee[0], ("",))[0] == "OpTypeArray":
                return True
    return False


def _square_2x2_in_cbuffer(text: str) -> bool:
    """A cbuffer's float2x2 (a matrix of 2-component columns with a MatrixStride: HLSL's 16)."""
    defs = _defs(text)
    vec2 = {i for i, (op, rest) in defs.items() if op == "OpTypeVector" and rest.split()[1] == "2"}
    mats = {i for i, (op, rest) in defs.items() if op == "OpTypeMatrix" and rest.split()[0] in vec2
            and rest.split()[1] == "2"}
    return any(m in mats and stride != 8 for m, stride in _strided_matrices(text, defs))


def _narrow_arrays_read_whole(text: str) -> bool:
    """A cbuffer's float or float2 array that WGSL cannot take widened (spirv.widen_uniform_arrays):
    read whole, or through a pointer passed on."""
    from .toolchain import spirv
    return spirv.unwidenable(text)


def _vector_logic(text: str) -> bool:
    defs = _defs(text)
    bools = {i for i, (op, _) in defs.items() if op == "OpTypeBool"}
    vectors = {i for i, (op, rest) in defs.items() if op == "OpTypeVector" and rest.split()[0] in bools}
    return any(op in ("OpLogicalAnd", "OpLogicalOr") and rest.split()[0] in vectors for op, rest in defs.values())


FEATURES: dict[str, Feature] = {
    "flat (nointerpolation) inputs": Feature(
        "a `nointerpolation` input, or an integer one", lambda t: re.search(rf"OpDecorate {_ID} Flat$", t, re.M) is not None),
    "clip or cull distances": Feature(
        "SV_ClipDistance / SV_CullDistance", lambda t: re.search(r"BuiltIn (?:Clip|Cull)Distance", t) is not None,
        {"wgsl": " in a fragment shader (WebGPU's optional clip-distances feature is a vertex output only)"}),
    "more than one colour output": Feature("SV_Target1 and above", _colour_outputs),
    "storage buffers": Feature(
        "a StructuredBuffer, RWStructuredBuffer, ByteAddressBuffer or tbuffer",
        lambda t: re.search(rf"OpDecorate {_ID} BufferBlock$|OpTypePointer StorageBuffer ", t, re.M) is not None),
    "unsigned integers": Feature("`uint` values", _unsigned),
    "bools in a cbuffer": Feature("a `bool` in a cbuffer, which HLSL stores as a 32-bit uint: declare it an int or "
                                  "a float and test it against 0", _cbuffer_bools),
    "non-square matrices": Feature("a float2x3, float4x2 or other non-square matrix", _non_square),
    "non-square matrices in a cbuffer": Feature(
        "a float4x2 or other non-square matrix in a cbuffer, laid out by HLSL's 16-byte rows",
        lambda t: _non_square(t, uniform_only=True)),
    "runtime-sized arrays inside a buffer's elements": Feature(
        "a StructuredBuffer of a struct that holds an unsized array", _nested_runtime_arrays),
    "arrays of arrays": Feature("a multi-dimensional array such as `float4 a[2][3]`", _arrays_of_arrays),
    "float2x2 matrices in a cbuffer": Feature(
        "a float2x2 in a cbuffer, each row in a 16-byte register", _square_2x2_in_cbuffer),
    "float and float2 arrays of a cbuffer read whole": Feature(
        "`float w[4] = Weights;`, or the array passed to a function", _narrow_arrays_read_whole),
    "arrays of arrays in a cbuffer": Feature("a multi-dimensional array such as `float4 a[2][3]` in a cbuffer",
                                             lambda t: _arrays_of_arrays(t, in_block=True)),
    "arrays of textures, samplers or buffers": Feature(
        "`Texture2D t[4]`, `SamplerState s[2]`, `ConstantBuffer<T> cb[3]`: a binding array",
        lambda t: _resource_arrays(t, ("image", "sampler", "block")),
        {"wgsl": " (binding_array is a wgpu-native extension, not WebGPU)"}),
    "arrays of separate textures or samplers": Feature(
        "`Texture2D t[4]` or `SamplerState s[2]` (not a sampler2D array)", lambda t: _resource_arrays(t, ("image", "sampler"))),
    "arrays of textures indexed by a variable": Feature(
        "`t[i]` with an `i` that is not a constant", _dynamic_sampler_index),
    "SV_Depth": Feature("an SV_Depth output (gl_FragDepth)", lambda t: _builtin(t, "FragDepth")),
    "SV_Coverage": Feature("an SV_Coverage input or output (the sample mask)", lambda t: _builtin(t, "SampleMask"),
                           {"es300": " (gl_SampleMask is GLES 3.2, or OES_sample_variables)"}),
    "bit-counting intrinsics": Feature(
        "countbits, reversebits, firstbithigh, firstbitlow",
        lambda t: re.search(r"= OpBit(?:Count|Reverse) |= OpExtInst %[\w.\-]+ %[\w.\-]+ Find(?:UMsb|SMsb|ILsb) ", t)
        is not None, {"es300": " (bitCount and findMSB are GLSL ES 3.10)"}),
    "RW textures": Feature("an RWTexture (an image written or read by load/store: a UAV)",
                           lambda t: re.search(r"= OpTypeImage %[\w.\-]+ (?!SubpassData)\w+ \d+ \d+ \d+ 2 ", t) is not None),
    "read-write RW textures of more than one 32-bit channel": Feature(
        "an RWTexture both read and written (`tex[c] += x`) in a format other than r32float, r32sint or r32uint",
        _read_write_wide, {"wgsl": " (WebGPU's read_write storage textures are r32float, r32sint and r32uint)"}),
    "atomics on RW textures": Feature("InterlockedAdd and the other Interlocked* on an RWTexture",
                                      lambda t: "= OpImageTexelPointer " in t),
    "attribute evaluation at a sample or offset": Feature(
        "EvaluateAttributeAtSample, EvaluateAttributeAtCentroid, EvaluateAttributeSnapped",
        lambda t: re.search(r"OpExtInst %[\w.\-]+ %[\w.\-]+ InterpolateAt", t) is not None),
    "subpass inputs": Feature("`[[vk::input_attachment_index]]` SubpassInput",
                              lambda t: "SubpassData" in t or "InputAttachmentIndex" in t),
    "wave intrinsics": Feature("WaveGetLaneCount, WaveActiveSum and the other Wave*",
                               lambda t: re.search(r"OpCapability GroupNonUniform", t) is not None,
                               {"wgsl": " in WebGPU's core (its optional subgroups feature is not targeted)",
                                "es300": " (GL_KHR_shader_subgroup is a GLES 3.2 extension)"}),
    "specialization constant expressions": Feature(
        "a `[[vk::constant_id]]` constant used in an expression", lambda t: "= OpSpecConstantOp " in t),
    "integer colour outputs": Feature("an int or uint SV_Target", lambda t: "int" in _colour_output_types(t),
                                      {"es100": " (gl_FragColor is a vec4)"}),
    "colour outputs narrower than float4": Feature(
        "a float, float2 or float3 SV_Target", lambda t: "narrow" in _colour_output_types(t)),
    "arrays as inputs or outputs": Feature("an array passed between stages, such as `float4 w[2] : TEXCOORD0`",
                                           _varying_arrays),
    "conservative depth": Feature(
        "SV_DepthGreaterEqual or SV_DepthLessEqual",
        lambda t: re.search(r"OpExecutionMode %[\w.\-]+ Depth(?:Greater|Less)$", t, re.M) is not None),
    "logical operators on bool vectors": Feature(
        "`&&` or `||` between bool2/3/4 values", _vector_logic),
}

# The GLSL ES and WebGPU features lutao does not target are one list, written once: GLES 3.1/3.2
# and WebGPU's optional features (subgroups, binding arrays are wgpu-native only) are out.
_NOT_ES300 = {"clip or cull distances", "bit-counting intrinsics", "storage buffers", "arrays of arrays", "arrays of textures indexed by a variable",
              "SV_Coverage", "RW textures", "atomics on RW textures", "attribute evaluation at a sample or offset",
              "subpass inputs", "wave intrinsics"}
_NOT_WGSL = {"clip or cull distances", "arrays as inputs or outputs", "read-write RW textures of more than one 32-bit channel", "runtime-sized arrays inside a buffer's elements", "arrays of textures, samplers or buffers", "atomics on RW textures",
             "attribute evaluation at a sample or offset", "subpass inputs", "wave intrinsics"}
# Features of the translators, not of the languages (each a translator's refusal in the corpus).
_ALL_LANGUAGES = frozenset({"es100", "es300", "wgsl"})
LIMITS: tuple[Limit, ...] = (
    Limit("spirv-cross", frozenset({"es100", "es300"}), "arrays of separate textures or samplers",
          "it cannot pair each texture of an array with its sampler statically",
          "declare a Texture2DArray, or separate textures, or a sampler2D array"),
    Limit("naga", frozenset({"es300"}), "arrays of textures, samplers or buffers",
          "its GLSL writer has no binding arrays", "declare them one by one"),
    Limit("naga", _ALL_LANGUAGES, "SV_Coverage",
          "its SPIR-V reader refuses the sample-mask array glslang writes, even unused",
          "drop the SV_Coverage output", uses=_coverage_output),
    Limit("naga", _ALL_LANGUAGES, "specialization constant expressions",
          "its SPIR-V reader has no OpSpecConstantOp", "make the constant a #define"),
    Limit("naga", _ALL_LANGUAGES, "non-square matrices in a cbuffer",
          "its SPIR-V reader takes no matrix stride but the packed one (8 for float4x2)",
          "store the matrix as float4 rows"),
    Limit("naga", frozenset({"es300"}), "logical operators on bool vectors",
          "its SPIR-V reader takes them for the scalar && and ||, and the select lutao lowers them to for WGSL "
          "becomes a bool mix() that GLSL ES 3.00 lacks", "combine the components one by one"),
    Limit("spirv-cross", frozenset({"es100"}), "colour outputs narrower than float4",
          "it assigns the value to gl_FragColor (a vec4) without widening it", "return a float4", has=False),
    Limit("naga", frozenset({"es300"}), "arrays as inputs or outputs",
          "its IR takes only scalars and vectors between stages", "pass the elements one by one"),
    Limit("naga", frozenset({"es300"}), "conservative depth",
          "its GLSL writer requires GL_EXT_conservative_depth for it, which GLSL ES 3.00 lacks; SPIRV-Cross drops "
          "the hint, which changes no value", "drop the hint", has=False),
    Limit("naga", _ALL_LANGUAGES, "float2x2 matrices in a cbuffer",
          "its SPIR-V reader takes a 2x2 matrix only at its packed column stride, 8 bytes, where HLSL's cbuffer has 16",
          "store the matrix as a float4 (m00, m01, m10, m11) and build the float2x2 from it"),
    Limit("naga", frozenset({"wgsl"}), "float and float2 arrays of a cbuffer read whole",
          "WGSL's float and float2 arrays stride 4 and 8 bytes, a uniform one 16; lutao reads each element through "
          "a float4, which a whole array cannot be", "read it element by element, or declare it float4[]"),
    Limit("naga", _ALL_LANGUAGES, "arrays of arrays in a cbuffer",
          "the inner array loses HLSL's 16-byte stride on the way (lutao's re-layout for naga), so naga's validator refuses it",
          "declare a one-dimensional array and index it `i * N + j`"),
)
TRANSLATORS = {"spirv-cross": "SPIRV-Cross", "naga": "naga"}

LANGUAGES: dict[str, Language] = {lang.name: lang for lang in (
    Language("es100", "GLSL ES 1.00 (GLES2, WebGL 1)", frozenset({"Texture2D", "TextureCube"}), False,
             "give ES 1.00 a 2D atlas",
             texel_fetch=False, version=100, appendix_a=True, optional_fragment_highp=True,
             lacks=frozenset(FEATURES) - {"arrays of textures, samplers or buffers", "arrays of separate textures or samplers",
                                          "arrays of textures indexed by a variable", "non-square matrices in a cbuffer",
                                          "arrays of arrays in a cbuffer",
                                          "specialization constant expressions",
                                          "logical operators on bool vectors", "colour outputs narrower than float4",
                                          "arrays as inputs or outputs", "conservative depth",
                                          "float2x2 matrices in a cbuffer",
                                          "float and float2 arrays of a cbuffer read whole"}),
    Language("es300", "GLSL ES 3.00 (GLES3, WebGL 2)",
             frozenset({"Texture2D", "TextureCube", "Texture3D", "Texture2DArray"}), True,
             "rewrite that part (GLES 3.1/3.2 features are not targeted)",
             lacks=frozenset(_NOT_ES300), version=300),
    Language("wgsl", "WGSL (WebGPU)",
             frozenset({"Texture2D", "TextureCube", "Texture3D", "Texture2DArray", "TextureCubeArray",
                        "Texture2DMS", "Texture1D"}), True,
             "rewrite that part",
             lacks=frozenset(_NOT_WGSL), family="wgsl"),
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
