"""Stages 1-4 for one shader variant and its targets: the front end once, then per target lutao's
refusal of what the language cannot express, the back end's SPIR-V passes and translation, the
validators, and the reflection. Every outcome is data: an Output, or a Failure naming the file and
the target (with the generated source where there is one), never an exception."""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

from .. import languages, targets
from ..errors import CompileError, LutaoError
from . import front, reflect_emitted, reflection, spirv, validate
from .back import backend_for
from .buildcache import file_digest
from .jobs import Failure, Job, Output
from .proc import run


def what(job: Job) -> str:
    """How an error names the job: lutao's own by shader.variant, a user's by its entry point."""
    s, v = job.shader, job.variant
    return (f"{s.path} ({s.entry}, {v.name}, {job.target})" if s.foreign
            else f"{s.path} ({v.shader}.{v.name}, {job.target})")


def compile_variant(jobs: list[Job], shown_as: Path | None = None) -> tuple[list[Output | Failure], dict]:
    """The jobs of one (shader, variant), and the files glslang read for them (path -> digest).
    `shown_as`: the folder the user gets the outputs in, which an error names instead of the
    temporary one it was staged in."""
    shader, variant = jobs[0].shader, jobs[0].variant
    with tempfile.TemporaryDirectory(prefix="lutao-build-") as tmp:
        tmpd = Path(tmp)
        base = tmpd / "base.spv"
        try:
            deps = {str(p): file_digest(p) for p in front.compile_hlsl(shader, variant, base)}
            where = f"{shader.path} ({shader.entry}, {variant.name})"
            used, invalid = spirv.disassemble(base, where), front_invalid(base, where)
        except LutaoError as e:
            # The front end failing fails every target of the variant, with the same words.
            return [Failure(j, str(e)) for j in jobs], {}
        out: list[Output | Failure] = []
        for job in jobs:
            r = _target(job, base, used, invalid, tmpd)
            if isinstance(r, Failure) and shown_as is not None:
                folder = shown_as / targets.get(job.target).folder
                r.message = r.message.replace(str(tmpd / job.target), str(folder)).replace(str(tmpd), str(shown_as))
            out.append(r)
    return out, deps


def _target(job: Job, base: Path, used: str, invalid: str | None, tmpd: Path) -> Output | Failure:
    shader, v, t = job.shader, job.variant, job.target
    target = targets.get(t)
    w = what(job)
    staged = tmpd / t / Path(job.rel).name
    try:
        # What the target's language cannot express is refused in lutao's words first.
        refused = refusal(target, used, invalid)
        if refused:
            return Failure(job, f"{w}: {refused}")
        backend = backend_for(target)
        spv = tmpd / f"{t}.spv"
        backend.prepare(base, spv, v, w)
        staged.parent.mkdir(exist_ok=True)
        text = backend.translate(spv, shader, v, staged, w)
        staged.write_text(text)     # staged: a temporary folder; the validators read it here
        if target.lang.appendix_a and "OpLoopMerge" in spirv.disassemble(spv, w):
            # The generated source is kept beside the error: the loop the user must bound is in it.
            return Failure(job, f"{w}: {unrolled_loop_refusal(target.lang.title)}", text)
    except LutaoError as e:
        return Failure(job, str(e))
    try:
        checks = validate.validate(staged, target)
        if target.lang.optional_fragment_highp and shader.stage == "frag" and v.settings.get("PRECISION_MEDIUMP"):
            # A mediump ES 1.00 build is the one a Mali-400 or WebGL 1 profile ships.
            checks += validate.gles2_fragment_precision(staged)
        if shader.foreign:
            # A user's manifest: read from the emitted program itself (the names a driver reports).
            refl = reflect_emitted.manifest_entry(job, text, spv, checks, w, base)
        else:
            # lutao's own manifest: the same reflection of the emitted program, with the catalog's
            # own facts on top (reflection.catalog_stage), checked against the drivers after the
            # build (driver_check.check).
            own = reflection.catalog_stage(emitted_entry(job, text, spv, w), reflection.spirv_reflect(spv, w),
                                           shader.textures, v.meta, v.fp16emu)
            own.sha256 = hashlib.sha256(text.encode()).hexdigest()
            refl = own.to_json()
    except LutaoError as e:
        return Failure(job, str(e), text)
    return Output(job.rel, text, refl, [c.__dict__ for c in checks], key=job.key)


def emitted_entry(job: Job, text: str, spv: Path, what: str) -> dict:
    """The emitted program's reflection (reflect_emitted) with the names of the stage it is: what
    reflection.from_emitted reads of a user's manifest entry."""
    target = targets.get(job.target)
    r = reflect_emitted.reflect(text, target, job.shader, spv, what)
    return r | {"file": Path(job.rel).name, "shader": job.shader.name, "variant": job.variant.name,
                "target": job.target, "language": target.language, "stage": job.shader.stage,
                "defines": job.variant.defines, "entry_point": r.get("entry_point") or "main"}


def unrolled_loop_refusal(title: str) -> str:
    """A loop left in an ES 1.00 target's module after lutao unrolled every loop it could: one whose
    trip count is known only at run time (a uniform bound, a while on a value, a break), which
    Appendix A forbids (glslang would say only "inductive-loop condition requires the form ...")."""
    return (f"{title} has no loops whose trip count is known only at run time (Appendix A): "
            + languages.build_instead(languages.targets_where(lambda lang: not lang.appendix_a),
                                      "give the loop a constant bound and mask each step (`for (int i = 0; i < 16; "
                                      "i++) s += (i < N) ? x : 0.0;`)")
            + "; lutao unrolled every loop it could, and this one's bound is a uniform, a value read at run time "
              "or a break")


def refusal(target: targets.Target, used: str, invalid: str | None) -> str | None:
    """lutao's sentence for what the target cannot take of the front end's module, or None."""
    language = languages.get(target.language)
    refused = language.refusals(used, target.translator)
    if not refused and invalid:
        # Every translator reads the module through spirv-opt, which refuses it in its own words;
        # what the user can do is the same for every target.
        refused = [f"glslang wrote SPIR-V that spirv-val rejects ({invalid}), so no translator can take it to "
                   f"{language.title}: rewrite that part of the HLSL (glslang's limit, not the target's)"]
    return refused[0] if refused else None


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
