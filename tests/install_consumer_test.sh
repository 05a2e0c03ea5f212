#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, then configures, builds and runs a separate project that
# uses find_package(scara).
set -euo pipefail
src=$1
build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$src/tests/install_consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/consumer" > "$work/build.log"
"$work/consumer/consumer" "$work/prefix/share/scara/config/scara.yaml"
"$work/consumer/ocp_consumer" "$work/prefix/share/scara/config/scara.yaml"
