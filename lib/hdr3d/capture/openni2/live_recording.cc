#include "hdr3d/capture/openni2/live_recording.h"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hdr3d/capture/nominal_rig.h"
#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/yaml_io.h"

namespace hdr3d::capture::openni2 {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) out.push_back(item);
  return out;
}

// A nominal camera model of device `d`'s `primary` stream (else `fallback`, else its first).
CameraModel NominalModel(const Device& d, StreamKind primary, StreamKind fallback) {
  StreamKind k = d.mode(primary).width > 0 ? primary : fallback;
  if (d.mode(k).width == 0) k = d.streams().front();
  const SensorInfo* s = d.sensor(k);
  return NominalCameraModel(d.mode(k).width, d.mode(k).height, s ? s->horizontal_fov_rad : 0,
                            s ? s->vertical_fov_rad : 0);
}

}  // namespace

StreamRequest ParseStreamMode(StreamKind kind, const std::string& text, const std::string& option) {
  StreamRequest r;
  r.kind = kind;
  if (text.empty() || text == "auto") return r;
  int w = 0, h = 0, fps = 0;
  char extra = 0;
  const int n = std::sscanf(text.c_str(), "%dx%d@%d%c", &w, &h, &fps, &extra);
  if (!((n == 2 || n == 3) && w > 0 && h > 0 && (n == 2 || fps > 0))) {
    throw InputError(option, "'" + text + "' is not WIDTHxHEIGHT or WIDTHxHEIGHT@FPS");
  }
  r.width = w;
  r.height = h;
  r.fps = n == 3 ? fps : 0;
  return r;
}

LiveRecording::LiveRecording(RecordingOptions options) : options_(std::move(options)) {
  stream_kinds_ = ParseStreamList(options_.streams, "--streams");
  sequence_ = ExposureSequence::Parse(options_.exposures_ms, options_.gains, options_.hold,
                                      "--exposures-ms");
  nd_ = ParsePositiveList(options_.nd_transmission, "--nd-transmission");
  for (double v : nd_) {
    if (v > 1) throw InputError("--nd-transmission", "a transmission must be in (0, 1]");
  }
}

LiveRecording::~LiveRecording() = default;

void LiveRecording::Open(const Session& session) {
  std::vector<StreamRequest> requests;
  for (StreamKind k : stream_kinds_) {
    if (k == StreamKind::kColour) {
      requests.push_back(ParseStreamMode(k, options_.colour_mode, "--colour-mode"));
    }
    if (k == StreamKind::kDepth) {
      requests.push_back(ParseStreamMode(k, options_.depth_mode, "--depth-mode"));
    }
    if (k == StreamKind::kIr) requests.push_back(ParseStreamMode(k, options_.ir_mode, "--ir-mode"));
  }
  std::vector<std::string> devices = options_.devices;
  if (devices.empty()) devices.push_back(playback() ? options_.playback : "");
  if (nd_.size() != 1 && nd_.size() != devices.size()) {
    throw InputError("--nd-transmission", "give one value, or one per device");
  }
  for (const std::string& d : devices) {
    OpenRequest request;
    request.device = d;
    request.playback = playback();
    request.streams = requests;
    request.hardware_registration = options_.hardware_registration;
    devices_.push_back(Device::Open(session, request));
  }

  // Camera names: --cameras, the rig's, the .oni side-car's, or camera<j>.
  if (!options_.rig_path.empty()) rig_ = ReadRigYaml(options_.rig_path);
  names_ = SplitNames(options_.cameras);
  if (!options_.cameras.empty() && names_.size() != devices_.size()) {
    throw InputError("--cameras",
                     "give one name per device (" + std::to_string(devices_.size()) + ")");
  }
  if (names_.empty()) {
    for (size_t j = 0; j < devices_.size(); ++j) {
      if (rig_ && j < rig_->cameras.size()) {
        names_.push_back(rig_->cameras[j].name);
      } else if (devices_[j]->frame_log() != nullptr) {
        names_.push_back(devices_[j]->frame_log()->camera);
      } else {
        names_.push_back("camera" + std::to_string(j));
      }
    }
  }
  for (size_t j = 0; j < names_.size(); ++j) {
    CheckCameraFolderName(names_[j], "--cameras");
    for (size_t i = 0; i < j; ++i) {
      if (names_[i] == names_[j]) throw InputError("--cameras", "'" + names_[j] + "' twice");
    }
    if (rig_ && rig_->Find(names_[j]) < 0) {
      throw InputError(options_.rig_path, "has no camera '" + names_[j] + "'");
    }
  }
  if (!options_.oni.empty()) {
    if (playback()) throw InputError("--oni", "records live devices only");
    for (size_t j = 0; j < devices_.size(); ++j) {
      if (devices_.size() == 1) {
        oni_paths_.push_back(options_.oni);
      } else {
        const fs::path p(options_.oni);
        oni_paths_.push_back(
            (p.parent_path() / (p.stem().string() + "-" + names_[j] + ".oni")).string());
      }
    }
  }
}

