// hdr3d-capture: live exposure-sequenced RGB-D capture through OpenNI2 (Kinect, PrimeSense,
// Xtion, Orbbec, ... and the project's test driver), written in the capture layout hdr3d-synth
// writes (docs/capture-layout.md), optionally also as .oni; and playback of an .oni through the
// same path. docs/capture.md explains devices, the exposure mapping and testing without a camera.

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/tool.h"
#include "hdr3d/capture/capture_controller.h"
#include "hdr3d/capture/nominal_rig.h"
#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/capture/openni2/openni2_device.h"
#include "hdr3d/capture/recording_session.h"
#include "hdr3d/capture/recording_writer.h"
#include "hdr3d/core/error.h"
#include "hdr3d/io/capture_layout.h"
#include "hdr3d/io/yaml_io.h"

namespace {

using namespace hdr3d;
using namespace hdr3d::capture;
namespace fs = std::filesystem;
namespace ni = hdr3d::capture::openni2;

volatile std::sig_atomic_t g_signals = 0;
volatile std::sig_atomic_t g_last_signal = 0;

extern "C" void OnSignal(int sig) {
  g_last_signal = sig;
  g_signals = g_signals + 1;
}

void InstallSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

ni::StreamRequest ParseMode(StreamKind kind, const std::string& text, const std::string& option) {
  ni::StreamRequest r;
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

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) out.push_back(item);
  return out;
}

std::string ModeText(const ni::VideoModeInfo& m) {
  return std::to_string(m.width) + "x" + std::to_string(m.height) + "@" + std::to_string(m.fps) +
         " " + m.pixel_format;
}

nlohmann::json SettingJson(const ExposureSetting& s, bool known, double k) {
  if (!known) return {{"known", false}, {"k", k}};
  return {{"known", true}, {"exposure_ms", s.exposure_ms}, {"gain", s.gain}, {"k", k}};
}

nlohmann::json SkewJson(const SkewStats& s) {
  return {{"pairs", s.count},
          {"mean_abs_us", s.mean_abs_us()},
          {"rms_us", s.rms_us()},
          {"max_abs_us", s.max_abs_us}};
}

}  // namespace

