"""lutao against glslang's own HLSL fragment tests (issue 30): every `Test/hlsl.*.frag` with the entry
point glslang's gtests give it (gtests/Hlsl.FromFile.cpp), through `lutao build --shader --keep-going`.

    .venv/bin/python bench/hlsl_corpus.py GLSLANG_CHECKOUT [--out out/hlsl_corpus]

The corpus is read where it is (a clone or snapshot of KhronosGroup/glslang; nothing of it is
committed here). Per entry: whether glslang alone compiles it (lutao's own glslang arguments),
which targets lutao built, and for each target it did not, the first line of the reason, counted
as lutao's own words (a Language refusal) or a translator's text. Writes corpus.json and prints the
counts; a traceback is counted and shown, never hidden."""

from __future__ import annotations

import argparse
import collections
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness import targets  # noqa: E402
from harness.toolchain import front  # noqa: E402

OWN_WORDS = re.compile(r"has no (Texture|texel fetch|integer)|GLSL ES 1\.00 \(GLES2|WGSL \(WebGPU\) has no")


def entries(repo: Path) -> list[tuple[str, str]]:
    text = (repo / "gtests" / "Hlsl.FromFile.cpp").read_text(errors="replace")
    return sorted({(f, e) for f, e in re.findall(r'\{"(hlsl\.[\w.\-]+\.frag)",\s*"(\w+)"', text)
                   if (repo / "Test" / f).is_file()})


def glslang_alone(src: Path, entry: str) -> bool:
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run(["glslangValidator", *front.GLSLANG_ARGS, "-e", entry, "-S", "frag", str(src), "-o",
                              str(Path(tmp) / "x.spv")], capture_output=True, text=True, cwd=src.parent, timeout=120)
        return res.returncode == 0


def one(src: Path, entry: str) -> dict:
    """`lutao build --shader SRC --entry E --keep-going`, in this process (the GL and Vulkan
    contexts of the drivers' checks are made once, not per entry)."""
    import contextlib
    import io
    import traceback

    from harness import cli
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "b"
        err, so = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(so):
            try:
                code = cli.main(["build", "--shader", str(src), "--entry", entry, "--out", str(out), "--keep-going"])
            except Exception:       # a bug of lutao's: counted and shown, never hidden
                traceback.print_exc()
                code = -1
        stderr = err.getvalue()
        built = sorted({st["target"] for f in ("glsl_es", "wgsl") if (out / f / "manifest.json").is_file()
                        for st in json.loads((out / f / "manifest.json").read_text())["stages"].values()})
        reasons = {t: m.strip() for t, m in re.findall(r"^lutao build: ([\w-]+) failed: (.*)$", stderr, re.M)}
        first = stderr.strip().splitlines()[-1] if stderr.strip() else ""
        return {"exit": code, "built": built, "reasons": reasons, "traceback": "Traceback" in stderr,
                "message": first[:300]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("repo", type=Path)
    p.add_argument("--out", type=Path, default=Path("out/hlsl_corpus"))
    a = p.parse_args()
    rows = []
    for f, e in entries(a.repo):
        src = a.repo / "Test" / f
        row = {"file": f, "entry": e, "glslang": glslang_alone(src, e)}
        if row["glslang"]:
            row |= one(src, e)
        rows.append(row)
        print(f"{f} ({e}): " + ("glslang refuses" if not row["glslang"] else f"built {','.join(row['built']) or 'none'}"
                                + (" TRACEBACK" if row["traceback"] else "")), flush=True)
    ok = [r for r in rows if r["glslang"]]
    all5 = [r for r in ok if len(r["built"]) == len(targets.TARGETS)]
    none = [r for r in ok if not r["built"]]
    why = collections.Counter(("lutao" if OWN_WORDS.search(m) else "translator")
                              for r in ok for m in r["reasons"].values())
    summary = {"entries": len(rows), "glslang_compiles": len(ok), "all_targets": len(all5),
               "some_targets": len(ok) - len(all5) - len(none), "no_target": len(none),
               "tracebacks": sum(r.get("traceback", False) for r in ok), "refusals_by_whom": dict(why)}
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "corpus.json").write_text(json.dumps({"summary": summary, "rows": rows}, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
