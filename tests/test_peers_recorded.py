"""lutao peers from recorded numbers (no browser, no timing): each peer's presets as its own source
cites them, a planted mis-read of N8AO (scored sRGB-encoded) changing the claim row, and the intensity
exponent fit that shows a method's shape apart from its level."""

from __future__ import annotations

import json

import numpy as np
import pytest

from harness import scenes
from harness.errors import LutaoError
from harness.peers import compare, fit, run
from harness.stages import score, verdict

from .checkout import REPO_ROOT

RES = (160, 90)


def test_each_peer_runs_at_its_presets_each_cited_from_its_own_source() -> None:
    """Every combination of a peer's `presets` lists runs radius-matched (the one its defaults are
    runs once, as the matched entry); --quick runs only its `fastest`; every `source` line cites a
    file and lines that exist in the pinned packages."""
    sc = scenes.load("crease")
    full = run.entries(sc, *RES)
    quick = run.entries(sc, *RES, quick=True)
    for p in run.config()["peer"]:
        mine = [e for e in full if e.kind == p["name"] and e.setting == "preset"]
        n = int(np.prod([len(v) for v in p["presets"].values()]))
        assert len(mine) == n - 1, p["name"]
        matched = dict(next(e for e in full if e.name == f"{p['name']} (matched)").settings)
        for e in mine:
            s = dict(e.settings)
            assert {k: s[k] for k in matched} == matched and {k: s[k] for k in p["presets"]} != p["defaults"]
        [fast] = [e for e in quick if e.kind == p["name"] and e.setting == "preset"]
        assert dict(fast.settings) == matched | p["fastest"]
    n8 = next(p for p in run.config()["peer"] if p["name"] == "n8ao")
    assert {e.name for e in quick if e.kind == "n8ao"} == {"n8ao (defaults)", "n8ao (matched)",
                                                          "n8ao (matched, Performance, halfRes)"}
    assert "Neural-High" in n8["presets"]["qualityMode"] and n8["presets"]["halfRes"] == [False, True]


def test_every_preset_citation_names_lines_that_exist_in_the_pinned_package() -> None:
    import re

    from harness import npm
    from harness.errors import ToolMissing
    try:
        root = npm.node_modules(install=False)
    except ToolMissing as e:
        pytest.skip(f"the pinned npm packages are not installed: {e}")
    if not root.is_dir():
        pytest.skip("the pinned npm packages are not installed")
    for p in run.config()["peer"]:
        for cite in p["source"]:
            m = re.match(r"([\w./-]+):(\d+)(?:-(\d+))?", cite)
            assert m, cite
            f = root / m[1]
            assert f.is_file() and f.read_text().count("\n") >= int(m[3] or m[2]), cite


DATA = REPO_ROOT / "tests" / "data"


def _recorded(encode=None) -> dict:
    """The recorded quick run (bench/peers_recorded.py), N8AO's rows scored from its recorded images,
    read as given or through `encode` (a planted mis-read)."""
    rec = json.loads((DATA / "peers_recorded.json").read_text())
    images = np.load(DATA / "peers_n8ao.npz")
    res = tuple(rec["resolution"])
    for r in rec["rows"]:
        if r["kind"] == "n8ao":
            for sn in rec["scenes"]:
                ao = images[f"{r['entry']}|{sn}"] / 255.0
                r["scores"][sn] = run.score_of(encode(ao) if encode else ao, scenes.load(sn), res)["score"]
            r["score_mean"] = float(np.mean(list(r["scores"].values())))
    return rec


def test_a_planted_srgb_misread_of_n8ao_changes_the_claim_row() -> None:
    """Recorded numbers, no timing: N8AO's recorded images scored as read (linearly) give the recorded
    scores; scored sRGB-encoded (gammaCorrection left at its default) each radius-matched setting
    scores worse on every scene, its defaults (which over-occlude) better -- 0.365 on crease, the
    figure the harness published while it read N8AO so -- and the claim row for three.js changes;
    Babylon.js's does not."""
    raw = json.loads((DATA / "peers_recorded.json").read_text())
    linear, planted = _recorded(), _recorded(compare.srgb_encode)
    for a, b, r in zip(linear["rows"], planted["rows"], raw["rows"], strict=True):
        if r["kind"] == "n8ao":
            for sn in raw["scenes"]:
                assert a["scores"][sn] == pytest.approx(r["scores"][sn], abs=2e-3), (r["entry"], sn)
                if r["setting"] == "defaults":
                    assert b["scores"][sn] < a["scores"][sn] - 0.002, (r["entry"], sn)
                else:
                    assert b["scores"][sn] > a["scores"][sn] + 0.002, (r["entry"], sn)
    assert next(r for r in planted["rows"] if r["entry"] == "n8ao (defaults)")["scores"]["crease"] == pytest.approx(0.365, abs=3e-3)
    [three, babylon] = compare.claim(linear)
    [three_p, babylon_p] = compare.claim(planted)
    assert three != three_p and babylon == babylon_p
    best = min((r for r in linear["rows"] if r["kind"] == "n8ao"), key=lambda r: r["score_mean"])
    said = [x for x in three["reasons"] if x.startswith(f"{best['entry']} scores better")]
    assert said and f"crease {best['scores']['crease']:.3f} vs" in said[0], three["reasons"]


