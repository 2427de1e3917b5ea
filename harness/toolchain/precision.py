"""The static precision rule, written once: which declarations of an emitted program are at a
precision lower than its package's policy, and which of those the build did not emit itself.

A GPU that honours `mediump` (Mali-400, most phones) computes a mediump accumulator at binary16;
the drivers here honour it only in places (measured on a 9-tap blur: SPIRV-Cross's accumulator
demoted to mediump drew the same image on llvmpipe, bit for bit; naga's default statement demoted
moved it by 0.003), so an image comparison cannot be relied on to see it. The text always shows it.

The translators lower some declarations legitimately: HLSL `min16float`/`half` become RelaxedPrecision
and SPIRV-Cross writes them unqualified under its `precision mediump float;` default (it qualifies
every other float `highp`); a mediump policy lowers everything. So "lower than the policy" alone
is not the rule. The rule: at build time every lowered declaration of each program is recorded in
its manifest stage (`lowered_precision`, a multiset of keys such as `mediump vec4 _9`); at judging
time any lowered declaration of the program file beyond that record is a demotion, and fails the
program. Each declaration's precision is its effective one -- its qualifier, else the default
precision in scope (GLSL ES 4.5.3-4.5.4), so dropping a `highp` under a mediump default, or changing
a default statement, demotes too. WGSL has no qualifiers: any `f16` (or `enable f16`) under a highp
policy is lower.
"""

from __future__ import annotations

import functools
import re
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

RANK = {"lowp": 0, "mediump": 1, "highp": 2}
F16 = "f16"      # WGSL's half type: binary16, mediump's precision

_FLOAT = re.compile(r"(?:float|[bdiu]?vec[234]|mat[234](?:x[234])?)$")
_INT = re.compile(r"(?:int|uint|[iu]vec[234])$")
_SAMPLER = re.compile(r"[iu]?sampler\w+$")
_QUALIFIERS = {"const", "uniform", "in", "out", "inout", "varying", "attribute", "centroid", "flat", "smooth",
               "noperspective", "invariant", "buffer", "shared", "coherent", "volatile", "restrict", "readonly",
               "writeonly", "precise", "sample", "patch"}
# The predeclared defaults (GLSL ES 1.00 4.5.3, 3.00 4.5.4): a fragment shader has none for float.
_PREDECLARED = {"frag": {"int": "mediump", "sampler2D": "lowp", "samplerCube": "lowp", "samplerExternalOES": "lowp"},
                "vert": {"float": "highp", "int": "highp", "sampler2D": "lowp", "samplerCube": "lowp",
                         "samplerExternalOES": "lowp"}}
_TOKEN = re.compile(r"[A-Za-z_]\w*|(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\w*|\S")


@dataclass(frozen=True)
class Lowered:
    """One declaration or statement at a precision lower than the policy."""
    line: int          # 1-based, in the program file
    precision: str     # lowp | mediump | f16
    kind: str          # default | declaration | parameter | return | define | enable | expression
    type: str
    name: str
    text: str          # the source line, as a person finds it

    @property
    def key(self) -> str:
        """What the manifest records: no line number, so a build's record and an edited file of it
        compare though lines move."""
        if self.kind == "default":
            return f"precision {self.precision} {self.type}"
        if self.kind == "enable":
            return f"enable {self.name}"
        if self.kind == "define":
            return f"{self.precision} define {self.name} {self.type}"
        if self.kind == "expression":
            return f"{self.precision} expression {self.text}"
        return f"{self.precision} {self.type} {self.name}"

    def describe(self, file: str) -> str:
        what = {"default": f"the default precision of {self.type}", "enable": "the extension f16",
                "define": f"macro {self.name} (`{self.type}`)",
                "expression": "an expression"}.get(self.kind, f"{self.kind} `{self.type} {self.name}`")
        return f"{file}:{self.line}: `{self.text}`: {what} is {self.precision}"


def _class(t: str) -> str | None:
    """The type whose default precision a declaration of `t` takes (None: no precision)."""
    if re.match(r"float16_t$|f16(?:vec[234]|mat[234](?:x[234])?)$", t):
        return F16                  # an extension's explicit half type: binary16 whatever its qualifier
    if _FLOAT.match(t) and not t.startswith(("b", "d")):
        return "float"
    if _INT.match(t):
        return "int"
    if _SAMPLER.match(t):
        return t
    return None


