#!/usr/bin/env bash
# Set up a fresh machine for slosh: the system library open3d needs, a virtual environment in
# .venv with the package and its test tools. Safe to run again: it does only what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

# 1. libusb-1.0: `import open3d` fails without it (Debian package libusb-1.0-0).
if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1\.0\.so'; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "setup: installing libusb-1.0-0 (needed by open3d)" >&2
    apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 >/dev/null
  elif command -v apt-get >/dev/null 2>&1 && command -v sudo >/dev/null 2>&1; then
    echo "setup: installing libusb-1.0-0 with sudo (needed by open3d)" >&2
    sudo apt-get update -qq >/dev/null && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 >/dev/null
  else
    echo "setup: error: the system library libusb-1.0 is missing and cannot be installed here;" \
         "install it (Debian/Ubuntu: apt-get install libusb-1.0-0) and run again" >&2
    exit 2
  fi
fi

# 2. The virtual environment, reinstalled when pyproject.toml changes.
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.slosh-installed
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: installing slosh and its dependencies into .venv (first run takes a few minutes)" >&2
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  .venv/bin/python -m pip install -q -e '.[test]'
  echo "$want" > "$stamp"
fi
