#!/usr/bin/env bash
# Installs the Debian packages loopmap builds and tests with. Idempotent: packages
# already present are skipped, so a second run costs one dpkg query.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libsqlite3-dev sqlite3
  libeigen3-dev libopencv-dev libceres-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev zlib1g-dev libcli11-dev
  libssl-dev openssl  # token hashes, TLS; tests make certificates with openssl
  python3 python3-grpcio python3-protobuf python3-pytest  # the Python client and its tests
  libcpp-httplib-dev  # loopmapd --http
  chromium python3-websocket  # the audit page tested in a real headless browser over DevTools
  clang libclang-rt-14-dev  # make fuzz, make clang
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi

echo "bootstrap: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "bootstrap: done"
