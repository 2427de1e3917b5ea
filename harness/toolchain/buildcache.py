"""The build cache: one entry per compile job, keyed by what it was compiled from, a hit only while
every file glslang read for it is unchanged. The same for lutao's catalog and a user's package."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from .. import cache, languages, targets
from ..errors import OutputError
from ..files import atomic_write
from . import validate
from .jobs import Job, Output

TOOLCHAIN_DIR = Path(__file__).parent


def _digest_files(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for p in sorted(paths):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()


def sources_digest(src_dir: Path) -> str:
    """The declarations and the toolchain itself. The shader sources are not here: each cache entry
    records the files glslang read for it (its depfile) and is a hit only while all are unchanged."""
    files = [p for p in src_dir.iterdir() if p.suffix == ".toml" and p.is_file()]
    files += [p for p in TOOLCHAIN_DIR.rglob("*") if p.suffix in (".py", ".conf")]
    files += [TOOLCHAIN_DIR.parent / n for n in ("languages.py", "targets.py")]
    return _digest_files(files)


def file_digest(p: Path) -> str | None:
    try:
        return hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError:
        return None


def tools_for(target: targets.Target) -> tuple[str, ...]:
    """The tools a target's build runs: glslang (front end and GLSL validation), SPIRV-Tools,
    SPIRV-Cross (reflection of every target), and naga where it translates or validates."""
    # A target of a language with no record yet needs no validator: its jobs fail by name (compiler.py).
    lang = languages.LANGUAGES.get(target.language)
    need = ["glslangValidator", "spirv-opt", "spirv-cross", *(lang.validator_tools if lang else ())]
    if target.translator == "naga":
        need.append("naga")
    return tuple(dict.fromkeys(need))


def key(job: Job, src_digest: str, versions: dict[str, str]) -> str:
    v = job.variant
    h = hashlib.sha256(json.dumps({
        "src": src_digest, "shader": v.shader, "variant": v.name,
        "defines": sorted(v.defines.items()), "fp16emu": v.fp16emu, "meta": v.meta,
        "target": job.target, "tools": {k: versions[k] for k in tools_for(targets.get(job.target))},
        "tint": bool(validate.tint_path()),
        # A user's package: the same names in another folder, file or entry point are another job.
        "path": str(job.shader.path.resolve()), "entry": job.shader.entry, "stage": job.shader.stage,
        "foreign": job.shader.foreign,
        # What an entry holds: raise it when a manifest entry gains a field (2: a stage's writes_depth).
        "entry_format": 2,
    }, sort_keys=True, default=str).encode())
    return h.hexdigest()[:32]


def lookup(entry_key: str, job_key: str) -> Output | None:
    """A cache entry whose every input file still has the content it was built from."""
    entry = cache.folder("build") / entry_key
    try:
        data = json.loads((entry / "output.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    deps = data.get("deps")
    if not isinstance(deps, dict) or not deps or any(file_digest(Path(p)) != d for p, d in deps.items()):
        return None
    return Output(data["rel"], data["text"], data["reflection"], data["checks"], True, job_key)


def store(entry_key: str, out: Output, deps: dict[str, str | None]) -> None:
    try:
        atomic_write(cache.folder("build") / entry_key / "output.json",
                     json.dumps(out.__dict__ | {"cached": False, "deps": deps}))
    except OutputError:
        pass            # a cache that cannot be written costs time, not results
