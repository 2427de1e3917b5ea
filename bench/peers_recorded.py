"""The recorded numbers tests/test_peers.py plants a mis-read in: a `lutao peers --quick` run's rows
(scores and times, as measured) and N8AO's AO images for its entries on the run's scenes, read
linearly (gammaCorrection false) and drawn again here with the same seeds, 8 bits per pixel.

    .venv/bin/python bench/peers_recorded.py OUT/peers.json

Writes tests/data/peers_recorded.json and tests/data/peers_n8ao.npz.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from harness import scenes
from harness.peers import run

DATA = Path(__file__).resolve().parents[1] / "tests" / "data"
KEEP = ("entry", "engine", "kind", "setting", "settings", "variant", "scores", "score_mean", "ms_median", "heavy")


def main(peers_json: Path) -> None:
    data = json.loads(peers_json.read_text())
    res = tuple(data["resolution"])
    n8ao = [r["entry"] for r in data["rows"] if r["kind"] == "n8ao"]
    page = run.Page()
    images = {}
    try:
        for sn in data["scenes"]:
            sc = scenes.load(sn)
            for e in run.entries(sc, *res, ("three",), quick=True):
                if e.name in n8ao:
                    ao, _ = run.render(page, sc, res, e)
                    images[f"{e.name}|{sn}"] = np.round(run.ao_of(ao) * 255).astype(np.uint8)
    finally:
        page.close()
    DATA.mkdir(exist_ok=True)
    np.savez_compressed(DATA / "peers_n8ao.npz", **images)
    keep = {k: data[k] for k in ("resolution", "time_resolution", "time_scene", "heavy_scene", "rounds", "renderer",
                                 "scenes", "seed_spread") if k in data}
    keep["rows"] = [{k: r[k] for k in KEEP if k in r} for r in data["rows"]]
    (DATA / "peers_recorded.json").write_text(json.dumps(keep, indent=1) + "\n")
    print(f"{DATA / 'peers_n8ao.npz'}: {len(images)} images; {DATA / 'peers_recorded.json'}: {len(keep['rows'])} rows")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
