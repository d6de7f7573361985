#!/usr/bin/env bash
# Builds the parsers' libFuzzer targets with clang (AddressSanitizer and UBSan on) and runs each
# for SECONDS (default 60): MAVLink frames, DroneCAN transfers, and map segments (the map store's
# record decoder; it needs the generated map.pb.cc of a build, HOMEWARD_PROTO_DIR, default
# build/perception). Exits non-zero if a fuzzer finds a crash; its reproducer is kept in
# build/fuzz/. Usage: tests/fuzz/run_fuzzers.sh [SECONDS]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SECONDS_EACH="${1:-60}"
OUT="${HOMEWARD_FUZZ_DIR:-$ROOT/build/fuzz}"
CXX="${HOMEWARD_FUZZ_CXX:-clang++}"
command -v "$CXX" >/dev/null || { echo "run_fuzzers: $CXX not found (apt-get install clang)" >&2; exit 2; }
mkdir -p "$OUT"
FLAGS=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -I"$ROOT/drivers/include" -I"$ROOT/common/include")
D="$ROOT/drivers/src"
"$CXX" "${FLAGS[@]}" "$ROOT/tests/fuzz/mavlink_parser_fuzz.cpp" "$D/mavlink/frame.cpp" \
  "$D/mavlink/sha256.cpp" -o "$OUT/mavlink_parser_fuzz"
"$CXX" "${FLAGS[@]}" "$ROOT/tests/fuzz/dronecan_reassembly_fuzz.cpp" "$D/dronecan/transfer.cpp" \
  "$D/dronecan/messages.cpp" "$D/dronecan/float16.cpp" -o "$OUT/dronecan_reassembly_fuzz"
PROTO="${HOMEWARD_PROTO_DIR:-$ROOT/build/perception}"
targets=(mavlink_parser_fuzz dronecan_reassembly_fuzz)
if [ -f "$PROTO/map.pb.cc" ]; then
  P="$ROOT/perception/src"
  "$CXX" "${FLAGS[@]}" -I"$ROOT/perception/include" -I"$ROOT/ipc/include" -I"$PROTO" \
    -I/usr/include/eigen3 -I/usr/include/opencv4 "$ROOT/tests/fuzz/map_record_fuzz.cpp" \
    "$P/map_store.cpp" "$P/pose_graph.cpp" "$ROOT/common/src/se3.cpp" "$ROOT/common/src/so3.cpp" \
    "$PROTO/map.pb.cc" -lprotobuf -lopencv_core -o "$OUT/map_record_fuzz"
  targets+=(map_record_fuzz)
else
  echo "run_fuzzers: no $PROTO/map.pb.cc (build the tree first): map_record_fuzz skipped" >&2
fi
status=0
for target in "${targets[@]}"; do
  mkdir -p "$OUT/corpus_$target"
  echo "run_fuzzers: $target for ${SECONDS_EACH}s"
  max_len=4096
  [ "$target" = map_record_fuzz ] && max_len=65536  # a segment holds several records
  if ! (cd "$OUT" && "./$target" -max_total_time="$SECONDS_EACH" -max_len="$max_len" \
        -print_final_stats=1 "corpus_$target" 2>"$target.log"); then
    echo "run_fuzzers: $target FOUND A CRASH; see $OUT/$target.log" >&2
    tail -30 "$OUT/$target.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$OUT/$target.log" | tail -2
  fi
done
exit $status
