"""A conformance run split over CI jobs (`lutao matrix --src DIR --shard I/N`) and put back together
(`lutao merge`): the job matrix of the user's CI is the distributed engine, lutao has no scheduler.

A shard is a set of shader variants ("groups"), every target of each: every check judges a program
only against the other programs of its own shader variant (judge_group), so a shard's records are
exactly the unsharded run's records of those variants, and the merge is their union."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from ..errors import LutaoError
from ..files import atomic_write

RESULTS = "results.json"
JUNIT = "junit.xml"
# What a record may differ in between a shard and an unsharded run: where its files are.
LOCATION_KEYS = ("file", "images")
FAILING = ("fail", "render_error", "unjudged", "not_built")


def select(groups: list[str], i: int, n: int) -> list[str]:
    """Shard i of n (1-based) of the shader variants: dealt out in sorted order, so every job of a
    CI matrix computes the same split from the same package."""
    return [g for k, g in enumerate(sorted(groups)) if k % n == i - 1]


def info(all_groups: list[str], mine: list[str], which: tuple[int, int]) -> dict:
    return {"index": which[0], "count": which[1], "groups": sorted(mine), "all_groups": sorted(all_groups)}


def failing(records: list[dict]) -> list[dict]:
    """The records that make a conformance run exit 1 (one rule for a run, a shard and a merge)."""
    return [r for r in records if r["status"] in FAILING]


def junit_xml(records: list[dict]) -> str:
    """One testcase per program: failures as failures, what no runtime here could draw as skipped."""
    bad = failing(records)
    skipped = [r for r in records if r["status"] in ("skipped", "unsupported")]
    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             f'<testsuite name="lutao-conformance" tests="{len(records)}" failures="{len(bad)}" '
             f'skipped="{len(skipped)}">']
    for r in records:
        lines.append(f'  <testcase classname="lutao.{r["shader"]}.{r["target"]}" name={quoteattr(r["key"])}>')
        msg = quoteattr(r.get("reason") or r["status"])
        if r in bad:
            lines.append(f'    <failure type="{r["status"]}" message={msg}>{escape(r.get("reason") or "")}</failure>')
        elif r in skipped:
            lines.append(f"    <skipped message={msg}/>")
        if r.get("note"):
            lines.append(f"    <system-out>{escape('note: ' + r['note'])}</system-out>")
        lines.append("  </testcase>")
    lines.append("</testsuite>")
    return "\n".join(lines) + "\n"


def _read(folder: Path) -> dict:
    path = folder / RESULTS
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LutaoError(f"{path}: missing; give the --out folder of a finished `lutao matrix --src ... --shard I/N`") from None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise LutaoError(f"{path}: not a conformance run's results ({e}); rerun that shard") from None
    if not isinstance(data, dict) or not isinstance(data.get("records"), list):
        raise LutaoError(f"{path}: not a conformance run's results; rerun that shard")
    if not isinstance(data.get("shard"), dict):
        raise LutaoError(f"{path}: not a shard (it was run without --shard); merge only `--shard I/N` folders")
    return data


def _relocate(rec: dict, src: Path, dst: Path) -> dict:
    """A record whose images were copied from shard folder `src` into `dst`."""
    out = dict(rec)
    if isinstance(rec.get("images"), dict):
        out["images"] = {k: str(dst / Path(v).relative_to(src)) if Path(v).is_relative_to(src) else v
                         for k, v in rec["images"].items()}
    return out


def check(folders: list[Path]) -> tuple[list[tuple[Path, dict]], dict[str, str]]:
    """The shards and the renderers they drew on, refused unless they are the N shards of one run,
    each once, drawn with the same inputs on the same renderers (checked before --out is made)."""
    shards = [(f, _read(f)) for f in folders]
    first = shards[0][1]
    count = first["shard"]["count"]
    for f, d in shards:
        for k in ("count", "all_groups"):
            if d["shard"].get(k) != first["shard"].get(k):
                raise LutaoError(f"{f / RESULTS}: a shard of another run (its {k} differs from {folders[0] / RESULTS}'s)")
        for k in ("inputs", "uniforms", "samplers"):
            if d.get(k) != first.get(k):
                raise LutaoError(f"{f / RESULTS}: drawn with other {k} than {folders[0] / RESULTS}; "
                                 "rerun every shard with the same inputs on the same machine image")
    # A shard dealt no variant (more jobs than shader variants) drew on no renderer: it agrees with any.
    renderers: dict[str, str] = {}
    for f, d in shards:
        for runtime, name in (d.get("renderers") or {}).items():
            if renderers.setdefault(runtime, name) != name:
                raise LutaoError(f"{f / RESULTS}: drew on {name} for {runtime}, another shard on {renderers[runtime]}; "
                                 "rerun every shard on the same machine image")
    seen: dict[int, Path] = {}
    for f, d in shards:
        i = d["shard"]["index"]
        if i in seen:
            raise LutaoError(f"shard {i}/{count} given twice: {seen[i]} and {f}")
        seen[i] = f
    missing = sorted(set(range(1, count + 1)) - set(seen))
    if missing:
        raise LutaoError(f"shards {', '.join(f'{i}/{count}' for i in missing)} are missing; give every shard's folder once")
    groups = [g for _, d in shards for g in d["shard"]["groups"]]
    if sorted(groups) != first["shard"]["all_groups"]:
        raise LutaoError("the shards' shader variants overlap or leave some out; rerun them from one package")
    keys: set[str] = set()
    for f, d in shards:
        for r in d["records"]:
            if r["key"] in keys:
                raise LutaoError(f"{f / RESULTS}: program {r['key']} is in two shards; rerun them from one package")
            keys.add(r["key"])
    return shards, renderers


def merge(folders: list[Path], out: Path, checked: tuple[list[tuple[Path, dict]], dict[str, str]] | None = None) -> dict:
    """The shards' results as one run in `out` (`check` refuses what is not one run's shards;
    `checked`: what it already returned, so the shards are not read twice)."""
    shards, renderers = checked if checked is not None else check(folders)
    first = shards[0][1]
    records = []
    for f, d in shards:
        if (f / "images").is_dir():
            shutil.copytree(f / "images", out / "images", dirs_exist_ok=True)
        records += [_relocate(r, f, out) for r in d["records"]]
    records.sort(key=lambda r: r["key"])
    merged = {k: first[k] for k in first if k not in ("records", "shard", "build")}
    merged |= {"renderers": renderers, "records": records, "builds": [d.get("build") for _, d in shards], "merged_from": [str(f) for f in folders]}
    atomic_write(out / RESULTS, json.dumps(merged, indent=1, sort_keys=True) + "\n")
    atomic_write(out / JUNIT, junit_xml(records))
    return merged


def comparable(records: list[dict]) -> dict[str, dict]:
    """Records by key without where their files are: what a merged and an unsharded run share."""
    return {r["key"]: {k: v for k, v in r.items() if k not in LOCATION_KEYS} for r in records}