def _strip_comments(text: str) -> str:
    """Comments blanked out, every newline kept (lines stay where they are)."""
    return re.sub(r"//[^\n]*|/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group(0)), text, flags=re.S)


def _macros(lines: list[str]) -> dict[str, str]:
    """Precision macros (`#define LUTAO_HIGHP mediump`), each at the lowest it is ever defined as:
    under `#ifdef GL_FRAGMENT_PRECISION_HIGH` it is highp on some devices and lower on the others."""
    out: dict[str, str] = {}
    for ln in lines:
        m = re.match(r"\s*#\s*define\s+(\w+)\s+(lowp|mediump|highp)\s*$", ln)
        if m and (m.group(1) not in out or RANK[m.group(2)] < RANK[out[m.group(1)]]):
            out[m.group(1)] = m.group(2)
    return out


def _lowest(a: dict[str, str], b: dict[str, str]) -> dict[str, str]:
    """Two branches' defaults joined: each type at the lower of the two (a type one branch leaves
    without a default keeps the other's, the more lenient reading of a program that would not compile)."""
    return {t: min((p for p in (a.get(t), b.get(t)) if p), key=RANK.__getitem__) for t in {*a, *b}}


@dataclass
class _Cond:
    """An open #if: the scope depth it opened at, the defaults then, and each branch's at its end."""
    depth: int
    start: dict[str, str]
    ends: list[dict[str, str]] = field(default_factory=list)
    has_else: bool = False


class _Glsl:
    def __init__(self, text: str, stage: str, below: int):
        self.lines = text.splitlines()
        self.macros = _macros(self.lines)
        self.below = below
        self.scopes: list[dict[str, str]] = [dict(_PREDECLARED.get(stage, _PREDECLARED["frag"]))]
        self.conds: list[_Cond] = []
        self.found: list[Lowered] = []

    def precision_of(self, token: str) -> str | None:
        return token if token in RANK else self.macros.get(token)

    def add(self, line: int, prec: str | None, kind: str, typ: str, name: str) -> None:
        if prec is not None and RANK[prec] < self.below:
            self.found.append(Lowered(line, prec, kind, typ, name, self.lines[line - 1].strip()[:200]))

    def directive(self, ln: str, n: int) -> None:
        m = re.match(r"\s*#\s*(\w+)", ln)
        word = m.group(1) if m else ""
        top = self.scopes[-1]
        d = re.match(r"\s*#\s*define\s+(\w+)(\([^)]*\))?\s*(.*?)\s*$", ln) if word == "define" else None
        if d and d.group(2) is None and d.group(3) in RANK:
            return                  # a precision macro: read where it is used (_macros)
        if d:
            # A macro that writes a qualifier into what uses it (`#define ACC mediump vec4`).
            low = [t for t in re.findall(r"\w+", d.group(3)) if t in RANK]
            if low:
                self.add(n, min(low, key=RANK.__getitem__), "define", d.group(3), d.group(1))
            return
        if word in ("if", "ifdef", "ifndef"):
            self.conds.append(_Cond(len(self.scopes), dict(top)))
            return
        if word not in ("elif", "else", "endif") or not self.conds:
            return
        c = self.conds[-1]
        if word == "endif":
            self.conds.pop()
        if c.depth != len(self.scopes):     # a conditional across braces: read as written
            return
        c.ends.append(dict(top))
        c.has_else |= word == "else"
        joined = c.start
        if word == "endif":
            # Without an #else one way through is the defaults as they were before the #if.
            joined = functools.reduce(_lowest, c.ends if c.has_else else [*c.ends, c.start])
        top.clear()
        top.update(joined)

    def statement(self, toks: list[tuple[str, int]], end: str) -> None:
        words = [t for t, _ in toks]
        if not words:
            return
        if words[0] == "precision" and len(words) >= 3:
            prec = self.precision_of(words[1])
            if prec:
                self.scopes[-1][words[2]] = prec
                self.add(toks[0][1], prec, "default", words[2], words[2])
            return
        if words[0] == "for" and len(words) > 2 and words[1] == "(":
            toks = toks[2:]         # `for (int i = 0`: the loop's own declaration
        self.declaration(toks, end)

    def declaration(self, toks: list[tuple[str, int]], end: str) -> None:
        i, prec = 0, None
        if i < len(toks) and toks[i][0] == "layout":
            i = _skip_parens(toks, i + 1)
        while i < len(toks) and (toks[i][0] in _QUALIFIERS or self.precision_of(toks[i][0])):
            prec = self.precision_of(toks[i][0]) or prec
            i += 1
        if i >= len(toks):
            return
        typ, line = toks[i]
        cls = _class(typ)
        if cls is None:
            return
        i += 1
        while i < len(toks) and toks[i][0] == "[":      # `float[5] x`
            i = _skip_brackets(toks, i)
        eff = "mediump" if cls == F16 else prec or self.scopes[-1].get(cls)
        decls = _split_commas(toks[i:])
        if not decls or not decls[0] or not re.match(r"[A-Za-z_]", decls[0][0][0]):
            return                      # `vec4(...)`: an expression, not a declaration
        first = decls[0]
        if len(first) > 1 and first[1][0] == "(":
            # A function's header or prototype: its return type and each parameter.
            self.add(line, eff, "return", typ, first[0][0])
            close = _skip_parens(first, 1)
            for p in _split_commas(first[2:close - 1]):
                if p and p[0][0] != "void":
                    self.declaration(p, ",")
            return
        kind = "parameter" if end == "," else "declaration"
        for d in decls:
            if d and re.match(r"[A-Za-z_]", d[0][0]):
                self.add(d[0][1], eff, kind, typ, d[0][0])

    def run(self) -> list[Lowered]:
        code = _strip_comments("\n".join(self.lines))
        toks: list[tuple[str, int]] = []
        for n, ln in enumerate(code.splitlines(), 1):
            if ln.lstrip().startswith("#"):
                self.directive(ln, n)
                continue
            for m in _TOKEN.finditer(ln):
                t = m.group(0)
                if t in (";", "{", "}"):
                    # `for (...;...;...)`: the first `;` inside its parentheses ends the declaration.
                    self.statement(toks, t)
                    toks = []
                    if t == "{":
                        self.scopes.append(dict(self.scopes[-1]))
                    elif t == "}" and len(self.scopes) > 1:
                        self.scopes.pop()
                else:
                    toks.append((t, n))
        self.statement(toks, ";")
        return self.found


def _skip_parens(toks: list[tuple[str, int]], i: int) -> int:
    """The index after the `)` closing the `(` at i (len(toks) if it is not closed)."""
    depth = 0
    for j in range(i, len(toks)):
        depth += {"(": 1, ")": -1}.get(toks[j][0], 0)
        if depth == 0:
            return j + 1
    return len(toks)


def _skip_brackets(toks: list[tuple[str, int]], i: int) -> int:
    depth = 0
    for j in range(i, len(toks)):
        depth += {"[": 1, "]": -1}.get(toks[j][0], 0)
        if depth == 0:
            return j + 1
    return len(toks)


def _split_commas(toks: list[tuple[str, int]]) -> list[list[tuple[str, int]]]:
    """Declarators (or parameters) at the top level of the tokens."""
    out: list[list[tuple[str, int]]] = [[]]
    depth = 0
    for t in toks:
        depth += {"(": 1, "[": 1, ")": -1, "]": -1}.get(t[0], 0)
        if t[0] == "," and depth == 0:
            out.append([])
        else:
            out[-1].append(t)
    return out


_WGSL_F16 = re.compile(r"\bf16\b|\bvec[234]h\b|\bmat[234]x[234]h\b|(?<![\w.])(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?h\b")


def _wgsl(text: str, below: int) -> list[Lowered]:
    """f16 in a WGSL program: `enable f16;` and each declaration, parameter, member or expression
    that uses the type (binary16, mediump's precision), one per line."""
    if below <= RANK["mediump"]:
        return []
    lines = text.splitlines()
    found = []
    for n, ln in enumerate(_strip_comments(text).splitlines(), 1):
        if not _WGSL_F16.search(ln):
            continue
        shown = lines[n - 1].strip()[:200]
        if re.match(r"\s*enable\b", ln):
            found.append(Lowered(n, F16, "enable", F16, F16, shown))
            continue
        m = re.match(r"\s*(?:var|let|const|override)\b(?:<[^>]*>)?\s*(\w+)\s*(?::\s*([^=;]+?))?\s*(?:=|;)", ln)
        if m:
            found.append(Lowered(n, F16, "declaration", (m.group(2) or "inferred").strip(), m.group(1), shown))
            continue
        m = re.search(r"->\s*(?:@\w+(?:\([^)]*\))?\s*)*([^{]+?)\s*\{", ln)
        if m and _WGSL_F16.search(m.group(1)):
            found.append(Lowered(n, F16, "return", m.group(1).strip(), "", shown))
        named = [p for p in re.finditer(r"(\w+)\s*:\s*([\w<>, ]+?)\s*(?=[,)]|$)", ln) if _WGSL_F16.search(p.group(2))]
        found += [Lowered(n, F16, "parameter", p.group(2).strip(), p.group(1), shown) for p in named]
        if not named and not (m and _WGSL_F16.search(m.group(1))):
            found.append(Lowered(n, F16, "expression", F16, "", " ".join(ln.split())[:200]))
    return found


def lowered(text: str, language: str, policy: str, stage: str = "frag") -> list[Lowered]:
    """Every declaration and default-precision statement of a program whose precision is lower
    than `policy` (highp or mediump), in file order. `language`: es100, es300 or wgsl."""
    below = RANK.get(policy, RANK["highp"])     # an unknown policy is read as the strictest
    from ..languages import get
    if get(language).family == "wgsl":
        return _wgsl(text, below)
    return _Glsl(text, stage, below).run()


def record(text: str, language: str, policy: str, stage: str = "frag") -> list[str]:
    """What a build records in the manifest stage: the keys of what it lowered, sorted."""
    return sorted(x.key for x in lowered(text, language, policy, stage))


def demotions(text: str, language: str, policy: str, recorded: list[str], stage: str = "frag") -> list[Lowered]:
    """The lowered declarations of `text` beyond what the build recorded (counted: a second
    `mediump float acc` where the build wrote one is a demotion too)."""
    left = Counter(recorded)
    out = []
    for x in lowered(text, language, policy, stage):
        if left[x.key] > 0:
            left[x.key] -= 1
        else:
            out.append(x)
    return out


def check(file: str, text: str, language: str, policy: str, recorded: list[str] | None,
          built_sha256: str | None, sha256: str, stage: str = "frag") -> dict[str, Any]:
    """The conformance check of one program file: `pass`, or `fail` naming the file, line,
    declaration and policy of each demotion. `recorded` None (a manifest from before the record):
    a file the build wrote unchanged (its sha256) passes; an edited one is judged by the policy
    alone, every lowered declaration a demotion."""
    edited = built_sha256 is not None and built_sha256 != sha256
    if recorded is None and not edited and built_sha256 is not None:
        return {"verdict": "pass", "policy": policy, "note": "the file is the build's own (sha256); the manifest has "
                "no record of its lowered precision (built by an older lutao)"}
    found = demotions(text, language, policy, recorded or [], stage)
    out: dict[str, Any] = {"policy": policy, "edited": edited, "lowered_by_build": len(recorded or []),
                              "demotions": [x.__dict__ | {"file": file} for x in found]}
    if not found:
        return out | {"verdict": "pass"}
    head = "; ".join(x.describe(file) for x in found[:3]) + (f"; and {len(found) - 3} more" if len(found) > 3 else "")
    basis = ("the build did not emit it so" if recorded is not None else
             "the manifest has no record of what the build lowered (rebuild it), so every lowered declaration counts")
    return out | {"verdict": "fail", "reason": f"{head}: lower than the package's precision policy ({policy}) "
                  f"and {basis} (a demotion: a GPU that honours precision computes it so, and a driver here may not)"}
