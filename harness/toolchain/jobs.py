"""The plain data of the compile pipeline: a job is one (shader, variant, target); compiling it gives
an Output or a Failure, as data, whichever way the shaders came in (lutao's catalog, a user's
`[[shader]]` package, one `--shader` file)."""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import targets
from .variants import Shader, Variant


@dataclass(frozen=True)
class Job:
    shader: Shader
    variant: Variant
    target: str

    @property
    def key(self) -> str:
        """shader.variant.target: how a failure is named in a package's manifest and rows."""
        return f"{self.shader.name}.{self.variant.name}.{self.target}"

    @property
    def rel(self) -> str:
        """Its path under the build root: glsl_es/ssao_lut.es100.frag, wgsl/ssao_lut.s32.wgsl, ..."""
        return targets.get(self.target).output_name(self.shader.name, self.variant.name, self.shader.stage)


@dataclass
class Output:
    rel: str                      # glsl_es/ssao_lut.es100.frag
    text: str
    reflection: dict[str, object]
    checks: list[dict[str, object]] = field(default_factory=list)
    cached: bool = False
    key: str = ""                 # the job's shader.variant.target


@dataclass
class Failure:
    job: Job
    message: str                  # the whole error, naming the file and the target
    text: str | None = None       # the generated source, where the failure came after translation

    @property
    def rel(self) -> str:
        return self.job.rel


def jobs_of(shaders: dict[str, Shader], variants: list[tuple[Variant, str]] | None = None) -> list[Job]:
    """Every (shader, variant, target) of the shaders, or of the selected (variant, target)s."""
    if variants is None:
        return [Job(s, v, t) for s in shaders.values() for v in s.variants.values() for t in v.targets]
    return [Job(shaders[v.shader], v, t) for v, t in variants]
