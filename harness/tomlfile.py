"""Every TOML lutao reads, read here: parsed, then checked against its JSON Schema (`schema/`), so
an unknown key, a misspelt table or an out-of-range value is refused by name before anything runs."""

from __future__ import annotations

import functools
import json
import tomllib
from pathlib import Path
from typing import Any

from . import assets
from .errors import LutaoError

SCHEMA_DIR = assets.path("schema")


@functools.cache
def _validator(name: str):
    import jsonschema
    schema = json.loads((SCHEMA_DIR / f"{name}.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _where(error) -> str:
    parts = []
    for p in error.absolute_path:
        parts.append(f"[{p}]" if isinstance(p, int) else (f".{p}" if parts else str(p)))
    return "".join(parts) or "(top level)"


def _message(error) -> str:
    """jsonschema's message, shortened where it quotes a whole table back."""
    if error.validator in ("oneOf", "anyOf") and error.context:
        # The alternative that got furthest says what is wrong with this entry.
        best = max(error.context, key=lambda e: (len(e.absolute_path), e.validator != "const"))
        return f"{_where(best)}: {best.message}" if best.absolute_path != error.absolute_path else best.message
    if len(error.message) > 300:
        return error.message[:300] + "..."
    return error.message


def check(data: Any, schema: str, path: Path | str) -> Any:
    """`data` if it satisfies schema/<schema>.schema.json, else a LutaoError naming `path`, the key
    and what is wrong (the first error in document order; all of them when there are a few)."""
    errors = sorted(_validator(schema).iter_errors(data), key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        lines = [f"{_where(e)}: {_message(e)}" for e in errors[:5]]
        more = f" (and {len(errors) - 5} more)" if len(errors) > 5 else ""
        raise LutaoError(f"{path}: " + "; ".join(lines) + more + f" (schema/{schema}.schema.json)")
    return data


def load(path: Path | str, schema: str, what: str = "") -> dict[str, Any]:
    """Read, parse and check one TOML file."""
    path = Path(path)
    if path.is_dir():
        raise LutaoError(f"{path} is a folder; it must be a TOML file")
    try:
        raw = path.read_bytes()
        data = tomllib.loads(raw.decode("utf-8"))
    except OSError as e:
        raise LutaoError(f"{path}: cannot read {what or 'it'}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        enc = "UTF-16" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else "not UTF-8"
        raise LutaoError(f"{path}: TOML is UTF-8 and this file is {enc}; save it as UTF-8") from None
    except tomllib.TOMLDecodeError as e:
        raise LutaoError(f"{path}: not valid TOML: {e}") from None
    return check(data, schema, path)
