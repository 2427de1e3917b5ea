"""`lutao report`: a static HTML page and a Markdown summary from results.jsonl (and bench/stability)."""

from __future__ import annotations

import html
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from .errors import LutaoError
from .files import atomic_write, read_json
from .matrix.profiles import shippable
from .matrix.record import CellRecord, latest, read_records
from .matrix.runner import RESULTS

COLOURS = {"pass": "#cfe8cf", "fail": "#f4c7c3", "compile_error": "#f4b183", "crash": "#e06666",
           "timeout": "#e69138", "unsupported": "#dddddd"}
VERDICT_COLOURS = {"faithful": "#cfe8cf", "degraded": "#fff2cc", "broken": "#f4c7c3"}


def _m(r: CellRecord, which: str, key: str) -> str:
    v = r.metrics.get(which, {}).get(key)
    return "" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)


def scene_table() -> list[str]:
    """How the paper's uniforms map to each scene's world units (scenes.shader_params)."""
    from . import scenes
    rows = ["| scene | what | far | fov_y | AO radius (world) | _SampleRange | _Area | _Falloff |",
            "|---|---|---|---|---|---|---|---|"]
    for n in scenes.list_scenes():
        s = scenes.load(n)
        p = scenes.shader_params(s, 96, 96)
        rows.append(f"| {n} | {s.doc} | {s.camera.far:g} | {s.camera.fov_y:g} | {s.radius:g} | "
                    f"{p['_SampleRange']:.2f} | {p['_Area']:.2f} | {p['_Falloff']:.3f} |")
    return rows


