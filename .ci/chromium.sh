#!/usr/bin/env bash
# Debian's Chromium for tests/test_site_browser.py (Playwright drives /usr/bin/chromium;
# no browser is downloaded). Installs it when missing; prints the version.
set -euo pipefail
if ! command -v chromium >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq chromium
fi
chromium --version
