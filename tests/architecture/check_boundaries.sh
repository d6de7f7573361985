#!/usr/bin/env bash
# The architecture's boundaries, checked on what was built and on the sources:
#   - homeward-gcs links no control code and no iceoryx; homeward-control no ground-station code;
#   - no product code (everything outside tests/) includes anything under tests/;
#   - the drivers include nothing from ipc/ (they know nothing of homeward's messages), and
#     perception's estimators take the StereoCamera model, not the message's calibration;
#   - the bench builds no ControlCore inputs of its own: it runs homeward-control's loop body
#     (ControlLoopBody), so the wiring it tests is the wiring that flies.
# Usage: check_boundaries.sh SOURCE_DIR BIN_DIR
set -euo pipefail
src="$1"
bin="$2"
fail=0
symbols() { nm -C "$1" 2>/dev/null | grep -c "$2" || true; }
n=$(symbols "$bin/homeward-gcs" 'homeward::control::')
[ "$n" -eq 0 ] || { echo "homeward-gcs links $n symbols of homeward::control"; fail=1; }
n=$(symbols "$bin/homeward-gcs" 'iox::')
[ "$n" -eq 0 ] || { echo "homeward-gcs links $n symbols of iceoryx"; fail=1; }
n=$(symbols "$bin/homeward-control" 'homeward::gcs::')
[ "$n" -eq 0 ] || { echo "homeward-control links $n symbols of homeward::gcs"; fail=1; }
cd "$src"
if hits=$(find . \( -path ./tests -o -path './build*' -o -path ./.git -o -path ./out \) -prune -o \
            \( -name '*.cpp' -o -name '*.hpp' \) -print |
          xargs grep -nE '#include +"[^"]*tests/' 2>/dev/null); then
  echo "product code includes tests/:"
  echo "$hits"
  fail=1
fi
if hits=$(grep -rnE '#include +"homeward/ipc/' drivers); then
  echo "the drivers include ipc/:"
  echo "$hits"
  fail=1
fi
if hits=$(grep -rn 'StereoCalibration' perception/include perception/src); then
  echo "perception's estimators take the message's StereoCalibration:"
  echo "$hits"
  fail=1
fi
if hits=$(grep -rnE 'ControlInputs|ControlCore[^a-zA-Z]' hil --include='*.cpp' --include='*.hpp'); then
  echo "the bench builds ControlCore's inputs itself instead of running ControlLoopBody:"
  echo "$hits"
  fail=1
fi
[ "$fail" -eq 0 ] && echo "boundaries hold: gcs and control apart, no product code includes tests/," \
  "drivers free of ipc, the estimators on StereoCamera, the bench on homeward-control's loop body"
exit "$fail"
