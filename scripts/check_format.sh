#!/usr/bin/env bash
# The C++ sources are formatted with the checkout's .clang-format: this lists every file that
# clang-format would change and fails when there is one. Fix with: clang-format -i FILE.
# The style is pinned to Debian 12's clang-format 14 (other versions format some constructs
# differently); with another version the check is skipped (exit 77).
set -euo pipefail
cd "$(dirname "$0")/.."
CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
if ! command -v "$CLANG_FORMAT" >/dev/null; then
  echo "check_format: $CLANG_FORMAT not found (scripts/setup.sh installs it)" >&2
  exit 77
fi
version=$("$CLANG_FORMAT" --version | grep -oE '[0-9]+\.[0-9]+\.[0-9]+' | head -n 1)
if [ "${version%%.*}" != 14 ]; then
  echo "check_format: clang-format $version is not the pinned major version 14; skipped" >&2
  exit 77
fi
if git rev-parse --git-dir >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp' '*.h' | grep -v '^tests/malformed/')
else
  mapfile -t files < <(find apps src include tests bench examples python -name '*.cpp' -o -name '*.hpp' -o -name '*.h' 2>/dev/null | grep -v '^tests/malformed/')
fi
bad=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue
  if ! "$CLANG_FORMAT" --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "check_format: ${#bad[@]} file(s) differ from .clang-format (run clang-format -i on them):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
