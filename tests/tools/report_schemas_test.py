#!/usr/bin/python3
"""Every tool's --report against its JSON Schema in docs/schemas/ (draft-07, python3-jsonschema).

Runs each tool once (hdr3d-score twice, for two kinds) with --report on a small synthetic capture,
validates each report against docs/schemas/<tool>.schema.json (which builds on the envelope
report.schema.json), and a failed run's report, which carries "error", against the envelope.
Each schema must itself be a valid draft-07 schema, and every tool must have one.

Usage: report_schemas_test.py TOOLS_DIR SOURCE_DIR
       report_schemas_test.py TOOLS_DIR SOURCE_DIR --write-schemas   (regenerates the per-tool
       schemas' parameter and result types from this run's reports; review the diff)
hdr3d-capture records two frames from the OpenNI2 test driver of tests/capture (the build
tree's openni2/ runtime; without it, its schema is only checked to be valid).
"""
import json
import os
import subprocess
import sys
import tempfile

try:
    import jsonschema
except ImportError:
    print("report_schemas_test: python3-jsonschema is not installed (scripts/install-deps)")
    sys.exit(77)

tools, src = sys.argv[1], sys.argv[2]
write = "--write-schemas" in sys.argv[3:]
schemas = os.path.join(src, "docs", "schemas")
ex = os.path.join(src, "examples")
work = tempfile.mkdtemp(prefix="hdr3d-report-schemas.")
failures = []


def run(tool, *args, expect=0, env=None):
    report = os.path.join(work, f"{tool}.{len(os.listdir(work))}.json")
    cmd = [os.path.join(tools, tool), *args, "--report", report]
    r = subprocess.run(cmd, capture_output=True, text=True,
                       env=None if env is None else {**os.environ, **env})
    if r.returncode != expect:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {r.returncode}, expected {expect}:\n{r.stderr}")
    with open(report) as f:
        return json.load(f)


def w(name):
    return os.path.join(work, name)


cap, wy, board = w("cap"), w("wy"), w("board")
rig = os.path.join(ex, "rig-two-kinects.yaml")
scene = os.path.join(ex, "scenes", "bulb-room.yaml")
reports = []  # (tool, report)
def keep(tool, *args, env=None):
    reports.append((tool, run(tool, *args, env=env)))


keep("hdr3d-synth", "--scene", scene, "--rig", rig, "--exposures", "1,0.25", "--frames", "2",
     "--supersampling", "1", "-o", cap)
keep("hdr3d-synth", "--scene", os.path.join(ex, "scenes", "wyckoff-chart.yaml"), "--rig", rig,
    "--mode", "wyckoff", "--exposures", "0.125,0.25,0.5,1", "--supersampling", "1", "--no-gt",
    "-o", wy)
keep("hdr3d-synth", "--rig", rig, "--mode", "checkerboard", "--views", "5", "--board", "9x6",
    "--supersampling", "1", "-o", board)
k0 = os.path.join(cap, "kinect0")
model = os.path.join(cap, "depth-model.yaml")
response = os.path.join(cap, "gt", "response.yaml")
keep("hdr3d-info", os.path.join(cap, "rig.yaml"), model)
keep("hdr3d-groups", "--capture", cap, "-o", w("groups.mk"))
keep("hdr3d-groups", "--capture", cap, "--group-size", "1", "-o", w("groups.json"))
keep("hdr3d-rig", "--camera-preset", "tum-fr2", "-o", w("tum-rig.yaml"))
keep("hdr3d-import", "--depth", os.path.join(k0, "000000.depth.png"), os.path.join(k0, "000001.depth.png"),
     "--colour", os.path.join(k0, "000000.colour.png"), os.path.join(k0, "000001.colour.png"),
     "--exposures", "1,0.25", "--camera-preset", "primesense", "-o", w("imported"))
# A ROS bag written by ROS's own writer (tests/tools/write_test_bag.py; skipped without it).
if subprocess.run(["/usr/bin/python3", os.path.join(src, "tests", "tools", "write_test_bag.py"),
                   "realsense", w("bag")], capture_output=True).returncode == 0:
    keep("hdr3d-import", "--bag", os.path.join(w("bag"), "test.bag"), "-o", w("bag-imported"))
keep("hdr3d-rig", "--rig", os.path.join(cap, "rig.yaml"), "--export", "ros", "--camera", "kinect1",
     "--sensor", "depth", "-o", w("kinect1-ir.yaml"))
keep("hdr3d-convert-depth", os.path.join(k0, "000000.depth.png"), "--depth-model", model,
     "-o", w("d0.exr"))
