"""Bench and stability: the pieces that decide what the charts and tables say."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from harness.bench import bench, stability
from harness.bench.chart import claims, pareto_front
from harness.bench.static_cost import static_cost


def test_pareto_front_keeps_only_undominated_points() -> None:
    pts = [(1.0, 5.0), (2.0, 2.0), (3.0, 3.0), (4.0, 1.0), (2.5, 2.0)]
    # (3, 3) is beaten by (2, 2) on both; (2.5, 2) by (2, 2) on time at equal error.
    assert pareto_front(pts) == [0, 1, 3]


def test_clock_choice_distrusts_a_timer_that_misses_the_draw() -> None:
    assert bench.trusted_clock(258.0, 1.4).startswith("wall (GPU timer does not cover")
    assert bench.trusted_clock(100.0, 97.0) == "wall, confirmed by GPU timer"
    assert bench.trusted_clock(100.0, None) == "wall (no GPU timer)"


def test_each_fetch_floor_has_its_variants_fetch_count() -> None:
    cfg = bench.config()
    for v in cfg["variant"]:
        p = bench.ao_pass(v["passes"])
        floor = bench.fetch_floor(cfg, v)
        assert static_cost(floor["shader"], floor["variant"])["static_fetches"] == \
            static_cost(p["shader"], p["variant"])["static_fetches"], v["name"]


def test_static_cost_counts_per_iteration_and_total() -> None:
    c = static_cost("ssao_lut", "default")
    assert c["static_fetches_per_iteration"] == 2 and c["static_fetches"] == 2 * 16 + 1
    assert c["static_alu"] > c["static_alu_per_iteration"] * 16 * 0.9
    assert static_cost("floor_empty", "default")["static_fetches"] == 0


def test_sweep_boundary_is_the_first_failing_value() -> None:
    s = stability.Sweep("x", "p", [1.0, 2.0, 3.0, 4.0], {"a": [0.0, 0.1, 0.5, float("nan")], "b": [0.0] * 4},
                        0.2, "m", "")
    assert s.boundary() == {"a": 3.0, "b": None}
    assert s.to_json()["fails_at"] == {"a": [3.0, 4.0], "b": []}


def test_quick_stability_emits_every_sweep(tmp_path: Path) -> None:
    data = stability.run(tmp_path, quick=True)
    assert {d["name"] for d in data} == {"depth", "normals", "mediump", "radius", "resolution", "edges", "storage", "noise"}
    assert (tmp_path / "stability.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "stability.json").read_text()) == json.loads(json.dumps(data))
    for d in data:
        assert all(len(v) == len(d["values"]) for v in d["errors"].values())


def test_bench_records_two_clocks_floors_and_accuracy(gl_ok: None, wgpu_ok: None, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = bench.config()
    small = dict(cfg, resolutions=[[64, 64]], quick_resolutions=[[64, 64]], quick_runs=3,
                 quick_accuracy_scenes=["crease"], accuracy_resolution=[48, 48],
                 variant=[dict(v, quick=True) for v in cfg["variant"]
                          if v["name"] in ("original", "lut-paper", "lut-halfres-upsample", "lut-paper-rgba4")])
    monkeypatch.setattr(bench, "config", lambda: small)
    recs = bench.run(tmp_path, quick=True)
    timed = [r for r in recs if "ms_median" in r]
    assert {r["runtime"] for r in timed} == {"gl", "wgpu"} and len(timed) == 7
    skipped = [r for r in recs if r.get("status") == "unsupported"]
    assert [(r["variant"], r["runtime"]) for r in skipped] == [("lut-paper-rgba4", "wgpu")]   # WebGPU has no 4444
    for r in timed:
        assert 0 < r["ms_min"] <= r["ms_median"] <= r["ms_max"]
        assert r["timer_query_ms"] is not None and r["clock"].startswith("wall")
        assert r["floor_fetch_ms"] > 0 and r["floor_empty_ms"] > 0
        assert np.isfinite(r["error_vs_ground_truth"]) and np.isfinite(r["error_vs_original"])
    orig = next(r for r in timed if r["variant"] == "original")
    assert orig["error_vs_original"] < 1e-6          # the original against itself
    for f in ("bench.json", "pareto.png", "pareto.svg", "claims.md"):
        assert (tmp_path / f).is_file(), f


def test_claims_table_reads_the_measurements(tmp_path: Path) -> None:
    rec = {"resolution": [1920, 1080], "renderer": "llvmpipe x", "static_alu": 1, "static_fetches": 1,
           "error_vs_original": 0.0, "accuracy_scenes": ["crease"], "accuracy_resolution": [96, 96]}
    judged = {"floor_raw": 0.087, "floor_blurred": 0.012}
    rows = [dict(rec, variant="original", runtime="gl", ms_median=100.0),
            dict(rec, **judged, variant="lut-paper", runtime="gl", ms_median=25.0, error_vs_original=0.094,
                 error_vs_original_blurred=0.031, verdict_raw="degraded", verdict_blurred="broken"),
            dict(rec, **judged, variant="lut-corrected", runtime="gl", ms_median=30.0, error_vs_original=0.002,
                 error_vs_original_blurred=0.001, verdict_raw="faithful", verdict_blurred="faithful")]
    text = claims(rows, tmp_path).read_text()
    assert "4.00x" in text and "holds on gl" in text
    assert "nearly true at the noise floor, false after the blur" in text
    assert "after the blur 0.031 against 0.012 (broken)" in text and "the corrected LUT is faithful" in text


def test_fastest_at_the_originals_accuracy_is_chosen_by_score_then_time() -> None:
    from harness.bench.chart import fastest_at_original_accuracy

    def row(v: str, ms: float, score: float) -> dict:
        return {"variant": v, "runtime": "gl", "renderer": "r", "resolution": [8, 8], "ms_median": ms,
                "error_vs_ground_truth": score}
    rows = [row("original", 90, 0.130), row("fast-but-worse", 10, 0.140), row("as-good", 30, 0.130),
            row("better-slower", 45, 0.120)]
    [d] = fastest_at_original_accuracy(rows)
    assert (d["best"], d["speedup"], d["goal_3x"]) == ("as-good", 3.0, True)
    assert d["fastest"] == "fast-but-worse"
    [d] = fastest_at_original_accuracy([row("original", 90, 0.130), row("worse", 10, 0.131)])
    assert d["best"] is None and d["fastest"] == "worse" and not d["goal_3x"]


def test_the_goal_is_judged_scene_by_scene_not_by_the_mean() -> None:
    """A variant better on average but worse on one scene is not 'at the original's accuracy'."""
    from harness.bench.chart import fastest_at_original_accuracy

    def row(v: str, ms: float, scores: dict[str, float]) -> dict:
        return {"variant": v, "runtime": "gl", "renderer": "r", "resolution": [8, 8], "ms_median": ms,
                "error_vs_ground_truth": sum(scores.values()) / len(scores),
                "per_scene": [{"scene": k, "score": x} for k, x in scores.items()]}
    rows = [row("original", 90, {"a": 0.10, "b": 0.03}), row("better-mean", 10, {"a": 0.05, "b": 0.031}),
            row("every-scene", 45, {"a": 0.10, "b": 0.03})]
    [d] = fastest_at_original_accuracy(rows)
    assert d["best"] == "every-scene" and not d["goal_3x"]
    assert d["best_mean"]["variant"] == "better-mean" and d["best_mean"]["worst_scene"] == "b"
    assert d["best_3x"]["variant"] == "better-mean"
    assert abs(d["best_3x"]["worst_scene_excess"] - 0.001) < 1e-12


