"""Do two matrix runs agree cell for cell? Statuses, verdicts, metrics and image digests.

    .venv/bin/python bench/compare_runs.py OLD/results.jsonl NEW/results.jsonl [--tolerance 0]

`--summary` counts the cells that moved status or verdict instead, with the commonest reasons: what
a change of judgement (thresholds, oracle) did to a whole run.

Reads each line as plain JSON (not through harness.matrix.record), so it also compares a run
written before a record-schema change with one written after it -- which is what a refactoring
that must not change behaviour needs. Exits 1 and lists every difference when they disagree.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

# What must be equal; everything else (durations, paths, provenance) may differ between runs.
COMPARED = ("status", "verdict", "metrics", "image_sha256", "original_variant", "renderer")


def load(path: Path) -> dict[str, dict]:
    out = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            d = json.loads(line)
        except json.JSONDecodeError:
            print(f"{path}:{n}: not JSON, ignored", file=sys.stderr)
            continue
        out[d["cell"]] = d
    return out


def diff(a: object, b: object, where: str, tol: float) -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{where}.{k}: only in {'old' if k in a else 'new'}" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += diff(a[k], b[k], f"{where}.{k}", tol)
        return out
    if isinstance(a, float) and isinstance(b, float):
        same = a == b or (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol
        return [] if same else [f"{where}: {a!r} -> {b!r}"]
    return [] if a == b else [f"{where}: {a!r} -> {b!r}"]


def compare_runs(old: dict[str, dict], new: dict[str, dict], tol: float = 0.0) -> list[str]:
    out = [f"{c}: only in {'old' if c in old else 'new'} run" for c in sorted(set(old) ^ set(new))]
    for c in sorted(set(old) & set(new)):
        for k in COMPARED:
            # A field that is absent and one that is empty both say "nothing here".
            a, b = (old[c].get(k) or None), (new[c].get(k) or None)
            out += diff(a, b, f"{c}: {k}", tol)
    return out


def transitions(old: dict[str, dict], new: dict[str, dict]) -> list[str]:
    """How many cells moved from one status (and verdict) to another, and the commonest reasons."""
    from collections import Counter
    moves: Counter[tuple[str, str]] = Counter()
    why: dict[tuple[str, str], Counter[str]] = {}
    for c in sorted(set(old) & set(new)):
        for key in ("status", "verdict"):
            a, b = old[c].get(key), new[c].get(key)
            if a != b:
                moves[(f"{key} {a}", f"{b}")] += 1
                reason = (new[c].get("explanation") or "").split(";")[0].split(" (")[0]
                why.setdefault((f"{key} {a}", f"{b}"), Counter())[reason[:90]] += 1
    out = []
    for (a, b), n in moves.most_common():
        top = "; ".join(f"{r or '-'} x{k}" for r, k in why[(a, b)].most_common(2))
        out.append(f"{n:5} cells: {a} -> {b}   ({top})")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("old", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("--tolerance", type=float, default=0.0, help="allowed absolute difference of a metric")
    p.add_argument("--summary", action="store_true", help="only count the cells that moved status or verdict")
    a = p.parse_args(argv)
    old, new = load(a.old), load(a.new)
    if a.summary:
        lines = transitions(old, new)
        print("\n".join(lines) or "no cell moved")
        print(f"{len(set(old) & set(new))} cells in both; {len(set(new) - set(old))} only in the new run")
        return 0
    problems = compare_runs(old, new, a.tolerance)
    for line in problems:
        print(line)
    print(f"{len(set(old) & set(new))} cells in both; {len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
