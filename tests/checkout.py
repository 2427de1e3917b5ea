"""The checkout the tests run in: lutao's own committed sources and outputs (tests only; the harness
finds its data through harness.assets, packaged or not)."""

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
