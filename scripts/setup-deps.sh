#!/usr/bin/env bash
# Installs the Debian 12 packages selfcharge needs. Idempotent: packages
# already present are not touched, and apt is not called at all when nothing
# is missing. Uses sudo when not root.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build ccache pkg-config git
  libopencv-dev          # imaging: video/image decode, superposition
  libceres-dev           # fit: nonlinear least squares
  libeigen3-dev          # fit, sim: small dense linear algebra
  libhdf5-dev            # io: analysis.h5, H5MD
  libcli11-dev           # app: command line
  libtomlplusplus-dev    # app/sim: TOML configs
  nlohmann-json3-dev     # io: summary.json
  libfmt-dev             # formatting of messages
  libfftw3-dev           # sim/turing: FFT/DCT exact solver
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox            # plots (PNG via pngcairo)
  ffmpeg                 # synth: H.264 test videos; OpenCV's FFmpeg backend
  python3-numpy python3-h5py python3-scipy  # validation tests (/usr/bin/python3)
  python3-xarray python3-h5netcdf           # tests: HDF5 outputs opened as xarray datasets
  python3-dev pybind11-dev python3-pybind11 # python/: the `selfcharge` module (pybind11: Debian 12 has no nanobind)
  python3-pytest python3-matplotlib         # tests/python (pytest) and examples/ (plots)
  python3-venv python3-pip python3-setuptools  # `pip install .` offline into a venv (docs/python.md)
  paraview python3-paraview                 # tests: dem.xdmf opened by pvbatch (Xdmf3 reader)
  imagej default-jre-headless               # tests: superpositions.tif opened by ImageJ
  libtiff-dev                               # imaging: the ImageJ TIFF stack
  libavformat-dev libavcodec-dev libavutil-dev  # imaging: the libav video reader (luma plane, threads)
  openmpi-bin libopenmpi-dev                # sweep: points over MPI ranks (mpirun)
  chromium                                  # tests: report.html rendered headless, every image loaded
  slurm-wlm munge                           # tests: docs/slurm_sweep.sh on a one-node Slurm started by the test
  clang-14 libclang-rt-14-dev libomp-14-dev # make fuzz: libFuzzer, ASan/UBSan runtimes, OpenMP for clang
)

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-deps: all ${#PKGS[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
