"""Stage 2: SPIR-V -> SPIR-V, per target: spirv-opt passes and lutao's own text-level passes.

lutao's passes work on `spirv-dis` text with friendly names and go back through `spirv-as`:
- name_globals: the HLSL `$Global` cbuffer instance has no name; give it one, so GL uniforms are
  `_Globals.<member>` instead of a numbered `_7`.
- mark_unroll + `spirv-opt --loop-unroll`: GLSL ES 1.00 (Appendix A) allows only inductive for
  loops, and SPIRV-Cross folds the paper's loop body into the for-increment clause. A fully
  unrolled loop is legal everywhere, so the legalisation happens here, not in the source.
- lower_int_mod: GLSL ES 1.00 reserves integer `%`; OpSMod/OpSRem become float floor/trunc math,
  exact for the small integers the shaders use.
- quantize_relaxed: rounds every RelaxedPrecision float result to binary16 (pack/unpackHalf2x16), so a
  desktop driver that ignores mediump shows what a fp16 GPU (Mali-400) computes.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from .proc import run

RESULT_RE = re.compile(r"^\s*(%[\w.\-]+) = (Op\w+) (%[\w.\-]+)(.*)$")


def optimize(src: Path, dst: Path, passes: list[str], what: str) -> None:
    run("spirv-opt", [*passes, str(src), "-o", str(dst)], what=what)


def disassemble(src: Path, what: str) -> str:
    return run("spirv-dis", [str(src)], what=what).stdout.decode()


def assemble(text: str, dst: Path, what: str) -> None:
    with tempfile.NamedTemporaryFile("w", suffix=".spvasm", delete=False) as f:
        f.write(text)
    try:
        run("spirv-as", ["--target-env", "spv1.0", f.name, "-o", str(dst)], what=what)
    finally:
        Path(f.name).unlink(missing_ok=True)
    run("spirv-val", [str(dst)], what=what)


def _names(text: str) -> dict[str, str]:
    return dict(re.findall(r'OpName (%[\w.\-]+) "([^"]*)"', text))


def _type_ids(text: str) -> dict[str, str]:
    return {m.group(1): m.group(2) for m in re.finditer(r"^\s*(%[\w.\-]+) = (OpType\w+.*)$", text, re.M)}


def name_globals(text: str, name: str = "_Globals") -> str:
    names = _names(text)
    block = next((i for i, n in names.items() if n == "$Global"), None)
    if block is None:
        return text
    ptr = re.search(rf"^\s*(%[\w.\-]+) = OpTypePointer Uniform {re.escape(block)}$", text, re.M)
    if not ptr:
        return text
    var = re.search(rf"^\s*(%[\w.\-]+) = OpVariable {re.escape(ptr.group(1))} Uniform", text, re.M)
    if not var:
        return text
    v = var.group(1)
    if v in names:
        return re.sub(rf'OpName {re.escape(v)} "[^"]*"', f'OpName {v} "{name}"', text)
    return text.replace(f'OpName {block} "$Global"', f'OpName {block} "$Global"\nOpName {v} "{name}"', 1)


def name_blocks(text: str) -> str:
    """Every cbuffer instance glslang leaves unnamed gets its block's name with a leading underscore
    (`cbuffer Params` -> `_Params.member`), so a user's GL uniforms have names that do not change
    with the shader's code (SPIRV-Cross would call it `_62`). The `$Global` one is `_Globals`."""
    text = name_globals(text)
    names = _names(text)
    for ptr, block in re.findall(r"^\s*(%[\w.\-]+) = OpTypePointer Uniform (%[\w.\-]+)$", text, re.M):
        if not re.search(rf"OpDecorate {re.escape(block)} Block\b", text):
            continue
        for var in re.findall(rf"^\s*(%[\w.\-]+) = OpVariable {re.escape(ptr)} Uniform", text, re.M):
            if names.get(var, "") == "" and names.get(block):
                wanted = "_" + re.sub(r"\W", "_", names[block])
                if var in names:
                    text = re.sub(rf'OpName {re.escape(var)} "[^"]*"', f'OpName {var} "{wanted}"', text)
                else:
                    text = text.replace(f'OpName {block} "{names[block]}"',
                                        f'OpName {block} "{names[block]}"\nOpName {var} "{wanted}"', 1)
    return text


# Where a two-file pair's vertex stage puts its uniform blocks: past the bindings a fragment stage
# takes (WebGPU has one bind group layout for both stages; D3D gives each stage its own slots).
VERTEX_BINDING_BASE = 16


