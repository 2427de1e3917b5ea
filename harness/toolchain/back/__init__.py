"""One small generator per output language over a shared base (base.Backend), chosen by target."""

from __future__ import annotations

from ...errors import LutaoError
from ...targets import Target
from .base import Backend
from .naga import NagaGlslBackend, WgslBackend
from .spirvcross import SpirvCrossBackend

# (translator, language) -> generator; a target record names both.
GENERATORS: dict[tuple[str, str], type[Backend]] = {
    ("spirv-cross", "es100"): SpirvCrossBackend,
    ("spirv-cross", "es300"): SpirvCrossBackend,
    ("naga", "es300"): NagaGlslBackend,
    ("naga", "wgsl"): WgslBackend,
}


def backend_for(target: Target) -> Backend:
    cls = GENERATORS.get((target.translator, target.language))
    if cls is None:
        raise LutaoError(f"target {target.name}: no generator writes {target.language} with {target.translator}; "
                         f"generators: {', '.join(f'{t}/{lang}' for t, lang in GENERATORS)}")
    return cls(target)


__all__ = ["GENERATORS", "Backend", "backend_for"]
