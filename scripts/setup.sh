#!/usr/bin/env bash
# Set up everything snakegp needs on a fresh Debian machine: system packages
# (libode-dev, pkg-config, a C++ compiler) through apt-get when missing, then
# a .venv with the build tools and the package built from source.
# Idempotent: a second run only rebuilds what changed.
# With --test it also installs what only the test suite needs (Debian's
# chromium, which renders the HTML report headless).
set -euo pipefail
WITH_TEST_TOOLS=0
[ "${1:-}" = "--test" ] && WITH_TEST_TOOLS=1
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

die() { echo "setup: $*" >&2; exit 1; }

apt_install() {
    if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null 2>&1; then
        die "missing $* : install it with 'sudo apt-get install $*'"
    fi
    echo "setup: installing $* with apt-get" >&2
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-get install -y -qq "$@" >/dev/null 2>&1; then
        apt-get update -qq >/dev/null 2>&1 || true
        apt-get install -y -qq "$@" >/dev/null || die "apt-get could not install $*"
    fi
}

missing=()
command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
command -v c++ >/dev/null 2>&1 || missing+=(g++)
if ! pkg-config --exists ode 2>/dev/null; then missing+=(libode-dev); fi
if [ "$WITH_TEST_TOOLS" = 1 ] && ! command -v chromium >/dev/null 2>&1; then missing+=(chromium); fi
if [ ${#missing[@]} -gt 0 ]; then apt_install "${missing[@]}"; fi
pkg-config --exists ode || die "ODE not found: install Debian's libode-dev"
command -v "$PYTHON" >/dev/null 2>&1 || die "python3 not found: install python3 (3.11 or newer)"
"$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
    || die "Python 3.11 or newer is needed, found $("$PYTHON" --version)"

if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV" || die "python3 -m venv failed: install python3-venv"
fi
PIP="$VENV/bin/python -m pip --disable-pip-version-check -q"

# Build tools live in the venv, so the build does not depend on what the
# system happens to have (cmake and ninja come as wheels from PyPI).
stamp="$VENV/.deps-$(cat pyproject.toml | sha1sum | cut -c1-12)"
if [ ! -f "$stamp" ]; then
    $PIP install "scikit-build-core>=0.10" "pybind11>=2.12" cmake ninja 2> >(grep -v "is ignored: it is neither" >&2)
    $PIP install -e ".[test,docs,dask,viz,results,mujoco]" --no-build-isolation 2> >(grep -v "is ignored: it is neither" >&2)
    touch "$stamp"
else
    # Rebuild the extension (fast when nothing changed: CMake is incremental).
    $PIP install -e . --no-build-isolation --no-deps 2> >(grep -v "is ignored: it is neither" >&2)
fi
"$VENV/bin/python" -c "import snakebot; print('setup: snakebot', snakebot.__version__, 'on ODE', snakebot.ode_version())"
