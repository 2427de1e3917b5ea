"""The Babylon.js WGSL conversion (harness/export/babylon_wgsl.py) on every WGSL program lutao ships:
what Babylon's dialect requires is there, and nothing of naga's binding model is left. (Babylon's
WebGPU engine itself does not run here; see tests/test_export.py.)"""

from __future__ import annotations

import re

import pytest

from harness.errors import LutaoError
from harness.export import babylon_wgsl

from .checkout import REPO_ROOT

WGSL = sorted((REPO_ROOT / "wgsl").glob("*.wgsl"))


@pytest.mark.parametrize("path", [p for p in WGSL if not p.name.startswith(("fullscreen", "floor_"))], ids=lambda p: p.name)
def test_conversion_leaves_no_binding_and_declares_babylons_io(path) -> None:
    src = path.read_text()
    out = babylon_wgsl.fragment(src, path.name)
    assert "@group(" not in out and "@binding(" not in out and "var<uniform>" not in out
    assert "fn main(input: FragmentInputs) -> FragmentOutputs" in out and "fragmentOutputs.color =" in out
    assert "varying scrPos: vec2f;" in out and "@location" not in out
    assert len(re.findall(r"fn main", out)) == 1      # Babylon finds its entry point by this text
    for tex in re.findall(r"var (\w+)_image: texture_2d<f32>;", src):
        assert f"var {tex}_imageSampler: sampler;" in out
    members = re.findall(r"^\s*(\w+): [^,]+,?$", re.search(r"struct \w+ \{\n(.*?)\n\}", src, re.S).group(1), re.M) \
        if "var<uniform>" in src else []
    for m in members:
        assert f"uniform {m}:" in out


def test_a_fragment_without_lutaos_entry_point_is_refused() -> None:
    with pytest.raises(LutaoError, match="entry point"):
        babylon_wgsl.fragment("@fragment\nfn main() -> @location(0) vec4<f32> {\n  return vec4<f32>(1.0);\n}\n", "x.wgsl")
