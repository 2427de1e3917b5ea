"""One small generator per output format over a shared base (base.Backend)."""

from .base import Backend
from .naga import NagaGlslBackend, WgslBackend
from .spirvcross import Es100Backend, Es300Backend

BACKENDS: dict[str, Backend] = {b.target: b for b in
                                (Es100Backend(), Es300Backend(), NagaGlslBackend(), WgslBackend())}

__all__ = ["BACKENDS", "Backend"]
