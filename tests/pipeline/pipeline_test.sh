#!/usr/bin/env bash
# examples/Makefile and examples/Snakefile over every capture setup (issue 23, docs/pipeline.md):
# one camera x 3 exposures, two cameras x one exposure behind ND filters, two cameras x two
# exposures, a capture with a dropped frame, a real capture without gt/. For each, Make (-j2)
# and Snakemake (-j2) write byte-identical outputs and a second run does nothing. On the 2 x 2
# capture: touching a frame re-runs only what depends on it, touching the rig re-runs
# back-projection onwards, a changed RIG= (an older file) or stage option re-runs its stage; a
# wrong or empty capture path exits non-zero with one line; the Slurm profile's dry run plans
# every job. Usage: pipeline_test.sh TOOLS_DIR SOURCE_DIR
set -euo pipefail
tools=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work=$(mktemp -d /tmp/hdr3d-pipeline-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
have_snakemake=1
command -v snakemake > /dev/null || have_snakemake=0

# The shipped rig and point-of-eye camera at a quarter of their size (160 x 120, 200 x 150): the
# test is about the pipeline's logic, not pixels.
scale() {  # scale IN OUT: every width, height and camera matrix divided by 4
  /usr/bin/python3 - "$1" "$2" <<'EOF'
import re, sys
def mat(m):
    v = [float(x) for x in m.group(2).replace("\n", " ").split(",")]
    v[0], v[4] = v[0] / 4, v[4] / 4
    v[2], v[5] = (v[2] + 0.5) / 4 - 0.5, (v[5] + 0.5) / 4 - 0.5
    return m.group(1) + "[ " + ", ".join(repr(x) for x in v) + " ]"
t = open(sys.argv[1]).read()
t = re.sub(r"(\b(?:width|height): )(\d+)", lambda m: m.group(1) + str(int(m.group(2)) // 4), t)
t = re.sub(r"(camera_matrix: !!opencv-matrix\s+rows: 3\s+cols: 3\s+dt: d\s+data: )\[([^\]]*)\]",
           mat, t)
open(sys.argv[2], "w").write(t)
EOF
}
scale "$src/examples/rig-two-kinects.yaml" "$work/rig.yaml"
scale "$src/examples/virtual-camera-eye.yaml" "$work/view.yaml"
"$tools/hdr3d-info" "$work/rig.yaml" "$work/view.yaml" > /dev/null || fail "the scaled rig or view"

synth() {  # synth NAME ARGS...: a small capture of the bulb room
  local name=$1; shift
  "$tools/hdr3d-synth" --scene "$src/examples/scenes/bulb-room.yaml" \
    --rig "$work/rig.yaml" --supersampling 1 -q -o "$work/$name" "$@"
}
run_make() {  # run_make CAPTURE OUT [VAR=value...]
  local cap=$1 out=$2; shift 2
  make --no-print-directory -f "$src/examples/Makefile" -j2 CAPTURE="$cap" TOOLS="$tools" \
    OUT="$out" VIEW="$work/view.yaml" "$@"
}
run_snake() {  # run_snake CAPTURE OUT [key=value...] [-- snakemake options]
  local cap=$1 out=$2; shift 2
  local config=() opts=()
  while (($#)); do
    if [[ $1 == -- ]]; then shift; opts=("$@"); break; fi
    config+=("$1"); shift
  done
  (cd "$work" && snakemake -s "$src/examples/Snakefile" -j2 -q "${opts[@]}" \
     --config capture="$cap" tools="$tools" out="$out" view="$work/view.yaml" "${config[@]}")
}
tool_runs() { grep -o "$tools/hdr3d-[a-z-]*" "$1" | sed "s|$tools/||" | sort | uniq -c | tr -s ' ' | tr '\n' ';'; }

synth onecam --mode sequence --exposures 1,0.5,0.25 --frames 3
synth ndone --mode nd-pair --exposures 1 --nd-transmission 1,0.25 --frames 2
synth twotwo --mode nd-pair --exposures 1,0.25 --nd-transmission 1,0.25 --frames 4
cp -r "$work/twotwo" "$work/dropped"
rm "$work"/dropped/kinect1/000003.*
synth nogt --mode nd-pair --exposures 1,0.25 --nd-transmission 1,0.25 --frames 2 --no-gt
[[ ! -e "$work/nogt/gt" ]] || fail "--no-gt wrote gt/"
cp "$work/twotwo/gt/response.yaml" "$work/response.yaml"

# setup name, expected groups, cameras per group, extra variables (Make) / config (Snakemake)
check_setup() {
  local name=$1 groups=$2 cameras=$3 make_var=${4:-} snake_var=${5:-}
  local cap="$work/$name" out="$work/$name-make"
  run_make "$cap" "$out" $make_var > "$work/$name.log" 2>&1 || { cat "$work/$name.log"; fail "make on $name"; }
  grep -q "pipeline outputs in $out: $groups group(s) x $cameras camera(s)" "$work/$name.log" \
    || { cat "$work/$name.log"; fail "make on $name: not $groups group(s) x $cameras camera(s)"; }
  local n
  n=$(ls "$out"/g*/view.png | wc -l)
  [[ $n == "$groups" ]] || fail "make on $name wrote $n views, not $groups"
  run_make "$cap" "$out" $make_var -n > "$work/$name-again.log" 2>&1
  grep -q "$tools/hdr3d-" "$work/$name-again.log" && { cat "$work/$name-again.log"; fail "a second make on $name re-runs tools"; }
  if ((have_snakemake)); then
    run_snake "$cap" "$work/$name-snake" $snake_var > "$work/$name-snake.log" 2>&1 \
      || { cat "$work/$name-snake.log"; fail "snakemake on $name"; }
    local files=0
    for f in $(cd "$out" && ls g*/* | grep -v '\.json$'); do
      cmp -s "$out/$f" "$work/$name-snake/$f" || fail "make and snakemake differ on $name: $f"
      files=$((files + 1))
    done
    [[ -z $(cd "$work/$name-snake" && ls g*/* | grep -v '\.json$' | while read -r f; do [[ -e "$out/$f" ]] || echo "$f"; done) ]] \
      || fail "snakemake on $name wrote files make did not"
    run_snake "$cap" "$work/$name-snake" $snake_var -- -n > "$work/$name-snake-again.log" 2>&1
    grep -q "Nothing to be done" "$work/$name-snake-again.log" \
      || { cat "$work/$name-snake-again.log"; fail "a second snakemake on $name has work"; }
    echo "$name: make and snakemake agree on $files files of $groups group(s)"
  fi
}
check_setup onecam 1 1          # one group of 3 exposures (the period of 1, 0.5, 0.25)
check_setup ndone 2 2           # every frame its own group (one exposure per camera)
check_setup twotwo 2 2
# One process per job (BATCH=0) writes the same files as the batches.
run_make "$work/twotwo" "$work/twotwo-direct" BATCH=0 > "$work/direct.log" 2>&1 \
  || { cat "$work/direct.log"; fail "make BATCH=0"; }
for f in $(cd "$work/twotwo-make" && ls g*/* | grep -v '\.json$'); do
  cmp -s "$work/twotwo-make/$f" "$work/twotwo-direct/$f" || fail "BATCH=0 and BATCH=1 differ: $f"
done
grep -q "hdr3d-merge-depth --batch" "$work/direct.log" && fail "BATCH=0 ran a batch"
# `make clouds` stops at the merged clouds, batched or not.
for batch in 0 1; do
  run_make "$work/twotwo" "$work/clouds-$batch" BATCH=$batch clouds > "$work/clouds.log" 2>&1 \
    || { cat "$work/clouds.log"; fail "make clouds BATCH=$batch"; }
  cmp -s "$work/twotwo-make/g000001/merged.ply" "$work/clouds-$batch/g000001/merged.ply" \
    || fail "make clouds BATCH=$batch: another merged cloud"
  [[ ! -e "$work/clouds-$batch/g000001/view.png" ]] || fail "make clouds BATCH=$batch rendered"
done
# A job that fails in a batch: make exits non-zero, the tool's error names the file, the other
# jobs of that stage are done (the stages after it are not: make stops, as without batches), and
# the next run, once the frame is repaired, ends with the same files.
cp -r "$work/twotwo" "$work/broken"
echo "not a PNG" > "$work/broken/kinect1/000002.depth.png"
if run_make "$work/broken" "$work/broken-make" > "$work/broken.log" 2>&1; then
  fail "make on a broken frame exits 0"
fi
grep -q "hdr3d-merge-depth: error: .*broken/kinect1/000002.depth.png" "$work/broken.log" \
  || { cat "$work/broken.log"; fail "the batch's error does not name the broken frame"; }
for f in g000000/kinect0 g000000/kinect1 g000001/kinect0; do
  [[ -s "$work/broken-make/$f.depth.exr" ]] || fail "the batch did not finish the job of $f"
done
[[ ! -e "$work/broken-make/g000001/kinect1.depth.exr" ]] || fail "a failed job left an output"
cp -p "$work/twotwo/kinect1/000002.depth.png" "$work/broken/kinect1/000002.depth.png"
touch "$work/broken/kinect1/000002.depth.png"
run_make "$work/broken" "$work/broken-make" > "$work/repaired.log" 2>&1 \
  || { cat "$work/repaired.log"; fail "make after the repair"; }
grep -q "g000000/kinect0.depth.exr" "$work/broken-make/.queue/merge-depth.jobs" \
  && fail "the repaired run redid a finished job"
for f in $(cd "$work/twotwo-make" && ls g*/* | grep -v '\.json$'); do
  cmp -s "$work/twotwo-make/$f" "$work/broken-make/$f" || fail "the repaired run differs: $f"
done
check_setup dropped 2 2
grep -q "warning: .*1 of 2 group(s) incomplete.*g000001 (kinect1 has 1 of 2 frames)" \
  "$work/dropped.log" || { cat "$work/dropped.log"; fail "no warning for the dropped frame"; }
[[ $(grep -c "warning" "$work/dropped.log") == 1 ]] || fail "more than one warning line"
check_setup nogt 1 2 "RESPONSE=$work/response.yaml" "response=$work/response.yaml"
cmp -s "$work/twotwo-make/g000000/merged.ply" "$work/dropped-make/g000000/merged.ply" \
  || fail "the complete group of the capture with a dropped frame differs"

# Without RESPONSE a capture with no gt/ is refused in one line.
if run_make "$work/nogt" "$work/nogt-x" > "$work/noresp.log" 2>&1; then fail "make without RESPONSE"; fi
grep -q "a real capture has no gt/" "$work/noresp.log" && [[ $(wc -l < "$work/noresp.log") == 1 ]] \
  || { cat "$work/noresp.log"; fail "make without RESPONSE: not one line"; }

# What re-runs on the 2 x 2 capture.
cap="$work/twotwo" out="$work/twotwo-make"
sleep 1
touch "$cap/kinect1/000003.depth.png"
run_make "$cap" "$out" -n > "$work/changed.log"
grep -q g000000 "$work/changed.log" && { cat "$work/changed.log"; fail "group 0 re-run"; }
grep -q "g000001/kinect1.depth.exr" "$work/changed.log" || fail "kinect1 depth of group 1 not re-run"
grep -q "hdr3d-merge-image" "$work/changed.log" && { cat "$work/changed.log"; fail "radiance re-run"; }
grep -q "g000001/view.png" "$work/changed.log" || fail "view of group 1 not re-run"
run_make "$cap" "$out" > /dev/null 2>&1

expect_runs() {  # expect_runs LOG WHAT "counts": the tools a run would do
  local got
  got=$(tool_runs "$1")
  [[ $got == "$3" ]] || { cat "$1"; fail "$2 runs '$got', not '$3'"; }
}
touch "$cap/rig.yaml"
run_make "$cap" "$out" -n > "$work/rig.log"
expect_runs "$work/rig.log" "touching the rig" " 4 hdr3d-backproject; 2 hdr3d-merge-cloud; 2 hdr3d-render;"
run_make "$cap" "$out" > /dev/null 2>&1
# Another rig file, older than every output: its path is a parameter of back-projection onwards.
cp -p "$cap/rig.yaml" "$work/old-rig.yaml"
touch -d '2000-01-01' "$work/old-rig.yaml"
run_make "$cap" "$out" RIG="$work/old-rig.yaml" -n > "$work/oldrig.log"
expect_runs "$work/oldrig.log" "RIG= an older file" " 4 hdr3d-backproject; 2 hdr3d-merge-cloud; 2 hdr3d-render;"
# A dry run changes nothing: the plain run still has nothing to do.
run_make "$cap" "$out" -n > "$work/plain.log"
grep -q "$tools/hdr3d-" "$work/plain.log" && { cat "$work/plain.log"; fail "a dry run with RIG= changed state"; }
run_make "$cap" "$out" MERGE_CLOUD_OPTS=--register -n > "$work/opts.log"
expect_runs "$work/opts.log" "MERGE_CLOUD_OPTS" " 2 hdr3d-merge-cloud; 2 hdr3d-render;"
run_make "$cap" "$out" RESPONSE="$work/response.yaml" -n > "$work/resp.log"
expect_runs "$work/resp.log" "RESPONSE= another file" " 4 hdr3d-backproject; 2 hdr3d-merge-cloud; 4 hdr3d-merge-image; 2 hdr3d-render;"
run_make "$cap" "$out" G=1 -n > "$work/g1.log"
[[ $(grep -c "hdr3d-merge-depth" "$work/g1.log") == 8 ]] || { cat "$work/g1.log"; fail "G=1 does not re-plan 4 groups"; }
if ((have_snakemake)); then
  # The rig was touched above, after snakemake's run, but Snakemake 7 re-runs a job only when an
  # input's content changed (it keeps their checksums): a touch alone re-runs nothing, a change
  # re-runs back-projection onwards.
  run_snake "$cap" "$work/twotwo-snake" -- -n > "$work/snake-touch.log" 2>&1
  grep -q "Nothing to be done" "$work/snake-touch.log" \
    || { cat "$work/snake-touch.log"; fail "snakemake: a touched rig re-runs jobs"; }
  run_snake "$cap" "$work/twotwo-snake" rig="$work/old-rig.yaml" -- -n > "$work/snake-rig.log" 2>&1
  grep -qE "^backproject +4 " "$work/snake-rig.log" && ! grep -q "^merge_depth " "$work/snake-rig.log" \
    || { cat "$work/snake-rig.log"; fail "snakemake: rig= an older file does not re-run from back-projection"; }
  run_snake "$cap" "$work/twotwo-snake" merge_cloud_opts=--register -- -n > "$work/snake-opts.log" 2>&1
  grep -qE "^merge_cloud +2 " "$work/snake-opts.log" && ! grep -q "^backproject " "$work/snake-opts.log" \
    || { cat "$work/snake-opts.log"; fail "snakemake: merge_cloud_opts does not re-run merge_cloud only"; }
  printf '\n' >> "$cap/rig.yaml"
  run_snake "$cap" "$work/twotwo-snake" -- -n > "$work/snake-touch.log" 2>&1
  grep -qE "^backproject +4 " "$work/snake-touch.log" && grep -qE "^render +2 " "$work/snake-touch.log" \
    && ! grep -q "^merge_depth " "$work/snake-touch.log" \
    || { cat "$work/snake-touch.log"; fail "snakemake: a changed rig does not re-run from back-projection"; }
fi

# A wrong or empty capture path: non-zero, one line, no folder created.
mkdir "$work/empty"
for bad in "$work/no-such-capture" "$work/empty"; do
  if run_make "$bad" "$bad/pipeline" > "$work/bad.log" 2>&1; then fail "make on $bad exits 0"; fi
  [[ $(wc -l < "$work/bad.log") == 1 ]] || { cat "$work/bad.log"; fail "make on $bad: not one line"; }
  grep -q "hdr3d-groups: error: .*$(basename "$bad")" "$work/bad.log" || { cat "$work/bad.log"; fail "make on $bad: no error naming it"; }
  [[ ! -e "$bad/pipeline" ]] || fail "make on $bad created its OUT"
  if ((have_snakemake)); then
    if run_snake "$bad" "$bad/pipeline" > "$work/bad.log" 2>&1; then fail "snakemake on $bad exits 0"; fi
    [[ $(wc -l < "$work/bad.log") == 1 ]] || { cat "$work/bad.log"; fail "snakemake on $bad: not one line"; }
  fi
done

if ((have_snakemake)); then
  # The Slurm profile plans every job of a fresh output folder (a dry run needs no cluster).
  (cd "$work" && snakemake -s "$src/examples/Snakefile" --profile "$src/examples/profiles/slurm" -n \
     --config capture="$cap" tools="$tools" out="$work/slurm") > "$work/slurm.log" 2>&1 \
    || { cat "$work/slurm.log"; fail "the Slurm profile's dry run"; }
  for rule in merge_depth merge_image backproject merge_cloud render; do
    grep -q "^rule $rule:" "$work/slurm.log" || fail "the Slurm dry run plans no $rule"
  done
  grep -q "slurm_partition=main" "$work/slurm.log" || fail "the Slurm dry run has no partition"
  grep -qE "^total +17 " "$work/slurm.log" || { grep total "$work/slurm.log"; fail "the Slurm dry run is not 17 jobs"; }
  echo "the Slurm profile's dry run plans 17 jobs"
else
  echo "snakemake is not installed (scripts/install-deps installs it): skipped that half"
  exit 77
fi
