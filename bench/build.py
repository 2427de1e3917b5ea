"""Build speed: every declared variant, all targets, cold (empty cache) and warm.

Floors (issue 2): cold <= 10 s, warm <= 1 s on the 2-core machine. Each run is a fresh process of
`lutao build --out TMP`, timed by wall clock and by the children's CPU time (resource.getrusage).
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from harness import assets, cache  # noqa: E402


def one(out: Path, cold: bool, env: dict[str, str]) -> tuple[float, float]:
    if cold:
        shutil.rmtree(cache.folder("build"), ignore_errors=True)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "harness.cli", "build", "--out", str(out)], check=True, cwd=ROOT,
                   env=env, capture_output=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)


def main(runs: int = 5) -> None:
    env = os.environ | {"PATH": f"{assets.tools_bin()}:{os.environ['PATH']}"}
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        for mode in ("cold", "warm"):
            walls, cpus = [], []
            for _ in range(runs):
                w, c = one(Path(tmp), mode == "cold", env)
                walls.append(w)
                cpus.append(c)
            res[mode] = {"wall_median_s": statistics.median(walls), "wall_min_s": min(walls),
                         "wall_max_s": max(walls), "cpu_median_s": statistics.median(cpus), "runs": runs}
    res["floors_s"] = {"cold": 10.0, "warm": 1.0}
    res["cores"] = os.cpu_count()
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
