#!/usr/bin/env bash
# examples/Makefile and examples/Snakefile on a small synthetic capture: both run the whole chain
# with -j2 and produce byte-identical outputs; a second make does nothing; touching one frame
# re-runs only what depends on it. Usage: pipeline_test.sh TOOLS_DIR SOURCE_DIR
set -euo pipefail
tools=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work=$(mktemp -d /tmp/hdr3d-pipeline-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$tools/hdr3d-synth" --scene "$src/examples/scenes/bulb-room.yaml" \
  --rig "$src/examples/rig-two-kinects.yaml" --mode nd-pair --exposures 1,0.25 \
  --nd-transmission 1,0.25 --frames 4 -o "$work/cap"

make --no-print-directory -f "$src/examples/Makefile" -j2 CAPTURE="$work/cap" TOOLS="$tools" G=2 \
  OUT="$work/make" > "$work/make.log" 2>&1 || { cat "$work/make.log"; fail "make"; }
for g in g000000 g000001; do
  for f in kinect0.depth.exr kinect1.radiance.exr kinect0.ply merged.ply view.png view.exr \
           view-depth.exr view-coverage.png; do
    [[ -s "$work/make/$g/$f" ]] || fail "make did not write $g/$f"
  done
done

# Nothing to do the second time.
make --no-print-directory -f "$src/examples/Makefile" -j2 CAPTURE="$work/cap" TOOLS="$tools" G=2 \
  OUT="$work/make" -n > "$work/again.log"
grep -q "$tools/hdr3d-" "$work/again.log" && { cat "$work/again.log"; fail "a second make re-runs tools"; }

# A changed frame of group 1, camera 1: only that group's depth of kinect1, its clouds, merge and
# view are redone; group 0 is untouched.
sleep 1
touch "$work/cap/kinect1/000003.depth.png"
make --no-print-directory -f "$src/examples/Makefile" -j2 CAPTURE="$work/cap" TOOLS="$tools" G=2 \
  OUT="$work/make" -n > "$work/changed.log"
grep -q g000000 "$work/changed.log" && { cat "$work/changed.log"; fail "group 0 re-run"; }
grep -q "g000001/kinect1.depth.exr" "$work/changed.log" || fail "kinect1 depth of group 1 not re-run"
grep -q "hdr3d-merge-image" "$work/changed.log" && { cat "$work/changed.log"; fail "radiance re-run"; }
grep -q "g000001/view.png" "$work/changed.log" || fail "view of group 1 not re-run"

if command -v snakemake > /dev/null; then
  (cd "$work" && snakemake -s "$src/examples/Snakefile" -j2 -q --config capture="$work/cap" tools="$tools" g=2 \
    out="$work/snake") > "$work/snake.log" 2>&1 || { cat "$work/snake.log"; fail "snakemake"; }
  for g in g000000 g000001; do
    for f in kinect0.depth.exr kinect1.depth.exr kinect0.radiance.exr kinect1.radiance.exr \
             kinect0.ply kinect1.ply merged.ply view.png view.exr view-depth.exr view-coverage.png; do
      cmp -s "$work/make/$g/$f" "$work/snake/$g/$f" || fail "make and snakemake differ in $g/$f"
    done
  done
  echo "make and snakemake agree on $(ls "$work"/snake/g*/* | wc -l) files"
else
  echo "snakemake is not installed (scripts/install-deps installs it): skipped that half"
  exit 77
fi
