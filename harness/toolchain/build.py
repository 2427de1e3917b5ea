"""`lutao build`'s library entry points: the shaders of a package in lutao's catalog form
(hlsl_src/lutao.toml) or of a user's (`[[shader]]` tables, one `--shader` file) become jobs, the one
pipeline compiles them (pipeline.py: cache, parallel pool, failures as data), and the one writer
stages and renames the results into place (write.py). The two forms differ only in what a manifest
stage says (lutao's conventions, or the emitted program's own reflection) and in whether a failure
stops the build (a catalog always; a package unless --keep-going)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import CompileError, LutaoError, writing
from . import contract, kernels_src, pipeline, write
from .buildcache import tools_for
from .jobs import Job, Output, jobs_of
from .variants import HLSL_DIR, Shader, load, select

__all__ = ["BuildResult", "Output", "Result", "build", "build_package", "by_cause", "check_out", "summary", "tools_for"]
summary, by_cause = write.summary, write.by_cause


@dataclass
class BuildResult:
    outputs: list[Output]
    written: list[Path]
    cached: int
    failures: dict[str, str] = field(default_factory=dict)     # shader.variant.target -> the error (--keep-going)


def build(out_dir: Path, target_names: list[str] | None = None, variants: list[str] | None = None,
          use_cache: bool = True, jobs: int | None = None, src_dir: Path = HLSL_DIR,
          catalog_file: Path | None = None, contract_file: Path | None = None, keep_going: bool = False) -> BuildResult:
    """A package in lutao's catalog form (hlsl_src/lutao.toml: `catalog`, `contract`): its variant
    table's every selected variant x target, with the contract's programs and pipelines joined into
    each manifest where the package has a contract."""
    if src_dir.resolve() == HLSL_DIR.resolve():
        kernels_src.check()
    if catalog_file is None:
        from . import package
        files = package.catalog_files(src_dir) if (src_dir / package.FILE).is_file() else None
        catalog_file, contract_file = files or (src_dir / "variants.toml", contract_file)
    shaders = load(catalog_file)
    jobs_list = select(shaders, variants, target_names)
    if not jobs_list:
        raise LutaoError(f"the build selects nothing: no variant {variants or ''} is declared for target "
                         f"{target_names or ''} in {catalog_file}")
    todo = jobs_of(shaders, jobs_list)
    _unique(todo)
    compiled = pipeline.run(todo, use_cache=use_cache, workers=jobs)
    if compiled.failures and not keep_going:
        _stop({f.job.key: f.message for f in compiled.failures}, bool(compiled.outputs))
    with writing(out_dir):
        c = contract.data(contract_file) if contract_file else None
        files = write.catalog_files(out_dir, compiled.outputs, compiled.versions, _declared(shaders), c, shaders)
        # --keep-going: each failure's error (and generated source) beside the outputs, as a package's.
        files |= write.failure_files(compiled.failures)
        written = write.staged(out_dir, files)
    return BuildResult(compiled.outputs, written, compiled.cached,
                       {f.job.key: f.message for f in compiled.failures})


def _declared(shaders: dict[str, Shader]):
    """Whether a manifest entry is still a declared variant on a declared target: an entry left by a
    variant since removed from variants.toml is dropped, not carried into the contract."""
    def ok(st: dict) -> bool:
        sh = shaders.get(str(st.get("shader")))
        v = sh.variants.get(str(st.get("variant"))) if sh else None
        return v is not None and st.get("target") in v.targets
    return ok


def _unique(jobs: list[Job]) -> None:
    """Two jobs that would write one file (a shader or variant named twice over) are refused first."""
    seen: set[str] = set()
    for j in jobs:
        if j.rel in seen:
            raise LutaoError(f"{j.shader.path}: two outputs would be {j.rel}; rename a shader or variant")
        seen.add(j.rel)


def _stop(failures: dict[str, str], built_some: bool) -> None:
    """A build without --keep-going that failed: nothing is written, and every error is said once.
    One cause for every target (the front end failed, an include cycle) is said as itself."""
    causes = set(failures.values())
    if len(causes) == 1 and not built_some:
        raise CompileError(f"{causes.pop()}\n(nothing was written)")
    raise CompileError("build failed; nothing was written (--keep-going writes what builds):\n"
                       + "\n".join(write.by_cause(failures)))


@dataclass
class Result:
    """A package's build: what was written, each failure (its label -> the error), each stage's reflection."""
    written: list[Path] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)
    stages: dict[str, dict] = field(default_factory=dict)       # folder/file -> reflection
    error_files: dict[str, str] = field(default_factory=dict)   # label -> folder/file.error.txt (--keep-going)
    cached: int = 0                                             # outputs the build cache gave


def build_package(shaders: dict[str, Shader], out: Path, keep_going: bool = False, package: str | None = None,
                  use_cache: bool = True, jobs: int | None = None) -> Result:
    """Every variant of every shader of a user's package (`package`: its name) or of one `--shader`
    file (None) for each of its targets, into `out`. Without --keep-going one failure writes nothing;
    with it each failure's error is written beside the outputs, and the others are still written."""
    todo = jobs_of(shaders)
    _unique(todo)
    compiled = pipeline.run(todo, use_cache=use_cache, workers=jobs, shown_as=out)
    # --shader names a failure by its target alone (one shader, one variant); a package by all three.
    label = (lambda f: f.job.target) if package is None else (lambda f: f.job.key)
    res = Result(failures={label(f): f.message for f in compiled.failures},
                 stages={o.rel: o.reflection for o in compiled.outputs}, cached=compiled.cached,
                 error_files={label(f): f"{f.rel}.error.txt" for f in compiled.failures} if keep_going else {})
    if compiled.failures and not keep_going:
        _stop(res.failures, bool(compiled.outputs))
    first = todo[0].shader
    head: dict = {"schema": "schema/manifest.schema.json"} | (
        {"generator": "lutao build --shader", "source": str(first.path), "entry": first.entry, "stage": first.stage}
        if package is None else {"generator": "lutao build --src", "package": package})
    res.written = write.staged(out, write.package_files(compiled.outputs, compiled.failures, compiled.versions,
                                                        head, label, keep_going))
    return res


def check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise LutaoError(f"--out {out} is a file; give a folder")
