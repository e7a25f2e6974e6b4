#!/usr/bin/env bash
# CI: a headless browser for the replay screenshot test (tests/viz/test_replay_browser.py).
# Installs Debian's chromium only when it is missing; quiet unless something fails.
set -euo pipefail
if [ -x /usr/bin/chromium ]; then
    exit 0
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
export DEBIAN_FRONTEND=noninteractive
if ! { apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium; } >"$log" 2>&1; then
    cat "$log" >&2
    echo "install_browser.sh: could not install chromium" >&2
    exit 1
fi
