"""lutao harness: toolchain driver, runners, reference model, scenes, matrix, bench and report."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