int main(int argc, char** argv) {
  tool::Tool t("hdr3d-capture",
               "Record RGB-D frames from OpenNI2 devices with auto exposure off and a manual "
               "exposure sequence (alternating light and dark, or a list), in the capture layout "
               "hdr3d-synth writes (OUT/<camera>/NNNNNN.{yaml,colour.png,depth.png,ir.png}, "
               "OUT/recording.yaml), optionally also as .oni; or play an .oni back through the "
               "same path. --list enumerates devices.");
  bool list = false, auto_exposure = false, fixed_ir = false, hardware_registration = false;
  std::string out, playback, streams_text = "colour,depth", colour_mode, depth_mode, ir_mode;
  std::string exposures_text = "16,4", gains_text, nd_text = "1", oni, rig_path, cameras_text;
  std::string depth_model_path;
  std::vector<std::string> devices;
  int hold = 1, settle = 0, queue = 32, writers = 2, max_settle = 90;
  int64_t frames = 0;
  double nominal_ms = 16, duration_s = 0, pair_tolerance_ms = 0, slow_disk_ms = 0;
  double min_free_mb = 64;
  cli::App& app = t.app();
  app.add_flag("--list", list,
               "Print every device (URI, name, serial, sensors, modes, camera controls) and exit");
  app.add_option("-o,--out", out,
                 "Output capture folder (created; must not already hold a recording)");
  app.add_option("--device", devices,
                 "Device URI or serial number; repeat for several devices (default: the first "
                 "device OpenNI reports)");
  app.add_option("--playback", playback,
                 "Play this .oni file instead of a live device (exposures from FILE.oni.yaml "
                 "when present)");
  app.add_option("--streams", streams_text,
                 "Streams to record, comma-separated, the first is the master the others pair "
                 "with: colour, depth, ir")
      ->capture_default_str();
  app.add_option("--colour-mode", colour_mode,
                 "Colour mode WIDTHxHEIGHT[@FPS] (default: 640x480@30 if offered, RGB888)");
  app.add_option("--depth-mode", depth_mode, "Depth mode WIDTHxHEIGHT[@FPS] (1 mm codes)");
  app.add_option("--ir-mode", ir_mode, "IR mode WIDTHxHEIGHT[@FPS] (16-bit)");
  app.add_option("--exposures-ms", exposures_text,
                 "Exposure times in milliseconds, cycled frame by frame (OpenNI takes whole "
                 "ms): '16,4' alternates light and dark")
      ->capture_default_str();
  app.add_option("--gains", gains_text,
                 "Gains in OpenNI units (100 = unity): one for all, or one per exposure "
                 "(default 100)");
  app.add_option("--hold", hold, "Frames each sequence entry is held")
      ->capture_default_str()
      ->check(cli::Range(1, 10000));
  app.add_option("--settle-frames", settle,
                 "Frames discarded after each exposure change (devices that apply settings "
                 "late and cannot report per-frame exposure)")
      ->capture_default_str()
      ->check(cli::Range(0, 100));
  app.add_option("--nominal-exposure-ms", nominal_ms,
                 "Exposure time of k = 1 at unity gain: k = exposure_ms / nominal x gain / 100 x "
                 "ND transmission")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--nd-transmission", nd_text,
                 "ND filter transmission per device, comma-separated (1 = none); included in k")
      ->capture_default_str();
  app.add_flag("--auto-exposure", auto_exposure,
               "Leave auto exposure on and record what the device reports (no sequence)");
  app.add_flag("--fixed-ir-exposure", fixed_ir,
               "Do not sequence the IR sensor (depth, IR); its k is then the ND transmission");
  app.add_option("--frames", frames,
                 "Sequence steps (frames) to record per device; 0 = until Ctrl-C / SIGTERM")
      ->capture_default_str()
      ->check(cli::Range(int64_t{0}, int64_t{100000000}));
  app.add_option("--duration-s", duration_s, "Stop after this many seconds (0 = no limit)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--oni", oni,
                 "Also record an .oni file (lossless, every frame of every stream) and its "
                 "side-car FILE.oni.yaml; with several devices FILE gets -<camera> before .oni");
  app.add_option("--rig", rig_path,
                 "Rig YAML (hdr3d-rig): camera j names device j's folder; copied to "
                 "OUT/rig.yaml (default: a nominal uncalibrated rig from the fields of view)");
  app.add_option("--cameras", cameras_text,
                 "Camera (folder) names per device, comma-separated (default: the rig's, else "
                 "camera0, camera1, ...)");
  app.add_option("--depth-model", depth_model_path,
                 "Depth model YAML copied to OUT/depth-model.yaml (default: metric, the depth "
                 "stream's units and value range, 0 = no depth)");
  app.add_flag("--hardware-registration", hardware_registration,
               "Turn the device's depth-to-colour registration on (default off: hdr3d registers "
               "with its own calibration)");
  app.add_option("--queue", queue,
                 "Frame sets waiting for the disk before new ones are dropped (counted)")
      ->capture_default_str()
      ->check(cli::Range(1, 100000));
  app.add_option("--writers", writers, "Writer threads (PNG encoding)")
      ->capture_default_str()
      ->check(cli::Range(1, 64));
  app.add_option("--min-free-mb", min_free_mb,
                 "Stop cleanly when the output's file system has less free space (MiB)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--pair-tolerance-ms", pair_tolerance_ms,
                 "Largest timestamp difference paired across a device's streams (default: half "
                 "the master's frame period)")
      ->check(cli::NonNegativeNumber);
  app.add_option("--max-settle-frames", max_settle,
                 "Fail when a device shows no requested exposure for this many frames in a row")
      ->capture_default_str()
      ->check(cli::Range(1, 100000));
  app.add_option("--simulate-slow-disk-ms", slow_disk_ms,
                 "Testing: sleep this long before writing each frame set (a slow disk)")
      ->check(cli::NonNegativeNumber);

  return t.Run(argc, argv, [&] {
    InstallSignalHandlers();
    if (list == !out.empty()) {
      throw InputError("--out", list ? "--list takes no --out" : "give -o/--out (or --list)");
    }
    if (!playback.empty() && !devices.empty()) {
      throw InputError("--playback", "plays a file; it takes no --device");
    }
    const std::vector<StreamKind> stream_kinds = ParseStreamList(streams_text, "--streams");
    const ExposureSequence sequence =
        ExposureSequence::Parse(exposures_text, gains_text, hold, "--exposures-ms");
    const std::vector<double> nd = ParsePositiveList(nd_text, "--nd-transmission");
    for (double v : nd) {
      if (v > 1) throw InputError("--nd-transmission", "a transmission must be in (0, 1]");
    }

    ni::Session session;
    t.report()["parameters"]["openni_version"] = ni::Session::Version();

    if (list) {
      const std::vector<ni::DeviceInfo> infos = ni::ListDevices(session, true);
      nlohmann::json jdevices = nlohmann::json::array();
      if (infos.empty()) std::cout << "no devices\n";
      for (const ni::DeviceInfo& d : infos) {
        std::cout << d.uri << "  " << d.name << " (" << d.vendor << ")";
        if (!d.serial.empty()) std::cout << "  serial " << d.serial;
        if (!d.firmware.empty()) std::cout << "  firmware " << d.firmware;
        std::cout << "\n";
        nlohmann::json jd = {{"uri", d.uri},
                             {"name", d.name},
                             {"vendor", d.vendor},
                             {"serial", d.serial},
                             {"firmware", d.firmware},
                             {"usb_vendor_id", d.usb_vendor_id},
                             {"usb_product_id", d.usb_product_id},
                             {"hardware_registration", d.registration_supported}};
        if (!d.error.empty()) {
          std::cout << "  error: " << d.error << "\n";
          jd["error"] = d.error;
        }
        nlohmann::json jsensors = nlohmann::json::array();
        for (const ni::SensorInfo& s : d.sensors) {
          std::cout << "  " << ToString(s.kind) << ":";
          nlohmann::json jmodes = nlohmann::json::array();
          // One line entry per size and format, with its frame rates.
          std::vector<std::pair<std::string, std::string>> groups;
          for (const ni::VideoModeInfo& m : s.modes) {
            const std::string key =
                std::to_string(m.width) + "x" + std::to_string(m.height) + " " + m.pixel_format;
            auto it = std::find_if(groups.begin(), groups.end(),
                                   [&](const auto& g) { return g.first == key; });
            if (it == groups.end()) {
              groups.push_back({key, std::to_string(m.fps)});
            } else {
              it->second += "," + std::to_string(m.fps);
            }
            jmodes.push_back({{"width", m.width},
                              {"height", m.height},
                              {"fps", m.fps},
                              {"pixel_format", m.pixel_format}});
          }
          for (size_t g = 0; g < groups.size(); ++g) {
            std::cout << (g ? "; " : " ") << groups[g].first << " @ " << groups[g].second << " fps";
          }
          std::cout << "\n    controls:";
          if (s.exposure) std::cout << " exposure";
          if (s.gain) std::cout << " gain";
          if (s.auto_exposure) std::cout << " auto-exposure";
          if (s.auto_white_balance) std::cout << " auto-white-balance";
          if (s.frame_exposure) std::cout << " per-frame-exposure";
          if (!(s.exposure || s.gain || s.auto_exposure || s.auto_white_balance)) {
            std::cout << " none";
          }
          std::cout << "\n";
          jsensors.push_back({{"stream", ToString(s.kind)},
                              {"modes", jmodes},
                              {"exposure", s.exposure},
                              {"gain", s.gain},
                              {"auto_exposure", s.auto_exposure},
                              {"auto_white_balance", s.auto_white_balance},
                              {"per_frame_exposure", s.frame_exposure},
                              {"horizontal_fov_rad", s.horizontal_fov_rad},
                              {"vertical_fov_rad", s.vertical_fov_rad}});
        }
        std::cout << "  hardware registration: "
                  << (d.registration_supported ? "available (off by default)" : "no") << "\n";
        jd["sensors"] = jsensors;
        jdevices.push_back(jd);
      }
      t.report()["results"]["devices"] = jdevices;
      return;
    }

    // --- open the devices ----------------------------------------------------------------
    std::vector<ni::StreamRequest> requests;
    for (StreamKind k : stream_kinds) {
      if (k == StreamKind::kColour) requests.push_back(ParseMode(k, colour_mode, "--colour-mode"));
      if (k == StreamKind::kDepth) requests.push_back(ParseMode(k, depth_mode, "--depth-mode"));
      if (k == StreamKind::kIr) requests.push_back(ParseMode(k, ir_mode, "--ir-mode"));
    }
    const bool is_playback = !playback.empty();
    if (devices.empty()) devices.push_back(is_playback ? playback : "");
    if (nd.size() != 1 && nd.size() != devices.size()) {
      throw InputError("--nd-transmission", "give one value, or one per device");
    }
    std::vector<std::unique_ptr<ni::Device>> opened;
    for (const std::string& d : devices) {
      ni::OpenRequest request;
      request.device = d;
      request.playback = is_playback;
      request.streams = requests;
      request.hardware_registration = hardware_registration;
      opened.push_back(ni::Device::Open(session, request));
    }

    // Camera names: --cameras, the rig's, the .oni side-car's, or camera<j>.
    std::optional<Rig> rig;
    if (!rig_path.empty()) rig = ReadRigYaml(rig_path);
    std::vector<std::string> names = SplitNames(cameras_text);
    if (!cameras_text.empty() && names.size() != opened.size()) {
      throw InputError("--cameras",
                       "give one name per device (" + std::to_string(opened.size()) + ")");
    }
    if (names.empty()) {
      for (size_t j = 0; j < opened.size(); ++j) {
        if (rig && j < rig->cameras.size()) {
          names.push_back(rig->cameras[j].name);
        } else if (opened[j]->frame_log() != nullptr) {
          names.push_back(opened[j]->frame_log()->camera);
        } else {
          names.push_back("camera" + std::to_string(j));
        }
      }
    }
    for (size_t j = 0; j < names.size(); ++j) {
      CheckCameraFolderName(names[j], "--cameras");
      for (size_t i = 0; i < j; ++i) {
        if (names[i] == names[j]) throw InputError("--cameras", "'" + names[j] + "' twice");
      }
      if (rig && rig->Find(names[j]) < 0) {
        throw InputError(rig_path, "has no camera '" + names[j] + "'");
      }
    }
    std::vector<std::string> oni_paths;
    if (!oni.empty()) {
      if (is_playback) throw InputError("--oni", "records live devices only");
      for (size_t j = 0; j < opened.size(); ++j) {
        if (opened.size() == 1) {
          oni_paths.push_back(oni);
        } else {
          const fs::path p(oni);
          oni_paths.push_back(
              (p.parent_path() / (p.stem().string() + "-" + names[j] + ".oni")).string());
        }
      }
    }
    std::vector<std::string> inputs, outputs = {out};
    if (!rig_path.empty()) inputs.push_back(rig_path);
    if (!depth_model_path.empty()) inputs.push_back(depth_model_path);
    if (is_playback) inputs.push_back(playback);
    for (const std::string& p : oni_paths) {
      outputs.push_back(p);
      outputs.push_back(OniFrameLogPath(p));
    }
    t.DeclareIO(inputs, outputs);
    if (fs::exists(fs::path(out) / "recording.yaml")) {
      throw InputError(out, "already holds a recording (recording.yaml); choose a new folder");
    }
    std::error_code ec;
    fs::create_directories(out, ec);
    if (!fs::is_directory(out)) throw RuntimeError(out, "cannot create the output folder");

    // --- rig and depth model -------------------------------------------------------------
    Rig out_rig;
    if (rig) {
      out_rig = *rig;
      for (size_t j = 0; j < opened.size(); ++j) {
        const RigCamera& cam = rig->cameras[rig->Find(names[j])];
        const ni::VideoModeInfo c = opened[j]->mode(StreamKind::kColour);
        const ni::VideoModeInfo d = opened[j]->mode(StreamKind::kDepth);
        if ((c.width && (c.width != cam.colour.width() || c.height != cam.colour.height())) ||
            (d.width && (d.width != cam.depth.width() || d.height != cam.depth.height()))) {
          t.Warn("camera '" + names[j] + "' of " + rig_path +
                 " was calibrated at another image size than the streams' modes");
        }
      }
    } else {
      for (size_t j = 0; j < opened.size(); ++j) {
        const ni::Device& d = *opened[j];
        RigCamera cam;
        cam.name = names[j];
        auto model = [&](StreamKind primary, StreamKind fallback) {
          StreamKind k = d.mode(primary).width > 0 ? primary : fallback;
          if (d.mode(k).width == 0) k = d.streams().front();
          const ni::SensorInfo* s = d.sensor(k);
          return NominalCameraModel(d.mode(k).width, d.mode(k).height,
                                    s ? s->horizontal_fov_rad : 0, s ? s->vertical_fov_rad : 0);
        };
        cam.colour = model(StreamKind::kColour, StreamKind::kDepth);
        cam.depth = model(StreamKind::kDepth, StreamKind::kIr);
        out_rig.cameras.push_back(cam);
      }
      t.Warn(
          "no --rig: OUT/rig.yaml is a nominal, uncalibrated rig from the devices' fields of "
          "view (calibrate with hdr3d-calibrate)");
    }
    WriteRigYaml(out + "/rig.yaml", out_rig);
    const ni::Device& d0 = *opened[0];
    const DepthModel depth_model =
        depth_model_path.empty() ? StreamDepthModel(d0.depth_units_per_metre(),
                                                    d0.depth_min_value(), d0.depth_max_value())
                                 : ReadDepthModelYaml(depth_model_path);
    WriteDepthModelYaml(out + "/depth-model.yaml", depth_model);

    // --- the recording ---------------------------------------------------------------------
    RecordingIndex index;
    index.source = is_playback ? "playback" : "live";
    index.oni = is_playback ? playback : (oni_paths.empty() ? "" : oni_paths[0]);
    index.nominal_exposure_ms = nominal_ms;
    if (!is_playback && !auto_exposure) {  // a playback's exposures come from its side-car
      index.sequence = sequence.entries();
      index.hold = sequence.hold();
    }
    for (size_t j = 0; j < opened.size(); ++j) {
      RecordingCameraIndex c;
      c.name = names[j];
      c.uri = opened[j]->info().uri;
      c.serial = opened[j]->info().serial;
      for (StreamKind k : opened[j]->streams()) c.streams.push_back(ToString(k));
      index.cameras.push_back(c);
    }
    WriterOptions wo;
    wo.out = out;
    wo.queue_capacity = static_cast<size_t>(queue);
    wo.threads = writers;
    wo.block_when_full = is_playback;
    wo.min_free_bytes = static_cast<uint64_t>(min_free_mb * 1024 * 1024);
    wo.simulated_write_delay_ms = slow_disk_ms;
    RecordingWriter writer(wo, index);

    ControllerOptions co;
    co.sequence = sequence;
    co.nominal_exposure_ms = nominal_ms;
    co.settle_frames = settle;
    co.frames = frames;
    co.max_settle_frames = max_settle;
    co.log_frames = !oni_paths.empty();
    const ni::VideoModeInfo master_mode = opened[0]->mode(opened[0]->streams().front());
    const double fps = master_mode.fps > 0 ? master_mode.fps : 30;
    co.pair_tolerance_us =
        static_cast<int64_t>((pair_tolerance_ms > 0 ? pair_tolerance_ms * 1e3 : 0.5e6 / fps) + 0.5);
    std::vector<DeviceSetup> setups;
    for (size_t j = 0; j < opened.size(); ++j) {
      DeviceSetup s;
      s.camera = names[j];
      s.streams = opened[j]->streams();
      s.nd_transmission = nd.size() == 1 ? nd[0] : nd[j];
      s.control = (is_playback || auto_exposure) ? nullptr : opened[j].get();
      s.control_ir = !fixed_ir;
      setups.push_back(s);
    }
    CaptureController controller(co, setups, &writer);

    nlohmann::json& params = t.report()["parameters"];
    params["source"] = index.source;
    params["streams"] = streams_text;
    params["exposures_ms"] = exposures_text;
    params["gains"] = gains_text.empty() ? "100" : gains_text;
    params["hold"] = hold;
    params["settle_frames"] = settle;
    params["nominal_exposure_ms"] = nominal_ms;
    params["nd_transmission"] = nd;
    params["auto_exposure"] = auto_exposure;
    params["frames"] = frames;
    params["duration_s"] = duration_s;
    params["queue"] = queue;
    params["writers"] = writers;
    params["pair_tolerance_us"] = co.pair_tolerance_us;
    params["simulate_slow_disk_ms"] = slow_disk_ms;

    std::vector<ni::Device*> raw;
    for (auto& d : opened) raw.push_back(d.get());
    for (size_t j = 0; j < opened.size() && !oni_paths.empty(); ++j) {
      opened[j]->RecordOni(oni_paths[j]);
    }
    const auto start = std::chrono::steady_clock::now();
    for (auto& d : opened) d->Start();
    if (!is_playback && !auto_exposure) {
      for (auto& d : opened) {
        for (const std::string& w : d->DisableAuto()) t.Warn(w);
      }
    }
    ni::FramePump pump(raw);
    pump.ReadCurrentSettings(auto_exposure && !is_playback);
    SessionOptions so;
    so.playback = is_playback;
    so.duration_s = duration_s;
    StopRequests stop;
    stop.count = [] { return static_cast<int>(g_signals); };
    stop.reason = [] { return std::string(g_last_signal == SIGTERM ? "SIGTERM" : "SIGINT"); };
    const SessionResult result = RunRecording(so, &pump, &controller, &writer, stop, start);
    const RecordingIndex& final_index = result.index;

    // .oni side-cars: the exposure of every frame in the file.
    for (size_t j = 0; j < oni_paths.size(); ++j) {
      OniFrameLog log;
      log.camera = names[j];
      log.uri = opened[j]->info().uri;
      log.serial = opened[j]->info().serial;
      log.nominal_exposure_ms = nominal_ms;
      log.nd_transmission = setups[j].nd_transmission;
      for (StreamKind k : opened[j]->streams()) {
        log.streams.push_back({k, controller.log(static_cast<int>(j), k)});
      }
      try {
        WriteOniFrameLog(OniFrameLogPath(oni_paths[j]), log);
      } catch (const Error& e) {
        t.Warn(std::string("cannot write the .oni side-car: ") + e.what());
      }
    }

    // --- report ----------------------------------------------------------------------------
    const std::vector<DeviceStats>& stats = result.stats;
    const WriterStats& ws = result.writer;
    nlohmann::json& results = t.report()["results"];
    results["stop_reason"] = final_index.stop_reason;
    results["recorded_s"] = result.recorded_s;
    results["index"] = writer.index_path();
    nlohmann::json jcams = nlohmann::json::array();
    for (size_t j = 0; j < stats.size(); ++j) {
      const DeviceStats& s = stats[j];
      const RecordingCameraIndex& ci = final_index.cameras[j];
      nlohmann::json jc = {{"name", s.camera},
                           {"uri", opened[j]->info().uri},
                           {"serial", opened[j]->info().serial},
                           {"steps", s.steps},
                           {"written", ci.written},
                           {"dropped_queue", ci.dropped_queue},
                           {"dropped_incomplete", ci.dropped_incomplete},
                           {"settling", s.settling},
                           {"before_start", s.before_start}};
      nlohmann::json jstreams = nlohmann::json::object();
      for (size_t k = 0; k < s.streams.size(); ++k) {
        const StreamStats& ss = s.stream[k];
        nlohmann::json js = {{"mode", ModeText(opened[j]->mode(s.streams[k]))},
                             {"received", ss.received},
                             {"missed", ss.missed}};
        if (k > 0) {
          js["unpaired"] = ss.unpaired;
          js["skew_to_master"] = SkewJson(ss.skew);
        }
        jstreams[ToString(s.streams[k])] = js;
      }
      jc["streams"] = jstreams;
      auto settings_json = [](const std::map<std::pair<double, double>, int64_t>& m) {
        nlohmann::json a = nlohmann::json::array();
        for (const auto& [key, count] : m) {
          a.push_back({{"exposure_ms", key.first}, {"gain", key.second}, {"frames", count}});
        }
        return a;
      };
      jc["exposures_applied"] = {{"colour", settings_json(s.colour_settings)},
                                 {"ir", settings_json(s.ir_settings)}};
      if (result.cameras[j].fps_recorded) jc["fps_recorded"] = *result.cameras[j].fps_recorded;
      jcams.push_back(jc);
    }
    results["cameras"] = jcams;
    // Skew between devices: each written frame of camera 0 with the nearest of camera j.
    nlohmann::json jcross = nlohmann::json::array();
    for (size_t j = 1; j < result.cameras.size(); ++j) {
      nlohmann::json jx = SkewJson(result.device_skew[j - 1]);
      jx["cameras"] = {names[0], names[j]};
      jcross.push_back(jx);
    }
    results["device_skew"] = jcross;
    const double total_s = result.total_s;
    results["writer"] = {{"written", ws.written},
                         {"dropped_queue", ws.dropped_queue},
                         {"dropped_incomplete", ws.dropped_incomplete},
                         {"discarded_at_stop", ws.discarded_at_stop},
                         {"queue_capacity", ws.queue_capacity},
                         {"queue_high_water", ws.queue_high_water},
                         {"bytes", ws.bytes},
                         {"write_s_mean", ws.written ? ws.write_s_total / ws.written : 0.0},
                         {"write_s_max", ws.write_s_max},
                         {"frames_per_s", total_s > 0 ? ws.written / total_s : 0.0}};
    nlohmann::json jframes = nlohmann::json::array();
    for (const StepRecord& r : result.steps) {
      const RecordingCameraIndex& ci = final_index.cameras[r.device];
      jframes.push_back({{"camera", names[r.device]},
                         {"index", r.index},
                         {"written", ci.IsWritten(r.index)},
                         {"device_timestamp_us", r.device_timestamp_us},
                         {"frame_index", r.frame_index},
                         {"timestamp_s", r.timestamp_s},
                         {"colour", SettingJson(r.colour_setting, r.colour_known, r.colour_k)},
                         {"ir", SettingJson(r.ir_setting, r.ir_known, r.ir_k)},
                         {"max_skew_us", r.max_skew_us}});
    }
    results["frames"] = jframes;
    if (is_playback) results["unmatched_playback_frames"] = pump.unmatched();
    t.Time("record", result.recorded_s);

    if (result.dropped > 0) {
      t.Warn("dropped " + std::to_string(result.dropped) + " frame(s) (" +
             std::to_string(ws.dropped_queue) + " because the disk did not keep up, queue of " +
             std::to_string(queue) + "; " + std::to_string(ws.dropped_incomplete) +
             " without a partner frame); listed in " + writer.index_path());
    }
    if (result.missed > 0) {
      t.Warn(std::to_string(result.missed) +
             " frame(s) were lost before they could be read (gaps in the devices' frame "
             "counters)");
    }
    if (is_playback && pump.unmatched() > 0) {
      t.Warn(std::to_string(pump.unmatched()) +
             " played frame(s) are not in the side-car: their exposure is unknown");
    }
    if (!writer.index_error().empty()) {
      t.Warn("the final index could not be written (" + writer.index_error() +
             "); the previous one is in place");
    }
    const std::string summary = std::to_string(result.written) + " frame(s) written to " + out;
    if (result.failed()) {
      t.WriteReportBeforeFailing();
      throw RuntimeError(result.write_failed ? out : opened[0]->info().uri,
                         (result.write_failed ? result.write_failure : result.device_error) + "; " +
                             summary + ", all complete and listed in " + writer.index_path());
    }
    t.Info(summary + " (" + final_index.stop_reason + ")");
  });
}
