"""Stage 5: the one compile pipeline. Every way in (lutao's catalog, a user's `[[shader]]` package,
one `--shader` file) hands it a list of jobs; it answers each from the build cache or compiles it
(the front end once per variant, the variants in parallel) and returns every Output and Failure as
data. What to do with a failure (stop, or keep going) and how to write the results is the caller's
(build.py, write.py)."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from .. import targets, tools
from . import buildcache
from .compiler import compile_variant
from .jobs import Failure, Job, Output


@dataclass
class Compiled:
    outputs: list[Output]
    failures: list[Failure]
    versions: dict[str, str]      # the tools' versions, as the manifests record them

    @property
    def cached(self) -> int:
        return sum(o.cached for o in self.outputs)


def run(jobs: list[Job], use_cache: bool = True, workers: int | None = None,
        shown_as: Path | None = None) -> Compiled:
    # Only the tools the selected targets need: an ES 1.00 build does not require naga.
    versions = tools.versions(tuple(dict.fromkeys(n for j in jobs for n in buildcache.tools_for(targets.get(j.target)))))
    digests: dict[Path, str] = {}
    for j in jobs:
        if j.shader.root not in digests:
            digests[j.shader.root] = buildcache.sources_digest(Path(j.shader.root))
    groups: dict[tuple[str, str], list[Job]] = {}
    for j in jobs:
        groups.setdefault((j.shader.name, j.variant.name), []).append(j)

    def one(group: list[Job]) -> list[Output | Failure]:
        keys = {j.key: buildcache.key(j, digests[j.shader.root], versions) for j in group}
        hits = {j.key: buildcache.lookup(keys[j.key], j.key) if use_cache else None for j in group}
        todo = [j for j in group if hits[j.key] is None]
        done, deps = compile_variant(todo, shown_as) if todo else ([], {})
        for r in done:
            if isinstance(r, Output) and use_cache and deps:     # --no-cache neither reads nor writes it
                buildcache.store(keys[r.key], r, deps)
        fresh = {r.job.key if isinstance(r, Failure) else r.key: r for r in done}
        return [hits[j.key] or fresh[j.key] for j in group]      # type: ignore[misc]

    with ThreadPoolExecutor(workers or max(2, os.cpu_count() or 2)) as pool:
        results = [r for rs in pool.map(one, groups.values()) for r in rs]
    return Compiled(sorted((r for r in results if isinstance(r, Output)), key=lambda o: o.rel),
                    [r for r in results if isinstance(r, Failure)], versions)
