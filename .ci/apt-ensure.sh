#!/usr/bin/env bash
# Install the Debian packages named as arguments when their commands are missing.
set -euo pipefail
declare -A CMD=([redis-server]=redis-server [chromium]=chromium)
missing=()
for pkg in "$@"; do
  command -v "${CMD[$pkg]:-$pkg}" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
