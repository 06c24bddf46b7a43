# Shared by scripts/test and scripts/demo: install what a fresh Debian 12 machine lacks, configure
# and build stance in Release.

STANCE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
STANCE_BUILD_DIR="${STANCE_BUILD_DIR:-$STANCE_ROOT/build}"

# Debian packages stance's build, tests, benchmarks and demo need (python3: scripts/check_layers.py,
# run by ctest; python3-matplotlib: the demo's plots and the test that checks them; clang and its
# runtime libraries: scripts/fuzz and scripts/sanitize, ThreadSanitizer included; pybind11-dev,
# python3-dev, python3-numpy: the Python module, python3-pytest: its tests, docs/python.md;
# python3-pandas: the module's optional to_pandas, tested when present).
STANCE_PACKAGES=(cmake make g++ pkg-config libeigen3-dev catch2 libbenchmark-dev libsimbody-dev
  libpugixml-dev python3 python3-matplotlib clang libclang-rt-14-dev pybind11-dev python3-dev python3-numpy
  python3-pytest python3-pandas)

stance_install_dependencies() {
  local missing=()
  for package in "${STANCE_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "stance: missing Debian packages: ${missing[*]}; run as root or install them with apt-get" >&2
    exit 1
  fi
  echo "stance: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

stance_configure() {
  cmake -S "$STANCE_ROOT" -B "$STANCE_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@"
}

stance_build() {
  stance_configure "$@"
  cmake --build "$STANCE_BUILD_DIR" -j2
}