def test_score_tolerance_admits_only_what_the_score_cannot_resolve() -> None:
    from harness.bench.chart import fastest_at_original_accuracy
    rows = [{"variant": v, "runtime": "wgpu", "renderer": "r", "resolution": [8, 8], "ms_median": ms,
             "error_vs_ground_truth": sc} for v, ms, sc in
            (("original", 500, 0.13345), ("same-program", 50, 0.13346), ("worse", 40, 0.1345))]
    assert fastest_at_original_accuracy(rows, 0.0)[0]["best"] is None
    d = fastest_at_original_accuracy(rows, 1e-4)[0]
    assert d["best"] == "same-program" and d["goal_3x"]


@pytest.mark.usefixtures("wgpu_ok")
def test_interleaved_chains_keep_each_chains_rounds_and_isolate_one_a_runtime_cannot_draw() -> None:
    from harness.stages import inputs, render
    cfg = bench.config()
    rgba4 = next(v for v in cfg["variant"] if v["name"] == "lut-paper-rgba4")["passes"]
    chains = {"empty": ([cfg["floors"]["empty"]], "wgsl"), "rgba4": (rgba4, "wgsl"),
              "original": ([{"shader": "ssao_reflect", "variant": "default"}], "wgsl")}
    t = bench.time_chains(chains, "crease", (32, 32), 3, render.renderer("wgpu"))
    assert list(t) == ["empty", "rgba4", "original"]
    assert isinstance(t["rgba4"], inputs.Unsupported) and "rgba4" in str(t["rgba4"])
    for k in ("empty", "original"):
        assert len(t[k]["ms_runs"]) == 3 and t[k]["ms_min"] <= t[k]["ms_median"] <= t[k]["ms_max"]
        assert t[k]["timer_query_ms"] is not None


def test_a_speedup_just_short_of_the_goal_is_not_printed_as_the_goal() -> None:
    from harness.bench.chart import speedup_text
    assert speedup_text(2.998) == "2.99x" and speedup_text(3.0) == "3.00x" and speedup_text(7.625) == "7.62x"
