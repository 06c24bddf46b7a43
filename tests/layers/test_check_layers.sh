#!/bin/sh
# scripts/check_layers.py on the repository's headers (must pass), and on copies broken on purpose
# (must fail): an upward include (model/ including trial/), an include cycle inside one folder, and
# a folder without a layer. Usage: test_check_layers.sh <repository root> <scratch directory>
set -eu
root=$1
scratch=$2
check="$root/scripts/check_layers.py"
python3 "$check" "$root"

broken() {  # <name> <sed-free edit command>: copy include/ into scratch/<name>, edit it, expect failure
  name=$1
  shift
  rm -rf "$scratch/$name"
  mkdir -p "$scratch/$name"
  cp -R "$root/include" "$scratch/$name/include"
  (cd "$scratch/$name/include/stance" && "$@")
  if python3 "$check" "$scratch/$name" > "$scratch/$name.log" 2>&1; then
    echo "FAIL: check_layers.py accepted $name"
    cat "$scratch/$name.log"
    exit 1
  fi
  echo "ok: check_layers.py rejects $name: $(head -n 1 "$scratch/$name.log")"
}

upward() { printf '#include "stance/trial/analyze.hpp"\n' >> model/model.hpp; }
cycle() { printf '#include "stance/model/model.hpp"\n' >> model/joint.hpp; }
unlayered() { mkdir -p extra && printf '#pragma once\n' > extra/thing.hpp; }
broken upward upward
broken cycle cycle
broken unlayered unlayered
