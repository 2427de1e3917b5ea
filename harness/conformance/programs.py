"""A build folder of the user's own (`lutao build --shader` or `--src`) as drawable programs: each
fragment stage of its manifests, with lutao's full-screen vertex stage written for its interface.

Every varying the fragment stage reads gets the quad's uv (0, 0 at the bottom-left corner, 1, 1 at
the top-right) in its first two components (z = 0, w = 1): a post-processing pass's TEXCOORD0. The
vertex stage is lutao's, in each target's language, so the only program under test is the user's."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from .. import languages, targets
from ..errors import LutaoError
from ..runners.common import QUAD, Program
from ..toolchain import driver_check
from ..toolchain.reflection import USER_BUILDS, Interface, Manifest, StageReflection, read_manifest

GENERATORS = USER_BUILDS
POSITION = "lutao_pos"


@dataclass
class Drawable:
    key: str                 # shader.variant.target, @runtime where it is not the target's own
    shader: str
    variant: str
    target: str
    runtime: str             # harness/runtimes.py: gl, wgpu, webgl1, webgl2, webgpu
    program: Program
    # (texture, sampler) pairs the program samples: each gets the input image of its texture with
    # the state of its sampler (None: the runtime's sampler is not named in the program, naga's GLSL).
    pairs: list[tuple[str, str | None]]
    samplers: list[str]      # the program's separate sampler names (WGSL bindings)
    precision_policy: str
    file: Path
    incompatibilities: list[str]   # what the manifest says some devices lack (a driver may refuse it)
    texture_kinds: dict[str, str] = dataclasses.field(default_factory=dict)   # HLSL texture -> Texture2D, ...
    inputs: list[dict] = dataclasses.field(default_factory=list)   # the manifest's varyings (flat ones marked)
    # What the build lowered itself (the manifest's `lowered_precision`; None: a manifest from before
    # it) and the sha256 of the file it wrote: the static precision check's record (precision.py).
    lowered_precision: list[str] | None = None
    built_sha256: str | None = None
    # A vertex + fragment pair: the vertex stage's file and, per input, (name, location, semantic,
    # width); drawn with a mesh (--mesh) instead of lutao's full-screen vertex stage.
    vertex_file: Path | None = None
    vertex_inputs: list[tuple[str, int | None, str, int]] = dataclasses.field(default_factory=list)
    # What it writes that the run does not judge: colour outputs past SV_Target0, SV_Depth.
    not_judged: list[str] = dataclasses.field(default_factory=list)
    # The colour output (SV_Target<output>) this row reads back, of the `outputs` drawn.
    output: int = 0
    outputs: int = 1

    @property
    def glsl(self) -> bool:
        return self.program.target.lang.family == "glsl"


_FILL = {1: "t.x", 2: "t", 3: "{v}3(t, 0.0)", 4: "{v}4(t, 0.0, 1.0)"}
_GL_WIDTH = {"float": 1, "vec2": 2, "vec3": 3, "vec4": 4}
_WGSL_WIDTH = {"f32": 1, "vec2<f32>": 2, "vec3<f32>": 3, "vec4<f32>": 4, "vec2f": 2, "vec3f": 3, "vec4f": 4}


def _width(table: dict[str, int], inp: dict, file: Path) -> int:
    if inp["type"] not in table:
        raise LutaoError(f"{file}: input {inp['name']} is a {inp['type']}; lutao's vertex stage fills float "
                         "varyings only (a post-processing pass's uv): draw it with a vertex stage of your own")
    return table[inp["type"]]


def gl_vertex(language: str, inputs: list[dict], file: Path, jitter: tuple[float, float] = (0.0, 0.0)) -> str:
    es100 = languages.get(language).version == 100
    lines = ["#version 100" if es100 else "#version 300 es", "precision highp float;",
             f"{'attribute' if es100 else 'in'} vec2 {POSITION};"]
    body = []
    for i in inputs:
        n = _width(_GL_WIDTH, i, file)
        flat = "flat " if i.get("flat") and not es100 else ""
        lines.append(f"{flat}{'varying' if es100 else 'out'} highp {i['type']} {i['name']};")
        body.append(f"    {i['name']} = {_FILL[n].format(v='vec')};")
    return "\n".join([*lines, "void main()", "{", f"    vec2 t = {POSITION} * 0.5 + 0.5{_offset(jitter, 'vec2')};", *body,
                      f"    gl_Position = vec4({POSITION}, 0.0, 1.0);", "}", ""])


def _offset(jitter: tuple[float, float], vec2: str) -> str:
    return "" if jitter == (0.0, 0.0) else f" + {vec2}({jitter[0]!r}, {jitter[1]!r})"


def wgsl_vertex(inputs: list[dict], file: Path, jitter: tuple[float, float] = (0.0, 0.0)) -> str:
    fields, body = ["    @builtin(position) position: vec4<f32>,"], []
    for i in inputs:
        n = _width(_WGSL_WIDTH, i, file)
        flat = " @interpolate(flat)" if i.get("flat") else ""
        fields.append(f"    @location({i['location']}){flat} v{i['location']}: {i['type']},")
        body.append(f"    o.v{i['location']} = {_FILL[n].format(v='vec').replace('vec3(', 'vec3<f32>(').replace('vec4(', 'vec4<f32>(')};")
    # y is negated: WebGPU's framebuffer row 0 is the top, GL's the bottom; with it both read back
    # bottom row first, as the input textures are uploaded, so one image compares with the other.
    return "\n".join(["struct LutaoVOut {", *fields, "}", "@vertex",
                      f"fn main(@location(0) {POSITION}: vec2<f32>) -> LutaoVOut {{", "    var o: LutaoVOut;",
                      f"    let t = {POSITION} * 0.5 + 0.5{_offset(jitter, 'vec2<f32>')};", *body,
                      f"    o.position = vec4<f32>({POSITION}.x, -{POSITION}.y, 0.0, 1.0);", "    return o;", "}", ""])


def _member(name: str) -> str:
    return name.rsplit(".", 1)[-1]


def _gl(st: dict, frag: StageReflection, target: targets.Target,
        file: Path) -> tuple[Program, list[tuple[str, str | None]]]:
    # Each combined sampler is its own input: keyed by (texture, sampler), so that one texture
    # sampled through two samplers gets each its state (inputs.draw_inputs).
    pairs = [(s["texture"], s.get("sampler")) for s in st["samplers"]]
    frag = dataclasses.replace(frag, textures=[dataclasses.replace(t, hlsl_name=f"{tex}|{smp}")
                                               for t, (tex, smp) in zip(frag.textures, pairs, strict=True)])
    vert = StageReflection("lutao-vertex", st["shader"], st["variant"], st["target"], "vert", {}, False,
                           None, None, None, inputs=[Interface(POSITION, 0, "vec2")])
    mode = "block" if frag.uniform_block else "struct"
    return (Program(dataclasses.replace(target, uniforms=mode), vert, frag,
                    gl_vertex(target.language, st["inputs"], file), file.read_text()), pairs)


def _components(type_: str) -> int:
    from ..toolchain.reflection import components
    return components(type_) or 4


def _semantic(name: str, location: int | None, by_location: dict[int, str]) -> str | None:
    """The HLSL semantic of a vertex input: lutao names them a_<SEMANTIC> (spirv.link_by_semantic;
    WGSL appends `_` to a name ending in a digit); naga's GLSL names them by location, which every
    target of one SPIR-V module shares."""
    if name.startswith("a_"):
        return name[2:].rstrip("_")
    return by_location.get(location) if location is not None else None


def _one_block(st: dict) -> None:
    if len(st.get("uniform_blocks", [])) > 1:
        raise NotDrawable(f"{len(st['uniform_blocks'])} uniform blocks (cbuffers): lutao matrix draws programs with "
                          "one; put the constants it is to set in one cbuffer, or judge this program in your engine")


def _reflection(m: Manifest, name: str) -> StageReflection:
    """A stage's StageReflection (read_manifest's), or the reason it has none as a row's reason."""
    if name not in m.stages:
        raise NotDrawable(f"{m.path.parent / name}: {m.refused[name]}")
    return m.stages[name]


