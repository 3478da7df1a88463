#!/usr/bin/env bash
# Installs every Debian package glocal needs to build, test and run.
# Idempotent: packages already present are skipped; nothing is downloaded
# outside Debian's archive. Used by the Dockerfile and on bare machines.
#
#   docker/install_deps.sh            build + test dependencies
#   docker/install_deps.sh --runtime  only the shared libraries the apps load
set -euo pipefail

runtime_only=0
for arg in "$@"; do
  case "$arg" in
    --runtime) runtime_only=1 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "install_deps.sh: unknown argument '$arg'" >&2; exit 2 ;;
  esac
done

# Build and test: compilers, the DDS stack with its code generator (Java),
# the libraries of DESIGN.md §6 that the code uses, and the tools the tests
# call (Cyclone DDS for the ROS 2 interop test, docker-compose to validate
# the compose file offline, iproute2 for network namespaces). The simulator
# loads meshes with assimp and casts lidar rays with Embree 3; run plots are
# drawn with matplotlib. Maps are exported as PCD through PCL's I/O; OctoMap
# is the benchmark peer of the TSDF integrator. The pose graph is solved with Ceres; loop
# closures are refined with PCL's GICP (registration). Persisted submaps carry zlib's crc32.
build_packages=(
  build-essential cmake make git pkg-config ca-certificates
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  libeigen3-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libassimp-dev libembree-dev python3-matplotlib
  libpcl-dev liboctomap-dev libceres-dev zlib1g-dev
  cyclonedds-dev cyclonedds-tools
  docker-compose iproute2 procps python3
)
# Runtime: what the built apps link against, plus the shm cleaner.
runtime_packages=(
  libfastrtps2.9 libfastcdr1 fastdds-tools libyaml-cpp0.7 libspdlog1.10 libfmt9 procps
  libassimp5 libembree3-3 python3 python3-matplotlib
  libpcl-io1.13 libpcl-common1.13 libpcl-registration1.13 libceres3
)

if ((runtime_only)); then packages=("${runtime_packages[@]}"); else packages=("${build_packages[@]}"); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install_deps.sh: all ${#packages[@]} packages present"
  exit 0
fi

echo "install_deps.sh: installing ${missing[*]}"
sudo=""
if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