std::vector<std::string> LiveRecording::inputs() const {
  std::vector<std::string> inputs;
  if (!options_.rig_path.empty()) inputs.push_back(options_.rig_path);
  if (!options_.depth_model_path.empty()) inputs.push_back(options_.depth_model_path);
  if (playback()) inputs.push_back(options_.playback);
  return inputs;
}

std::vector<std::string> LiveRecording::outputs() const {
  std::vector<std::string> outputs = {options_.out};
  for (const std::string& p : oni_paths_) {
    outputs.push_back(p);
    outputs.push_back(OniFrameLogPath(p));
  }
  return outputs;
}

Rig LiveRecording::OutputRig(const Message& warn) const {
  Rig out_rig;
  if (rig_) {
    out_rig = *rig_;
    for (size_t j = 0; j < devices_.size(); ++j) {
      const RigCamera& cam = rig_->cameras[rig_->Find(names_[j])];
      const VideoModeInfo c = devices_[j]->mode(StreamKind::kColour);
      const VideoModeInfo d = devices_[j]->mode(StreamKind::kDepth);
      if ((c.width && (c.width != cam.colour.width() || c.height != cam.colour.height())) ||
          (d.width && (d.width != cam.depth.width() || d.height != cam.depth.height()))) {
        warn("camera '" + names_[j] + "' of " + options_.rig_path +
             " was calibrated at another image size than the streams' modes");
      }
    }
    return out_rig;
  }
  for (size_t j = 0; j < devices_.size(); ++j) {
    RigCamera cam;
    cam.name = names_[j];
    cam.colour = NominalModel(*devices_[j], StreamKind::kColour, StreamKind::kDepth);
    cam.depth = NominalModel(*devices_[j], StreamKind::kDepth, StreamKind::kIr);
    out_rig.cameras.push_back(cam);
  }
  warn(
      "no --rig: OUT/rig.yaml is a nominal, uncalibrated rig from the devices' fields of "
      "view (calibrate with hdr3d-calibrate)");
  return out_rig;
}

void LiveRecording::Prepare(const Message& warn) {
  const std::string& out = options_.out;
  if (fs::exists(fs::path(out) / "recording.yaml")) {
    throw InputError(out, "already holds a recording (recording.yaml); choose a new folder");
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out)) throw RuntimeError(out, "cannot create the output folder");

  WriteRigYaml(out + "/rig.yaml", OutputRig(warn));
  const Device& d0 = *devices_[0];
  const DepthModel depth_model =
      options_.depth_model_path.empty()
          ? StreamDepthModel(d0.depth_units_per_metre(), d0.depth_min_value(), d0.depth_max_value())
          : ReadDepthModelYaml(options_.depth_model_path);
  WriteDepthModelYaml(out + "/depth-model.yaml", depth_model);

  index_.source = playback() ? "playback" : "live";
  index_.oni = playback() ? options_.playback : (oni_paths_.empty() ? "" : oni_paths_[0]);
  index_.nominal_exposure_ms = options_.nominal_exposure_ms;
  if (!playback() && !options_.auto_exposure) {  // a playback's exposures come from its side-car
    index_.sequence = sequence_.entries();
    index_.hold = sequence_.hold();
  }
  for (size_t j = 0; j < devices_.size(); ++j) {
    RecordingCameraIndex c;
    c.name = names_[j];
    c.uri = devices_[j]->info().uri;
    c.serial = devices_[j]->info().serial;
    for (StreamKind k : devices_[j]->streams()) c.streams.push_back(ToString(k));
    index_.cameras.push_back(c);
  }
  WriterOptions wo;
  wo.out = out;
  wo.queue_capacity = static_cast<size_t>(options_.queue);
  wo.threads = options_.writers;
  wo.block_when_full = playback();
  wo.min_free_bytes = static_cast<uint64_t>(options_.min_free_mb * 1024 * 1024);
  wo.simulated_write_delay_ms = options_.simulate_slow_disk_ms;
  writer_ = std::make_unique<RecordingWriter>(wo, index_);

  ControllerOptions& co = controller_options_;
  co.sequence = sequence_;
  co.nominal_exposure_ms = options_.nominal_exposure_ms;
  co.settle_frames = options_.settle_frames;
  co.frames = options_.frames;
  co.max_settle_frames = options_.max_settle_frames;
  co.log_frames = !oni_paths_.empty();
  const VideoModeInfo master_mode = d0.mode(d0.streams().front());
  const double fps = master_mode.fps > 0 ? master_mode.fps : 30;
  const double tolerance_ms = options_.pair_tolerance_ms;
  co.pair_tolerance_us =
      static_cast<int64_t>((tolerance_ms > 0 ? tolerance_ms * 1e3 : 0.5e6 / fps) + 0.5);
  for (size_t j = 0; j < devices_.size(); ++j) {
    DeviceSetup s;
    s.camera = names_[j];
    s.streams = devices_[j]->streams();
    s.nd_transmission = nd_.size() == 1 ? nd_[0] : nd_[j];
    s.control = (playback() || options_.auto_exposure) ? nullptr : devices_[j].get();
    s.control_ir = !options_.fixed_ir_exposure;
    setups_.push_back(s);
  }
  controller_ = std::make_unique<CaptureController>(co, setups_, writer_.get());
}

