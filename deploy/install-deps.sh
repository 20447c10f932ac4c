#!/usr/bin/env bash
# Installs every build, run and test dependency of supercav-bench from Debian 12 packages.
# Idempotent: packages already present are left alone; safe to run on every build.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev libyaml-cpp-dev libgtest-dev libgmock-dev libbenchmark-dev
  libfastrtps-dev fastddsgen
  coinor-libipopt-dev
  libsdp-dev            # CSDP: the independent reference SDP solver used by the tests
  can-utils iproute2 python3-can  # python3-can: a test reads the bench's can.log with python-can
  gnuplot-nox           # scvbench report renders its PNG figures with gnuplot
  clang-format          # deploy/check-format.sh (a test): the sources follow .clang-format
  clang libclang-rt-dev # deploy/fuzz.sh: the parsers' libFuzzer targets (libclang-rt: libFuzzer, ASan, UBSan; only a Recommends of clang)
  qemu-system-x86 busybox-static cpio kmod  # CAN tests run in a real kernel under qemu
  openssh-client openssh-server fastdds-tools  # placed runs over ssh, the Fast DDS Discovery Server (multihost tests)
  libcpp-httplib-dev    # the dashboard's HTTP server (header-only)
  chromium              # the dashboard's page tests run it headless
  slurm-wlm munge       # scvbench campaign --executor slurm; its tests start a single-node cluster (deploy/slurm-single-node.sh)
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
else
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# After the packages (it needs apt lists): the kernel with CAN that the qemu CAN tests boot
# (downloaded and unpacked into a cache, not installed on the host).
"$(dirname "$0")/fetch-test-kernel.sh"