def separate_stage_blocks(text: str) -> str:
    """A vertex stage paired with a fragment stage of another file (a package's `vertex = ...`):
    each of its uniform blocks gets a `_vs` name (`_Globals_vs`, type `_Global_vs`) and a binding
    past VERTEX_BINDING_BASE, so its `$Global` and the fragment stage's are two buffers, as in D3D,
    instead of one name of two types (GL refuses to link it) and one binding of two layouts
    (WebGPU makes no pipeline). A VSMain/PSMain pair of one file gets the same: glslang numbers each
    stage's bindings alone, so its vertex stage's cbuffer lands where the fragment stage has a texture."""
    names = _names(text)
    for ptr, block in re.findall(r"^\s*(%[\w.\-]+) = OpTypePointer Uniform (%[\w.\-]+)$", text, re.M):
        if not re.search(rf"OpDecorate {re.escape(block)} Block\b", text):
            continue
        if names.get(block):
            text = text.replace(f'OpName {block} "{names[block]}"', f'OpName {block} "{names[block]}_vs"', 1)
        for var in re.findall(rf"^\s*(%[\w.\-]+) = OpVariable {re.escape(ptr)} Uniform", text, re.M):
            if names.get(var):
                text = re.sub(rf'OpName {re.escape(var)} "[^"]*"', f'OpName {var} "{names[var]}_vs"', text)
            text = re.sub(rf"(OpDecorate {re.escape(var)} Binding )(\d+)\b",
                          lambda m: f"{m[1]}{int(m[2]) + VERTEX_BINDING_BASE}", text)
    return text


def mark_unroll(text: str) -> str:
    return re.sub(r"(OpLoopMerge %[\w.\-]+ %[\w.\-]+) \w+[^\n]*$", r"\1 Unroll", text, flags=re.M)


def dedupe_decorations(text: str) -> str:
    """spirv-opt's loop unroller can repeat a RelaxedPrecision decoration, which spirv-val rejects."""
    seen: set[str] = set()
    out = []
    for line in text.splitlines():
        if line.lstrip().startswith("OpDecorate"):
            if line.strip() in seen:
                continue
            seen.add(line.strip())
        out.append(line)
    return "\n".join(out) + "\n"


def _find_type(text: str, decl: str) -> str:
    for tid, t in _type_ids(text).items():
        if t == decl:
            return tid
    raise ValueError(f"SPIR-V module has no {decl}")


def _glsl_import(text: str) -> tuple[str, str]:
    """The module's GLSL.std.450 import id, adding the import when the module has none."""
    ext = re.search(r'^\s*(%[\w.\-]+) = OpExtInstImport "GLSL.std.450"', text, re.M)
    if ext:
        return text, ext.group(1)
    glsl = "%lutao_glsl"
    text = re.sub(r"^(\s*OpMemoryModel)", f'{glsl} = OpExtInstImport "GLSL.std.450"\n\\1', text,
                  count=1, flags=re.M)
    return text, glsl


def lower_vector_logic(text: str) -> str:
    """`bool4 && bool4` and `||` as OpSelect: naga's SPIR-V reader makes a vector OpLogicalAnd/Or
    WGSL's scalar-only `&&`/`||`, which its validator then refuses ("Incompatible operands:
    LogicalAnd(vec4<bool>, _)"). Both operands are already evaluated in SPIR-V, so a && b is
    select(a ? b : a) and a || b is select(a ? a : b), component by component. Scalars are left."""
    bools = set(re.findall(r"^\s*(%[\w.\-]+) = OpTypeBool$", text, re.M))
    vectors = {v for v, c in re.findall(r"^\s*(%[\w.\-]+) = OpTypeVector (%[\w.\-]+) \d+$", text, re.M) if c in bools}
    if not vectors:
        return text

    def swap(m: re.Match) -> str:
        res, op, ty, a, b = m.groups()
        if ty not in vectors:
            return m.group(0)
        return f"{res} = OpSelect {ty} {a} {b} {a}" if op == "And" else f"{res} = OpSelect {ty} {a} {a} {b}"
    return re.sub(r"(%[\w.\-]+) = OpLogical(And|Or) (%[\w.\-]+) (%[\w.\-]+) (%[\w.\-]+)", swap, text)


_SIGN_AGNOSTIC = ("IAdd", "ISub", "IMul", "ShiftLeftLogical", "ShiftRightLogical", "ShiftRightArithmetic",
                  "BitwiseAnd", "BitwiseOr", "BitwiseXor")


