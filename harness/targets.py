"""The targets lutao generates for: one record each, read by build, runners, matrix, bench and report.

Adding a target is adding one `Target` here (and a generator in `toolchain/back/` if no existing
translator writes its language).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import LutaoError

# How a runtime sets the fragment stage's uniforms:
#   struct: a plain `uniform _Globals _Globals;` struct, set member by member by name (GL);
#   block:  a std140 uniform block, filled from the reflected offsets (GL);
#   buffer: a uniform buffer at a bind-group binding, filled from the reflected offsets (WebGPU).
UNIFORM_MODES = ("struct", "block", "buffer")


@dataclass(frozen=True)
class Target:
    name: str            # what the CLI, variants.toml and matrix.toml call it
    folder: str          # output folder under the build root
    language: str        # es100 | es300 | wgsl: what a device profile accepts
    translator: str      # spirv-cross | naga: the generator in toolchain/back/
    runtime: str         # gl (moderngl over EGL) | wgpu (wgpu-py over Vulkan)
    uniforms: str        # one of UNIFORM_MODES
    vert_ext: str
    frag_ext: str
    # Whether the target's name is part of the file name: GLSL targets share glsl_es/, WGSL is alone in wgsl/.
    name_in_file: bool = True
    # Loops fully unrolled in SPIR-V before translation: what GLSL ES 1.00 (Appendix A) requires,
    # and elsewhere a choice a compiler's own unroll heuristics may not make.
    unroll: bool = False
    doc: str = ""

    @property
    def lang(self):
        """Its language record (languages.py): how its programs are validated, reflected and run."""
        from .languages import get
        return get(self.language)

    def ext(self, stage: str) -> str:
        return self.vert_ext if stage == "vert" else self.frag_ext

    def output_name(self, shader: str, variant: str, stage: str) -> str:
        """Path under the build root: glsl_es/ssao_lut.es100.frag, wgsl/ssao_lut.s32.wgsl, ..."""
        parts = [shader] if variant == "default" else [shader, variant]
        if self.name_in_file:
            parts.append(self.name)
        parts.append(self.ext(stage))
        return f"{self.folder}/{'.'.join(parts)}"


TARGETS: dict[str, Target] = {t.name: t for t in (
    Target("es100", "glsl_es", "es100", "spirv-cross", "gl", "struct", "vert", "frag", unroll=True,
           doc="GLSL ES 1.00 (GLES2, WebGL 1), Appendix A legal"),
    Target("es300", "glsl_es", "es300", "spirv-cross", "gl", "struct", "vert", "frag",
           doc="GLSL ES 3.00 (GLES3, WebGL 2)"),
    Target("es300-naga", "glsl_es", "es300", "naga", "gl", "block", "vert", "frag",
           doc="GLSL ES 3.00 by a second translator (naga), judged like SPIRV-Cross's against the model"),
    Target("wgsl", "wgsl", "wgsl", "naga", "wgpu", "buffer", "wgsl", "wgsl", name_in_file=False,
           doc="WGSL (WebGPU)"),
    Target("wgsl-unroll", "wgsl", "wgsl", "naga", "wgpu", "buffer", "wgsl", "wgsl",
           unroll=True, doc="WGSL with every loop unrolled in SPIR-V, the kernel folded into constants"),
)}


def get(name: str) -> Target:
    """The target called `name`; an unknown name is a user error that lists the valid ones."""
    if name not in TARGETS:
        raise LutaoError(f"unknown target {name!r}; valid targets: {', '.join(TARGETS)}")
    return TARGETS[name]


def with_language(language: str) -> list[Target]:
    return [t for t in TARGETS.values() if t.language == language]


def folders() -> list[str]:
    return sorted({t.folder for t in TARGETS.values()})
