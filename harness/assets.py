"""Where lutao's own files are: its catalog shaders and their generated programs, its schemas, the
Mesa tools' build script, and where it keeps what it downloads or recomputes.

An installed lutao (a wheel) carries `hlsl_src/`, `glsl_es/`, `wgsl/`, `schema/` and
`scripts/mesa_tools/` as package data under `harness/_assets/` (setup.py maps them there) and reads
them through importlib.resources. A source checkout has no `_assets`: it reads the same folders at
its top level, where lutao's own shaders are built and committed. Nothing else in lutao knows which
of the two it runs from, except the build of lutao's own catalog, which writes into a checkout.
"""

from __future__ import annotations

import functools
import os
from importlib import resources
from pathlib import Path

ASSETS = ("hlsl_src", "glsl_es", "wgsl", "schema", "scripts/mesa_tools")
HARNESS = Path(__file__).resolve().parent


def _checkout() -> Path | None:
    top = HARNESS.parent
    return top if (top / "pyproject.toml").is_file() and (top / "hlsl_src").is_dir() else None


# The source checkout this harness runs from, or None for an installed lutao. Only the build of
# lutao's own catalog writes here (`lutao build` with no --out).
REPO_ROOT: Path | None = _checkout()


@functools.cache
def root() -> Path:
    """The folder that holds hlsl_src/, glsl_es/, wgsl/, schema/ and scripts/mesa_tools/."""
    packaged = resources.files("harness") / "_assets"
    if packaged.is_dir():
        # Wheels install unzipped, so the traversable is a real folder that tools can be given.
        return Path(str(packaged))
    if REPO_ROOT is not None:
        return REPO_ROOT
    raise RuntimeError(f"lutao's data is missing: neither {packaged} nor a source checkout around {HARNESS}; "
                       "reinstall lutao")


def path(*parts: str) -> Path:
    """A file or folder of lutao's own data, e.g. path("schema", "package.schema.json")."""
    return root().joinpath(*parts)


def user_cache() -> Path:
    """lutao's folder in the user's cache directory (XDG): tools it installs, npm packages, data."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "lutao"


def tools_bin() -> Path:
    """Where `cargo install --root` puts naga-cli for lutao (scripts/setup.sh, `lutao doctor`'s hint)."""
    return user_cache() / "tools" / "bin"


# lutao's own programs and data, as default arguments take them (a folder, fixed for the process).
ROOT: Path = root()
