# The full conformance matrix as N parallel jobs, the way Mesa's CI spreads dEQP over runners:
# each job runs one balanced shard (`lutao matrix --shard I/N`), uploads its folder, and a last job
# merges them (`lutao merge`), which refuses overlapping or missing cells and mixed tool versions.
# Exit codes gate the workflow: 1 = a cell failed that harness/matrix/expectations.toml does not
# expect (or an expected failure started passing), 2 = bad input, 3 = a missing tool.
name: matrix
on:
  workflow_dispatch:
  schedule:
    - cron: "17 3 * * 1"
jobs:
  shard:
    runs-on: ubuntu-22.04
    container: debian:12
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - name: Base system (Python 3.11, Rust, apt: all the README assumes)
        run: |
          apt-get update -qq
          apt-get install -y -qq git python3.11 python3.11-venv python3-pip curl ca-certificates build-essential
          curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
          echo "$HOME/.cargo/bin" >> "$GITHUB_PATH"
      - uses: actions/checkout@v4
      - name: Set up (the README's set-up)
        run: make setup
      - name: Shard ${{ matrix.shard }} of 4
        run: .venv/bin/lutao matrix --no-progress --shard ${{ matrix.shard }}/4 --out out/shard-${{ matrix.shard }}
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: shard-${{ matrix.shard }}
          path: out/shard-${{ matrix.shard }}
  merge:
    needs: shard
    if: always()
    runs-on: ubuntu-22.04
    container: debian:12
    steps:
      - name: Base system
        run: |
          apt-get update -qq
          apt-get install -y -qq git python3.11 python3.11-venv python3-pip curl ca-certificates build-essential
          curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
          echo "$HOME/.cargo/bin" >> "$GITHUB_PATH"
      - uses: actions/checkout@v4
      - run: make setup
      - uses: actions/download-artifact@v4
        with:
          path: shards
      - name: Merge, judge, report
        run: .venv/bin/lutao merge shards/shard-1 shards/shard-2 shards/shard-3 shards/shard-4 --out out/matrix
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: matrix-report
          path: out/matrix