def md_table(lines: list[str]) -> str:
    """A Markdown pipe table as an HTML table (the claims and scene tables appear in both reports)."""
    rows = [[c.strip() for c in ln.strip().strip("|").split(" | ")] for ln in lines if ln.strip().startswith("|")]
    rows = [r for r in rows if not set("".join(r)) <= {"-", "|"}]
    if not rows:
        return ""
    head, body = rows[0], rows[1:]
    out = ["<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in body]
    return "\n".join(out) + "</table>"


def _sections_html(text: str) -> str:
    """A Markdown file of headings, paragraphs and pipe tables (ablation.md) as HTML."""
    h: list[str] = []
    table: list[str] = []
    for ln in [*text.splitlines(), ""]:
        if ln.startswith("|"):
            table.append(ln)
            continue
        if table:
            h.append(md_table(table))
            table = []
        if ln.startswith("#"):
            level = min(len(ln) - len(ln.lstrip("#")), 4)
            h.append(f"<h{level}>{html.escape(ln.lstrip('#').strip())}</h{level}>")
        elif ln.strip():
            h.append(f"<p>{html.escape(ln)}</p>")
    return "\n".join(h)


def _rows(p: Path, cmd: str) -> list[dict]:
    """bench.json or stability.json: a list of objects, or a message naming the file."""
    rows = read_json(p, f"run `lutao {cmd} --out {p.parent}` again")
    if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
        raise LutaoError(f"{p}: not a `lutao {cmd}` result (a list of records); run `lutao {cmd} --out {p.parent}` again")
    return rows


def bench_table(out: Path) -> list[str]:
    p = out / "bench.json"
    if not p.is_file():
        return []
    rows = ["| renderer | resolution | variant | ms median (min-max), wall | GPU timer ms | clock | fetch floor ms | "
            "x fetch floor | empty pass ms | static ALU / fetches (per iteration) | score vs GT | vs original (floor), raw; "
            "after blur |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in _rows(p, "bench"):
        if "ms_median" not in r:
            res = "x".join(map(str, r.get("resolution", []))) or "-"
            rows.append(f"| {r.get('runtime')} | {res} | {r.get('variant', '-')} | {r.get('status')}: "
                        f"{r.get('explanation')} | | | | | | | | |")
            continue
        tq = "-" if r["timer_query_ms"] is None else f"{r['timer_query_ms']:.1f}"
        empty = f" (variant = x{r['empty_pass_ratio']:.1f})" if "empty_pass_ratio" in r else ""
        rows.append(f"| {r['runtime']}: {r['renderer']} | {r['resolution'][0]}x{r['resolution'][1]} | {r['variant']} | "
                    f"{r['ms_median']:.1f} ({r['ms_min']:.1f}-{r['ms_max']:.1f}) | {tq} | {r['clock']} | "
                    f"{r['floor_fetch_ms']:.1f} | {r['fetch_bound_ratio']:.2f} | {r['floor_empty_ms']:.1f}{empty} | "
                    f"{r['static_alu']} / {r['static_fetches']} ({r['static_alu_per_iteration']} / "
                    f"{r['static_fetches_per_iteration']}) | {r.get('error_vs_ground_truth', float('nan')):.3f} | "
                    f"{_vs_original(r)} |")
    return rows


def phones_table(out: Path) -> list[str]:
    """Each bench variant on the paper's phones: Mesa's compilers' dynamic counts through the cost model."""
    p = out / "bench.json"
    if not p.is_file():
        return []
    seen: dict[str, dict] = {}
    for r in _rows(p, "bench"):
        if r.get("phones"):
            seen.setdefault(r["variant"], r["phones"])
    if not seen:
        return []
    cols = list(next(iter(seen.values())))
    base = seen.get("original", {})
    rows = ["| variant | " + " | ".join(f"{c}: cycles/px, model ms (FPS), x original" for c in cols) + " |",
            "|---|" + "---|" * len(cols)]
    for name, ph in seen.items():
        cells = []
        for c in cols:
            x, o = ph.get(c, {}), base.get(c, {})
            if not x.get("ms"):
                cells.append(f"n/a ({x.get('note', '')})")
                continue
            speed = f", {o['ms'] / x['ms']:.2f}x" if o.get("ms") else ""
            cells.append(f"{x['cycles_per_pixel']:.0f}, {x['ms']:.0f} ({x['fps']:.1f}){speed}")
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    return rows


def _vs_original(r: dict) -> str:
    if "floor_raw" not in r:
        return "-"
    return (f"{r['error_vs_original']:.3f} ({r['floor_raw']:.3f}) {r['verdict_raw']}; "
            f"{r['error_vs_original_blurred']:.3f} ({r['floor_blurred']:.3f}) {r['verdict_blurred']}")


def stability_table(out: Path) -> list[str]:
    p = out / "stability.json"
    if not p.is_file():
        return []
    rows = ["| sweep | parameter | metric > threshold | boundary (first failing value) per method |", "|---|---|---|---|"]
    for sw in _rows(p, "stability"):
        b = "; ".join(f"{m}: {'never' if v is None else v}" for m, v in sw["boundary"].items())
        rows.append(f"| {sw['name']} | {sw['parameter']} | {sw['metric']} > {sw['threshold']} | {b} |")
    return rows


def _img(rel: str | None) -> str:
    return f'<img src="{html.escape(rel)}" width="160">' if rel else ""


@dataclass
class Run:
    """One matrix run as the report reads it."""
    out: Path
    records: list[CellRecord]
    base: Path                     # the folder of results.jsonl, which image paths are relative to

    @property
    def counts(self) -> dict[str, int]:
        counts: dict[str, int] = defaultdict(int)
        for r in self.records:
            counts[r.status.value] += 1
        return dict(sorted(counts.items()))

    @property
    def renderers(self) -> list[str]:
        return sorted({r.renderer for r in self.records if r.renderer})

    def rel(self, p: str | None) -> str | None:
        return str((self.base / p).relative_to(self.out)) if p else None


def _html_head(run: Run) -> list[str]:
    out = run.out
    h = ['<!doctype html><meta charset="utf-8"><title>lutao report</title>',
         "<style>body{font-family:sans-serif;margin:1em}table{border-collapse:collapse;font-size:12px}"
         "td,th{border:1px solid #aaa;padding:2px 4px}pre{white-space:pre-wrap;font-size:11px;max-height:20em;overflow:auto}</style>",
         "<h1>lutao conformance report</h1>",
         f"<p>{len(run.records)} cells: " + ", ".join(f"{k} {v}" for k, v in run.counts.items()) + "</p>",
         "<p>Renderers: " + "; ".join(html.escape(x) for x in run.renderers) + "</p>"]
    for name, title in (("pareto.png", "Speed against accuracy"), ("stability.png", "Stability sweeps")):
        if (out / name).is_file():
            h.append(f'<h2>{title}</h2><img src="{name}" width="900">')
    if bench_table(out):
        h.append("<h2>Frame times</h2>" + md_table(bench_table(out)))
    if phones_table(out):
        h.append("<h2>The paper's phones (Mesa's lima and ir3 compilers, cost model)</h2>" + md_table(phones_table(out)))
    if stability_table(out):
        h.append("<h2>Where methods break</h2>" + md_table(stability_table(out)))
    if (out / "claims.md").is_file():
        h.append("<h2>The paper's claims</h2>" + md_table((out / "claims.md").read_text().splitlines()))
    if (out / "ablation.md").is_file():
        h.append(_sections_html((out / "ablation.md").read_text()))
    if (out / "peers.md").is_file():
        h.append(_sections_html((out / "peers.md").read_text()))
        from .peers.run import engines
        for engine in engines():
            if (out / f"peers-{engine}.png").is_file():
                h.append(f'<img src="peers-{engine}.png" width="700">')
    h.append("<h2>Scenes and parameters</h2>" + md_table(scene_table()))
    return h


def _html_profiles(ship: dict[str, list]) -> list[str]:
    h = ["<h2>Device profiles: what ships</h2>"]
    for pname, rows in ship.items():
        good = [x for x in rows if x.shippable]
        h.append(f"<h3>{html.escape(pname)}: {len(good)} of {len(rows)} configurations shippable</h3><table>"
                 "<tr><th>cell</th><th>status</th><th>verdict</th><th>shippable</th><th>note</th></tr>")
        for x in rows:
            c = "#cfe8cf" if x.shippable else "#f4c7c3"
            h.append(f'<tr style="background:{c}"><td>{html.escape(x.cell)}</td><td>{x.status}</td>'
                     f'<td>{x.verdict or "-"}</td><td>{"yes" if x.shippable else "no"}</td><td>{html.escape(x.note)}</td></tr>')
        h.append("</table>")
    return h


IMAGE_ORDER = ("gpu", "reference", "diff", "original", "original_twin", "blurred", "original_blurred", "ground_truth")


def _floor(r: CellRecord) -> str:
    """The LUT's difference from the original beside what another noise seed does to the original."""
    f = r.metrics.get("vs_original_floor")
    if not f:
        return ""
    raw, blur = r.metrics["vs_original"], r.metrics["vs_original_blurred"]
    return (f"{raw['mean']:.3f} ({f['bound_raw']:.3f}) {r.verdicts.get('raw', '')}; "
            f"{blur['mean']:.3f} ({f['bound_blurred']:.3f}) {r.verdicts.get('blurred', '')}")


def _html_row(run: Run, r: CellRecord) -> str:
    c = r.cell
    lut = " ".join(str(v) for v in (c.lut_encoding, c.lut_format, c.lut_filter) if v)
    if c.premultiplied:
        lut += " premult"
    why = html.escape(r.explanation)
    if r.log:
        why += f"<details><summary>log</summary><pre>{html.escape(r.log)}</pre></details>"
    imgs = "".join(_img(run.rel(r.images.get(k))) for k in IMAGE_ORDER)
    return (f'<tr><td>{html.escape(r.id)}</td><td>{c.target}</td><td>{r.precision}</td>'
            f'<td>{html.escape(lut)}</td><td style="background:{COLOURS.get(r.status.value, "#fff")}">{r.status.value}</td>'
            f'<td style="background:{VERDICT_COLOURS.get(r.verdict or "", "#fff")}">{r.verdict or "-"}</td>'
            f'<td>{_m(r, "vs_reference", "fail_percent")}</td><td>{_m(r, "vs_reference", "ambiguous_percent")}</td>'
            f'<td>{_floor(r)}</td><td>{_m(r, "vs_ground_truth", "score")}</td>'
            f'<td>{_m(r, "vs_ground_truth", "mean")}</td><td>{why}</td><td>{imgs}</td></tr>')


def html_page(run: Run) -> str:
    h = _html_head(run) + _html_profiles(shippable(run.records))
    h.append("<h2>Matrix</h2><table><tr><th>cell</th><th>target</th><th>precision</th><th>LUT</th><th>status</th>"
             "<th>verdict</th><th>vs ref fail%</th><th>ambiguous%</th><th>vs original (noise floor): raw; after blur</th>"
             "<th>score vs GT</th><th>vs GT mean</th><th>why</th><th>" + " | ".join(IMAGE_ORDER) + "</th></tr>")
    h += [_html_row(run, r) for r in sorted(run.records, key=lambda r: r.id)]
    h.append("</table>")
    return "\n".join(h) + "\n"


def _md_mediump(records: list[CellRecord]) -> list[str]:
    stage_rows = [r for r in records if r.metrics.get("mediump_by_stage")]
    if not stage_rows:
        return []
    stages_ = list(stage_rows[0].metrics["mediump_by_stage"])
    md = ["", "## Where mediump changes the image (reference model, one stage at binary16 at a time)", "",
          "Mean |AO change| (percent of pixels changed by more than one sample).", "",
          "| cell | all stages | " + " | ".join(stages_) + " |", "|---|---|" + "---|" * len(stages_)]
    for r in stage_rows:
        m = r.metrics
        allm = m["mediump_vs_highp_model"]
        cells = [f"{allm['mean']:.4f} ({allm['fail_percent']:.1f}%)"]
        for st in stages_:
            x = m["mediump_by_stage"].get(st)
            cells.append("-" if x is None else f"{x['mean']:.4f} ({x['fail_percent']:.1f}%)")
        md.append(f"| {r.id} | " + " | ".join(cells) + " |")
    return md


def markdown(run: Run) -> str:
    out, records = run.out, run.records
    md = ["# lutao report", "", f"{len(records)} cells: " + ", ".join(f"{k} {v}" for k, v in run.counts.items()), "",
          "Renderers: " + "; ".join(run.renderers), ""]
    if (out / "claims.md").is_file():
        md += [(out / "claims.md").read_text(), ""]
    if bench_table(out):
        md += ["## Frame times", "", *bench_table(out), ""]
    if (out / "ablation.md").is_file():
        md += [(out / "ablation.md").read_text(), ""]
    if (out / "peers.md").is_file():
        md += [(out / "peers.md").read_text(), ""]
    if phones_table(out):
        md += ["## The paper's phones (Mesa's lima and ir3 compilers, cost model)", "",
               "Not measured on a phone: dynamic issue cycles per pixel from the compilers' disassembly "
               "(`lutao cost`), through harness/phones/phones.toml's fragment-bound model at the phone's "
               "resolution. Mesa's open drivers, not the vendors' drivers the paper ran.", "",
               *phones_table(out), ""]
    if stability_table(out):
        md += ["## Where methods break", "", *stability_table(out), ""]
    md += ["## Scenes and the shader's parameters in their world units", "",
           "_SampleRange = 2048 R / (2 far tan(fov/2)), _Area = 2048 R / far, _Falloff = 2048 * 0.02 R / far, "
           "_NoiseFactor = width / 16 (see harness/scenes/scene.py: shader_params).", "", *scene_table(), ""]
    md += ["## Shippable per device profile", ""]
    for pname, rows in shippable(records).items():
        good = [x.cell for x in rows if x.shippable]
        md.append(f"- **{pname}**: {len(good)} of {len(rows)} shippable" + (": " + ", ".join(good[:8]) if good else ""))
    md += ["", "## Cells that are not pass", ""]
    md += [f"- `{r.id}`: {r.status.value} -- {r.explanation}" for r in records if r.status.value != "pass"]
    md += _md_mediump(records)
    md += ["", "## Verdicts (LUT against the original algorithm, against the noise floor)", "",
           "Mean |difference| from the original, with in brackets the floor's bound (the original against itself "
           "under other noise seeds), raw and after the 16x16 depth-aware blur.", "",
           "| cell | status | verdict | vs original (floor): raw; after blur | score vs GT |", "|---|---|---|---|---|"]
    md += [f"| {r.id} | {r.status.value} | {r.verdict} | {_floor(r)} | {_m(r, 'vs_ground_truth', 'score')} |"
           for r in sorted(records, key=lambda r: r.id) if r.verdict]
    return "\n".join(md) + "\n"


def load_run(out: Path) -> Run:
    from .files import link_problem
    for p in (out / "matrix", out / "matrix" / RESULTS, out / RESULTS):
        link = link_problem(p)
        if link:
            raise LutaoError(f"{p} is {link}; remove the link, or give the --out of a `lutao matrix` run")
        if p.name == RESULTS and p.is_dir():
            raise LutaoError(f"{p} is a folder, not the results file `lutao matrix` writes; move it away and run "
                             "`lutao matrix` again")
    results = out / "matrix" / RESULTS if (out / "matrix" / RESULTS).is_file() else out / RESULTS
    # The last record of each cell, as the matrix keeps it: a record duplicated (a copy, a merge by
    # hand) or a retry is one cell, not two.
    records = list(latest(read_records(results)).values())
    if not records:
        raise LutaoError(f"{results} has no results; run `lutao matrix` first")
    return Run(out, records, results.parent)


def render(out: Path) -> tuple[Path, Path]:
    """report.html and summary.md in `out`, from out/matrix/results.jsonl (and bench, stability)."""
    run = load_run(out)
    page, summary = out / "report.html", out / "summary.md"
    try:
        texts = html_page(run), markdown(run)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as e:
        # A result file that parses but does not hold what lutao writes (edited, or from another version).
        raise LutaoError(f"{out}: a result file there (results.jsonl, bench.json, stability.json, cost.json) "
                         f"does not hold what lutao writes ({type(e).__name__}: {e}); rerun the command that "
                         "wrote it") from None
    for path, text in zip((page, summary), texts, strict=True):
        atomic_write(path, text)
    return page, summary
