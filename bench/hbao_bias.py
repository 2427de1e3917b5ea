"""The bias of lutao's horizon variants against ground truth, mean (AO - GT) over each scene's mask,
from the NumPy model of hbao.hlsl (float32, 320x180) at R = 0.5 and 1.5, at intensity 1. Beside it,
`one layer`: the bias of the ground truth's own rays tested against the single layer the G-buffer
holds (bench/hbao_layers.py, when its /tmp/hbao_layers.json is there): what a screen-space method
cannot see (hidden layers, off-screen) or wrongly sees (a surface taken as infinitely thick).
Prints a line per scene, R and variant; writes /tmp/hbao_bias.json.

    .venv/bin/python bench/hbao_bias.py [WxH]

Measured (issue 28, the calibrated estimator), mean bias / contact crease grazing sky steps:
    R = 0.5  hbao       -0.004 -0.001 -0.000 +0.001 +0.001
             hbao.d8    -0.004 -0.001 +0.000 +0.001 +0.003
             hbao.fast  -0.003 -0.001 +0.003 +0.004 +0.005
    R = 1.5  hbao       -0.017 +0.011 -0.005 +0.003 +0.012
             hbao.d8    -0.015 +0.011 -0.006 +0.002 +0.014
             hbao.fast  -0.011 +0.009 +0.003 +0.020 +0.027
    one layer - GT at R = 0.5: -0.014 +0.003 -0.006 -0.008 -0.010; at 1.5: -0.029 +0.025 -0.011 -0.006 -0.013
(before: hbao at R = 0.5 +0.019 +0.057 +0.009 +0.024 +0.059, at 1.5 +0.049 +0.173 +0.013 +0.025 +0.084,
with the falloff 1 - d^2/R^2 and HORIZON_BIAS 0.1; docs/findings.md has the analysis.)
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

W, H = (int(x) for x in (sys.argv[1] if len(sys.argv) > 1 else "320x180").split("x"))
VARIANTS = ("default", "d8", "fast")
cat = catalog()["hbao"].variants
layers_file = Path("/tmp/hbao_layers.json")
layers = json.loads(layers_file.read_text()) if layers_file.exists() and (W, H) == (320, 180) else {}
out = {}
for sn in scenes.list_scenes():
    base = scenes.load(sn)
    for R in (0.5, 1.5):
        sc = dataclasses.replace(base, radius=R)
        g, params = scenes.gbuffer(sc, W, H), scenes.shader_params(sc, W, H, noise_size=16)
        gt = scenes.ground_truth(sc, W, H, radius=R)
        m = gt.mask
        for v in VARIANTS:
            # Each variant over its own noise (variants.toml `noise`), as the matrix and the bundles give it.
            si = SceneInputs(sc, g, params, W, H, 16, cat[v].noise_texture)
            ao = render_variant("hbao", si.reference(), cat[v].defines, "float32")
            row = {"bias": float((ao - gt.ao)[m].mean()), "min": float(ao[m].min()), "gt_min": float(gt.ao[m].min())}
            if f"{sn} R={R}" in layers:
                row["one layer"] = layers[f"{sn} R={R}"]
            out[f"{sn} R={R} hbao.{v}"] = row
            print(sn, R, v, {k: round(x, 3) for k, x in row.items()}, flush=True)
json.dump(out, open("/tmp/hbao_bias.json", "w"), indent=1)
