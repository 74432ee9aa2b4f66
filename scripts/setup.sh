#!/usr/bin/env bash
# vl3 setup: installs the Debian packages vl3 needs (only those missing), builds a
# Release with CMake presets, then renders the demo (`demo`) or runs the tests (`test`).
set -euo pipefail

usage() {
  echo "usage: scripts/setup.sh demo|test|build|paraview" >&2
  echo "  demo   build the vl3 command, then render scenes/demo.json to out/demo.png (+ out/demo.timings.json)" >&2
  echo "  test   build, then run the whole test suite with ctest, the minimal build's suite, then fuzz the loaders (scripts/fuzz.sh)" >&2
  echo "  build  install what is missing and build only" >&2
  echo "  paraview  build, and install ParaView (pvbatch) and Xvfb for bench/paraview/compare.sh" >&2
  exit 2
}
[ $# -eq 1 ] || usage
action=$1
case "$action" in demo|test|build|paraview) ;; *) usage ;; esac

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

# Open MPI refuses root and more ranks than cores unless told; later MPI tests rely on these.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

# OpenVDB (with the Boost headers its own headers and CMake module need) reads .vdb grids.
# OpenCL: the ICD loader and headers to build against, PoCL as the CPU device (so the
# opencl backend runs for real without a GPU), clinfo to inspect platforms.
# OpenGL: OSMesa (llvmpipe, headless) and EGL with Mesa's vendor library and drivers,
# so the glsl backend and its blend engine run for real here too. gnuplot draws the
# model's plots (vl3 model predict/validate --plot). vl3 serve: Boost.Beast (in libboost-dev's
# headers) for HTTP and WebSocket, TurboJPEG for its frames. Ninja builds (the presets name it): unlike
# make it compiles a library's files while the libraries it links are still compiling.
packages=(cmake ninja-build g++ make pkg-config libtbb-dev libglm-dev libpng-dev zlib1g-dev nlohmann-json3-dev
          libcli11-dev libexpat1-dev libboost-dev libturbojpeg0-dev libdcmtk-dev libopenvdb-dev libboost-iostreams-dev libgtest-dev libgmock-dev libbenchmark-dev libopenmpi-dev openmpi-bin python3
          ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers pocl-opencl-icd clinfo
          libosmesa6-dev libgl-dev libegl-dev libegl-mesa0 libgl1-mesa-dri gnuplot-nox)
# The test action also fuzzes the loaders: clang with its libFuzzer and sanitizer runtimes; and
# drives the viewer in Debian's Chromium with playwright-core from npm (Node.js and npm from
# Debian unless the machine has them already).
if [ "$action" = test ]; then
  packages+=(clang libclang-rt-14-dev chromium)
  command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)
fi
# The benchmark against ParaView only: Debian's ParaView for pvbatch, under a virtual X server.
[ "$action" = paraview ] && packages+=(paraview python3-paraview xvfb xauth)
missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "vl3 setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

werror=OFF
[ "${CI:-}" = "true" ] && werror=ON
jobs=$(nproc 2>/dev/null || echo 2)

scripts/configure.sh release -DVL3_WERROR=$werror

case "$action" in
  demo)
    # The demo needs the command alone: its libraries, not the tests, benchmarks or fuzzers.
    cmake --build --preset release -j "$jobs" --target vl3
    mkdir -p out
    build/release/apps/vl3/vl3 render scenes/demo.json --out out/demo.png --timings out/demo.timings.json
    echo "vl3 setup: wrote out/demo.png and out/demo.timings.json"
    ;;
  test)
    # playwright-core as the lock file has it; it drives /usr/bin/chromium, never a downloaded one.
    npm ci --prefix serve/tests/browser --no-audit --no-fund --loglevel=error
    cmake --build --preset release -j "$jobs"
    # The backends this setup installs must run: their tests fail rather than skip.
    export VL3_REQUIRE_BACKENDS=tbb,opencl,glsl
    ctest --preset release -j "$jobs"
    # Optional components really are optional: the minimal build (reference, tbb, the two
    # direct-send compositors, no optional package) builds and passes its own suite.
    scripts/configure.sh minimal -DVL3_WERROR=$werror
    cmake --build --preset minimal -j "$jobs"
    VL3_REQUIRE_BACKENDS=tbb ctest --preset minimal -j "$jobs"
    # The parsers again under ASan/UBSan, then two minutes of fuzzing (12 s per parser).
    scripts/fuzz.sh 12
    ;;
  build | paraview) cmake --build --preset release -j "$jobs" ;;
esac
