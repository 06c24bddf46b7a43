#!/usr/bin/env bash
# Configures, builds and runs tests/consumer via add_subdirectory, via find_package after
# `cmake --install`, and via pkg-config. Usage: run.sh <stance source dir> <scratch dir>
set -euo pipefail
src="$1"
work="$2"
rm -rf "$work"
mkdir -p "$work"

cmake -S "$src/tests/consumer" -B "$work/subdirectory" -DSTANCE_CONSUMER_MODE=subdirectory -DSTANCE_SOURCE_DIR="$src" >/dev/null
cmake --build "$work/subdirectory" >/dev/null
"$work/subdirectory/consumer"

cmake -S "$src" -B "$work/stance" -DCMAKE_INSTALL_PREFIX="$work/prefix" -DSTANCE_BUILD_TESTS=OFF \
  -DSTANCE_BUILD_BENCHMARKS=OFF -DSTANCE_BUILD_EXAMPLES=OFF -DSTANCE_BUILD_TOOLS=OFF >/dev/null
cmake --install "$work/stance" >/dev/null
cmake -S "$src/tests/consumer" -B "$work/installed" -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/installed" >/dev/null
"$work/installed/consumer"

PKG_CONFIG_PATH="$work/prefix/share/pkgconfig" pkg-config --exists stance
# shellcheck disable=SC2046
c++ $(PKG_CONFIG_PATH="$work/prefix/share/pkgconfig" pkg-config --cflags stance) "$src/tests/consumer/main.cpp" -o "$work/pkgconfig_consumer"
"$work/pkgconfig_consumer"
echo "consumer: add_subdirectory, find_package and pkg-config all build and run"