def bitcast_mixed_sign(text: str) -> str:
    """An integer operation whose operands and result differ in signedness (`int r = u >> 2` on a
    uint `u`, as glslang writes a ByteAddressBuffer's address) is done in one type with bitcasts
    around it: the operands to the type the operation is defined in (the signed one for an
    arithmetic right shift, the unsigned one for a logical one, else the first operand's), the
    result back to its declared type. SPIR-V defines these operations on the bits, so no value
    changes; naga's reader instead types the result as the operand and refuses the next operation
    that mixes it with an int ("Add can't work with ... Uint ... and ... Sint"). A shift's amount
    is left alone (WGSL takes a u32 amount for either base)."""
    ints = {m.group(1): m.group(2) for m in re.finditer(r"^\s*(%[\w.\-]+) = OpTypeInt 32 ([01])$", text, re.M)}
    kind: dict[str, tuple[str, int]] = {t: (sg, 1) for t, sg in ints.items()}
    for m in re.finditer(r"^\s*(%[\w.\-]+) = OpTypeVector (%[\w.\-]+) (\d+)$", text, re.M):
        if m.group(2) in ints:
            kind[m.group(1)] = (ints[m.group(2)], int(m.group(3)))
    type_of_kind = {k: t for t, k in kind.items()}
    typeof = {m.group(1): m.group(2) for m in re.finditer(
        r"^[ \t]*(%[\w.\-]+) = Op(?!Type)\w+ (%[\w.\-]+)", text, re.M)}
    count = 0

    def fix(m: re.Match) -> str:
        nonlocal count
        indent, res, op, ty, a, b = m.groups()
        operands = [a] if op.startswith("Shift") else [a, b]
        if ty not in kind or any(typeof.get(x) not in kind or kind[typeof[x]][1] != kind[ty][1] for x in operands):
            return m.group(0)
        sign = {"ShiftRightArithmetic": "1", "ShiftRightLogical": "0"}.get(op, kind[typeof[a]][0])
        work = type_of_kind.get((sign, kind[ty][1]))
        if work is None or (all(kind[typeof[x]][0] == sign for x in operands) and kind[ty][0] == sign):
            return m.group(0)
        lines, args = [], [a, b]
        for k, x in enumerate(operands):
            if kind[typeof[x]][0] != sign:
                count += 1
                args[k] = f"%lutao_bitcast_{count}"
                lines.append(f"{indent}{args[k]} = OpBitcast {work} {x}")
        if kind[ty][0] == sign:
            return "\n".join([*lines, f"{indent}{res} = Op{op} {ty} {args[0]} {args[1]}"])
        count += 1
        tmp = f"%lutao_bitcast_{count}"
        return "\n".join([*lines, f"{indent}{tmp} = Op{op} {work} {args[0]} {args[1]}",
                          f"{indent}{res} = OpBitcast {ty} {tmp}"])
    return re.sub(rf"^([ \t]*)(%[\w.\-]+) = Op({'|'.join(_SIGN_AGNOSTIC)}) (%[\w.\-]+) (%[\w.\-]+) (%[\w.\-]+)$",
                  fix, text, flags=re.M)


def lower_int_mod(text: str) -> str:
    if not re.search(r"= Op(SMod|SRem) ", text):
        return text
    f32 = _find_type(text, "OpTypeFloat 32")
    text, glsl = _glsl_import(text)
    ints = {tid for tid, t in _type_ids(text).items() if t.startswith("OpTypeInt 32")}
    out: list[str] = []
    n = 0
    for line in text.splitlines():
        m = re.match(r"^(\s*)(%[\w.\-]+) = Op(SMod|SRem) (%[\w.\-]+) (%[\w.\-]+) (%[\w.\-]+)\s*$", line)
        if m and m.group(4) in ints:
            ind, res, op, ty, a, b = m.groups()
            n += 1
            p = f"%lutao_mod{n}_"
            rnd = "Floor" if op == "SMod" else "Trunc"  # SMod takes the divisor's sign, SRem the dividend's
            out += [f"{ind}{p}a = OpConvertSToF {f32} {a}", f"{ind}{p}b = OpConvertSToF {f32} {b}",
                    f"{ind}{p}q = OpFDiv {f32} {p}a {p}b", f"{ind}{p}r = OpExtInst {f32} {glsl} {rnd} {p}q",
                    f"{ind}{p}m = OpFMul {f32} {p}r {p}b", f"{ind}{p}s = OpFSub {f32} {p}a {p}m",
                    f"{ind}{res} = OpConvertFToS {ty} {p}s"]
        else:
            out.append(line)
    return "\n".join(out) + "\n"


