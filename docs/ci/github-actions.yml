# .github/workflows/lutao.yml in your repository: drift check, conformance in 4 parallel jobs,
# one merged JUnit report. The job matrix is GitHub's; lutao only runs its shard.
name: lutao
on: [push, pull_request]
env:
  LUTAO_SRC: shaders
  LUTAO_BUILD: generated
  LUTAO_OUT: lutao-out
  LUTAO_ARGS: --input Source=ci/scene.png --uniform Exposure=0.5 --runtime gl --runtime wgpu
jobs:
  drift:
    runs-on: ubuntu-latest
    container: debian:12
    steps:
      - uses: actions/checkout@v4
      - run: sh ci/lutao-setup.sh          # your install of lutao and the tools `lutao doctor` names
      - run: sh ci/lutao-ci.sh check
  shard:
    runs-on: ubuntu-latest
    container: debian:12
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - run: sh ci/lutao-setup.sh
      - run: sh ci/lutao-ci.sh shard ${{ matrix.shard }} 4
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: lutao-shard-${{ matrix.shard }}
          path: lutao-out/shard-${{ matrix.shard }}
  merge:
    needs: shard
    if: always()
    runs-on: ubuntu-latest
    container: debian:12
    steps:
      - uses: actions/checkout@v4
      - run: sh ci/lutao-setup.sh
      - uses: actions/download-artifact@v4
        with:
          pattern: lutao-shard-*
          path: lutao-out
      # download-artifact puts each artifact in a folder of its name: lutao-out/lutao-shard-I.
      - run: for d in lutao-out/lutao-shard-*; do mv "$d" "lutao-out/shard-${d##*-}"; done
      - run: sh ci/lutao-ci.sh merge
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: lutao-conformance
          path: lutao-out/merged    # results.json, junit.xml, images/