def test_the_exponent_fit_scores_as_score_py_and_finds_a_planted_exponent() -> None:
    """fit.Target scores AO^k exactly as score.score does, and the fit recovers the exponent of ground
    truth drawn as GT^(1/2) (one step of 2^(1/8)) at the score ground truth itself has."""
    size = verdict.thresholds()["vs_original"]["blur_size"]
    targets, images, truth = {}, {}, {}
    for sn in ("crease", "contact"):
        sc = scenes.load(sn)
        g, gt = scenes.gbuffer(sc, *RES), score.ground_truth(sc, *RES)
        targets[sn] = fit.Target.of(gt.ao, gt.mask, g.encoded, size)
        noisy = np.clip(gt.ao + np.random.default_rng(1).normal(0, 0.05, gt.ao.shape), 0, 1)
        for k, got in zip((1.0, 2.0), targets[sn].scores(noisy, [1.0, 2.0]), strict=True):
            assert got == pytest.approx(score.score(noisy ** k, gt.ao, gt.stderr, g.encoded, gt.mask, size).score, abs=1e-12)
        images[sn] = np.sqrt(gt.ao)
        truth[sn] = score.score(gt.ao, gt.ao, gt.stderr, g.encoded, gt.mask, size).score
    f = fit.fit({"planted": images}, targets.__getitem__)["planted"]
    assert abs(np.log2(f["exponent"]) - 1.0) <= 1 / 8 + 1e-9, f
    assert f["score_mean"] <= np.mean(list(truth.values())) + 2e-3, (f, truth)


def test_the_fitted_score_shows_shape_apart_from_level() -> None:
    """The planted sRGB mis-read moves N8AO's level (its as-drawn score) a long way and its shape (the
    score at its fitted exponent) hardly at all; the fitted exponent moves by about sRGB's 2.2-2.4."""
    rec = json.loads((DATA / "peers_recorded.json").read_text())
    images = np.load(DATA / "peers_n8ao.npz")
    res = tuple(rec["resolution"])
    size = verdict.thresholds()["vs_original"]["blur_size"]
    targets = {}
    for sn in rec["scenes"]:
        sc = scenes.load(sn)
        gt = score.ground_truth(sc, *res)
        targets[sn] = fit.Target.of(gt.ao, gt.mask, scenes.gbuffer(sc, *res).encoded, size)
    entry = "n8ao (matched)"
    lin = {sn: images[f"{entry}|{sn}"] / 255.0 for sn in rec["scenes"]}
    enc = {sn: compare.srgb_encode(a) for sn, a in lin.items()}
    f = fit.fit({"linear": lin, "srgb": enc}, targets.__getitem__)
    drawn = {k: np.mean([targets[sn].scores(v[sn], [1.0])[0] for sn in v]) for k, v in (("linear", lin), ("srgb", enc))}
    assert drawn["srgb"] - drawn["linear"] > 0.005, drawn
    assert abs(f["srgb"]["score_mean"] - f["linear"]["score_mean"]) < 0.25 * (drawn["srgb"] - drawn["linear"]), (f, drawn)
    assert 1.8 <= f["srgb"]["exponent"] / f["linear"]["exponent"] <= 2.8, f


def _with_rounds(rec: dict, rounds: int = 9, seed: int = 3) -> dict:
    """The recorded rows with per-round whole-frame times: each entry's recorded effect time over a
    shared per-round scene time, with the round-to-round drift a loaded machine has (seeded)."""
    rng = np.random.default_rng(seed)
    scene = 100.0 * (1 + 0.2 * rng.random(rounds))
    for r in rec["rows"]:
        r["frame_ms"] = [float(s + r["ms_median"] * (1 + 0.05 * rng.standard_normal())) for s in scene]
    return rec