def _pair(vs: dict, m: Manifest, vname: str, target: targets.Target, vfile: Path,
          by_location: dict[int, str]) -> tuple[StageReflection, list]:
    """The user's vertex stage as the runners take it, and its inputs (name, location, semantic, width)."""
    ins = []
    for i in vs["inputs"]:
        sem = _semantic(i["name"], i.get("location"), by_location)
        if sem is None:
            raise NotDrawable(f"{vfile}: vertex input {i['name']} has no semantic lutao can match to a mesh "
                              "attribute; rebuild it with this lutao")
        ins.append((i["name"], i.get("location"), sem, _components(i["type"])))
    if target.lang.family == "wgsl":
        ubo = [b for b in vs.get("bindings", []) if b["kind"] == "uniform_buffer"]
        other = [b for b in vs.get("bindings", []) if b["kind"] != "uniform_buffer"]
        if other or len(ubo) > 1:
            raise NotDrawable(f"{vfile}: the vertex stage binds {', '.join(b['name'] for b in other) or 'two buffers'}; "
                              "lutao matrix draws vertex stages that read one uniform buffer")
    elif vs.get("samplers"):
        raise NotDrawable(f"{vfile}: the vertex stage samples textures; lutao matrix draws vertex stages "
                          "without them")
    else:
        _one_block(vs)
    # What the runners read of a vertex stage: its uniforms and inputs (its outputs are the fragment stage's).
    return dataclasses.replace(_reflection(m, vname), outputs=[], meta={"entry": vs["entry_point"]}), ins