def _ensure_decls(text: str, decls: dict[str, str]) -> tuple[str, dict[str, str]]:
    """Find or add the types/constants quantize needs; SPIR-V forbids duplicate scalar types."""
    found: dict[str, str] = {}
    add: list[str] = []
    for key, decl in decls.items():
        m = re.search(rf"^\s*(%[\w.\-]+) = {re.escape(decl)}\s*$", text, re.M)
        if m:
            found[key] = m.group(1)
        else:
            found[key] = f"%lutao_{key}"
            add.append(f"{found[key]} = {decl}")
    if add:
        # Declarations go right after the last existing type/constant/global, before any function.
        idx = text.index("OpFunction ")
        idx = text.rindex("\n", 0, idx) + 1
        text = text[:idx] + "\n".join(add) + "\n" + text[idx:]
    return text, found


ID_RE = re.compile(r"%[\w.\-]+")


class _HalfRounder:
    """Rewrites module text so that each relaxed float result is rounded right after it is defined;
    later uses read the rounded value (`<id>_h`)."""

    def __init__(self, text: str, relaxed: set[str]):
        self.relaxed = relaxed
        types = _type_ids(text)
        self.f32 = _find_type(text, "OpTypeFloat 32")
        self.vec_n = {tid: int(t.split()[2]) for tid, t in types.items()
                      if t.startswith("OpTypeVector") and t.split()[1] == self.f32}
        text, self.glsl = _glsl_import(text)
        text, ids = _ensure_decls(text, {"u32": "OpTypeInt 32 0"})
        text, ids2 = _ensure_decls(text, {"v2f32": f"OpTypeVector {self.f32} 2", "f0": f"OpConstant {self.f32} 0"})
        ids |= ids2
        self.text, self.v2, self.u32, self.zero = text, ids["v2f32"], ids["u32"], ids["f0"]
        self.out: list[str] = []
        self.rename: dict[str, str] = {}
        self.pending: list[tuple[str, str, str]] = []
        self.n = 0

    def renamed(self, s: str) -> str:
        return ID_RE.sub(lambda k: self.rename.get(k.group(0), k.group(0)), s)

    def scalar(self, ind: str, src: str, dst: str) -> None:
        self.n += 1
        p = f"%lutao_h{self.n}_"
        self.out.extend([f"{ind}{p}v = OpCompositeConstruct {self.v2} {src} {self.zero}",
                         f"{ind}{p}p = OpExtInst {self.u32} {self.glsl} PackHalf2x16 {p}v",
                         f"{ind}{p}u = OpExtInst {self.v2} {self.glsl} UnpackHalf2x16 {p}p",
                         f"{ind}{dst} = OpCompositeExtract {self.f32} {p}u 0"])

    def flush(self) -> None:
        for ind, res, ty in self.pending:
            q = self.rename[res]
            if ty == self.f32:
                self.scalar(ind, res, q)
                continue
            comps = []
            for c in range(self.vec_n[ty]):
                comp = f"{q}_c{c}"
                self.out.append(f"{ind}{comp}x = OpCompositeExtract {self.f32} {res} {c}")
                self.scalar(ind, f"{comp}x", comp)
                comps.append(comp)
            self.out.append(f"{ind}{q} = OpCompositeConstruct {ty} {' '.join(comps)}")
        self.pending.clear()

    def line(self, line: str) -> None:
        m = RESULT_RE.match(line)
        # Rounding goes after a block's phis, which must stay first.
        if self.pending and not (m and m.group(2) == "OpPhi"):
            self.flush()
        is_decl = bool(m and m.group(2).startswith(("OpType", "OpConstant", "OpSpecConstant")))
        if m and not is_decl:
            res, op, ty, rest = m.groups()
            line = f"{line[: line.index(res)]}{res} = {op} {ty}{self.renamed(rest)}"
        elif not m and not line.lstrip().startswith(("OpDecorate", "OpName", "OpMemberName", "OpEntryPoint")):
            line = self.renamed(line)
        self.out.append(line)
        if m and not is_decl:
            res, op, ty, _ = m.groups()
            if res in self.relaxed and (ty == self.f32 or ty in self.vec_n) and op not in ("OpVariable",
                                                                                          "OpFunctionParameter"):
                self.rename[res] = f"{res}_h"
                self.pending.append((line[: len(line) - len(line.lstrip())], res, ty))

    def run(self) -> str:
        for ln in self.text.splitlines():
            self.line(ln)
        self.flush()
        text = "\n".join(self.out) + "\n"
        # A phi may name a value defined later in the text (a loop's back edge).
        return re.sub(r"(OpPhi %[\w.\-]+)(.*)$", lambda mm: mm.group(1) + self.renamed(mm.group(2)), text,
                      flags=re.M)


