#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs, only those missing (idempotent, needs root).
set -euo pipefail
packages=(
  cmake g++ make pkg-config
  libeigen3-dev libhdf5-dev libyaml-cpp-dev libgtest-dev libbenchmark-dev hdf5-tools
  snakemake
  python3-numpy python3-pandas python3-h5py python3-matplotlib python3-meshio python3-scipy python3-pytest
  python3-jsonschema python3-yaml python3-jinja2 python3-mdanalysis
  nlohmann-json3-dev libcli11-dev help2man
  lammps openmpi-bin
  pandoc chromium
  valgrind
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
