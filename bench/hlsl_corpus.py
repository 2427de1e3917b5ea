"""lutao against glslang's own HLSL fragment tests (issue 30): every `Test/hlsl.*.frag` with the entry
point glslang's gtests give it (gtests/Hlsl.FromFile.cpp), through `lutao build --shader --keep-going`.

    .venv/bin/python bench/hlsl_corpus.py GLSLANG_CHECKOUT [--out out/hlsl_corpus]

The corpus is read where it is (a clone or snapshot of KhronosGroup/glslang; nothing of it is
committed here). Per entry: whether glslang alone compiles it (lutao's own glslang arguments),
which targets lutao built, and for each target it did not, the whole reason (its *.error.txt),
counted as lutao's own words (a Language refusal, which names a language's title: "GLSL ES 3.00
(GLES3, WebGL 2) has no ...") or a translator's text. The reasons are grouped by cause (the tool's
sentence with names and numbers blanked) and printed by count, lutao's and the translators' apart.
Writes corpus.json and prints the counts; a traceback is counted and shown, never hidden."""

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

from harness import languages, targets  # noqa: E402
from harness.toolchain import front  # noqa: E402

# lutao's own refusals all name the target's language by its title ("GLSL ES 3.00 (GLES3, WebGL 2)
# has no ...", "naga cannot carry ... into WGSL (WebGPU)", languages.py); no translator's text does.
OWN_WORDS = re.compile("|".join(re.escape(lang.title) for lang in languages.LANGUAGES.values()))


def own_words(reason: str) -> bool:
    return OWN_WORDS.search(reason) is not None


def cause(reason: str) -> str:
    """What a reason says, apart from where: the message after lutao's `FILE (entry, variant,
    target):` and the tool's `X failed (exit N):` headers, with paths, quoted names and numbers
    blanked, so that one cause over many files counts once."""
    lines = [ln.strip() for ln in reason.splitlines() if ln.strip()]
    body = []
    for ln in lines:
        ln = re.sub(r"^\S+ \([^)]*\):\s*", "", ln)                      # FILE (entry, variant, target):
        ln = re.sub(r"^\S+\.(?:frag|wgsl|vert|spv)(?::\d+)*:?\s*", "", ln)  # a staged file's name
        if not ln or re.fullmatch(r"[\w-]+(?: validator)? failed \(exit -?\d+\):?", ln) or \
                re.match(r"(?:Generating \w+ output requires|Could not parse|Global variable \[|Function \[|"
                         r"Entry point \w+ at \w+ is invalid|Type \[\d+\] '.*' is invalid|\s*\^|\d+ \|)", ln):
            continue
        body.append(ln)
    text = " ".join(body[:3]) if body else (lines[0] if lines else "")
    if own_words(text):
        # The language and the feature, not the advice nor the texture's name.
        return re.sub(r"\(\S+ is (?:one|a \w+ of integers)\)", "(X is one)", text.split(";")[0].split(": ")[0])[:160]
    text = re.sub(r"'[^']*'|\"[^\"]*\"|`[^`]*`", "'X'", text)
    text = re.sub(r"\b\d+\b", "N", text)
    text = re.sub(r"\(\w+ is (?:one|a \w+ of integers)\)", "(X is one)", text)
    return text[:160]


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
        # The whole reason is each unbuilt target's *.error.txt: stderr has its first line only, and
        # none where the drivers' check of the built ones speaks last.
        reasons = {t: m.strip() for t, m in re.findall(r"^lutao build: ([\w-]+) failed: (.*)$", stderr, re.M)}
        for t, target in targets.TARGETS.items():
            err_file = out / (target.output_name(re.sub(r"\W", "_", src.stem), "default", "frag") + ".error.txt")
            if t not in built and err_file.is_file():
                reasons[t] = err_file.read_text().strip().replace(tmp, "TMP")
        # What the drivers' check says of the targets that did build (a manifest they disagree with).
        first = stderr.strip().splitlines()[-1] if stderr.strip() else ""
        driver = code != 0 and bool(built) and not re.match(r"lutao build: [\w-]+ failed: ", first)
        return {"exit": code, "built": built, "reasons": reasons, "traceback": "Traceback" in stderr,
                "driver_check": first[:300] if driver else None, "message": first[:300]}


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
    why = collections.Counter(("lutao" if own_words(m) else "translator")
                              for r in ok for m in r["reasons"].values())
    causes: dict[str, collections.Counter] = {"lutao": collections.Counter(), "translator": collections.Counter()}
    where: dict[str, set[str]] = collections.defaultdict(set)
    for r in ok:
        for t, m in r["reasons"].items():
            c = cause(m)
            causes["lutao" if own_words(m) else "translator"][c] += 1
            where[c].add(f"{r['file']}:{t}")
    summary = {"entries": len(rows), "glslang_compiles": len(ok), "all_targets": len(all5),
               "some_targets": len(ok) - len(all5) - len(none), "no_target": len(none),
               "tracebacks": sum(r.get("traceback", False) for r in ok), "refusals_by_whom": dict(why),
               # Built, but the drivers' check (driver_check.py) disagrees with a manifest: not a refusal.
               "built_but_driver_check_disagrees": sum(bool(r.get("driver_check")) for r in ok)}
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "corpus.json").write_text(json.dumps(
        {"summary": summary, "causes": {k: dict(v.most_common()) for k, v in causes.items()},
         "cause_where": {k: sorted(v) for k, v in where.items()}, "rows": rows}, indent=1) + "\n")
    for whom, counter in causes.items():
        print(f"\nrefusals in {whom}'s words, by cause:")
        for c, n in counter.most_common():
            print(f"{n:5d}  {c}")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