keep("hdr3d-merge-depth", os.path.join(k0, "000000.depth.png"), os.path.join(k0, "000001.depth.png"),
     "--depth-model", model, "-o", w("merged.exr"))
keep("hdr3d-merge-image", "--frame", os.path.join(k0, "000000.yaml"),
     os.path.join(k0, "000001.yaml"), "--response", response, "-o", w("radiance.exr"))
keep("hdr3d-odometry", os.path.join(k0, "000000.yaml"), os.path.join(k0, "000001.yaml"),
     "--rig", os.path.join(cap, "rig.yaml"), "--depth-model", model, "--response", response,
     "-o", w("trajectory.txt"))
keep("hdr3d-merge-image", "--frame", os.path.join(k0, "000000.yaml"),
     os.path.join(k0, "000001.yaml"), "--response", response, "--poses", w("trajectory.txt"),
     "--rig", os.path.join(cap, "rig.yaml"), "--depth-model", model, "-o", w("radiance-moving.exr"))
keep("hdr3d-tonemap", w("radiance.exr"), "-o", w("tonemapped.png"))
keep("hdr3d-colourmap", w("merged.exr"), "-o", w("depth-colour.png"))
keep("hdr3d-comparagram", os.path.join(k0, "000000.colour.png"),
     os.path.join(k0, "000001.colour.png"), "--response", response)
keep("hdr3d-estimate-response", "--capture", wy, "--camera", "kinect0", "-o", w("response.yaml"))
keep("hdr3d-backproject", "--rig", os.path.join(cap, "rig.yaml"), "--camera", "kinect0",
     "--depth", w("merged.exr"), "--radiance", w("radiance.exr"), "-o", w("k0.ply"))
keep("hdr3d-convert-cloud", w("k0.ply"), "-o", w("k0-copy.ply"))
keep("hdr3d-merge-cloud", w("k0.ply"), os.path.join(cap, "gt", "points.ply"), "--depth-model",
     model, "-o", w("merged.ply"))
keep("hdr3d-merge-cloud", w("k0.ply"), os.path.join(cap, "gt", "points.ply"), "--depth-model",
     model, "--method", "paper", "-o", w("merged-paper.ply"))
keep("hdr3d-merge-cloud", w("k0.ply"), "-o", w("one.ply"))  # one cloud: written unchanged
keep("hdr3d-estimate-response", "--kind", "distance", "--raw", os.path.join(k0, "000000.depth.png"),
     "--truth", os.path.join(cap, "gt", "kinect0.depth.exr"), "-o", w("fitted-model.yaml"))
keep("hdr3d-comparagram", "--kind", "depth", w("d0.exr"), w("merged.exr"))
keep("hdr3d-score", "--kind", "cloud", "--estimate", w("k0.ply"), "--truth",
     os.path.join(cap, "gt", "points.ply"))
keep("hdr3d-score", "--kind", "rig", "--estimate", os.path.join(cap, "rig.yaml"), "--truth", rig)
keep("hdr3d-synth", "--scene", scene, "--rig", rig, "--exposures", "1,0.25", "--frames", "3",
     "--supersampling", "1", "--motion", "handheld", "-o", w("moving"))
moving_gt = os.path.join(w("moving"), "gt", "kinect0.trajectory.txt")
keep("hdr3d-score", "--kind", "trajectory", "--estimate", moving_gt, "--truth", moving_gt,
     "--rpe-unit", "f")
keep("hdr3d-render", "--cloud", w("merged.ply"), "--rig", os.path.join(cap, "rig.yaml"),
     "--camera", "kinect0", "--png", w("view.png"))
# A moving rig: two clouds at the poses of a trajectory, fused in its world frame and seen from
# every pose of it.
keep("hdr3d-merge-cloud", w("k0.ply"), w("k0-copy.ply"), "--rig", os.path.join(cap, "rig.yaml"),
     "--depth-model", model, "--poses", w("trajectory.txt"), "-o", w("world.ply"))
keep("hdr3d-render", "--cloud", w("world.ply"), "--rig", os.path.join(cap, "rig.yaml"),
     "--camera", "kinect0", "--poses", w("trajectory.txt"), "--png", w("path.png"))
keep("hdr3d-score", "--kind", "depth", "--estimate", w("merged.exr"), "--truth",
     os.path.join(cap, "gt", "kinect0.depth.exr"))
keep("hdr3d-score", "--kind", "radiance", "--estimate", w("radiance.exr"), "--truth",
     os.path.join(cap, "gt", "kinect0.radiance.exr"))
boards = sorted(f for f in os.listdir(os.path.join(board, "kinect0")) if f.endswith(".colour.png"))
keep("hdr3d-calibrate", "--images", *[os.path.join(board, "kinect0", f) for f in boards],
     "--board", "9x6", "--square-m", "0.04", "-o", w("calibrated.yaml"))
