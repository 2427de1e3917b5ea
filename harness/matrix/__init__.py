"""The conformance matrix: cells declared in matrix.toml, run isolated, compared three ways."""