def test_the_frontier_answers_every_peer_setting_and_a_slower_lutao_changes_it() -> None:
    """Recorded numbers, no timing. Every peer setting is a frontier row; a peer's defaults, matched
    radius and fastest preset are the ones the claim must beat. Where a lutao entry dominates a
    setting, it is at most that setting's score on every scene and its per-round time ratio's median
    is at most 1.0. A planted slower lutao (each round 10% over the slowest peer) leaves those settings undominated and names
    the nearest lutao entry with its ratio."""
    rec = _with_rounds(_recorded())
    [three, babylon] = compare.claim(rec)
    for c in (three, babylon):
        peers = [r for r in rec["rows"] if r["engine"] == c["engine"] and r["kind"] != "lutao"]
        assert sorted(f["peer"] for f in c["frontier"]) == sorted(r["entry"] for r in peers)
    required = {f["peer"] for c in (three, babylon) for f in c["frontier"] if f["required"]}
    assert {"n8ao (defaults)", "n8ao (matched)", "n8ao (matched, Performance, halfRes)",
            "babylon-ssao2 (matched, samples 8, ssaoRatio 0.5)"} <= required
    assert "three-gtao (matched, samples 8)" in required and "three-ssao (matched, kernelSize 16)" in required
    rows = {r["entry"]: r for r in rec["rows"]}
    beaten = [f for c in (three, babylon) for f in c["frontier"] if f["dominated_by"]]
    assert beaten, "the recorded quick run has lutao ahead of some peer settings"
    for f in beaten:
        m, p = rows[f["dominated_by"]], rows[f["peer"]]
        assert all(m["scores"][s] <= p["scores"][s] for s in rec["scenes"]) and f["ratio"]["median"] <= 1.0
        assert f["ratio"]["rounds"] == 9 and f["ratio"]["min"] <= f["ratio"]["median"] <= f["ratio"]["max"]
    slow = _with_rounds(_recorded())
    slowest = [max(ts) for ts in zip(*(r["frame_ms"] for r in slow["rows"]), strict=True)]
    for r in slow["rows"]:
        if r["kind"] == "lutao":
            r["frame_ms"] = [1.1 * t for t in slowest]
    front = {f["peer"]: f for c in compare.claim(slow) for f in c["frontier"]}
    for f in beaten:
        g = front[f["peer"]]
        assert g["dominated_by"] is None and g["ratio"]["median"] > 1.0, g
    md = "\n".join(compare.markdown(slow, compare.claim(slow)))
    assert "peer settings still ahead: " in md and f"| {beaten[0]['peer']} |" in md


def test_a_lutao_entry_worse_on_one_scene_does_not_dominate_and_the_scene_is_named() -> None:
    """One scene a few thousandths worse is enough to lose a setting; the row names the scene and
    both scores."""
    rec = _with_rounds(_recorded())
    [three, _] = compare.claim(rec)
    f = next((f for f in three["frontier"] if f["dominated_by"]), None)
    if f is None:
        pytest.skip("the recorded run has no three.js setting lutao dominates")
    for r in rec["rows"]:
        if r["engine"] == "three" and r["kind"] == "lutao":
            peer = next(x for x in rec["rows"] if x["entry"] == f["peer"])
            r["scores"]["crease"] = peer["scores"]["crease"] + 0.003
    g = next(x for x in compare.claim(rec)[0]["frontier"] if x["peer"] == f["peer"])
    assert g["dominated_by"] is None and "crease" in g["lost"]
    assert g["lost"]["crease"][1] == pytest.approx(g["lost"]["crease"][0] + 0.003)


def test_the_heavy_scene_is_the_time_scene_with_tens_of_thousands_of_triangles_on_its_floor() -> None:
    """peers.toml [run.heavy]: the time scene's camera and primitives, plus instanced spheres resting on
    its floor inside the configured area and outside its box, tens of thousands of triangles in all,
    the same every run (seeded)."""
    from harness.peers import scene_spec
    rc = run.config()["run"]
    cfg, sc = rc["heavy"], scenes.load(rc["time_scene"])
    plain, heavy = scene_spec.spec(sc, 640, 360), scene_spec.heavy(sc, 640, 360, cfg)
    assert heavy["camera"] == plain["camera"] and heavy["primitives"][:-1] == plain["primitives"]
    inst = heavy["primitives"][-1]
    assert inst["type"] == "instances" and len(inst["at"]) == cfg["instances"]
    assert 10_000 <= heavy["triangles"] == scene_spec.triangles(cfg) < 1_000_000
    x0, z0, x1, z1 = cfg["area"]
    box = next(p for p in sc.primitives if p["type"] == "box")
    for x, y, z in inst["at"]:
        assert y == cfg["radius"] and x0 <= x <= x1 and z0 <= z <= z1
        assert not (box["min"][0] - y <= x <= box["max"][0] + y and box["min"][2] - y <= z <= box["max"][2] + y)
    assert scene_spec.heavy(sc, 640, 360, cfg) == heavy


def _with_heavy(rec: dict) -> dict:
    """Each row's heavy-scene timing: its recorded per-round frames again (the same ratios as on the
    time scene), so that only a planted change moves the heavy column."""
    for r in rec["rows"]:
        r["heavy"] = {"ms_median": r["ms_median"], "frame_ms_median": float(np.median(r["frame_ms"])),
                      "frame_ms": list(r["frame_ms"])}
    return rec