openni2 = os.path.join(os.path.dirname(os.path.abspath(tools)), "openni2")
if os.path.exists(os.path.join(openni2, "OpenNI2", "Drivers", "libHdr3dSynth.so.0")):
    keep("hdr3d-capture", "-o", w("rec"), "--frames", "2", "--rig", rig, "-q",
         env={"LD_LIBRARY_PATH": openni2, "HDR3D_SYNTH_SCENE": scene, "HDR3D_SYNTH_RIG": rig,
              "HDR3D_SYNTH_DEVICES": "1", "LSAN_OPTIONS": "detect_leaks=0"})
# A failed run's report: the envelope with "error".
failed = run("hdr3d-tonemap", w("missing.exr"), "-o", w("never.png"), expect=2)

# -- schemas -------------------------------------------------------------------------------------
def load(name):
    with open(os.path.join(schemas, name)) as f:
        return json.load(f)


envelope = load("report.schema.json")
jsonschema.Draft7Validator.check_schema(envelope)
resolver = jsonschema.RefResolver(base_uri="file://" + schemas + "/", referrer=envelope)


def validate(instance, schema, what):
    try:
        jsonschema.Draft7Validator(schema, resolver=resolver).validate(instance)
    except jsonschema.ValidationError as e:
        failures.append(f"{what}: {e.message} (at {'/'.join(map(str, e.absolute_path))})")


def type_of(v):
    """The JSON Schema type of a decoded JSON value (bool before int: True is an int)."""
    for kind, name in ((bool, "boolean"), (int, "integer"), (float, "number"), (str, "string"),
                       (list, "array"), (dict, "object")):
        if isinstance(v, kind):
            return name
    return "null"


if write:  # the per-tool schemas' key types from this run's reports (keys seen in every run)
    by_tool = {}
    for tool, report in reports:
        by_tool.setdefault(tool, []).append(report)
    for tool, runs in by_tool.items():
        path = os.path.join(schemas, f"{tool}.schema.json")
        old = load(f"{tool}.schema.json") if os.path.exists(path) else {}
        section = {}
        for part in ("parameters", "results"):
            keys = {}
            for r in runs:
                for k, v in r.get(part, {}).items():
                    t = type_of(v)
                    prev = keys.get(k, t)
                    keys[k] = "number" if {prev, t} == {"integer", "number"} else prev
            always = sorted(k for k in keys if all(k in r.get(part, {}) for r in runs))
            props = {k: {"type": t} for k, t in sorted(keys.items())}
            for k, p in props.items():  # keep hand-written descriptions
                d = old.get("properties", {}).get(part, {}).get("properties", {}).get(k, {})
                if "description" in d:
                    p["description"] = d["description"]
            section[part] = {"type": "object", "properties": props, "required": always}
        schema = {
            "$schema": "http://json-schema.org/draft-07/schema#",
            "$id": f"{tool}.schema.json",
            "title": f"{tool} --report",
            "description": old.get("description", f"The report of {tool} (docs/tools.md)."),
            "allOf": [{"$ref": "report.schema.json"}],
            "properties": {"tool": {"const": tool}, **section},
        }
        with open(path, "w") as f:
            json.dump(schema, f, indent=2)
            f.write("\n")
        print(f"wrote {path}")

tool_names = sorted(f for f in os.listdir(tools) if f.startswith("hdr3d-") and "." not in f
                    and os.access(os.path.join(tools, f), os.X_OK))
for tool in tool_names:
    if not os.path.exists(os.path.join(schemas, f"{tool}.schema.json")):
        failures.append(f"{tool}: no docs/schemas/{tool}.schema.json")
        continue
    schema = load(f"{tool}.schema.json")
    jsonschema.Draft7Validator.check_schema(schema)
    for t, report in reports:
        if t == tool:
            validate(report, schema, f"{tool}'s report")
validate(failed, envelope, "a failed run's report")
if "error" not in failed:
    failures.append("a failed run's report has no error")
validate({"tool": "x"}, envelope, "CONTROL")  # the envelope must refuse an incomplete report
if not any(f.startswith("CONTROL") for f in failures):
    failures.append("the envelope schema accepted a report with only 'tool'")
failures = [f for f in failures if not f.startswith("CONTROL")]

subprocess.run(["rm", "-rf", work])
if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print(f"report_schemas_test: {len(reports)} reports of {len({t for t, _ in reports})} tools and a "
      f"failed run's report match docs/schemas/ ({len(tool_names)} tools have a schema)")
