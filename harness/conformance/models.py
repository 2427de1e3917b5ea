"""The registry of NumPy reference models for a user's shaders: a model is any callable

    model(inputs: dict[str, ndarray], uniforms: dict[str, tuple[float, ...]], width: int, height: int,
          defines: dict[str, int | float | bool]) -> ndarray

returning the (height, width, 3 or 4) image the shader should draw, row 0 = bottom as the inputs
(each (H, W, 4) float64 in [0, 1] for 8-bit images; texel centres at ((x + 0.5)/W, (y + 0.5)/H)).
It is found by the name a distribution registers under the entry-point group `lutao.models`
(`[project.entry-points."lutao.models"] tonemap = "mypkg.models:tonemap"`), or given as `module:function`."""

from __future__ import annotations

import importlib
import multiprocessing
from collections.abc import Callable
from importlib.metadata import entry_points

import numpy as np

from ..errors import LutaoError

GROUP = "lutao.models"
Model = Callable[..., object]
# A model is the user's code: it runs in a process of its own, as a matrix cell does, so that one
# that loops is stopped and one that raises or crashes is reported by name, not as lutao's traceback.
TIMEOUT_S = 300.0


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


def _child(conn, name: str, *args: object) -> None:
    try:
        conn.send(("ok", np.asarray(get(name)(*args), dtype=np.float64)))
    except BaseException as e:      # the user's model failing, whatever it raises, is reported
        conn.send(("error", f"{type(e).__name__}: {e}"))


def call(name: str, inputs: dict, uniforms: dict, width: int, height: int, defines: dict) -> np.ndarray:
    """The model's image, computed in a worker process under TIMEOUT_S; its failure is a LutaoError."""
    how = "model(inputs, uniforms, width, height, defines) -> (height, width, 3 or 4) array"
    ctx = multiprocessing.get_context("spawn")      # no fork of a process that holds GL/Vulkan state
    recv, send = ctx.Pipe(duplex=False)
    p = ctx.Process(target=_child, args=(send, name, inputs, uniforms, width, height, defines), daemon=True)
    p.start()
    send.close()
    try:
        if not recv.poll(TIMEOUT_S):
            raise LutaoError(f"--model {name}: ran past {TIMEOUT_S:.0f} s and was stopped; make it faster or check "
                             "it for an endless loop")
        try:
            kind, value = recv.recv()
        except EOFError:
            p.join()
            raise LutaoError(f"--model {name}: its process died (exit {p.exitcode}) before returning an image; "
                             f"it is called as {how}") from None
    finally:
        if p.is_alive():
            p.kill()
        p.join()
    if kind == "error":
        raise LutaoError(f"--model {name} failed: {value}; fix the model (it is called as {how})")
    return value
