#!/usr/bin/env bash
# The book's browser test drives the system Chromium (Debian's package); nothing downloads a browser
# of its own. Install it where we may (root, or passwordless sudo, with apt-get); else say how.
set -euo pipefail
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "setup: the book's browser test needs Chromium; install it with your system's package manager" >&2
  exit 0
fi
if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif sudo -n true 2>/dev/null; then
  as_root=(sudo -n)
else
  echo "setup: the book's browser test needs Chromium; run: sudo apt-get update && sudo apt-get install -y chromium" >&2
  exit 0
fi
echo "== setup: installing chromium (Debian package) for the book's browser test"
"${as_root[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq chromium >/dev/null