def quantize_relaxed(text: str) -> str:
    """Round every RelaxedPrecision float (vector) result to binary16 inside the shader.

    Written as UnpackHalf2x16(PackHalf2x16(vec2(x, 0))).x rather than OpQuantizeToF16: naga's
    SPIR-V reader does not know OpQuantizeToF16, and both SPIRV-Cross (packHalf2x16) and naga
    (pack2x16float) translate the GLSL.std.450 pair.
    """
    relaxed = set(re.findall(r"OpDecorate (%[\w.\-]+) RelaxedPrecision", text))
    if not relaxed:
        return text
    return _HalfRounder(text, relaxed).run()


# naga's SPIR-V reader rejects combined image-samplers ("invalid id"); SPIRV-Tools 2025.x splits them.
WGSL_PASSES = ["--split-combined-image-sampler", "--resolve-binding-conflicts"]


# --- HLSL cbuffer packing -> WGSL's uniform layout --------------------------------------------
# HLSL packs a cbuffer member right after the one before unless it would cross a 16-byte register
# (`float a; float3 b;` puts b at 4). WGSL's uniform address space (and std140) align a vec3 or
# vec4 to 16 and a vec2 to 8, so naga refuses such a module outright. The block is re-laid out here,
# before naga reads it, by WGSL's rules; the manifest then reflects the new offsets from the emitted
# module, and every uploader writes by the manifest. A block that is already legal is left alone.

