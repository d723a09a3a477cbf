#!/usr/bin/env bash
# Re-bless the golden check reports in tests/golden/ from every sprag profile in
# profiles/. Review `git diff tests/golden` before committing: a golden change is a
# geometry change.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
for p in profiles/*.json profiles/*.csv; do
  [ -e "$p" ] || continue
  case "$p" in
    *.json) grep -qE '"(outline_mm|facets)"' "$p" || continue ;;
    *.csv) head -1 "$p" | grep -q '^x_mm,y_mm' || continue ;;
  esac
  stem=$(basename "${p%.*}")
  # The check flags a profile needs.
  flags=()
  # (none today: a profile that needs a geometry states it in its `geometry` key)
  "${CARGO_TARGET_DIR:-target}/release/vvl" check "$p" "${flags[@]}" --expect "tests/golden/$stem.json" --bless >/dev/null || [ $? -eq 1 ]
done
