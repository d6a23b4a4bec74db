#pragma once
// The command-line conventions every hdr3d tool shares (docs/tools.md): --help, --version,
// --threads, --quiet, --verbose, --report FILE.json, exit codes 0 / 1 (runtime) / 2 (usage or
// bad input), one-line errors, progress on stderr. Only tools include this (nlohmann/json is
// slow to compile, CLI11 more so: only cli.cc includes it; the library never sees either).

#include <chrono>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/cli.h"
#include "hdr3d/camera/pose.h"

namespace hdr3d::tool {

// The --report document's layout version: 2 added schema_version, command_line and error.
inline constexpr int kReportSchemaVersion = 2;

class Tool {
 public:
  Tool(std::string name, std::string description);

  cli::App& app() { return app_; }
  const std::string& name() const { return name_; }
  bool quiet() const { return quiet_; }
  bool verbose() const { return verbose_; }
  int threads() const { return threads_; }

  // The --report document (schema kReportSchemaVersion, docs/tools.md): {"tool", "version",
  // "schema_version", "command_line", "inputs", "outputs", "parameters", "results", "timings_s"},
  // and "error" {"exit_code", "message"} when the run failed. Tools fill "parameters" and
  // "results"; Run() adds the rest.
  nlohmann::json& report() { return report_; }
  const std::string& report_path() const { return report_path_; }

  // Parses argv, applies --threads, runs `work`, writes the report, returns the exit code.
  // `work` throws hdr3d::Error (or anything else) to fail; Run() never lets an exception escape.
  // Library messages never reach stderr raw: OpenCV's log is silenced and its errors (and
  // std::bad_alloc) become one error line naming the stage; --threads above the core count runs
  // on the cores there are (TBB would warn, and the results do not depend on it).
  int Run(int argc, char** argv, const std::function<void()>& work);

  // Writes the report now, as Run() does after a success, ignoring a failure to write it: for a
  // tool about to fail whose partial results are worth keeping (hdr3d-capture's frames). Only
  // with CommitOutputsAsWritten(): otherwise the failing run discards it with every output.
  void WriteReportBeforeFailing();

  // Records the wall time of a named stage in the report ("timings_s").
  void Time(const std::string& stage, double seconds);

  // Messages on stderr: Warn unless --quiet, Info only with --verbose. One line each: control
  // characters in `message` are written as C escapes (hdr3d::EscapeControls); quote file names
  // in it with hdr3d::QuoteName.
  void Warn(const std::string& message) const;
  void Info(const std::string& message) const;

  // Names the stage now running ("merge", "tonemap"...) and, when it works on one, the file: the
  // error line of a failure that names neither says where it happened ("out of memory in stage
  // 'merge'", an OpenCV error). Run() starts with none (the error line names no stage).
  // hdr3d-tonemap, -merge-image, -merge-depth, -render, -backproject, -merge-cloud, -calibrate and
  // -estimate-response name theirs; the other tools have one stage each.
  void Stage(std::string stage, std::string file = "");

  // Declares what the tool reads and writes before any work: throws InputError when an output
  // (or the --report file) names an input or another output, and checks every output path
  // (CheckOutputPath: its folder exists and is writable, "-" and special files are writable)
  // and every folder the tool will create outputs in (CheckOutputFolder), which it then creates
  // (a failing run removes those it created while they are empty). Listed in the report.
  void DeclareIO(std::vector<std::string> inputs, std::vector<std::string> outputs,
                 std::vector<std::string> output_folders = {});

  // By default Run() holds every output back until `work` has succeeded (an OutputTransaction:
  // a failing run leaves every existing output as it was) and then commits them all. A tool
  // whose outputs must land as they are made (hdr3d-capture: frames written while recording)
  // calls this before Run().
  void CommitOutputsAsWritten() { defer_outputs_ = false; }

 private:
  void WriteReport();  // with inputs and outputs, when --report was given
  // After a failure, once DeclareIO has checked the report path: the report with "error".
  void WriteFailureReport(int exit_code, const std::string& message);