def _by_location(stages: dict) -> dict[tuple[str, str], dict[int, str]]:
    """(source, variant) -> {input location: semantic}, from the targets that name inputs a_<SEMANTIC>."""
    out: dict[tuple[str, str], dict[int, str]] = {}
    for st in stages.values():
        if st["stage"] == "vert":
            for i in st["inputs"]:
                sem = _semantic(i["name"], None, {})
                if sem is not None and i.get("location") is not None:
                    out.setdefault((st["source"], st["variant"]), {})[i["location"]] = sem
    return out


def _wgsl(st: dict, m: Manifest, name: str, target: targets.Target,
          file: Path) -> tuple[Program, list[tuple[str, str | None]], list[str]]:
    ubo = [b for b in st["bindings"] if b["kind"] == "uniform_buffer"]
    other = [b for b in st["bindings"] if b["kind"] not in ("texture", "sampler", "uniform_buffer")]
    if other or len(ubo) > 1 or any(b["group"] != 0 for b in st["bindings"]):
        raise NotDrawable(f"lutao matrix draws group 0's textures, samplers and one uniform buffer (cbuffer); this "
                          f"program also binds {', '.join(b['name'] for b in other) or 'another uniform buffer'}: put "
                          "the constants it is to set in one cbuffer, or judge this program in your engine")
    frag = _reflection(m, name)
    vert = StageReflection("lutao-vertex", st["shader"], st["variant"], st["target"], "vert", {}, False,
                           None, None, None, inputs=[Interface(POSITION, 0, "vec2")], meta={"entry": "main"})
    # Which sampler a WGSL texture is sampled through is not in its bindings: every texture is
    # paired with every sampler's state by name at draw time (inputs.py).
    pairs = [(t.hlsl_name, None) for t in frag.textures]
    samplers = list(frag.meta["samplers"])    # type: ignore[arg-type]
    return Program(target, vert, frag, wgsl_vertex(st["inputs"], file), file.read_text()), pairs, samplers


def vertex_uniforms(build: Path) -> frozenset[str]:
    """The HLSL names of every uniform a vertex stage of the build reads."""
    names: set[str] = set()
    for folder in sorted({t.folder for t in targets.TARGETS.values()}):
        path = build / folder / "manifest.json"
        if not path.is_file():
            continue
        for st in read_manifest(path).entries.values():
            if st.get("stage") != "vert":
                continue
            names |= {u["member"] for u in st.get("uniforms", [])}
            names |= {m.get("member") or _member(m["name"]) for b in st.get("uniform_blocks", []) for m in b["members"]}
            names |= {m.get("member") or m["name"] for b in st.get("bindings", []) if b["kind"] == "uniform_buffer"
                      for m in b.get("members", [])}
    return frozenset(names)


class NotDrawable(LutaoError):
    """A program of a build that lutao's runners cannot draw (what it binds), said as its row's reason."""


def _manifests(build: Path) -> tuple[list[tuple[str, Manifest]], dict[tuple[str, str], dict[int, str]]]:
    """(folder, manifest) of each language's manifest of a user's build, read by the one reader
    (toolchain.reflection.read_manifest), and every vertex input's semantic by location (source,
    variant) across them (naga's GLSL names inputs by location)."""
    semantics: dict[tuple[str, str], dict[int, str]] = {}
    manifests = []
    for folder in sorted({t.folder for t in targets.TARGETS.values()}):
        path = build / folder / "manifest.json"
        if not path.is_file():
            continue
        m = read_manifest(path)
        if not m.user:
            raise LutaoError(f"{path}: not the manifest of a shader of your own (`lutao build --shader` or "
                             "`--src DIR` with a lutao.toml writes one); lutao's own programs run with `lutao matrix`")
        manifests.append((folder, m))
        for k, v in _by_location(m.entries).items():
            semantics.setdefault(k, {}).update(v)
    return manifests, semantics