def test_a_lutao_slower_on_the_heavy_scene_alone_loses_what_it_dominated() -> None:
    """Recorded numbers, no timing. With heavy-scene times that change no ratio the frontier is the one
    without them; a planted lutao 10% over the slowest peer on the heavy scene only (a second scene
    render it pays and the peer does not) leaves every setting it dominated undominated, its time ratio
    on the time scene still at most 1.0 and its heavy ratio over 1.0, and the table prints both."""
    plain = compare.claim(_with_rounds(_recorded()))
    same = compare.claim(_with_heavy(_with_rounds(_recorded())))
    assert [[(f["peer"], f["dominated_by"]) for f in c["frontier"]] for c in plain] == \
        [[(f["peer"], f["dominated_by"]) for f in c["frontier"]] for c in same]
    beaten = [f for c in same for f in c["frontier"] if f["dominated_by"]]
    assert beaten and all(f["ratio_heavy"]["median"] <= 1.0 for f in beaten)
    slow = _with_heavy(_with_rounds(_recorded()))
    slowest = [max(ts) for ts in zip(*(r["heavy"]["frame_ms"] for r in slow["rows"]), strict=True)]
    for r in slow["rows"]:
        if r["kind"] == "lutao":
            r["heavy"]["frame_ms"] = [1.1 * t for t in slowest]
            r["heavy"]["ms_median"] = float(np.median(slowest)) * 1.1
    claims = compare.claim(slow)
    front = {f["peer"]: f for c in claims for f in c["frontier"]}
    for f in beaten:
        g = front[f["peer"]]
        assert g["dominated_by"] is None and g["ratio"]["median"] <= 1.0 < g["ratio_heavy"]["median"], g
    slow["heavy_scene"] = {"name": "crease (heavy)", "triangles": 76800, "config": {}}
    md = "\n".join(compare.markdown(slow, claims))
    assert "| heavy time ratio |" in md and "76,800 triangles more" in md
    peer = beaten[0]["peer"]
    row = next(line for line in md.splitlines() if f"| {peer} |" in line and "none (nearest" in line)
    assert f"| {front[peer]['ratio_heavy']['median']:.2f} [" in row


def test_lutaos_own_speed_settings_are_frontier_entries_in_both_engines() -> None:
    """peers.toml [[lutao]] `settings`: lutao's documented speed setting (scale 0.5, lutao-effect.js) on
    hbao.fast and hbao in both engines, each an entry drawn through its variant's own bundle with the
    parameter set, cited, and refused where its variant is not exported. Recorded numbers, no timing:
    a setting's row is a lutao frontier entry like a variant's (here a planted one, the recorded hbao
    row with 0.8 of the peer's per-round frames, dominates the Babylon SSAO ratio-0.5 setting the
    recorded run leaves undominated), and the claim's default stays the default export as it ships."""
    cfg = run.config()
    sc = scenes.load("crease")
    for lu in cfg["lutao"]:
        got = {e.name: e for e in run.entries(sc, *RES, (lu["engine"],)) if e.kind == "lutao" and e.settings}
        for v in ("hbao.fast", "hbao"):
            e = got[f"lutao {v} (scale 0.5) ({lu['engine']})"]
            assert e.variant == v and dict(e.settings) == {"scale": 0.5} and v in lu["variants"]
            assert e.js("/b/")["settings"] == {"scale": 0.5}
        assert all("lutao-effect.js" in st["source"] for st in lu["settings"])
    with pytest.raises(LutaoError, match="which its variants do not export"):
        run.lutao_settings({"engine": "three", "variants": ["hbao"], "settings": [{"variant": "hbao.fast",
                                                                                 "scale": 0.5, "source": "x"}]})
    rec = _with_rounds(_recorded())
    peer = "babylon-ssao (matched, ssaoRatio 0.5)"
    before = next(f for f in compare.claim(rec)[1]["frontier"] if f["peer"] == peer)
    assert before["dominated_by"] is None
    rows = {r["entry"]: r for r in rec["rows"]}
    p = rows[peer]
    better = dict(rows["lutao hbao (babylon)"], entry="lutao hbao (scale 0.5) (babylon)", settings={"scale": 0.5},
                  frame_ms=[0.8 * t for t in p["frame_ms"]])
    better["scores"] = {s: min(better["scores"][s], p["scores"][s]) for s in rec["scenes"]}
    rec["rows"].append(better)
    [_, babylon] = compare.claim(rec)
    after = next(f for f in babylon["frontier"] if f["peer"] == peer)
    assert after["dominated_by"] == better["entry"] and after["ratio"]["median"] == pytest.approx(0.8)
    assert babylon["lutao"] == f"lutao {compare.DEFAULT} (babylon)"
