#!/usr/bin/env bash
# Installs the Debian packages shearcell needs to build, test and benchmark. Idempotent: packages
# already present are skipped, so a second call costs a dpkg query and nothing else.
set -euo pipefail
packages=(
  build-essential cmake g++ clang clang-format libclang-rt-14-dev
  libhdf5-dev hdf5-tools libtomlplusplus-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcgal-dev libgmp-dev libmpfr-dev
  python3-matplotlib python3-h5py python3-numpy nlohmann-json3-dev python3-pytest
  pybind11-dev python3-pybind11  # the Python package's compiled analyses (python/)
)
for option in "$@"; do
  case "$option" in
    --with-lammps) packages+=(lammps openmpi-bin) ;;
    --with-workflow) packages+=(snakemake python3-pytest python3-mdanalysis) ;;
    --with-slurm) packages+=(slurmctld slurmd slurm-client munge) ;;
  esac
done
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then exit 0; fi
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
