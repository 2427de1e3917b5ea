"""Stage 5: build every (variant, target), cached by content hash, in parallel, written atomically."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from .. import cache, targets, tools
from ..errors import CompileError, LutaoError, OutputError, writing
from ..files import atomic_write
from . import contract, front, kernels_src, validate
from .back import backend_for
from .variants import HLSL_DIR, Shader, Variant, load, select

TOOLCHAIN_DIR = Path(__file__).parent


@dataclass
class Output:
    rel: str                      # glsl_es/ssao_lut.es100.frag
    text: str
    reflection: dict[str, object]
    checks: list[dict[str, object]] = field(default_factory=list)
    cached: bool = False


@dataclass
class BuildResult:
    outputs: list[Output]
    written: list[Path]
    cached: int


def _digest_files(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for p in sorted(paths):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def _sources_digest(src_dir: Path) -> str:
    """The declarations and the toolchain itself. The shader sources are not here: each cache entry
    records the files glslang read for it (its depfile) and is a hit only while all are unchanged."""
    files = [p for p in src_dir.iterdir() if p.suffix == ".toml"]
    files += [p for p in TOOLCHAIN_DIR.rglob("*") if p.suffix in (".py", ".conf")]
    return _digest_files(files)


def _file_digest(p: Path) -> str | None:
    try:
        return hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError:
        return None


def _cached(entry: Path) -> Output | None:
    """A cache entry whose every input file still has the content it was built from."""
    try:
        data = json.loads((entry / "output.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    deps = data.get("deps")
    if not isinstance(deps, dict) or not deps or any(_file_digest(Path(p)) != d for p, d in deps.items()):
        return None
    return Output(data["rel"], data["text"], data["reflection"], data["checks"], True)


def tools_for(target: targets.Target) -> tuple[str, ...]:
    """The tools a target's build runs: glslang (front end and GLSL validation), SPIRV-Tools,
    SPIRV-Cross (reflection of every target), and naga where it translates or validates."""
    need = ["glslangValidator", "spirv-opt", "spirv-cross"]
    if target.translator == "naga" or target.language == "wgsl":
        need.append("naga")
    return tuple(need)


def cache_key(variant: Variant, target: str, src_digest: str, versions: dict[str, str]) -> str:
    h = hashlib.sha256(json.dumps({
        "src": src_digest, "shader": variant.shader, "variant": variant.name,
        "defines": sorted(variant.defines.items()), "fp16emu": variant.fp16emu, "meta": variant.meta,
        "target": target, "tools": {k: versions[k] for k in tools_for(targets.get(target))},
        "tint": bool(validate.tint_path()),
    }, sort_keys=True).encode())
    return h.hexdigest()[:32]


def _build_variant(shader: Shader, variant: Variant, target_names: list[str], src_digest: str,
                   versions: dict[str, str], use_cache: bool) -> list[Output]:
    outputs: list[Output] = []
    todo: list[str] = []
    for t in target_names:
        hit = _cached(cache.folder("build") / cache_key(variant, t, src_digest, versions)) if use_cache else None
        if hit is not None:
            outputs.append(hit)
        else:
            todo.append(t)
    if not todo:
        return outputs
    with tempfile.TemporaryDirectory(prefix="lutao-build-") as tmp:
        tmpd = Path(tmp)
        base = tmpd / "base.spv"
        deps = {str(p): _file_digest(p) for p in front.compile_hlsl(shader, variant, base)}
        for t in todo:
            target = targets.get(t)
            backend = backend_for(target)
            what = f"{shader.path} ({variant.shader}.{variant.name}, {t})"
            spv = tmpd / f"{t}.spv"
            backend.prepare(base, spv, variant, what)
            rel = target.output_name(shader.name, variant.name, shader.stage)
            staged = tmpd / t / Path(rel).name
            staged.parent.mkdir()
            text = backend.translate(spv, shader, variant, staged, what)
            staged.write_text(text)     # staged: a temporary folder, moved into place below
            checks = validate.validate(staged, target)
            if target.language == "es100" and shader.stage == "frag" and variant.settings.get("PRECISION_MEDIUMP"):
                # A mediump ES 1.00 build is the one a Mali-400 or WebGL 1 profile ships.
                checks += validate.gles2_fragment_precision(staged)
            refl = backend.reflect(spv, text, shader, variant, Path(rel).name, what)
            refl.sha256 = hashlib.sha256(text.encode()).hexdigest()
            out = Output(rel, text, refl.to_json(), [c.__dict__ for c in checks])
            outputs.append(out)
            if use_cache:       # --no-cache neither reads nor writes it
                _store(cache.folder("build") / cache_key(variant, t, src_digest, versions), out, deps)
    return outputs


def _store(entry: Path, out: Output, deps: dict[str, str | None]) -> None:
    try:
        atomic_write(entry / "output.json", json.dumps(out.__dict__ | {"cached": False, "deps": deps}))
    except OutputError:
        pass            # a cache that cannot be written costs time, not results


def build(out_dir: Path, target_names: list[str] | None = None, variants: list[str] | None = None,
          use_cache: bool = True, jobs: int | None = None, src_dir: Path = HLSL_DIR,
          catalog_file: Path | None = None, contract_file: Path | None = None) -> BuildResult:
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
    # Only the tools the selected targets need: an ES 1.00 build does not require naga.
    versions = tools.versions(tuple(dict.fromkeys(n for _, t in jobs_list for n in tools_for(targets.get(t)))))
    src_digest = _sources_digest(src_dir)
    by_variant: dict[tuple[str, str], list[str]] = {}
    vobj: dict[tuple[str, str], Variant] = {}
    for v, t in jobs_list:
        by_variant.setdefault((v.shader, v.name), []).append(t)
        vobj[(v.shader, v.name)] = v
    workers = jobs or max(2, os.cpu_count() or 2)
    outputs: list[Output] = []
    errors: list[str] = []
    with ThreadPoolExecutor(workers) as pool:
        futs = [pool.submit(_build_variant, shaders[s], vobj[(s, n)], ts, src_digest, versions, use_cache)
                for (s, n), ts in by_variant.items()]
        for f in futs:
            try:
                outputs.extend(f.result())
            except LutaoError as e:
                errors.append(str(e))
    if errors:
        raise CompileError("build failed; nothing was written:\n" + "\n\n".join(errors))
    with writing(out_dir):
        c = contract.data(contract_file) if contract_file else None
        written = _write_atomically(out_dir, outputs, versions, _declared(shaders), c, shaders)
    return BuildResult(sorted(outputs, key=lambda o: o.rel), written, sum(o.cached for o in outputs))


def _declared(shaders: dict[str, Shader]):
    """Whether a manifest entry is still a declared variant on a declared target: an entry left by a
    variant since removed from variants.toml is dropped, not carried into the contract."""
    def ok(st: dict) -> bool:
        sh = shaders.get(str(st.get("shader")))
        v = sh.variants.get(str(st.get("variant"))) if sh else None
        return v is not None and st.get("target") in v.targets
    return ok


def _write_atomically(out_dir: Path, outputs: list[Output], versions: dict[str, str],
                      declared=lambda st: True, c: dict | None = None, shaders: dict | None = None) -> list[Path]:
    """Stage every file next to its destination, then rename each into place."""
    folders = targets.folders()
    staged: list[tuple[Path, Path]] = []
    out_dir.mkdir(parents=True, exist_ok=True)
    stage_root = Path(tempfile.mkdtemp(prefix=".lutao-staging-", dir=out_dir))
    try:
        for folder in folders:
            mine = [o for o in outputs if o.rel.startswith(folder + "/")]
            if not mine:
                continue
            dest_dir = out_dir / folder
            manifest_path = dest_dir / "manifest.json"
            stages: dict[str, object] = {}
            old_tools: dict[str, str] = {}
            if manifest_path.is_file():
                try:
                    old = json.loads(manifest_path.read_text())
                    stages, old_tools = old.get("stages", {}), old.get("tools", {})
                    stages = {k: st for k, st in stages.items() if declared(st)}
                except (json.JSONDecodeError, AttributeError):
                    stages = {}
            for o in mine:
                name = Path(o.rel).name
                p = stage_root / folder / name
                p.parent.mkdir(parents=True, exist_ok=True)
                p.write_text(o.text)     # staged: renamed into place once all are written
                staged.append((p, dest_dir / name))
                stages[name] = o.reflection
            # A partial build keeps the versions an earlier build recorded for tools it did not run.
            stages = dict(sorted(stages.items()))
            manifest = {"manifest_version": contract.MANIFEST_VERSION, "generator": "lutao build",
                        "schema": "schema/manifest.schema.json",
                        "tools": dict(sorted((old_tools | versions).items())), "stages": stages}
            # A package without a contract (fine: it is optional) has no programs or pipelines.
            if c is not None:
                manifest |= {"programs": contract.programs(stages, c, shaders), "pipelines": contract.pipelines(c)}
            mp = stage_root / folder / "manifest.json"
            mp.write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")   # staged
            staged.append((mp, manifest_path))
        for src, dst in staged:
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
    finally:
        shutil.rmtree(stage_root, ignore_errors=True)
    return [dst for _, dst in staged]
