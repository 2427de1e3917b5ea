"""The commands of `lutao`, one module per command (or pair): thin bodies over the library.
`harness/cli.py` parses the options and dispatches here."""
