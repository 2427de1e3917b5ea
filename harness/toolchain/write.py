"""Stage 6: the one writer. The programs and one manifest per output folder (manifest_version
contract.MANIFEST_VERSION, whichever way the shaders came in) are staged in a hidden folder beside
their destination and then renamed into place, so a reader sees each file whole, old or new, and a
failure before the renames changes nothing under --out."""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from .. import targets
from . import contract, proc
from .jobs import Failure, Output


def staged(out_dir: Path, files: dict[str, str]) -> list[Path]:
    """Write `files` (path under out_dir -> text), each renamed into place once all are staged."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stage_root = Path(tempfile.mkdtemp(prefix=".lutao-staging-", dir=out_dir))
    moves: list[tuple[Path, Path]] = []
    try:
        for rel, text in files.items():
            p = stage_root / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text)     # staged: renamed into place below
            moves.append((p, out_dir / rel))
        for src, dst in moves:
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)
    finally:
        shutil.rmtree(stage_root, ignore_errors=True)
    return [dst for _, dst in moves]


def _manifest(head: dict, versions: dict[str, str], stages: dict, extra: dict | None = None) -> str:
    doc = {"manifest_version": contract.MANIFEST_VERSION, **head, "tools": dict(sorted(versions.items())),
           "stages": dict(sorted(stages.items())), **(extra or {})}
    return json.dumps(doc, indent=1, sort_keys=True) + "\n"


def catalog_files(out_dir: Path, outputs: list[Output], versions: dict[str, str],
                  declared: Callable[[dict], bool], c: dict | None, shaders: dict) -> dict[str, str]:
    """lutao's catalog form: each folder's manifest keeps the stages an earlier build of other
    variants or targets wrote there (while still declared), with the contract's programs and
    pipelines joined in where the package has a contract."""
    files: dict[str, str] = {}
    for folder in targets.folders():
        mine = [o for o in outputs if o.rel.startswith(folder + "/")]
        if not mine:
            continue
        stages, old_tools = _earlier(out_dir / folder / "manifest.json", declared)
        for o in mine:
            files[o.rel] = o.text
            stages[Path(o.rel).name] = o.reflection
        # A partial build keeps the versions an earlier build recorded for tools it did not run.
        extra = None
        if c is not None:       # a package without a contract (fine: it is optional) has no programs
            extra = {"programs": contract.programs(dict(sorted(stages.items())), c, shaders),
                     "pipelines": contract.pipelines(c)}
        files[f"{folder}/manifest.json"] = _manifest(
            {"generator": "lutao build", "schema": "schema/manifest.schema.json"}, old_tools | versions, stages, extra)
    return files


def _earlier(path: Path, declared: Callable[[dict], bool]) -> tuple[dict, dict]:
    if not path.is_file():
        return {}, {}
    try:
        old = json.loads(path.read_text())
        return {k: st for k, st in old.get("stages", {}).items() if declared(st)}, old.get("tools", {})
    except (json.JSONDecodeError, AttributeError):
        return {}, {}


def package_files(outputs: list[Output], failures: list[Failure], versions: dict[str, str], head: dict,
                  label: Callable[[Failure], str], keep_going: bool) -> dict[str, str]:
    """A user's form: the programs, each folder's manifest of them and of what failed, and with
    --keep-going each failure's error (and generated source, where there is one) beside them."""
    files: dict[str, str] = {o.rel: o.text for o in outputs} | (failure_files(failures) if keep_going else {})
    folders = {f.rel.split("/")[0] for f in failures} | {o.rel.split("/")[0] for o in outputs}
    for folder in sorted(folders):
        stages = {Path(o.rel).name: o.reflection for o in outputs if o.rel.startswith(folder + "/")}
        failed = {label(f): summary(f.message) for f in failures if f.rel.startswith(folder + "/")}
        files[f"{folder}/manifest.json"] = _manifest(head, versions, stages, {"failed": failed})
    return dict(sorted(files.items()))


def failure_files(failures: list[Failure]) -> dict[str, str]:
    """Each failure's error (`.error.txt`) and, where translation got that far, its source (`.failed`)."""
    files = {}
    for f in failures:
        files[f"{f.rel}.error.txt"] = f.message + "\n"
        if f.text is not None:
            files[f"{f.rel}.failed"] = f.text
    return files


def by_cause(failures: dict[str, str]) -> list[str]:
    """`label, label: the error` lines, one per distinct error: a cause every target shares (the
    front end, an include cycle) is said once, with the targets it stopped."""
    causes: dict[str, list[str]] = {}
    for label, message in sorted(failures.items()):
        causes.setdefault(message, []).append(label)
    return [f"{', '.join(labels)}: {message}" for message, labels in causes.items()]


def summary(message: str) -> str:
    """The line of a tool's error that says what is wrong (glslang's first ERROR, naga's `error:`),
    after the first where that only says which tool failed on which file ("... naga failed (exit
    255):"), else the first (lutao's own refusal: one sentence, kept whole up to a long path's length)."""
    lines = [ln.strip() for ln in proc.plain(message).splitlines() if ln.strip()]
    cause = next((ln for ln in lines if "ERROR" in ln or "error:" in ln), None)
    if lines and cause is None and re.search(r"failed \(exit -?\d+\):$", lines[0]) and len(lines) > 1:
        cause = lines[1]
    if cause is not None and lines and re.search(r"failed \(exit -?\d+\):$", lines[0]) and cause != lines[0]:
        return f"{lines[0]} {cause}"[:600]
    return (cause or (lines[0] if lines else ""))[:600]
