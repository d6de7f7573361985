#!/usr/bin/env bash
# The systemd units of deploy/ as systemd itself reads them: systemd-analyze verify, with the
# homeward binaries' /usr/bin paths pointed at this build's (it checks that every Exec* command
# exists). Any complaint (an unknown key is only a warning to systemd) fails the test.
# usage: verify_units.sh SOURCE_DIR BIN_DIR
set -euo pipefail
src="$1"
bin="$2"
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "skipped: systemd-analyze is not installed"
  exit 77
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for unit in "$src"/deploy/*.service; do
  sed "s|/usr/bin/homeward-|$bin/homeward-|g" "$unit" >"$work/$(basename "$unit")"
done
if ! command -v iox-roudi >/dev/null 2>&1; then
  sed -i "s|/usr/bin/iox-roudi|/bin/true|" "$work/homeward-roudi.service"
fi
out="$(systemd-analyze verify "$work"/*.service 2>&1)" || {
  echo "$out"
  exit 1
}
if [ -n "$out" ]; then
  echo "systemd-analyze verify complained:"
  echo "$out"
  exit 1
fi
echo "deploy/: $(ls "$work" | wc -l) units verified"
