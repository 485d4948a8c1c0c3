#!/bin/sh
# Builds the .deb with CPack, checks that its Depends names the Debian runtime
# libraries the binary links (read by dpkg-shlibdeps, not written by hand),
# extracts it and runs the binary from the extracted tree.
set -eu
build=$1; work=$2
rm -rf "$work"; mkdir -p "$work"
(cd "$build" && cpack -G DEB -B "$work" >/dev/null)
deb=$(ls "$work"/*.deb)
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
# (Debian links Ceres statically: its runtime needs show up as libcholmod, libglog.)
for lib in libopencv-videoio libhdf5 libfftw3 libcholmod libgoogle-glog gnuplot ffmpeg; do
  echo "$depends" | grep -q "$lib" || { echo "FAIL: Depends lacks $lib"; exit 1; }
done
dpkg-deb -x "$deb" "$work/root"
"$work/root/usr/bin/selfcharge" --version | grep '^selfcharge '
test -f "$work/root/usr/share/doc/selfcharge/CITATION.cff"
echo "deb ok: $(basename "$deb")"
