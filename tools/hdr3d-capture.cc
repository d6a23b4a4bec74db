// hdr3d-capture: live exposure-sequenced RGB-D capture through OpenNI2 (Kinect, PrimeSense,
// Xtion, Orbbec, ... and the project's test driver), written in the capture layout hdr3d-synth
// writes (docs/capture-layout.md), optionally also as .oni; and playback of an .oni through the
// same path. docs/capture.md explains devices, the exposure mapping and testing without a camera.

#include <csignal>
#include <iostream>
#include <optional>

#include "common/capture_report.h"
#include "common/tool.h"
#include "hdr3d/capture/openni2/live_recording.h"
#include "hdr3d/capture/openni2/openni2_device.h"
#include "hdr3d/core/error.h"

namespace {

using namespace hdr3d;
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

}  // namespace

int main(int argc, char** argv) {
  tool::Tool t("hdr3d-capture",
               "Record RGB-D frames from OpenNI2 devices with auto exposure off and a manual "
               "exposure sequence (alternating light and dark, or a list), in the capture layout "
               "hdr3d-synth writes (OUT/<camera>/NNNNNN.{yaml,colour.png,depth.png,ir.png}, "
               "OUT/recording.yaml), optionally also as .oni; or play an .oni back through the "
               "same path. --list enumerates devices.");
  bool list = false;
  ni::RecordingOptions o;
  cli::App& app = t.app();
  app.add_flag("--list", list,
               "Print every device (URI, name, serial, sensors, modes, camera controls) and exit");
  app.add_option("-o,--out", o.out,
                 "Output capture folder (created; must not already hold a recording)");
  app.add_option("--device", o.devices,
                 "Device URI or serial number; repeat for several devices (default: the first "
                 "device OpenNI reports)");
  app.add_option("--playback", o.playback,
                 "Play this .oni file instead of a live device (exposures from FILE.oni.yaml "
                 "when present)");
  app.add_option("--streams", o.streams,
                 "Streams to record, comma-separated, the first is the master the others pair "
                 "with: colour, depth, ir")
      ->capture_default_str();
  app.add_option("--colour-mode", o.colour_mode,
                 "Colour mode WIDTHxHEIGHT[@FPS] (default: 640x480@30 if offered, RGB888)");
  app.add_option("--depth-mode", o.depth_mode, "Depth mode WIDTHxHEIGHT[@FPS] (1 mm codes)");
  app.add_option("--ir-mode", o.ir_mode, "IR mode WIDTHxHEIGHT[@FPS] (16-bit)");
  app.add_option("--exposures-ms", o.exposures_ms,
                 "Exposure times in milliseconds, cycled frame by frame (OpenNI takes whole "
                 "ms): '16,4' alternates light and dark")
      ->capture_default_str();
  app.add_option("--gains", o.gains,
                 "Gains in OpenNI units (100 = unity): one for all, or one per exposure "
                 "(default 100)");
  app.add_option("--hold", o.hold, "Frames each sequence entry is held")
      ->capture_default_str()
      ->check(cli::Range(1, 10000));
  app.add_option("--settle-frames", o.settle_frames,
                 "Frames discarded after each exposure change (devices that apply settings "
                 "late and cannot report per-frame exposure)")
      ->capture_default_str()
      ->check(cli::Range(0, 100));
  app.add_option("--nominal-exposure-ms", o.nominal_exposure_ms,
                 "Exposure time of k = 1 at unity gain: k = exposure_ms / nominal x gain / 100 x "
                 "ND transmission")
      ->capture_default_str()
      ->check(cli::PositiveNumber);
  app.add_option("--nd-transmission", o.nd_transmission,
                 "ND filter transmission per device, comma-separated (1 = none); included in k")
      ->capture_default_str();
  app.add_flag("--auto-exposure", o.auto_exposure,
               "Leave auto exposure on and record what the device reports (no sequence)");
  app.add_flag("--fixed-ir-exposure", o.fixed_ir_exposure,
               "Do not sequence the IR sensor (depth, IR); its k is then the ND transmission");
  app.add_option("--frames", o.frames,
                 "Sequence steps (frames) to record per device; 0 = until Ctrl-C / SIGTERM")
      ->capture_default_str()
      ->check(cli::Range(int64_t{0}, int64_t{100000000}));
  app.add_option("--duration-s", o.duration_s, "Stop after this many seconds (0 = no limit)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--oni", o.oni,
                 "Also record an .oni file (lossless, every frame of every stream) and its "
                 "side-car FILE.oni.yaml; with several devices FILE gets -<camera> before .oni");
  app.add_option("--rig", o.rig_path,
                 "Rig YAML (hdr3d-rig): camera j names device j's folder; copied to "
                 "OUT/rig.yaml (default: a nominal uncalibrated rig from the fields of view)");
  app.add_option("--cameras", o.cameras,
                 "Camera (folder) names per device, comma-separated (default: the rig's, else "
                 "camera0, camera1, ...)");
  app.add_option("--depth-model", o.depth_model_path,
                 "Depth model YAML copied to OUT/depth-model.yaml (default: metric, the depth "
                 "stream's units and value range, 0 = no depth)");
  app.add_flag("--hardware-registration", o.hardware_registration,
               "Turn the device's depth-to-colour registration on (default off: hdr3d registers "
               "with its own calibration)");
  app.add_option("--queue", o.queue,
                 "Frame sets waiting for the disk before new ones are dropped (counted)")
      ->capture_default_str()
      ->check(cli::Range(1, 100000));
  app.add_option("--writers", o.writers, "Writer threads (PNG encoding)")
      ->capture_default_str()
      ->check(cli::Range(1, 64));
  app.add_option("--min-free-mb", o.min_free_mb,
                 "Stop cleanly when the output's file system has less free space (MiB)")
      ->capture_default_str()
      ->check(cli::NonNegativeNumber);
  app.add_option("--pair-tolerance-ms", o.pair_tolerance_ms,
                 "Largest timestamp difference paired across a device's streams (default: half "
                 "the master's frame period)")
      ->check(cli::NonNegativeNumber);
  app.add_option("--max-settle-frames", o.max_settle_frames,
                 "Fail when a device shows no requested exposure for this many frames in a row")
      ->capture_default_str()
      ->check(cli::Range(1, 100000));
  app.add_option("--simulate-slow-disk-ms", o.simulate_slow_disk_ms,
                 "Testing: sleep this long before writing each frame set (a slow disk)")
      ->check(cli::NonNegativeNumber);

  t.CommitOutputsAsWritten();  // frames land as they are recorded
  return t.Run(argc, argv, [&] {
    InstallSignalHandlers();
    if (list == !o.out.empty()) {
      throw InputError("--out", list ? "--list takes no --out" : "give -o/--out (or --list)");
    }
    if (!o.playback.empty() && !o.devices.empty()) {
      throw InputError("--playback", "plays a file; it takes no --device");
    }
    std::optional<ni::Session> session;  // declared first: it outlives the devices
    ni::LiveRecording recording(o);      // checks the option texts
    session.emplace();
    t.report()["parameters"]["openni_version"] = ni::Session::Version();
    if (list) {
      const std::vector<ni::DeviceInfo> infos = ni::ListDevices(*session, true);
      tool::PrintDeviceList(std::cout, infos);
      t.report()["results"]["devices"] = tool::DeviceListJson(infos);
      return;
    }

    recording.Open(*session);
    t.DeclareIO(recording.inputs(), recording.outputs());
    const auto warn = [&](const std::string& m) { t.Warn(m); };
    recording.Prepare(warn);
    tool::AddRecordingParameters(recording, &t.report()["parameters"]);
    capture::StopRequests stop;
    stop.count = [] { return static_cast<int>(g_signals); };
    stop.reason = [] { return std::string(g_last_signal == SIGTERM ? "SIGTERM" : "SIGINT"); };
    const capture::SessionResult result = recording.Record(stop, warn);
    t.report()["results"] = tool::RecordingResultsJson(recording, result);
    t.Time("record", result.recorded_s);

    const std::string index_path = recording.writer().index_path();
    const std::string summary = std::to_string(result.written) + " frame(s) written to " + o.out;
    if (result.failed()) {
      t.WriteReportBeforeFailing();
      throw RuntimeError(result.write_failed ? o.out : recording.device(0).info().uri,
                         (result.write_failed ? result.write_failure : result.device_error) + "; " +
                             summary + ", all complete and listed in " + index_path);
    }
    t.Info(summary + " (" + result.index.stop_reason + ")");
  });
}
