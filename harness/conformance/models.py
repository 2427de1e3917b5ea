"""The registry of NumPy reference models for a user's shaders: a model is any callable

    model(inputs: dict[str, ndarray], uniforms: dict[str, tuple[float, ...]], width: int, height: int,
          defines: dict[str, int | float | bool]) -> ndarray

returning the (height, width, 3 or 4) image the shader should draw, row 0 = bottom as the inputs
(each (H, W, 4) float64 in [0, 1] for 8-bit images; texel centres at ((x + 0.5)/W, (y + 0.5)/H)).
It is found by the name a distribution registers under the entry-point group `lutao.models`
(`[project.entry-points."lutao.models"] tonemap = "mypkg.models:tonemap"`), or given as `module:function`."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from importlib.metadata import entry_points

from ..errors import LutaoError

GROUP = "lutao.models"
Model = Callable[..., object]


def registered() -> dict[str, str]:
    """Every registered model: name -> its `module:function`."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP)}


def get(name: str) -> Model:
    eps = {ep.name: ep for ep in entry_points(group=GROUP)}
    try:
        if name in eps:
            fn = eps[name].load()
        elif ":" in name:
            mod, _, attr = name.partition(":")
            fn = getattr(importlib.import_module(mod), attr)
        else:
            known = ", ".join(sorted(eps)) or "none"
            raise LutaoError(f"--model {name}: no model of that name in the entry-point group {GROUP} (registered: "
                             f"{known}); register one in your distribution's pyproject.toml, or give module:function")
    except (ImportError, AttributeError) as e:
        raise LutaoError(f"--model {name}: cannot load it ({type(e).__name__}: {e})") from None
    if not callable(fn):
        raise LutaoError(f"--model {name}: {fn!r} is not callable")
    return fn