def _kinds(st: dict, language: str) -> dict[str, str]:
    """HLSL texture -> its kind (Texture2D, TextureCube, ...), as the stage's manifest declares it."""
    if languages.get(language).family == "glsl":
        return {s["texture"]: languages.kind_of(s["type"]) for s in st.get("samplers", [])}
    return {b.get("hlsl", b["name"]): languages.kind_of(b["type"]) for b in st.get("bindings", []) if b["kind"] == "texture"}


def load(build: Path, only_runtimes: list[str] | None = None, allow_empty: bool = False,
         refused: dict[str, dict] | None = None) -> list[Drawable]:
    """Every fragment program of a build folder of the user's own on every runtime that runs its
    language (harness/runtimes.py; `only_runtimes` restricts them), in a stable order. A program
    lutao cannot draw goes into `refused` (shader.variant.target -> {shader, variant, target,
    reason}) instead."""
    from .. import runtimes
    for r in only_runtimes or []:
        runtimes.get(r)
    refused = {} if refused is None else refused
    found = []
    manifests, semantics = _manifests(build)
    for folder, m in manifests:
        path = m.path
        # A vertex stage of the same source, variant and target is the fragment stage's pair (a
        # VSMain/PSMain file, as driver_check.pairs links them).
        for fname, st in sorted(m.entries.items()):
            if st["stage"] != "frag":
                continue
            target = targets.get(st["target"])
            file = build / folder / fname
            if not file.is_file():
                raise LutaoError(f"{file}: listed in {path} but missing; rebuild the folder")
            vname = driver_check.pair_of(st, m.entries)
            vfile, vins = None, []
            try:
                if target.lang.family == "glsl":
                    _one_block(st)
                    prog, pairs = _gl(st, _reflection(m, fname), target, file)
                    samplers = sorted({s for _, s in pairs if s})
                else:
                    prog, pairs, samplers = _wgsl(st, m, fname, target, file)
                if vname is not None:
                    vs = m.entries[vname]
                    vfile = build / folder / vname
                    if not vfile.is_file():
                        raise LutaoError(f"{vfile}: listed in {path} but missing; rebuild the folder")
                    vrefl, vins = _pair(vs, m, vname, target, vfile, semantics.get((vs["source"], vs["variant"]), {}))
                    prog = dataclasses.replace(prog, vert=vrefl, vert_src=vfile.read_text())
            except NotDrawable as e:
                # One program lutao cannot draw is a row of the run that says why, not a refused run.
                refused[f"{st['shader']}.{st['variant']}.{st['target']}"] = {
                    "shader": st["shader"], "variant": st["variant"], "target": st["target"], "reason": str(e)}
                continue
            prog = dataclasses.replace(prog, contract=browser_contract(st, prog, samplers))
            found += [dataclasses.replace(d, pairs=pairs, samplers=samplers, vertex_file=vfile, vertex_inputs=vins)
                      for d in _on_runtimes(st, target, prog, file, only_runtimes)]
    if not found and not allow_empty and not refused:
        raise LutaoError(f"{build}: no fragment program of a `lutao build --shader/--src` build in it")
    return found


def _on_runtimes(st: dict, target: targets.Target, prog: Program, file: Path,
                 only_runtimes: list[str] | None) -> list[Drawable]:
    """The program on each runtime of its language. gl and wgpu draw every colour output into an
    attachment of its own, each read back as a row (`shader.variant:SV_TargetN.target`) judged with
    the other targets' same output; the browser runtimes draw SV_Target0 only, the rest not judged."""
    from .. import runtimes
    out = []
    locs = sorted({o["location"] for o in st.get("outputs", []) if o.get("location") is not None}) or [0]
    base = f"{st['shader']}.{st['variant']}.{st['target']}"
    for r in runtimes.for_language(target.language):
        if only_runtimes and r not in only_runtimes:
            continue
        browser = runtimes.get(r).browser
        for loc in ([0] if browser else locs):
            v = st["variant"] if loc == 0 else f"{st['variant']}:SV_Target{loc}"
            key = base if loc == 0 else f"{st['shader']}.{v}.{st['target']}"
            out.append(Drawable(key if r == target.runtime else f"{key}@{r}", st["shader"], v, st["target"], r, prog,
                                [], [], st.get("precision_policy", "highp"), file, list(st.get("incompatibilities", [])),
                                _kinds(st, target.language), list(st["inputs"]), st.get("lowered_precision"),
                                st.get("sha256"), not_judged=unjudged_outputs(st, browser), output=loc,
                                outputs=1 if browser else max(locs) + 1))
    return out