def _round(x: int, a: int) -> int:
    return -(-x // a) * a


class _Layout:
    def __init__(self, text: str) -> None:
        self.types = _type_ids(text)
        self.consts = {m.group(1): int(m.group(2)) for m in re.finditer(
            r"^\s*(%[\w.\-]+) = OpConstant %[\w.\-]+ (\d+)$", text, re.M)}
        self.offsets = {(s, int(i)): int(o) for s, i, o in re.findall(
            r"OpMemberDecorate (%[\w.\-]+) (\d+) Offset (\d+)", text)}
        self.strides = {a: int(s) for a, s in re.findall(r"OpDecorate (%[\w.\-]+) ArrayStride (\d+)", text)}

    def members(self, struct: str) -> list[str]:
        return self.types[struct].split()[1:]

    def align_size(self, tid: str) -> tuple[int, int]:
        """WGSL uniform-address-space alignment and size of a type."""
        op, *args = self.types[tid].split()
        if op in ("OpTypeFloat", "OpTypeInt"):
            if int(args[0]) != 32:
                raise _Unsupported(f"a {args[0]}-bit scalar")
            return 4, 4
        if op == "OpTypeVector":
            n = int(args[1])
            return {2: (8, 8), 3: (16, 12), 4: (16, 16)}[n]
        if op == "OpTypeMatrix":
            a, s = self.align_size(args[0])
            return a, int(args[1]) * _round(s, a)
        if op == "OpTypeArray":
            a, s = self.align_size(args[0])
            return _round(a, 16), int(self.consts[args[1]]) * self.stride(tid)
        if op == "OpTypeStruct":
            offs = self.layout(tid)
            a = _round(max(self.align_size(m)[0] for m in args), 16)
            return a, _round(offs[-1] + self.align_size(args[-1])[1], a)
        raise _Unsupported(op)

    def stride(self, array: str) -> int:
        elem = self.types[array].split()[1]
        a, s = self.align_size(elem)
        return _round(_round(s, a), 16)

    def layout(self, struct: str) -> list[int]:
        """Each member's WGSL offset: the next multiple of its alignment."""
        offs, end = [], 0
        for m in self.members(struct):
            a, s = self.align_size(m)
            offs.append(_round(end, a))
            end = offs[-1] + s
        return offs

    def legal(self, struct: str) -> bool:
        end = 0
        for i, m in enumerate(self.members(struct)):
            a, s = self.align_size(m)
            off = self.offsets.get((struct, i))
            if off is None or off % a or off < end:
                return False
            if self.types[m].startswith("OpTypeArray") and self.strides.get(m, 0) % 16:
                return False
            if self.types[m].startswith("OpTypeStruct") and not self.legal(m):
                return False
            end = off + s
        return True


class _Unsupported(Exception):
    pass


def uniform_blocks(text: str) -> dict[str, str]:
    """Each Block-decorated struct of the Uniform storage class (a cbuffer) -> its pointer type."""
    ptrs = {b: p for p, b in re.findall(r"^\s*(%[\w.\-]+) = OpTypePointer Uniform (%[\w.\-]+)$", text, re.M)}
    return {b: ptrs[b] for b in re.findall(r"OpDecorate (%[\w.\-]+) Block$", text, re.M) if b in ptrs}


def relayout_uniform_blocks(text: str) -> str:
    """Every Uniform block whose HLSL offsets WGSL cannot express, with its members at WGSL's offsets
    (nested structs and array strides too)."""
    lay = _Layout(text)
    blocks = list(uniform_blocks(text))
    todo: list[str] = []
    for b in blocks:
        try:
            if not lay.legal(b):
                todo.append(b)
        except _Unsupported:
            continue        # naga says what it cannot take; lutao does not guess a layout for it
    done: set[str] = set()

    def visit(struct: str) -> None:
        nonlocal text
        if struct in done:
            return
        done.add(struct)
        for i, (m, off) in enumerate(zip(lay.members(struct), lay.layout(struct), strict=True)):
            text = re.sub(rf"(OpMemberDecorate {re.escape(struct)} {i} Offset )\d+\b", rf"\g<1>{off}", text)
            if lay.types[m].startswith("OpTypeArray"):
                text = re.sub(rf"(OpDecorate {re.escape(m)} ArrayStride )\d+\b", rf"\g<1>{lay.stride(m)}", text)
            if lay.types[m].startswith("OpTypeStruct"):
                visit(m)
    for b in todo:
        visit(b)
    return text


_NARROW = {1: "OpCompositeExtract {t} {v} 0", 2: "OpVectorShuffle {t} {v} {v} 0 1"}


def widen_uniform_arrays(text: str) -> str:
    """A uniform array's stride is 16 bytes in HLSL's cbuffers and in WGSL's uniform address space,
    but WGSL's own `array<f32>` strides 4 and `array<vec2<f32>>` 8, so naga refuses such a member
    (`float Weights[4]`, `float2 Offsets[3]`). Each becomes an array of 4-vectors of the same
    layout, and every load of one element reads its first components (as Tint lowers them). The
    manifest keeps the HLSL element type (reflect_emitted). A module that reads such an array
    otherwise (whole, or through a pointer it passes on) is left for naga to refuse."""
    types = _type_ids(text)
    consts = dict(re.findall(r"^\s*(%[\w.\-]+) = OpConstant %[\w.\-]+ (\d+)$", text, re.M))
    out = text
    for n, (block, ptr) in enumerate(uniform_blocks(text).items()):
        widened = _widen_block(out, types, consts, block, ptr, n)
        if widened is None:
            return text
        out = widened
    return out


def unwidenable(text: str) -> bool:
    """Whether a module has a uniform float or 2-vector array that widen_uniform_arrays cannot widen."""
    types = _type_ids(text)
    return any(_narrow_arrays(types, b) for b in uniform_blocks(text)) and widen_uniform_arrays(text) == text


def _narrow_arrays(types: dict[str, str], block: str) -> dict[int, tuple[str, str, int, str]]:
    """member index -> (array type, scalar type, components, length) of each float/int or
    2-vector array member of a block."""
    found = {}
    for i, m in enumerate(types[block].split()[1:]):
        op, *args = types[m].split()
        if op != "OpTypeArray":
            continue
        elem = types[args[0]].split()
        if elem[0] in ("OpTypeFloat", "OpTypeInt") and elem[1] == "32":
            found[i] = (m, args[0], 1, args[1])
        elif elem[0] == "OpTypeVector" and elem[2] == "2":
            found[i] = (m, elem[1], 2, args[1])
    return found


def _widen_block(text: str, types: dict[str, str], consts: dict[str, str], block: str, ptr: str,
                 n: int) -> str | None:
    narrow = _narrow_arrays(types, block)
    if not narrow:
        return text
    var = re.search(rf"^\s*(%[\w.\-]+) = OpVariable {re.escape(ptr)} Uniform$", text, re.M)
    if var is None:
        return text
    v = var.group(1)
    add, members = [], types[block].split()[1:]
    wide: dict[int, tuple[str, str]] = {}      # member -> (vec4 type, pointer-to-vec4 type)
    for i, (arr, scalar, _comps, length) in narrow.items():
        key = f"wide{n}_{i}"
        text, ids = _ensure_decls(text, {f"{key}_v4": f"OpTypeVector {scalar} 4"})
        text, ids2 = _ensure_decls(text, {f"{key}_pv4": f"OpTypePointer Uniform {ids[key + '_v4']}"})
        new = f"%lutao_{key}"
        add.append(f"{new} = OpTypeArray {ids[key + '_v4']} {length}")
        text = re.sub(rf"^(\s*OpDecorate {re.escape(arr)} ArrayStride \d+)$", rf"\1\n               OpDecorate {new} ArrayStride 16",
                      text, count=1, flags=re.M)
        members[i] = new
        wide[i] = (ids[key + "_v4"], ids2[key + "_pv4"])
    # The block, its pointer and its variable move after the new arrays (declared before the functions).
    moved = [f"{block} = OpTypeStruct {' '.join(members)}", f"{ptr} = OpTypePointer Uniform {block}",
             f"{v} = OpVariable {ptr} Uniform"]
    for decl in (rf"{re.escape(block)} = OpTypeStruct .*", rf"{re.escape(ptr)} = OpTypePointer Uniform .*",
                 rf"{re.escape(v)} = OpVariable .*"):
        text = re.sub(rf"^\s*{decl}\n", "", text, count=1, flags=re.M)
    idx = text.rindex("\n", 0, text.index("OpFunction ")) + 1
    text = text[:idx] + "\n".join(add + moved) + "\n" + text[idx:]
    return _narrow_loads(text, consts, v, narrow, wide)


def _narrow_loads(text: str, consts: dict[str, str], v: str, narrow: dict, wide: dict) -> str | None:
    """Every access chain to one element of a widened member points at its 4-vector, and each load
    of it takes the element's components; None where an element pointer is used otherwise."""
    elems: dict[str, tuple[int, str]] = {}      # element pointer -> (member, the element's type)
    lines = text.split("\n")
    chain = re.compile(rf"^(\s*)(%[\w.\-]+) = (OpAccessChain|OpInBoundsAccessChain) (%[\w.\-]+) {re.escape(v)}((?: %[\w.\-]+)*)$")
    for k, ln in enumerate(lines):
        m = chain.match(ln)
        if not m:
            continue
        idx = m.group(5).split()
        member = int(consts.get(idx[0], -1)) if idx else -1
        if member not in narrow:
            continue
        if len(idx) == 1:
            return None                         # the whole array
        if len(idx) == 2:
            lines[k] = f"{m.group(1)}{m.group(2)} = {m.group(3)} {wide[member][1]} {v} {' '.join(idx)}"
            elems[m.group(2)] = (member, "")
    load = re.compile(r"^(\s*)(%[\w.\-]+) = OpLoad (%[\w.\-]+) (%[\w.\-]+)(.*)$")
    out = []
    for ln in lines:
        m = load.match(ln)
        if m and m.group(4) in elems:
            member = elems[m.group(4)][0]
            ind, res, ty = m.group(1), m.group(2), m.group(3)
            tmp = f"{res}_lutao_v4"
            out += [f"{ind}{tmp} = OpLoad {wide[member][0]} {m.group(4)}{m.group(5)}",
                    f"{ind}{res} = " + _NARROW[narrow[member][2]].format(t=ty, v=tmp)]
            continue
        if any(re.search(rf"{re.escape(p)}\b(?![\w.\-])", ln) for p in elems) and not chain.match(ln):
            return None                         # an element pointer passed on or stored
        out.append(ln)
    return "\n".join(out)


# --- Vertex + fragment pairs: varyings linked by HLSL semantic -----------------------------------
# GLSL ES links a vertex output to a fragment input by name, WGSL by @location; glslang names them
# after each stage's own parameter (`@entryPointOutput.uv` in one, `i.uv` in the other) and numbers
# locations in each stage's declaration order. HLSL links by semantic, so lutao does: the front end
# keeps each variable's semantic (SPV_GOOGLE_hlsl_functionality1), this pass gives every varying
# the name v_<SEMANTIC> and a location that depends on the semantic alone, then drops the extension
# so no translator sees it. Only for shaders of the user's own (lutao's own stay byte-identical).

SEMANTIC_LOCATIONS = {**{f"TEXCOORD{i}": i for i in range(8)}, "COLOR0": 8, "COLOR1": 9, "NORMAL0": 10,
                      "TANGENT0": 11}
FREE = range(12, 16)      # WebGPU guarantees 16 inter-stage locations; custom semantics go here


def semantic_location(semantic: str) -> int:
    s = semantic.upper()
    s = s + "0" if not s[-1].isdigit() else s
    if s in SEMANTIC_LOCATIONS:
        return SEMANTIC_LOCATIONS[s]
    import zlib
    return FREE[zlib.crc32(s.encode()) % len(FREE)]


_SPV_ID = r"%[\w.\-]+"


def mark_write_only_images(text: str) -> str:
    """`OpDecorate NonReadable` on every storage image (an HLSL RWTexture) the module writes but
    never reads. glslang marks none, and naga then declares each one `read_write`, which WebGPU has
    only for r32 formats: a write-only RWTexture2D<float4> made no pipeline. With the mark naga
    writes `write` access, which WebGPU has for every storage format."""
    images = set(re.findall(rf"^[ \t]*({_SPV_ID}) = OpTypeImage {_SPV_ID} \w+ \d+ \d+ \d+ 2 \w+$", text, re.M))
    ptrs = {p for p, t in re.findall(rf"^[ \t]*({_SPV_ID}) = OpTypePointer UniformConstant ({_SPV_ID})$", text, re.M)
            if t in images}
    variables = [v for v, p in re.findall(rf"^[ \t]*({_SPV_ID}) = OpVariable ({_SPV_ID}) UniformConstant$", text, re.M)
                 if p in ptrs]
    loads = re.findall(rf"^[ \t]*({_SPV_ID}) = OpLoad {_SPV_ID} ({_SPV_ID})$", text, re.M)
    read = set(re.findall(rf"= OpImageRead {_SPV_ID} ({_SPV_ID}) ", text))
    for v in variables:
        mine = {x for x, src in loads if src == v}
        decorated = re.search(rf"OpDecorate {re.escape(v)} NonReadable\b", text)
        if mine and not (mine & read) and not decorated and not re.search(rf"OpImageTexelPointer {_SPV_ID} {re.escape(v)} ", text):
            text = re.sub(rf"^([ \t]*OpDecorate {re.escape(v)} Binding \d+)$", rf"\1\n               OpDecorate {v} NonReadable",
                          text, count=1, flags=re.M)
    return text


def link_by_semantic(text: str) -> str:
    from ..errors import CompileError
    stage = "vert" if re.search(r"OpEntryPoint Vertex ", text) else "frag"
    sems = dict(re.findall(r'OpDecorateString (%[\w.\-]+) (?:UserSemantic|HlslSemanticGOOGLE) "([^"]*)"', text))
    storage = dict(re.findall(r"^\s*(%[\w.\-]+) = OpVariable %[\w.\-]+ (Input|Output)", text, re.M))
    builtin = set(re.findall(r"OpDecorate (%[\w.\-]+) BuiltIn", text))
    varying = "Output" if stage == "vert" else "Input"
    used: dict[int, str] = {}
    for var, sem in sems.items():
        if var in builtin or var not in storage:
            continue
        name = re.sub(r"\W", "_", sem.upper())
        if storage[var] == varying:
            loc = semantic_location(sem)
            if loc in used and used[loc] != name:
                raise CompileError(f"the semantics {used[loc]} and {name} would share location {loc}: give one of "
                                   "them a TEXCOORDn semantic (n < 8)")
            used[loc] = name
            text = re.sub(rf"(OpDecorate {re.escape(var)} Location )\d+\b", rf"\g<1>{loc}", text)
            text = re.sub(rf'(OpName {re.escape(var)} )"[^"]*"', rf'\g<1>"v_{name}"', text)
        elif stage == "vert":
            text = re.sub(rf'(OpName {re.escape(var)} )"[^"]*"', rf'\g<1>"a_{name}"', text)
    text = re.sub(r'^\s*OpDecorateString %[\w.\-]+ (?:UserSemantic|HlslSemanticGOOGLE) "[^"]*"\n', "", text, flags=re.M)
    text = re.sub(r'^\s*OpDecorateString %[\w.\-]+ (?:UserTypeGOOGLE|UserType) "[^"]*"\n', "", text, flags=re.M)
    return re.sub(r'^\s*OpExtension "SPV_GOOGLE_(?:hlsl_functionality1|user_type)"\n', "", text, flags=re.M)
