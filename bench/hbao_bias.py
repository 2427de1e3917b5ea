"""The bias of lutao's horizon variants against ground truth, mean (AO - GT) over each scene, from the
NumPy model of hbao.hlsl (float32, 320x180) at R = 0.5 and 1.5: as drawn, without HORIZON_BIAS (the
model's jitter[3] = -0.1) and also without the falloff (_Area x 1e4). Prints a line per scene, R and
variant; writes /tmp/hbao_bias.json.

    .venv/bin/python bench/hbao_bias.py
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import dataclasses
import json

from harness import scenes
from harness.reference.models import render_variant
from harness.stages.inputs import SceneInputs
from harness.toolchain.variants import catalog

W, H = 320, 180
cat = catalog()["hbao"].variants
out = {}
for sn in scenes.list_scenes():
    base = scenes.load(sn)
    for R in (0.5, 1.5):
        sc = dataclasses.replace(base, radius=R)
        si = SceneInputs(sc, scenes.gbuffer(sc, W, H), scenes.shader_params(sc, W, H, noise_size=16), W, H, 16)
        gt = scenes.ground_truth(sc, W, H, radius=R)
        m = gt.mask
        for v in ("default", "d8", "fast"):
            var = cat[v]
            rinp = si.reference()
            row = {}
            for label, jit, area in (("as is", (0.0, 0.0, 0.0, 0.0), 1.0), ("no HORIZON_BIAS", (0.0, 0.0, 0.0, -0.1), 1.0),
                                     ("no bias, no falloff", (0.0, 0.0, 0.0, -0.1), 1e4)):
                r2 = dataclasses.replace(rinp, params=dict(rinp.params, _Area=rinp.params["_Area"] * area))
                ao = render_variant("hbao", r2, var.defines, "float32", None, jit)
                row[label] = float((ao - gt.ao)[m].mean())
            out[f"{sn} R={R} hbao.{v}"] = row
            print(sn, R, v, {k: round(x, 3) for k, x in row.items()}, "gt min", round(float(gt.ao[m].min()), 2), flush=True)
json.dump(out, open("/tmp/hbao_bias.json", "w"), indent=1)
