#!/usr/bin/env bash
# Build the web page into web/dist/: tetvr-web compiled to WebAssembly, its JavaScript bindings made by
# wasm-bindgen, and the page's own files. Serve web/dist with `tetvr serve DIR` or any static server.
#
# Needs, once: rustup target add wasm32-unknown-unknown
#              cargo install wasm-bindgen-cli --version <the wasm-bindgen in Cargo.lock> --root target/tools
# (WASM_BINDGEN names another binary.) The build shares target/ with the rest of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/"/, "", $3); print $3 }' Cargo.lock)
bindgen=${WASM_BINDGEN:-$(command -v wasm-bindgen || echo target/tools/bin/wasm-bindgen)}
if [ ! -x "$bindgen" ]; then
  echo "web/build.sh: no wasm-bindgen: cargo install wasm-bindgen-cli --version $version --root target/tools (or set WASM_BINDGEN)" >&2
  exit 1
fi
if ! "$bindgen" --version | grep -qF " $version"; then
  echo "web/build.sh: $bindgen is $("$bindgen" --version), but Cargo.lock has wasm-bindgen $version: cargo install wasm-bindgen-cli --version $version --root target/tools" >&2
  exit 1
fi
if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  echo "web/build.sh: the wasm32-unknown-unknown target is not installed: rustup target add wasm32-unknown-unknown" >&2
  exit 1
fi
cargo build --release -p tetvr-web --target wasm32-unknown-unknown
rm -rf web/dist
"$bindgen" --target web --no-typescript --out-dir web/dist target/wasm32-unknown-unknown/release/tetvr_web.wasm
cp web/page/* web/dist/
echo "web/dist: $(du -sh web/dist | cut -f1) ($(du -h web/dist/tetvr_web_bg.wasm | cut -f1) of WebAssembly)"
