#!/usr/bin/env bash
# package_test.sh BUILD: `cpack -G DEB` of the build tree, then checks both packages
# (docs/install.md): names, dependencies, contents, and that the tools run from the unpacked
# runtime package.
set -euo pipefail
build=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "package_test: $*" >&2; exit 1; }
command -v dpkg-deb >/dev/null && command -v dpkg-shlibdeps >/dev/null \
  || { echo "package_test: skipped: dpkg-deb or dpkg-shlibdeps (dpkg-dev) missing"; exit 77; }
(cd "$tmp" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$tmp/out" >"$tmp/cpack.log" 2>&1) \
  || { cat "$tmp/cpack.log"; fail "cpack failed"; }
runtime=$(find "$tmp/out" -maxdepth 1 -name 'hdr3d_*.deb')
dev=$(find "$tmp/out" -maxdepth 1 -name 'libhdr3d-dev_*.deb')
[[ -n $runtime && -n $dev ]] || fail "expected hdr3d_*.deb and libhdr3d-dev_*.deb, got: $(ls "$tmp/out")"
depends=$(dpkg-deb -f "$runtime" Depends)
for lib in libopencv-core libopenexr libc6; do
  grep -q "$lib" <<<"$depends" || fail "runtime package Depends lacks $lib: $depends"
done
dpkg-deb -f "$dev" Depends | grep -q libopencv-dev || fail "dev package Depends lacks libopencv-dev"
dpkg-deb -c "$runtime" >"$tmp/runtime.txt"
dpkg-deb -c "$dev" >"$tmp/dev.txt"
grep -q './usr/bin/hdr3d-merge-cloud$' "$tmp/runtime.txt" || fail "no hdr3d-merge-cloud"
grep -q './usr/share/man/man1/hdr3d-render.1' "$tmp/runtime.txt" || fail "no man page"
grep -q './usr/share/bash-completion/completions/hdr3d-render$' "$tmp/runtime.txt" \
  || fail "no bash completion"
grep -q './usr/include/' "$tmp/runtime.txt" && fail "runtime package holds headers"
grep -q './usr/include/hdr3d/cloud/point_cloud7.h$' "$tmp/dev.txt" || fail "no headers"
grep -q 'cmake/hdr3d/hdr3dConfig.cmake$' "$tmp/dev.txt" || fail "no hdr3dConfig.cmake"
grep -q 'pkgconfig/hdr3d.pc$' "$tmp/dev.txt" || fail "no hdr3d.pc"
grep -q './usr/bin/' "$tmp/dev.txt" && fail "dev package holds tools"
dpkg-deb -x "$runtime" "$tmp/root"
[[ $("$tmp/root/usr/bin/hdr3d-info" --version) == "hdr3d-info (hdr3d) "* ]] || fail "unpacked tool fails"
echo "package_test: $(basename "$runtime") ($(du -k "$runtime" | cut -f1) KB), $(basename "$dev")"
