#!/usr/bin/env bash
# Install the Debian packages named as arguments when they are missing (a package that provides
# a command is checked by that command, a library by dpkg).
set -euo pipefail
declare -A CMD=([redis-server]=redis-server [chromium]=chromium [docker-compose]=docker-compose)
missing=()
for pkg in "$@"; do
  if [ -n "${CMD[$pkg]:-}" ]; then
    command -v "${CMD[$pkg]}" >/dev/null 2>&1 || missing+=("$pkg")
  else
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