SessionResult LiveRecording::Record(const StopRequests& stop, const Message& warn) {
  std::vector<Device*> raw;
  for (auto& d : devices_) raw.push_back(d.get());
  for (size_t j = 0; j < devices_.size() && !oni_paths_.empty(); ++j) {
    devices_[j]->RecordOni(oni_paths_[j]);
  }
  const auto start = std::chrono::steady_clock::now();
  for (auto& d : devices_) d->Start();
  if (!playback() && !options_.auto_exposure) {
    for (auto& d : devices_) {
      for (const std::string& w : d->DisableAuto()) warn(w);
    }
  }
  pump_ = std::make_unique<FramePump>(raw);
  pump_->ReadCurrentSettings(options_.auto_exposure && !playback());
  SessionOptions so;
  so.playback = playback();
  so.duration_s = options_.duration_s;
  const SessionResult result =
      RunRecording(so, pump_.get(), controller_.get(), writer_.get(), stop, start);
  WriteOniSideCars(warn);

  const WriterStats& ws = result.writer;
  if (result.dropped > 0) {
    warn("dropped " + std::to_string(result.dropped) + " frame(s) (" +
         std::to_string(ws.dropped_queue) + " because the disk did not keep up, queue of " +
         std::to_string(options_.queue) + "; " + std::to_string(ws.dropped_incomplete) +
         " without a partner frame); listed in " + writer_->index_path());
  }
  if (result.missed > 0) {
    warn(std::to_string(result.missed) +
         " frame(s) were lost before they could be read (gaps in the devices' frame "
         "counters)");
  }
  if (playback() && pump_->unmatched() > 0) {
    warn(std::to_string(pump_->unmatched()) +
         " played frame(s) are not in the side-car: their exposure is unknown");
  }
  if (!writer_->index_error().empty()) {
    warn("the final index could not be written (" + writer_->index_error() +
         "); the previous one is in place");
  }
  return result;
}

// .oni side-cars: the exposure of every frame in the file.
void LiveRecording::WriteOniSideCars(const Message& warn) const {
  for (size_t j = 0; j < oni_paths_.size(); ++j) {
    OniFrameLog log;
    log.camera = names_[j];
    log.uri = devices_[j]->info().uri;
    log.serial = devices_[j]->info().serial;
    log.nominal_exposure_ms = options_.nominal_exposure_ms;
    log.nd_transmission = setups_[j].nd_transmission;
    for (StreamKind k : devices_[j]->streams()) {
      log.streams.push_back({k, controller_->log(static_cast<int>(j), k)});
    }
    try {
      WriteOniFrameLog(OniFrameLogPath(oni_paths_[j]), log);
    } catch (const Error& e) {
      warn(std::string("cannot write the .oni side-car: ") + e.what());
    }
  }
}

int64_t LiveRecording::unmatched_playback_frames() const { return pump_ ? pump_->unmatched() : 0; }

}  // namespace hdr3d::capture::openni2
