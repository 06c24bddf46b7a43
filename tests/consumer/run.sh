#!/usr/bin/env bash
# Configures, builds and runs tests/consumer via add_subdirectory, via find_package after
# `cmake --install`, and via pkg-config. Usage: run.sh <stance source dir> <scratch dir>
set -euo pipefail
src="$1"
work="$2"
rm -rf "$work"
mkdir -p "$work"

# The add_subdirectory build and the install-then-find_package build are independent: they run at the
# same time (each compile is ~14 s of one core, and ctest has little else to run by then).
(
  cmake -S "$src/tests/consumer" -B "$work/subdirectory" -DSTANCE_CONSUMER_MODE=subdirectory -DSTANCE_SOURCE_DIR="$src" >/dev/null
  cmake --build "$work/subdirectory" >/dev/null
  "$work/subdirectory/consumer"
) > "$work/subdirectory.log" 2>&1 &
subdirectory=$!
trap 'kill "$subdirectory" 2>/dev/null || true' EXIT  # a failure below leaves no build behind

cmake -S "$src" -B "$work/stance" -DCMAKE_INSTALL_PREFIX="$work/prefix" -DSTANCE_BUILD_TESTS=OFF \
  -DSTANCE_BUILD_BENCHMARKS=OFF -DSTANCE_BUILD_EXAMPLES=OFF -DSTANCE_BUILD_TOOLS=OFF -DSTANCE_BUILD_PYTHON=OFF >/dev/null
cmake --install "$work/stance" >/dev/null
cmake -S "$src/tests/consumer" -B "$work/installed" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/installed" >/dev/null
"$work/installed/consumer"

PKG_CONFIG_PATH="$work/prefix/share/pkgconfig" pkg-config --exists stance
# shellcheck disable=SC2046
c++ $(PKG_CONFIG_PATH="$work/prefix/share/pkgconfig" pkg-config --cflags stance) "$src/tests/consumer/main.cpp" -o "$work/pkgconfig_consumer"
"$work/pkgconfig_consumer"
status=0
wait "$subdirectory" || status=$?
cat "$work/subdirectory.log"
[ "$status" -eq 0 ] || { echo "consumer: the add_subdirectory build failed (exit $status)" >&2; exit 1; }
echo "consumer: add_subdirectory, find_package and pkg-config all build and run"
