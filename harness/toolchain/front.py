"""Stage 1: canonical HLSL/Cg (DX9 sampler2D/tex2D) -> SPIR-V, by glslang."""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import CompileError, LutaoError
from .proc import run
from .variants import Shader, Variant

GLSLANG_ARGS = ["-D", "-V", "--hlsl-dx9-compatible", "--auto-map-bindings", "--auto-map-locations"]


def define_arg(k: str, v: object) -> str:
    """A define for glslang's preprocessor: bools as 1/0, numbers as written."""
    if isinstance(v, bool):
        v = int(v)
    return f"-D{k}={v}"


def compile_hlsl(shader: Shader, variant: Variant, out: Path) -> list[Path]:
    """Compile to `out`; the files glslang read (the source and every include, nested ones too)."""
    check_includes(shader.path, Path(shader.root))
    defines = [define_arg(k, v) for k, v in sorted(variant.defines.items())]
    depfile = out.with_suffix(".d")
    # A shader of the user's own keeps its semantics for the varyings' link (spirv.link_by_semantic).
    extra = ["-fhlsl_functionality1"] if variant.meta.get("foreign") else []
    try:
        run("glslangValidator",
            [*GLSLANG_ARGS, *extra, "-e", shader.entry, "-S", shader.stage, f"-I{shader.root}", *defines, shader.source,
             "-o", str(out),
             "--depfile", str(depfile)],
            what=f"{shader.path} ({variant.shader}.{variant.name})", cwd=shader.root)
    except CompileError as e:
        # Only when nothing else failed: a failed compile also reports no entry point.
        if "Entry point not found" in str(e) and not re.search(r"ERROR: .*:\d+:", str(e)):
            how = (f"`entry` of shader {shader.name} in {shader.root / 'lutao.toml'}"
                   if variant.meta.get("package") else "--entry NAME (default main)")
            found = entry_candidates(shader.path.read_text(errors="replace"))
            has = f" (the file has: {', '.join(found)})" if found else ""
            raise CompileError(f"{shader.path}: no entry point {shader.entry!r} for the {shader.stage} stage{has}; "
                               f"name the HLSL function with {how}") from None
        # glslang prints the file name first, then ERROR lines; keep only what names file and line.
        msg = str(e).splitlines()
        lines = [ln for ln in msg if re.search(r"ERROR|error", ln)] or msg
        raise CompileError(msg[0] + "\n" + "\n".join(lines[:20])) from None
    return read_depfile(depfile, Path(shader.root))


_INCLUDE_RE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*[<"]([^">\n]+)[">]', re.M)
_COMMENT_RE = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)
_GUARD_RE = re.compile(r"\A\s*#[ \t]*ifndef[ \t]+(\w+)[ \t]*\n\s*#[ \t]*define[ \t]+\1\b")


def check_includes(source: Path, root: Path) -> None:
    """Refuse an #include cycle that no file on it guards (`#ifndef X` / `#define X` first): glslang
    recurses into one without end, growing without a limit (it has no `#pragma once` either). A cheap
    scan of the directives (bytes as latin-1, as glslang takes any bytes in comments); the tool
    timeout in proc.run stays the backstop for what this cannot see (an #if around an #include)."""
    def text(p: Path) -> str:
        return _COMMENT_RE.sub("", p.read_bytes().decode("latin-1"))

    def visit(p: Path, chain: tuple[Path, ...]) -> None:
        body = text(p)
        for name in _INCLUDE_RE.findall(body):
            inc = next((c.resolve() for c in (p.parent / name, root / name) if c.is_file()), None)
            if inc is None:
                continue        # glslang names the missing header itself
            if inc in chain:
                cycle = (*chain[chain.index(inc):], inc)
                if not any(_GUARD_RE.match(text(c)) for c in cycle[:-1]):
                    raise CompileError(f"{source}: an #include cycle with no include guard ("
                                       + " -> ".join(c.name for c in cycle) + "); glslang would recurse without "
                                       "end: remove the #include, or guard the file with #ifndef NAME / #define "
                                       "NAME ... #endif (glslang has no #pragma once)")
                continue
            if len(chain) < 64:
                visit(inc, (*chain, inc))

    if source.is_file():
        visit(source.resolve(), (source.resolve(),))


def read_depfile(path: Path, cwd: Path) -> list[Path]:
    """glslang's Makefile-style `out: dep dep ...`, paths relative to the folder it ran in."""
    text = path.read_text().replace("\\\n", " ")
    _, _, deps = text.partition(": ")
    return sorted({(cwd / d).resolve() for d in deps.split()})


def check_entry(path: Path, entry: str, fix: str = "name the HLSL function with --entry NAME (without --entry: main)"
                ) -> None:
    """Refuse (bad input, exit 2) an --entry the file does not have, before anything is built: the
    name appears nowhere in the file or the headers it includes (comments aside); the message lists
    the entry points they seem to have (entry_points). Where an #include
    cannot be found, or the name appears at all (a macro may make the function), glslang decides."""
    texts, todo, seen = [], [path.resolve()], set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        try:
            body = _COMMENT_RE.sub("", p.read_bytes().decode("latin-1"))
        except OSError:
            return
        texts.append(body)
        for name in _INCLUDE_RE.findall(body):
            inc = next((c.resolve() for c in (p.parent / name, path.parent / name) if c.is_file()), None)
            if inc is None:
                return
            todo.append(inc)
    if any(re.search(rf"\b{re.escape(entry)}\b", t) for t in texts):
        return
    found = list(dict.fromkeys(e for t in texts for e in entry_candidates(t)))
    has = f"the file has: {', '.join(found)}" if found else "no function of the file looks like an entry point"
    raise LutaoError(f"{path}: has no entry point {entry!r} ({has}); {fix}")


def entry_candidates(text: str) -> list[str]:
    """Functions of an HLSL file that look like entry points (entry_points)."""
    return [name for name, _ in entry_points(text)]


def entry_points(text: str) -> list[tuple[str, str]]:
    """(function, stage) of what looks like an entry point: a semantic after its parameters
    (`float4 PSMain(...) : SV_Target`), parameters with semantics, or a struct of semantics taken
    or returned (`VSOut VSMain(VSIn i)`). A vertex stage writes SV_Position; anything else here is
    taken for a fragment stage."""
    structs = {name: body for name, body in re.findall(r"struct\s+(\w+)\s*\{(.*?)\}", text, re.S)
               if re.search(r":\s*\w+", body)}
    out = []
    for ret, name, params, sem in re.findall(r"^\s*([\w<>]+)\s+(\w+)\s*\(([^)]*)\)\s*(?::\s*(\w+))?\s*\{?", text, re.M):
        takes = re.search(r":\s*(SV_\w+|TEXCOORD\d*|POSITION|COLOR\d*)", params) or \
            any(re.search(rf"\b{s}\b", params) for s in structs)
        if not (sem or takes or ret in structs):
            continue
        writes_position = (sem or "").upper() == "SV_POSITION" or \
            (ret in structs and re.search(r":\s*SV_Position\b", structs[ret], re.I) is not None)
        writes_target = (sem or "").upper().startswith("SV_TARGET") or \
            (ret in structs and re.search(r":\s*SV_Target", structs[ret], re.I) is not None)
        out.append((name, "vert" if writes_position and not writes_target else "frag"))
    return out
