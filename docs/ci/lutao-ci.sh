#!/bin/sh
# lutao in your repository's CI: the steps the job templates beside this file run, one per job.
# Copy this file into your repository (e.g. ci/lutao-ci.sh); the templates call it.
#
#   lutao-ci.sh check        drift: the committed generated shaders are what `lutao build` gives
#   lutao-ci.sh shard I N    conformance, shard I of N (one job of the CI's job matrix)
#   lutao-ci.sh merge        the shards' folders as one run, with a JUnit report
#
# Settings, from the environment (the templates set them):
#   LUTAO_SRC     your shader package (a folder with lutao.toml)          default: shaders
#   LUTAO_BUILD   where its generated shaders are committed               default: generated
#   LUTAO_OUT     where the conformance folders go (CI artifacts)          default: lutao-out
#   LUTAO_ARGS    the conformance run's inputs: --input NAME=IMAGE, --uniform K=V, --runtime R, ...
# Exit codes are lutao's: 0 done, 1 a program failed or the outputs drifted, 2 bad input, 3 a tool
# is missing (`lutao doctor` names it), 4 a shader does not compile.
set -eu
SRC=${LUTAO_SRC:-shaders}
BUILD=${LUTAO_BUILD:-generated}
OUT=${LUTAO_OUT:-lutao-out}
ARGS=${LUTAO_ARGS:-}

case "${1:-}" in
  check)
    lutao build --check --src "$SRC" --out "$BUILD" ;;
  shard)
    [ $# -eq 3 ] || { echo "usage: lutao-ci.sh shard I N" >&2; exit 2; }
    # shellcheck disable=SC2086  # LUTAO_ARGS is a list of options
    lutao matrix --src "$SRC" --shard "$2/$3" --out "$OUT/shard-$2" $ARGS ;;
  merge)
    lutao merge "$OUT"/shard-* --out "$OUT/merged" ;;
  *)
    echo "usage: lutao-ci.sh check | shard I N | merge" >&2; exit 2 ;;
esac
