#include "common/tool.h"

#include <glob.h>
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <new>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <optional>
#include <sstream>

#include "hdr3d/core/error.h"
#include "hdr3d/core/version.h"
#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/camera_formats.h"

namespace hdr3d::tool {
namespace fs = std::filesystem;

namespace {
bool batch_capable = false;  // set by Main: the tool documents --batch
}  // namespace

Tool::Tool(std::string name, std::string description)
    : name_(std::move(name)), app_(std::move(description), name_) {
  app_.set_version_flag("--version", name_ + " (hdr3d) " + std::string(kVersion));
  if (batch_capable) {
    app_.add_option("--batch", batch_file_,
                    "Run many jobs in one process, paying the start-up once: FILE (- = stdin) "
                    "holds one job's arguments per line (quotes as in a shell; # comments); each "
                    "job runs as its own command line would. Takes no other argument");
  }
  app_.add_option("--threads", threads_,
                  "Worker threads for parallel stages; 0 = all cores. Results do not depend on it.")
      ->capture_default_str()
      ->check(cli::Range(0, 1024));
  app_.add_flag("-q,--quiet", quiet_, "Print nothing but errors (no warnings, no progress)");
  app_.add_flag("-v,--verbose", verbose_, "Print what is being done and the elapsed time");
  app_.add_option("--report", report_path_,
                  "Write a JSON summary (inputs, parameters, results, timings in seconds) here");
  app_.column_width(34);
}

void Tool::Warn(const std::string& message) const {
  if (!quiet_) std::cerr << name_ << ": warning: " << EscapeControls(message) << "\n";
}

void Tool::Info(const std::string& message) const {
  if (verbose_ && !quiet_) std::cerr << name_ << ": " << EscapeControls(message) << "\n";
}

void Tool::Stage(std::string stage, std::string file) {
  stage_ = std::move(stage);
  stage_file_ = std::move(file);
}

void Tool::DeclareIO(std::vector<std::string> inputs, std::vector<std::string> outputs,
                     std::vector<std::string> output_folders) {
  inputs_ = std::move(inputs);
  outputs_ = std::move(outputs);
  std::vector<std::string> all_outputs = outputs_;
  if (!report_path_.empty()) all_outputs.push_back(report_path_);
  std::vector<std::string> distinct = all_outputs;
  distinct.insert(distinct.end(), output_folders.begin(), output_folders.end());
  CheckOutputsDistinct(inputs_, distinct);
  for (const std::string& folder : output_folders) CheckOutputFolder(folder);
  // The folders are made now, so that the outputs in them can be checked; a failing run removes
  // the ones it made (when they are still empty).
  for (const std::string& folder : output_folders) {
    std::vector<fs::path> missing;
    std::error_code ec;
    for (fs::path p = folder; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    fs::create_directories(folder, ec);
    if (!fs::is_directory(folder, ec)) {
      throw RuntimeError(folder, "cannot create the output folder: " + ec.message());
    }
    created_folders_.insert(created_folders_.end(), missing.begin(), missing.end());
  }
  for (const std::string& output : all_outputs) CheckOutputPath(output);
  outputs_.insert(outputs_.end(), output_folders.begin(), output_folders.end());
  io_declared_ = true;
}

void Tool::WriteReport() {
  if (report_path_.empty()) return;
  report_["inputs"] = inputs_;
  report_["outputs"] = outputs_;
  // Names and arguments need not be UTF-8: invalid bytes become U+FFFD rather than an exception.
  WriteFileAtomically(report_path_,
                      report_.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

void Tool::WriteFailureReport(int exit_code, const std::string& message) {
  // Only once the report path was checked against the inputs (DeclareIO): a report must never
  // replace an input, even on the way out.
  if (report_path_.empty() || !io_declared_) return;
  report_["error"] = {{"exit_code", exit_code}, {"message", message}};
  try {
    WriteReport();
  } catch (...) {
  }
}

void Tool::WriteReportBeforeFailing() {
  try {
    WriteReport();
  } catch (...) {
  }
}

void Tool::Time(const std::string& stage, double seconds) {
  report_["timings_s"][stage] = seconds;
  if (std::find(stage_order_.begin(), stage_order_.end(), stage) == stage_order_.end()) {
    stage_order_.push_back(stage);
  }
}

namespace {

// OpenCV calls this instead of printing an error it is about to throw (when OPENCV_DUMP_ERRORS
// is set): the exception itself becomes the tool's error line.
int SilentOpenCvError(int, const char*, const char*, const char*, int, void*) { return 0; }

}  // namespace

int Tool::Run(int argc, char** argv, const std::function<void()>& work) {
  int exit_code = 0;
  std::string usage_error;
  std::vector<std::string> renamed;
  if (!app_.Parse(argc, argv, &exit_code, &usage_error, &renamed)) {
    if (exit_code != 0) {
      std::cerr << name_ << ": usage error: " << EscapeControls(usage_error) << " (see " << name_
                << " --help)\n";
    }
    return exit_code;
  }
  if (quiet_ && verbose_) {
    std::cerr << name_ << ": usage error: --quiet and --verbose exclude each other\n";
    return 2;
  }
  if (!batch_file_.empty()) {  // Main runs a batch before parsing; here it came with more
    std::cerr << name_ << ": usage error: --batch takes no other argument (see " << name_
              << " --help)\n";
    return 2;
  }
  // Old option names still work for one release (docs/tools.md, "Renamed options").
  for (const std::string& r : renamed) Warn(r + " (the old name goes in the next release)");
  const auto start = std::chrono::steady_clock::now();
  // Where a failure that names neither happened: "in stage 'merge' on FILE".
  const auto where = [this] {
    if (stage_.empty()) return std::string();
    std::string at = " in stage '" + stage_ + "'";
    if (!stage_file_.empty()) at += " on " + QuoteName(stage_file_);
    return at;
  };
  std::string message;  // of a failure
  int code = 1;
  try {
    cv::redirectError(SilentOpenCvError);
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    // More threads than cores would not be faster, and TBB (OpenCV's parallel back end) prints a
    // warning on stderr when asked for them; the results do not depend on the count.
    const int cores = std::max(1, cv::getNumberOfCPUs());
    cv::setNumThreads(threads_ == 0 ? -1 : std::min(threads_, cores));
    report_["tool"] = name_;
    report_["version"] = kVersion;
    report_["schema_version"] = kReportSchemaVersion;
    report_["command_line"] = std::vector<std::string>(argv, argv + argc);
    std::optional<OutputTransaction> outputs;
    if (defer_outputs_) outputs.emplace();
    work();
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    Time("total", elapsed);
    WriteReport();
    // What the tool printed must have reached standard output (a full disk, a closed
    // descriptor): checked before any output is committed, as a failure of the run.
    errno = 0;
    std::cout.flush();
    if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0 || !std::cout) {
      throw RuntimeError("", std::string("cannot write to standard output: ") +
                                 std::strerror(errno != 0 ? errno : EIO));
    }
    if (outputs) outputs->Commit();
    if (verbose_ && !quiet_) {
      // What was written and where the time went, stage by stage (the report's timings_s).
      std::string stages;  // in the order they were first timed (the report's keys are sorted)
      for (const std::string& stage : stage_order_) {
        if (stage == "total") continue;
        char buf[64];
        std::snprintf(buf, sizeof(buf), "%s%s %.3f s", stages.empty() ? "" : ", ", stage.c_str(),
                      report_["timings_s"][stage].get<double>());
        stages += buf;
      }
      std::vector<std::string> written = outputs_;
      if (!report_path_.empty()) written.push_back(report_path_);
      std::string names;
      for (const std::string& o : written) names += (names.empty() ? "" : ", ") + QuoteName(o);
      if (!names.empty()) Info("wrote " + names);
      if (!stages.empty()) Info("stages: " + stages);
    }
    Info("done in " + std::to_string(elapsed) + " s");
    return 0;
  } catch (const Error& e) {
    message = e.what();
    code = e.kind() == Error::Kind::kInput ? 2 : 1;
  } catch (const std::bad_alloc&) {
    message = "out of memory" + where();
    code = 1;
  } catch (const cv::Exception& e) {
    if (e.code == cv::Error::StsNoMem) {
      message = "out of memory" + where() + " (OpenCV: " + EscapeControls(e.err) + ")";
    } else {
      message = "OpenCV failed" + where() + ": " + EscapeControls(e.err) + " (in " +
                EscapeControls(e.func) + ")";
    }
    code = 1;
  } catch (const std::exception& e) {
    message = EscapeControls(e.what()) + where();
    code = 1;
  }
  // Every output was rolled back; the report, when asked for, says what failed.
  for (const fs::path& folder : created_folders_) {  // deepest first; only empty ones go
    std::error_code ec;
    if (report_path_.empty() || fs::path(report_path_).parent_path() != folder) {
      fs::remove(folder, ec);
    }
  }
  std::cerr << name_ << ": error: " << message << "\n";
  WriteFailureReport(code, message);
  return code;
}

Progress::Progress(const Tool& tool, std::string label, size_t total)
    : enabled_(!tool.quiet() && isatty(STDERR_FILENO) && total > 1),
      label_(std::move(label)),
      total_(total) {}

Progress::~Progress() {
  if (enabled_ && last_percent_ >= 0) std::cerr << "\n";
}

void Progress::Step(size_t done) {
  if (!enabled_) return;
  const int percent = static_cast<int>(100 * done / total_);
  if (percent == last_percent_) return;
  last_percent_ = percent;
  const int width = 30;
  const int filled = percent * width / 100;
  std::cerr << "\r" << label_ << " [" << std::string(filled, '#')
            << std::string(width - filled, ' ') << "] " << done << "/" << total_ << std::flush;
}

namespace {

bool HasExtension(const fs::path& p, const std::vector<std::string>& extensions) {
  if (extensions.empty()) return true;
  const std::string ext = Extension(p.string());
  return std::find(extensions.begin(), extensions.end(), ext) != extensions.end();
}

}  // namespace

std::string Extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::vector<std::string> ExpandInputs(const std::vector<std::string>& args,
                                      const std::vector<std::string>& extensions) {
  std::vector<std::string> out;
  for (const std::string& arg : args) {
    std::error_code ec;
    if (!arg.empty() && arg[0] == '@') {
      const std::string list = arg.substr(1);
      std::istringstream in(ReadFileBytes(list, size_t{64} << 20));
      const fs::path base = fs::path(list).parent_path();
      std::string line;
      size_t before = out.size();
      while (std::getline(in, line)) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        if (line.empty() || line[0] == '#') continue;
        const fs::path p(line);
        out.push_back(p.is_absolute() || base.empty() ? p.string() : (base / p).string());
      }
      if (out.size() == before) throw InputError(list, "input list names no files");
    } else if (fs::is_directory(arg, ec)) {
      std::vector<std::string> files;
      for (const auto& entry : fs::directory_iterator(arg, ec)) {
        // Hidden files are skipped: among them the temporaries of a run writing there now.
        if (entry.path().filename().string().rfind('.', 0) == 0) continue;
        if (entry.is_regular_file() && HasExtension(entry.path(), extensions)) {
          files.push_back(entry.path().string());
        }
      }
      if (files.empty()) throw InputError(arg, "directory holds no input files");
      std::sort(files.begin(), files.end());
      out.insert(out.end(), files.begin(), files.end());
    } else if (!fs::exists(arg, ec) && arg.find_first_of("*?[") != std::string::npos) {
      glob_t g{};
      const int rc = glob(arg.c_str(), 0, nullptr, &g);
      if (rc != 0 || g.gl_pathc == 0) {
        globfree(&g);
        throw InputError(arg, "pattern matches no files");
      }
      std::vector<std::string> files(g.gl_pathv, g.gl_pathv + g.gl_pathc);
      globfree(&g);
      std::sort(files.begin(), files.end());
      out.insert(out.end(), files.begin(), files.end());
    } else {
      out.push_back(arg);
    }
  }
  return out;
}

std::string OutputInDir(const std::string& out_dir, const std::string& input,
                        const std::string& new_extension) {
  return (fs::path(out_dir) / (fs::path(input).stem().string() + new_extension)).string();
}

void AddExrCompressionOption(cli::App& app, std::string& value) {
  value = "zip";
  app.add_option("--exr-compression", value,
                 "EXR outputs: zip (lossless, zlib level 1) or none (uncompressed: written ~10x "
                 "and read ~5x faster, for intermediates no person reads; same pixels)")
      ->check(cli::IsMember({"zip", "none"}))
      ->capture_default_str();
}

void CheckSensorSize(const std::string& path, int width, int height, int sensor_width,
                     int sensor_height, const std::string& sensor) {
  if (width == sensor_width && height == sensor_height) return;
  throw InputError(path, "is " + std::to_string(width) + "x" + std::to_string(height) + " but " +
                             sensor + " is " + std::to_string(sensor_width) + "x" +
                             std::to_string(sensor_height));
}

void AddPoseListOptions(cli::App& app, std::string& format, cli::Option* poses, int* stride) {
  cli::Option* f = app.add_option("--pose-format", format,
                                  "The --poses list's format: auto, tum, redwood, colmap "
                                  "(images.txt)")
                       ->check(cli::IsMember({"auto", "tum", "redwood", "colmap"}))
                       ->capture_default_str();
  if (poses != nullptr) f->needs(poses);
  if (stride == nullptr) return;
  cli::Option* s = app.add_option("--pose-stride", *stride,
                                  "With --poses: input i takes pose i x N (clouds of "
                                  "hdr3d-merge-depth --group N outputs take their groups' first "
                                  "frames' poses)")
                       ->check(cli::Range(1, 1000000))
                       ->capture_default_str();
  if (poses != nullptr) s->needs(poses);
}

std::vector<Pose> PosesOfInputs(const std::string& path, const std::string& format, size_t inputs,
                                int stride) {
  const std::vector<LabelledPose> list = ReadPoseListFile(path, format);
  const size_t s = static_cast<size_t>(std::max(stride, 1));
  const size_t least = inputs == 0 ? 0 : (inputs - 1) * s + 1, most = inputs * s;
  if (list.size() < least || list.size() > most) {
    const std::string want = least == most ? std::to_string(least)
                                           : std::to_string(least) + " to " + std::to_string(most);
    throw InputError(path, "lists " + std::to_string(list.size()) + " poses for " +
                               std::to_string(inputs) + " input(s)" +
                               (s > 1 ? " at --pose-stride " + std::to_string(s) : "") +
                               " (expected " + want + ")");
  }
  std::vector<Pose> poses;
  for (size_t i = 0; i < inputs; ++i) poses.push_back(list[i * s].world_from_camera);
  return poses;
}

void AddDepthPresetOption(cli::App& app, std::string& value, cli::Option* depth_model_option,
                          const std::string& default_text) {
  app.add_option("--preset", value,
                 "Built-in depth model instead of --depth-model: kinect (paper eq. 6, "
                 "alpha=-0.0030711016 1/(m code), beta=3.3309495161 1/m, 0.3-5.3 m, certainty "
                 "eq. 7), mm (1000 codes/m, 0.3-10 m, inverse-variance certainty, sigma 1.5 mm at "
                 "1 m), tum (as mm but 5000 codes/m), nyu (NYU Depth v2's raw disparity: "
                 "r = 351.3 / (1092.5 - d), 0.3-10 m). Default: " +
                     default_text)
      ->check(cli::IsMember({"kinect", "mm", "tum", "nyu"}))
      ->excludes(depth_model_option);
}

void AddDisplayColourOption(cli::App& app, std::string& value, const std::string& what,
                            const std::string& default_text) {
  app.add_option("--display-colour", value,
                 what +
                     ": camera (sRGB of the light, clipped: an 8-bit sRGB image's own RGB) or "
                     "normalised (99th-percentile luminance -> white, then sRGB). Default: " +
                     default_text)
      ->check(cli::IsMember({"camera", "normalised"}));
}

std::vector<std::string> SplitJobLine(const std::string& line, const std::string& source) {
  enum class In { kSpace, kWord, kSingle, kDouble } in = In::kSpace;
  std::vector<std::string> words;
  std::string word;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in == In::kSingle) {
      if (c == '\'') {
        in = In::kWord;
      } else {
        word += c;
      }
    } else if (in == In::kDouble) {
      if (c == '"') {
        in = In::kWord;
      } else if (c == '\\' && i + 1 < line.size() && (line[i + 1] == '"' || line[i + 1] == '\\')) {
        word += line[++i];
      } else {
        word += c;
      }
    } else if (c == ' ' || c == '\t' || c == '\r') {
      if (in == In::kWord) words.push_back(std::move(word));
      word.clear();
      in = In::kSpace;
    } else if (c == '\'') {
      in = In::kSingle;
    } else if (c == '"') {
      in = In::kDouble;
    } else if (c == '\\') {
      if (i + 1 == line.size()) throw InputError(source, "a backslash ends the line");
      word += line[++i];
      in = In::kWord;
    } else {
      word += c;
      in = In::kWord;
    }
  }
  if (in == In::kSingle || in == In::kDouble) throw InputError(source, "unterminated quote");
  if (in == In::kWord) words.push_back(std::move(word));
  return words;
}

