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

# The paper's two other setups (issue 23), which once stopped at "need at least 2 ...": one camera
# alternating two exposures (merge-cloud of one cloud), and two cameras with an ND filter at one
# exposure each (G=1: merge-depth and merge-image of one frame).
"$tools/hdr3d-synth" --scene "$src/examples/scenes/bulb-room.yaml" \
  --rig "$src/examples/rig-two-kinects.yaml" --mode sequence --exposures 1,0.25 --frames 2 \
  --supersampling 1 -q -o "$work/onecam"
"$tools/hdr3d-synth" --scene "$src/examples/scenes/bulb-room.yaml" \
  --rig "$src/examples/rig-two-kinects.yaml" --mode nd-pair --exposures 1 \
  --nd-transmission 1,0.25 --frames 1 --supersampling 1 -q -o "$work/ndone"
for setup in "onecam 2" "ndone 1"; do
  read -r name g <<<"$setup"
  make --no-print-directory -f "$src/examples/Makefile" -j2 CAPTURE="$work/$name" TOOLS="$tools" \
    G="$g" OUT="$work/$name-out" > "$work/$name.log" 2>&1 \
    || { cat "$work/$name.log"; fail "make on $name"; }
  [[ -s "$work/$name-out/g000000/view.png" && -s "$work/$name-out/g000000/merged.ply" ]] \
    || fail "make on $name wrote no view"
done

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
