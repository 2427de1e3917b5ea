"""The peers' adapters feed each peer lutao's scene and read back its AO alone; the claim is
answered from the numbers. Each check can fail: a camera 5 degrees off fails the geometry check, a
painted scene must not change what is read back."""

from __future__ import annotations

import json

import numpy as np
import pytest

from harness import scenes
from harness.errors import LutaoError
from harness.peers import compare, run

from .checkout import REPO_ROOT

pytestmark = pytest.mark.timing
RES = (160, 90)


@pytest.fixture(scope="module")
def page(browser_ok: None):
    p = run.Page()
    yield p
    p.close()


def _entry(name: str, res=RES, scene: str = "crease") -> run.Entry:
    return next(e for e in run.entries(scenes.load(scene), *res) if e.name == name)


@pytest.mark.parametrize("engine", ["three", "babylon"])
def test_each_engine_rebuilds_lutaos_scenes_and_a_wrong_fov_fails(page: run.Page, engine: str) -> None:
    bound = run.config()["geometry"]
    e = _entry(f"lutao hbao.d8 ({engine})")
    for name in ("crease", "contact", "steps"):
        sc = scenes.load(name)
        _, g = run.render(page, sc, RES, e)
        err = run.geometry_error(g, sc, RES)
        assert all(err[k] <= bound[k] for k in bound), (name, err)
    sc = scenes.load("crease")
    _, g = run.render(page, sc, RES, e, fov_offset=5.0)
    err = run.geometry_error(g, sc, RES)
    assert any(err[k] > bound[k] for k in bound), err


def test_the_heavy_scene_draws_its_instances_in_both_engines_alike(page: run.Page) -> None:
    """The time scene made heavy (peers.toml [run.heavy]) draws its spheres on crease's floor: in each
    engine a tenth of the pixels come nearer than the plain scene's (none farther), and the two engines
    put them in the same pixels at the same depth. A heavy scene that drew nothing fails here."""
    from harness.reference.ssao import decode_depth_bytes
    sc, cfg = scenes.load("crease"), run.config()["run"]["heavy"]
    depth = {}
    for engine in ("three", "babylon"):
        e = _entry(f"lutao hbao.d8 ({engine})")
        _, plain = run.render(page, sc, RES, e)
        _, heavy = run.render(page, sc, RES, e, heavy_cfg=cfg)
        dp, dh = (decode_depth_bytes(np.round(np.clip(g, 0, 1) * 255).astype(np.uint8)) for g in (plain, heavy))
        assert np.mean(dh < dp - 1e-3) > 0.05 and not np.any(dh > dp + 1e-3), engine
        depth[engine] = dh
    assert np.mean(np.abs(depth["three"] - depth["babylon"]) > 1e-3) < 0.002


PEERS = [p["name"] for p in run.config()["peer"]]


@pytest.mark.parametrize("peer", PEERS)
def test_each_peer_reads_back_its_ao_not_the_composite(page: run.Page, peer: str) -> None:
    sc = scenes.load("crease")
    e = _entry(f"{peer} (matched)")
    white, _ = run.render(page, sc, RES, e)
    red, _ = run.render(page, sc, RES, e, colour=(1.0, 0.2, 0.1))
    assert np.abs(white[..., 0] - white[..., 1]).max() < 1e-3 and np.abs(white[..., 0] - white[..., 2]).max() < 1e-3
    assert np.abs(white - red).max() <= 1.5 / 255, "the read-back depends on the surfaces' colour: not the AO alone"
    ao = run.ao_of(white)
    g = scenes.gbuffer(sc, *RES)
    assert ao[g.mask].min() < 0.98, "no occlusion at all where the crease is"


def test_the_peers_are_the_versions_the_lock_pins() -> None:
    lock = json.loads((REPO_ROOT / "harness" / "export" / "package-lock.json").read_text())["packages"]
    wanted = json.loads((REPO_ROOT / "harness" / "export" / "package.json").read_text())["dependencies"]
    for p in run.config()["peer"]:
        assert lock[f"node_modules/{p['package']}"]["version"] == wanted[p["package"]], p["name"]


def test_a_matched_setting_is_a_formula_of_the_scene_and_nothing_else() -> None:
    names = {"R": 0.5, "SampleRange": 98.0}
    assert run.evaluate("SampleRange / 2048", names) == 98.0 / 2048
    for bad in ("__import__('os')", "R ** 2", "unknown * 2", "[R]"):
        with pytest.raises(LutaoError, match="only numbers"):
            run.evaluate(bad, names)


def _row(entry: str, kind: str, scores: dict, ms: float) -> dict:
    return {"entry": entry, "engine": "three", "kind": kind, "variant": compare.DEFAULT if kind == "lutao" else None,
            "scores": scores, "score_mean": float(np.mean(list(scores.values()))), "ms_median": ms}


def test_the_claim_is_answered_scene_by_scene_with_the_reason() -> None:
    base = {"scenes": ["a", "b"], "rows": [_row("lutao", "lutao", {"a": 0.05, "b": 0.05}, 10.0),
                                           _row("p (defaults)", "p", {"a": 0.09, "b": 0.09}, 20.0),
                                           _row("p (matched)", "p", {"a": 0.06, "b": 0.04}, 20.0)]}
    [three, _] = compare.claim(base | {"rows": base["rows"] + [_row("lutao", "lutao", {"a": 1, "b": 1}, 1) | {"engine": "babylon"}]})
    assert not three["ahead_of_every_peer"] and "on b 0.040 vs 0.050" in three["reasons"][0]
    base["rows"][2]["scores"]["b"] = 0.06
    [three, _] = compare.claim(base | {"rows": base["rows"] + [_row("lutao", "lutao", {"a": 1, "b": 1}, 1) | {"engine": "babylon"}]})
    assert three["ahead_of_every_peer"], three
    base["rows"][0]["ms_median"] = 25.0            # as accurate everywhere, but slower
    [three, _] = compare.claim(base | {"rows": base["rows"] + [_row("lutao", "lutao", {"a": 1, "b": 1}, 1) | {"engine": "babylon"}]})
    assert not three["ahead_of_every_peer"] and "is faster" in three["reasons"][0]


def test_n8ao_is_read_linearly_its_srgb_display_is_what_gamma_correction_draws(page: run.Page) -> None:
    """N8AOPass sRGB-encodes its output while gammaCorrection is true (its default): the harness sets
    it false. Drawn with it true, the read-back is the sRGB encoding of the harness's read-back."""
    sc = scenes.load("crease")
    e = _entry("n8ao (matched)")
    linear, _ = run.render(page, sc, RES, e)
    planted = run.Entry("n8ao gamma", "three", "n8ao", "matched", tuple(sorted(dict(e.settings, gammaCorrection=True).items())))
    encoded, _ = run.render(page, sc, RES, planted)
    lin, enc = run.ao_of(linear), run.ao_of(encoded)
    assert np.abs(compare.srgb_encode(lin) - enc).max() < 1e-4
    assert (enc - lin).mean() > 0.02, "the harness's read-back is itself sRGB-encoded"


# `lutao peers --quick` itself runs from the installed wheel: tests/test_install.py.