  std::string name_;
  cli::App app_;
  int threads_ = 0;
  bool quiet_ = false;
  bool verbose_ = false;
  bool defer_outputs_ = true;
  bool io_declared_ = false;
  std::string report_path_;
  std::string batch_file_;  // only to refuse --batch with other arguments (Main runs batches)
  std::string stage_, stage_file_;
  nlohmann::json report_;
  std::vector<std::string> inputs_, outputs_;
  std::vector<std::filesystem::path> created_folders_;  // by DeclareIO, deepest first
  std::vector<std::string> stage_order_;                // of Time(), first call first
};

// A tool's main: runs `entry` (the tool's whole command line, as main would) once, or, for
// `TOOL --batch FILE`, once per job of FILE ("-" = standard input): one job per line, its
// arguments as on a command line (words split at white space; '...' and "..." quote, \ escapes
// one character; blank lines and lines starting with # skipped). Every job runs as a run of its
// own would: its own options, outputs committed or discarded alone, its own error line, so the
// outputs are byte-identical to one process per job; only the start-up is paid once. A failing
// job does not stop the others; the batch then ends with one line counting the failures and the
// exit code of the first (docs/tools.md, "Batches").
int Main(int argc, char** argv, int (*entry)(int, char**));

// The words of one --batch line (throws InputError naming `source` on an open quote).
std::vector<std::string> SplitJobLine(const std::string& line, const std::string& source);

// A progress bar on stderr, drawn only when stderr is a terminal and not --quiet.
class Progress {
 public:
  Progress(const Tool& tool, std::string label, size_t total);
  ~Progress();
  void Step(size_t done);

 private:
  bool enabled_;
  std::string label_;
  size_t total_;
  int last_percent_ = -1;
};

// Expands input arguments: a directory -> its regular files whose extension is in `extensions`
// (all files when empty), sorted, hidden files (".name", such as a running tool's temporaries)
// skipped; a glob pattern -> its sorted matches (as glob(3): a wildcard matches no leading dot);
// "@list.txt" -> the paths listed one per line (relative to the list's folder; blank lines and
// '#' comments skipped); anything else is taken as a path. Throws InputError when a directory,
// glob or list yields nothing, or a list cannot be read (missing, not a regular file).
std::vector<std::string> ExpandInputs(const std::vector<std::string>& args,
                                      const std::vector<std::string>& extensions);

// The colour images the tools read from folders and globs (ExpandInputs' `extensions`).
inline const std::vector<std::string> kColourImageExtensions = {".png", ".jpg",  ".jpeg",
                                                                ".tif", ".tiff", ".ppm"};

// --exr-compression zip|none (default zip) of the tools that write EXRs, into `value`
// (hdr3d::ParseExrCompression reads it).
void AddExrCompressionOption(cli::App& app, std::string& value);

// --preset kinect|mm|tum of the tools that take a depth model: a built-in model
// (hdr3d::DepthModel::Preset reads it) instead of `depth_model_option`, which it excludes.
// `default_text` ends the help: what the tool uses without either.
void AddDepthPresetOption(cli::App& app, std::string& value, cli::Option* depth_model_option,
                          const std::string& default_text);

// --display-colour camera|normalised of the tools that write a cloud's display colours
// (hdr3d::ParseDisplayColours reads it); `default_text` ends the help.
void AddDisplayColourOption(cli::App& app, std::string& value, const std::string& what,
                            const std::string& default_text);

// Throws InputError(path, "is WxH but <sensor> is W'xH'") unless width x height is the sensor's
// size; `sensor` names it, e.g. "kinect0's depth sensor in rig.yaml".
void CheckSensorSize(const std::string& path, int width, int height, int sensor_width,
                     int sensor_height, const std::string& sensor);

// --pose-format auto|tum|redwood|colmap (the --poses list's format, ReadPoseListFile's `format`;
// default auto) and, when `stride` is given, --pose-stride N (PosesOfInputs' stride, default 1),
// both needing `poses` (the tool's --poses option) when it is given.
void AddPoseListOptions(cli::App& app, std::string& format, cli::Option* poses,
                        int* stride = nullptr);

// The poses of `inputs` inputs from the pose list `path` (format as ReadPoseListFile's, named by
// --pose-format): input i takes pose i * stride (world from camera), so that with stride N the
// outputs of `hdr3d-merge-depth --group N` (one per group, named after its first frame) take their
// first frames' poses. The list must hold (inputs - 1) * stride + 1 to inputs * stride poses
// (InputError naming `path` otherwise).
std::vector<Pose> PosesOfInputs(const std::string& path, const std::string& format, size_t inputs,
                                int stride);

// The extension of `path` with its dot, lower-cased ("A.EXR" -> ".exr"; "" when it has none).
std::string Extension(const std::string& path);

// The output path for `input` inside `out_dir`: out_dir / (stem of input + new_extension).
std::string OutputInDir(const std::string& out_dir, const std::string& input,
                        const std::string& new_extension);

}  // namespace hdr3d::tool