def unjudged_outputs(st: dict, browser: bool = True) -> list[str]:
    """What a manifest stage writes that a runtime does not judge: SV_Target1 and above where it
    draws colour output 0 only (the browser runtimes), and SV_Depth (a depth attachment is given,
    never read)."""
    more = [f"SV_Target{o['location']} ({o['name']})" for o in st.get("outputs", [])
            if browser and o.get("location") not in (None, 0)]
    return more + (["SV_Depth"] if st.get("writes_depth") else [])


def jittered(d: Drawable, jitter: tuple[float, float]) -> Program:
    """d's program with every varying's uv moved by `jitter` (in uv units): the same fragment stage.
    A pair keeps its own vertex stage (its mesh is moved instead: inputs.draw_inputs)."""
    if d.vertex_file is not None:
        return d.program
    st = d.inputs or [{"name": i.name, "type": i.type, "location": i.location} for i in d.program.frag.inputs]
    src = gl_vertex(d.program.target.language, st, d.file, jitter) if d.glsl else wgsl_vertex(st, d.file, jitter)
    return dataclasses.replace(d.program, vert_src=src)


def browser_contract(st: dict, prog: Program, samplers: list[str]) -> dict:
    """The program's contract as the bundles' modules take it (harness/export/web: createPass), so
    the browser runtimes draw a user's program through the code a bundle ships."""
    f = prog.frag
    block = f.uniform_block is not None
    mode = ("buffer" if languages.get(st["language"]).family == "wgsl" else "block") if block else "struct"
    return {"shader": st["shader"], "variant": st["variant"], "target": st["target"], "language": st["language"],
            "stages": {"vertex": {"file": "lutao-vertex", "entry_point": "main"},
                       # WebGL 1 enables each before compiling (lutao-webgl.js: enableExtensions).
                       "fragment": {"file": st["file"], "entry_point": st["entry_point"],
                                    "extensions": [e["name"] for e in st.get("extensions", [])]}},
            "draw": {"primitive": "triangle-list", "vertex_count": 6, "vertices": [float(x) for x in QUAD],
                     "attribute_format": "float32x2", "attribute": {"name": POSITION, "location": 0}}
            # A program that writes SV_Depth is drawn with a depth attachment (the manifest says so).
            | ({"depth": {"format": "depth32float", "compare": "always"}} if st.get("writes_depth") else {}),
            "uniforms": {"set_by": mode, "block": f.uniform_block, "binding": f.uniform_block_binding,
                         "size": f.uniform_block_size or 0,
                         "members": [{"name": u.name, "member": u.member, "type": u.type, "offset": u.offset}
                                     | ({"count": u.count, "stride": u.stride} if u.count else {})
                                     | ({"matrix_order": u.matrix_order, "matrix_stride": u.matrix_stride}
                                        if u.matrix_order else {})
                                     for u in f.uniforms]},
            "textures": [{"name": t.name, "hlsl_name": t.hlsl_name, "image": t.hlsl_name, "unit": t.unit,
                          "texture_binding": t.unit, "sampler_binding": t.sampler_binding,
                          # No storage of its own: each upload names its format (8-bit or half float).
                          "storage": {}, "sampler": {}} for t in f.textures],
            # Separate samplers (WGSL): their state is the run's (--sampler), set by with_samplers.
            "samplers": [{"name": n, "binding": f.meta["samplers"][n]} for n in samplers]
            if languages.get(st["language"]).family == "wgsl" else []}


def with_samplers(d: Drawable, states: dict[str, tuple[str, str]], default: tuple[str, str]) -> Program:
    """d's program whose contract gives each separate sampler the state of the run."""
    c = dict(d.program.contract or {})
    c["samplers"] = [s | dict(zip(("filter", "wrap"), states.get(s["name"], default), strict=True))
                     for s in c.get("samplers", [])]
    return dataclasses.replace(d.program, contract=c)
