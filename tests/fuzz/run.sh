#!/bin/sh
# run.sh - builds the libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined) of
# fuzz_readers.c (one per reader of the CLI) and fuzz_bind_data.c (the checks of the modifier's
# bind data in a .blend, source/blender/MOD_discrete_elastica_bind_data.c) and fuzzes each for
# SECONDS (default 40; six targets: about 4.5 minutes with the build). Fails if any input
# crashes a target, trips a sanitizer, allocates more than 256 MB at once, takes more than 10 s,
# or breaks an invariant; the input is kept in WORKDIR/<target>/ (crash-*, timeout-*, oom-*) and
# its path printed.
#   usage: sh tests/fuzz/run.sh WORKDIR [SECONDS]
set -eu
W=${1:?usage: run.sh WORKDIR [SECONDS]}
T=${2:-40}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
CC=${FUZZ_CC:-clang}
mkdir -p "$W"
W=$(cd "$W" && pwd)
CLI="$ROOT/source/cli"
FLAGS="-std=c11 -g -O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all"
# The readers are compiled once; each target is fuzz_readers.c for one reader.
OBJS=""
for src in meshio polyfill textfile select clierr; do
  # shellcheck disable=SC2086
  "$CC" $FLAGS -I"$CLI" -c "$CLI/$src.c" -o "$W/$src.o"
  OBJS="$OBJS $W/$src.o"
done
# shellcheck disable=SC2086
"$CC" $FLAGS -I"$ROOT/source/elastica/include" \
  -c "$ROOT/source/blender/MOD_discrete_elastica_bind_data.c" -o "$W/bind_data.o"
fails=0
n=0
for reader in off obj ply index weights bind_data; do
  n=$((n + 1))
  exe="$W/fuzz_$reader"
  if [ "$reader" = bind_data ]; then
    # shellcheck disable=SC2086
    "$CC" $FLAGS -fsanitize=fuzzer -I"$ROOT/source/blender" -I"$ROOT/source/elastica/include" \
      "$HERE/fuzz_bind_data.c" "$W/bind_data.o" -lm -o "$exe"
  else
    # shellcheck disable=SC2086
    "$CC" $FLAGS -fsanitize=fuzzer -DFUZZ_READER=$n -I"$CLI" "$HERE/fuzz_readers.c" $OBJS -lm \
      -o "$exe"
  fi
  # A scratch corpus: the inputs libFuzzer adds stay out of the repository.
  rm -rf "${W:?}/$reader"
  mkdir -p "$W/$reader/corpus"
  cp "$HERE/corpus/$reader"/* "$W/$reader/corpus/"
  echo "fuzz: $reader for $T s ($(ls "$HERE/corpus/$reader" | wc -l) corpus files)"
  if (cd "$W/$reader" && "$exe" -max_total_time="$T" -timeout=10 -malloc_limit_mb=256 \
        -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 corpus \
        >"$W/$reader/log.txt" 2>&1); then
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb" "$W/$reader/log.txt" | tr '\n' ' '
    echo
  else
    fails=$((fails + 1))
    echo "FAIL: fuzz $reader: $(ls "$W/$reader" | grep -E '^(crash|timeout|oom|leak)-' | sed "s|^|$W/$reader/|" | tr '\n' ' ')"
    grep -E "ERROR|SUMMARY|invariant" "$W/$reader/log.txt" | head -5
  fi
done
[ "$fails" -eq 0 ]