int Main(int argc, char** argv, int (*entry)(int, char**)) {
  batch_capable = true;
  std::string file;
  if (argc == 3 && std::string(argv[1]) == "--batch") file = argv[2];
  if (argc == 2 && std::string(argv[1]).rfind("--batch=", 0) == 0) file = argv[1] + 8;
  const std::string name = fs::path(argv[0]).filename().string();
  if (file.empty()) {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--batch" || a.rfind("--batch=", 0) == 0) {
        std::cerr << name << ": usage error: --batch takes no other argument (see " << name
                  << " --help)\n";
        return 2;
      }
    }
    return entry(argc, argv);
  }
  std::string text;
  try {
    if (file == "-") {
      std::ostringstream in;
      in << std::cin.rdbuf();
      text = in.str();
    } else {
      text = ReadFileBytes(file);
    }
  } catch (const Error& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 2;
  }
  std::vector<std::vector<std::string>> jobs;
  std::vector<int> lines;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    try {
      jobs.push_back(SplitJobLine(line, file + ":" + std::to_string(n)));
    } catch (const Error& e) {
      std::cerr << name << ": error: " << e.what() << "\n";
      return 2;
    }
    if (!jobs.back().empty() &&
        (jobs.back()[0] == "--batch" || jobs.back()[0].rfind("--batch=", 0) == 0)) {
      std::cerr << name << ": error: " << QuoteName(file + ":" + std::to_string(n))
                << ": a job cannot be a --batch\n";
      return 2;
    }
    lines.push_back(n);
  }
  // The jobs allocate and free the same large images again and again: kept on the heap rather
  // than returned to the system after each job (glibc's default), a job does not fault its
  // memory in anew (about 1/3 of a batch's system time otherwise).
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  int first_code = 0;
  std::vector<int> failed;
  for (size_t j = 0; j < jobs.size(); ++j) {
    std::vector<char*> job_argv = {argv[0]};
    for (std::string& w : jobs[j]) job_argv.push_back(w.data());
    job_argv.push_back(nullptr);
    const int code = entry(int(job_argv.size()) - 1, job_argv.data());
    if (code != 0) {
      if (first_code == 0) first_code = code;
      failed.push_back(lines[j]);
    }
  }
  if (!failed.empty()) {
    std::string list;
    for (size_t i = 0; i < failed.size() && i < 8; ++i) {
      list += (i ? ", " : "") + std::to_string(failed[i]);
    }
    if (failed.size() > 8) list += ", ...";
    std::cerr << name << ": error: " << QuoteName(file) << ": " << failed.size() << " of "
              << jobs.size() << " job(s) failed (line " << list << ")\n";
  }
  return first_code;
}

}  // namespace hdr3d::tool
