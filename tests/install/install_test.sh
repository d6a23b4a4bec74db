#!/usr/bin/env bash
# install_test.sh BUILD SOURCE [FLAGS]: `cmake --install` of the build tree into a scratch prefix,
# then checks what a user gets (docs/install.md): every tool runs from bin/, no internal header
# is installed and the public ones compile on their own, a program outside the tree builds and
# runs against hdr3d through find_package(hdr3d) and through pkg-config, every tool has a man
# page, bash completion offers options and choices, the docs are there. FLAGS: extra compile and
# link flags for the outside program (the sanitizer tree's -fsanitize=...).
set -euo pipefail
build=$1 src=$2 flags=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/usr
fail() { echo "install_test: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; exit 1; }
libdir=$(dirname "$(find "$prefix" -name hdr3d.pc | head -n 1)")/..
[[ -f $libdir/libhdr3d.a ]] || fail "libhdr3d.a not installed"

# Tools: every one built is installed and runs.
mapfile -t tools < <(find "$build/tools" -maxdepth 1 -type f -executable -name 'hdr3d-*' \
  -printf '%f\n' | sort)
((${#tools[@]} >= 14)) || fail "only ${#tools[@]} tools in $build/tools"
for t in "${tools[@]}"; do
  [[ -x $prefix/bin/$t ]] || fail "$t not installed in bin/"
  [[ $("$prefix/bin/$t" --version) == "$t (hdr3d) "* ]] || fail "$t --version from bin/ failed"
  page=$(find "$prefix" -path "*/man1/$t.1")
  [[ -n $page ]] || fail "no man page for $t"
  grep -q '^\.SH OPTIONS' "$page" && grep -qF '\-\-version' "$page" || fail "$page has no options"
  [[ -f $prefix/share/bash-completion/completions/$t ]] || fail "no bash completion for $t"
done
[[ -f $prefix/share/doc/hdr3d/formats.md ]] || fail "docs not installed"

# Headers: the public ones, not the internal ones; together they compile.
while read -r h; do
  [[ -z $h || $h == \#* ]] && continue
  [[ ! -e $prefix/include/$h ]] || fail "internal header $h installed"
done <"$src/lib/internal-headers.txt"
export PKG_CONFIG_PATH=$libdir/pkgconfig
(cd "$prefix/include" && find hdr3d -name '*.h' | sort | sed 's/.*/#include "&"/') >"$tmp/all.cc"
(($(wc -l <"$tmp/all.cc") >= 40)) || fail "only $(wc -l <"$tmp/all.cc") headers installed"
# shellcheck disable=SC2046
c++ -std=c++17 -fsyntax-only $(pkg-config --cflags hdr3d) "$tmp/all.cc" \
  || fail "the installed headers do not compile on their own"

# An outside program, through CMake and through pkg-config.
cmake -S "$src/tests/install/consumer" -B "$tmp/cmake" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS=$flags" "-DCMAKE_EXE_LINKER_FLAGS=$flags" \
  >"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "find_package(hdr3d) failed"; }
cmake --build "$tmp/cmake" >>"$tmp/consumer.log" 2>&1 \
  || { cat "$tmp/consumer.log"; fail "the find_package consumer did not build"; }
"$tmp/cmake/consumer" "$tmp/a.ply" | grep -q "3072 points" || fail "find_package consumer failed"
# shellcheck disable=SC2046,SC2086
c++ -std=c++17 -O1 $flags "$src/tests/install/consumer/main.cc" -o "$tmp/pc-consumer" \
  $(pkg-config --cflags --libs hdr3d) || fail "the pkg-config consumer did not build"
"$tmp/pc-consumer" "$tmp/b.ply" | grep -q "3072 points" || fail "pkg-config consumer failed"

# Bash completion: option names, an option's choices, file names.
completion=$prefix/share/bash-completion/completions/hdr3d-render
reply=$(PATH=$prefix/bin:$PATH bash -c 'source "$1"
  COMP_WORDS=(hdr3d-render --splat); COMP_CWORD=1; _hdr3d_complete; echo "${COMPREPLY[*]}"
  COMP_WORDS=(hdr3d-render --sensor ""); COMP_CWORD=2; _hdr3d_complete; echo "${COMPREPLY[*]}"
  complete -p hdr3d-merge-cloud' _ "$completion")
[[ $(sed -n 1p <<<"$reply") == "--splat-scale" ]] || fail "completion of --splat: '$reply'"
[[ $(sed -n 2p <<<"$reply") == "colour depth" ]] || fail "completion of --sensor: '$reply'"
grep -q "_hdr3d_complete" <<<"$(sed -n 3p <<<"$reply")" || fail "merge-cloud has no completion"
echo "install_test: ${#tools[@]} tools, $(wc -l <"$tmp/all.cc") headers, both consumers ran"
