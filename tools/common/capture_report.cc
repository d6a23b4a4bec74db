#include "common/capture_report.h"

#include <algorithm>
#include <map>
#include <string>
#include <utility>

namespace hdr3d::tool {
namespace ni = capture::openni2;
using capture::ToString;
using nlohmann::json;

namespace {

std::string ModeText(const ni::VideoModeInfo& m) {
  return std::to_string(m.width) + "x" + std::to_string(m.height) + "@" + std::to_string(m.fps) +
         " " + m.pixel_format;
}

json SettingJson(const capture::ExposureSetting& s, bool known, double k) {
  if (!known) return {{"known", false}, {"k", k}};
  return {{"known", true}, {"exposure_ms", s.exposure_ms}, {"gain", s.gain}, {"k", k}};
}

json SkewJson(const capture::SkewStats& s) {
  return {{"pairs", s.count},
          {"mean_abs_us", s.mean_abs_us()},
          {"rms_us", s.rms_us()},
          {"max_abs_us", s.max_abs_us}};
}

// (exposure_ms, gain) -> frames.
json SettingsJson(const std::map<std::pair<double, double>, int64_t>& m) {
  json a = json::array();
  for (const auto& [key, count] : m) {
    a.push_back({{"exposure_ms", key.first}, {"gain", key.second}, {"frames", count}});
  }
  return a;
}

}  // namespace

void PrintDeviceList(std::ostream& out, const std::vector<ni::DeviceInfo>& devices) {
  if (devices.empty()) out << "no devices\n";
  for (const ni::DeviceInfo& d : devices) {
    out << d.uri << "  " << d.name << " (" << d.vendor << ")";
    if (!d.serial.empty()) out << "  serial " << d.serial;
    if (!d.firmware.empty()) out << "  firmware " << d.firmware;
    out << "\n";
    if (!d.error.empty()) out << "  error: " << d.error << "\n";
    for (const ni::SensorInfo& s : d.sensors) {
      out << "  " << ToString(s.kind) << ":";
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
      }
      for (size_t g = 0; g < groups.size(); ++g) {
        out << (g ? "; " : " ") << groups[g].first << " @ " << groups[g].second << " fps";
      }
      out << "\n    controls:";
      if (s.exposure) out << " exposure";
      if (s.gain) out << " gain";
      if (s.auto_exposure) out << " auto-exposure";
      if (s.auto_white_balance) out << " auto-white-balance";
      if (s.frame_exposure) out << " per-frame-exposure";
      if (!(s.exposure || s.gain || s.auto_exposure || s.auto_white_balance)) out << " none";
      out << "\n";
    }
    out << "  hardware registration: "
        << (d.registration_supported ? "available (off by default)" : "no") << "\n";
  }
}

json DeviceListJson(const std::vector<ni::DeviceInfo>& devices) {
  json jdevices = json::array();
  for (const ni::DeviceInfo& d : devices) {
    json jd = {{"uri", d.uri},
               {"name", d.name},
               {"vendor", d.vendor},
               {"serial", d.serial},
               {"firmware", d.firmware},
               {"usb_vendor_id", d.usb_vendor_id},
               {"usb_product_id", d.usb_product_id},
               {"hardware_registration", d.registration_supported}};
    if (!d.error.empty()) jd["error"] = d.error;
    json jsensors = json::array();
    for (const ni::SensorInfo& s : d.sensors) {
      json jmodes = json::array();
      for (const ni::VideoModeInfo& m : s.modes) {
        jmodes.push_back({{"width", m.width},
                          {"height", m.height},
                          {"fps", m.fps},
                          {"pixel_format", m.pixel_format}});
      }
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
    jd["sensors"] = jsensors;
    jdevices.push_back(jd);
  }
  return jdevices;
}

void AddRecordingParameters(const ni::LiveRecording& recording, json* parameters) {
  const ni::RecordingOptions& o = recording.options();
  json& params = *parameters;
  params["source"] = recording.index().source;
  params["streams"] = o.streams;
  params["exposures_ms"] = o.exposures_ms;
  params["gains"] = o.gains.empty() ? "100" : o.gains;
  params["hold"] = o.hold;
  params["settle_frames"] = o.settle_frames;
  params["nominal_exposure_ms"] = o.nominal_exposure_ms;
  params["nd_transmission"] = recording.nd_transmission();
  params["auto_exposure"] = o.auto_exposure;
  params["frames"] = o.frames;
  params["duration_s"] = o.duration_s;
  params["queue"] = o.queue;
  params["writers"] = o.writers;
  params["pair_tolerance_us"] = recording.pair_tolerance_us();
  params["simulate_slow_disk_ms"] = o.simulate_slow_disk_ms;
}

json RecordingResultsJson(const ni::LiveRecording& recording,
                          const capture::SessionResult& result) {
  const capture::RecordingIndex& final_index = result.index;
  const std::vector<std::string>& names = recording.names();
  json results;
  results["stop_reason"] = final_index.stop_reason;
  results["recorded_s"] = result.recorded_s;
  results["index"] = recording.writer().index_path();
  json jcams = json::array();
  for (size_t j = 0; j < result.stats.size(); ++j) {
    const capture::DeviceStats& s = result.stats[j];
    const capture::RecordingCameraIndex& ci = final_index.cameras[j];
    const ni::Device& device = recording.device(j);
    json jc = {{"name", s.camera},
               {"uri", device.info().uri},
               {"serial", device.info().serial},
               {"steps", s.steps},
               {"written", ci.written},
               {"dropped_queue", ci.dropped_queue},
               {"dropped_incomplete", ci.dropped_incomplete},
               {"settling", s.settling},
               {"before_start", s.before_start}};
    json jstreams = json::object();
    for (size_t k = 0; k < s.streams.size(); ++k) {
      const capture::StreamStats& ss = s.stream[k];
      json js = {{"mode", ModeText(device.mode(s.streams[k]))},
                 {"received", ss.received},
                 {"missed", ss.missed}};
      if (k > 0) {
        js["unpaired"] = ss.unpaired;
        js["skew_to_master"] = SkewJson(ss.skew);
      }
      jstreams[ToString(s.streams[k])] = js;
    }
    jc["streams"] = jstreams;
    jc["exposures_applied"] = {{"colour", SettingsJson(s.colour_settings)},
                               {"ir", SettingsJson(s.ir_settings)}};
    if (result.cameras[j].fps_recorded) jc["fps_recorded"] = *result.cameras[j].fps_recorded;
    jcams.push_back(jc);
  }
  results["cameras"] = jcams;
  // Skew between devices: each written frame of camera 0 with the nearest of camera j.
  json jcross = json::array();
  for (size_t j = 1; j < result.cameras.size(); ++j) {
    json jx = SkewJson(result.device_skew[j - 1]);
    jx["cameras"] = {names[0], names[j]};
    jcross.push_back(jx);
  }
  results["device_skew"] = jcross;
  const capture::WriterStats& ws = result.writer;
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
  json jframes = json::array();
  for (const capture::StepRecord& r : result.steps) {
    const capture::RecordingCameraIndex& ci = final_index.cameras[r.device];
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
  if (recording.playback())
    results["unmatched_playback_frames"] = recording.unmatched_playback_frames();
  return results;
}

}  // namespace hdr3d::tool
