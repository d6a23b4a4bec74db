#include "hdr3d/capture/capture_controller.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hdr3d/capture/oni_frame_log.h"
#include "hdr3d/core/error.h"

namespace hdr3d::capture {

const char* ToString(StreamKind kind) {
  switch (kind) {
    case StreamKind::kColour:
      return "colour";
    case StreamKind::kDepth:
      return "depth";
    case StreamKind::kIr:
      return "ir";
  }
  return "?";
}

StreamKind ParseStreamKind(const std::string& name, const std::string& option) {
  if (name == "colour" || name == "color") return StreamKind::kColour;
  if (name == "depth") return StreamKind::kDepth;
  if (name == "ir") return StreamKind::kIr;
  throw InputError(option, "unknown stream '" + name + "' (colour, depth, ir)");
}

std::vector<StreamKind> ParseStreamList(const std::string& text, const std::string& option) {
  std::vector<StreamKind> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const StreamKind k = ParseStreamKind(item, option);
    if (std::find(out.begin(), out.end(), k) != out.end()) {
      throw InputError(option, "stream '" + item + "' given twice");
    }
    out.push_back(k);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

CaptureController::CaptureController(ControllerOptions options, std::vector<DeviceSetup> devices,
                                     FrameSetSink* sink)
    : options_(std::move(options)), sink_(sink) {
  if (options_.sequence.empty()) {
    options_.sequence = ExposureSequence({ExposureSetting{options_.nominal_exposure_ms, 100}}, 1);
  }
  if (!(options_.nominal_exposure_ms > 0)) {
    throw InputError("nominal_exposure_ms", "must be > 0");
  }
  for (DeviceSetup& setup : devices) {
    if (setup.streams.empty()) throw InputError(setup.camera, "a device needs a stream");
    Device d;
    d.setup = std::move(setup);
    const int n = static_cast<int>(d.setup.streams.size());
    d.pairer = std::make_unique<StreamPairer<Tagged>>(n, options_.pair_tolerance_us);
    d.stats.camera = d.setup.camera;
    d.stats.streams = d.setup.streams;
    d.stats.stream.resize(n);
    d.last_frame_index.assign(n, std::numeric_limits<int64_t>::min());
    d.colour_schedule.push_back({std::numeric_limits<int64_t>::min(), {}, false});
    d.ir_schedule.push_back({std::numeric_limits<int64_t>::min(), {}, false});
    d.log.resize(n);
    devices_.push_back(std::move(d));
  }
}

int CaptureController::StreamSlot(const Device& d, StreamKind kind) const {
  for (size_t i = 0; i < d.setup.streams.size(); ++i) {
    if (d.setup.streams[i] == kind) return static_cast<int>(i);
  }
  return -1;
}

bool CaptureController::MasterIsColour(const Device& d) const {
  return d.setup.streams[0] == StreamKind::kColour;
}

void CaptureController::Start() {
  std::lock_guard<std::mutex> lock(mutex_);
  started_ = true;
}

void CaptureController::Resolve(const Device& d, const RawFrame& f, int64_t timestamp_us,
                                ExposureSetting* setting, bool* known) const {
  if (f.applied) {
    *setting = *f.applied;
    *known = true;
    return;
  }
  const auto& schedule = f.stream == StreamKind::kColour ? d.colour_schedule : d.ir_schedule;
  // The last setting applied while handling a frame older than this one.
  const ScheduleEntry* in_force = &schedule.front();
  for (auto it = schedule.rbegin(); it != schedule.rend(); ++it) {
    if (it->after_timestamp_us < timestamp_us) {
      in_force = &*it;
      break;
    }
  }
  *setting = in_force->setting;
  *known = in_force->known;
}

void CaptureController::ApplyStep(Device* d, int64_t step, int64_t timestamp_us, bool first) {
  const ExposureSetting& want = options_.sequence.At(step);
  const bool colour_master = MasterIsColour(*d);
  const bool has_colour = StreamSlot(*d, StreamKind::kColour) >= 0;
  const bool has_ir =
      StreamSlot(*d, StreamKind::kDepth) >= 0 || StreamSlot(*d, StreamKind::kIr) >= 0;
  const StreamKind ir_stream =
      StreamSlot(*d, StreamKind::kDepth) >= 0 ? StreamKind::kDepth : StreamKind::kIr;
  const ExposureSetting& previous = options_.sequence.At(step - 1);
  const bool changed = first || step == 0 || previous != want;
  bool any = false;
  auto apply = [&](StreamKind stream, std::vector<ScheduleEntry>* schedule) -> ExposureSetting {
    const std::optional<ExposureSetting> back = d->setup.control->Apply(stream, want);
    schedule->push_back({timestamp_us, back ? *back : want, true});
    // Keep the schedule short: only the entries that can still be in force matter.
    if (schedule->size() > 64) schedule->erase(schedule->begin(), schedule->begin() + 32);
    any = true;
    return back ? *back : want;
  };
  if (changed && has_colour && d->setup.control->CanControl(StreamKind::kColour)) {
    const ExposureSetting got = apply(StreamKind::kColour, &d->colour_schedule);
    if (colour_master) {
      d->target = got;
      d->target_known = true;
    }
  }
  if (changed && has_ir && d->setup.control_ir && d->setup.control->CanControl(ir_stream)) {
    const ExposureSetting got = apply(ir_stream, &d->ir_schedule);
    if (!colour_master) {
      d->target = got;
      d->target_known = true;
    }
  }
  if (!any && first) {
    // Nothing to control: the master sensor runs at whatever it holds.
    d->target_known = false;
  }
  if (any) d->settle_left = options_.settle_frames;
}

void CaptureController::OnFrame(int device, RawFrame frame) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (device < 0 || device >= static_cast<int>(devices_.size())) {
    throw RuntimeError("capture", "frame of an unknown device " + std::to_string(device));
  }
  Device& d = devices_[device];
  const int slot = StreamSlot(d, frame.stream);
  if (slot < 0) return;  // a stream this device does not record
  StreamStats& ss = d.stats.stream[slot];
  ++ss.received;
  if (d.last_frame_index[slot] != std::numeric_limits<int64_t>::min() &&
      frame.frame_index > d.last_frame_index[slot] + 1) {
    ss.missed += frame.frame_index - d.last_frame_index[slot] - 1;
  }
  d.last_frame_index[slot] = frame.frame_index;

  Tagged t;
  Resolve(d, frame, frame.timestamp_us, &t.setting, &t.known);
  if (options_.log_frames) {
    t.log_index = static_cast<int64_t>(d.log[slot].size());
    d.log[slot].push_back(
        {frame.timestamp_us, frame.frame_index, FrameHash(frame.image), t.setting, t.known});
  }
  if (!started_) {
    ++d.stats.before_start;
    return;
  }
  const bool done = closed_ || (options_.frames > 0 && d.step >= options_.frames);
  if (slot == 0) {
    if (done) return;
    if (d.setup.control == nullptr) {
      t.record = true;  // passive: every frame is a step
    } else if (!d.armed) {
      // Settings are ignored until a stream runs: apply the first one now; this frame settles.
      ApplyStep(&d, d.step, frame.timestamp_us, true);
      d.armed = true;
      ++d.stats.settling;
    } else {
      const bool at_target = !d.target_known || (t.known && t.setting == d.target);
      if (at_target && d.settle_left == 0) {
        t.record = true;
        d.settle_run = 0;
      } else {
        if (d.settle_left > 0) --d.settle_left;
        ++d.stats.settling;
        if (++d.settle_run > options_.max_settle_frames) {
          throw RuntimeError(d.setup.camera,
                             "the device does not apply the requested exposure: asked for " +
                                 std::to_string(d.target.exposure_ms) + " ms at gain " +
                                 std::to_string(d.target.gain) + ", frames still show " +
                                 std::to_string(t.setting.exposure_ms) + " ms at gain " +
                                 std::to_string(t.setting.gain) + " after " +
                                 std::to_string(d.settle_run) +
                                 " frames (auto exposure still on?)");
        }
      }
    }
    if (t.record) {
      t.step = d.step++;
      if (!d.have_origin) {
        d.have_origin = true;
        d.origin_timestamp_us = frame.timestamp_us;
        if (!have_common_origin_) {
          have_common_origin_ = true;
          common_origin_host_s_ = frame.host_time_s;
        }
        d.origin_host_s = frame.host_time_s - common_origin_host_s_;
      }
      // Ask for the next step's setting right away (before the device exposes its next frame).
      if (d.setup.control != nullptr && !(options_.frames > 0 && d.step >= options_.frames)) {
        ApplyStep(&d, d.step, frame.timestamp_us, false);
      }
    }
  }
  t.frame = std::move(frame);
  const int64_t ts = t.frame.timestamp_us;
  d.pairer->Add(slot, ts, std::move(t));
  Emit(&d, d.pairer->Poll(false));
}

void CaptureController::Emit(Device* d, std::vector<StreamPairer<Tagged>::Group> groups) {
  const int n = static_cast<int>(d->setup.streams.size());
  for (auto& g : groups) {
    if (!g.master.record) continue;  // settling frames and their partners
    ++d->stats.steps;
    StepRecord rec;
    rec.device = static_cast<int>(d - devices_.data());
    rec.index = g.master.step;
    rec.device_timestamp_us = g.master.frame.timestamp_us;
    rec.frame_index = g.master.frame.frame_index;
    rec.timestamp_s =
        (g.master.frame.timestamp_us - d->origin_timestamp_us) * 1e-6 + d->origin_host_s;
    if (rec.timestamp_s < 0) rec.timestamp_s = 0;
    FrameSet set;
    set.device = rec.device;
    set.camera = d->setup.camera;
    set.index = rec.index;
    set.timestamp_s = rec.timestamp_s;
    set.device_timestamp_us = rec.device_timestamp_us;
    set.frame_index = rec.frame_index;
    set.nd_transmission = d->setup.nd_transmission;
    bool complete = true;
    auto place = [&](Tagged&& tagged) {
      const StreamKind kind = tagged.frame.stream;
      if (kind == StreamKind::kColour) {
        set.colour_setting = tagged.setting;
        set.colour_known = tagged.known;
      } else if (!set.ir_known || kind == StreamKind::kDepth) {
        set.ir_setting = tagged.setting;
        set.ir_known = tagged.known;
      }
      const int64_t skew = std::llabs(tagged.frame.timestamp_us - rec.device_timestamp_us);
      set.max_skew_us = std::max(set.max_skew_us, skew);
      if (kind == StreamKind::kColour) set.colour = std::move(tagged.frame);
      if (kind == StreamKind::kDepth) set.depth = std::move(tagged.frame);
      if (kind == StreamKind::kIr) set.ir = std::move(tagged.frame);
    };
    place(std::move(g.master));
    for (int s = 1; s < n; ++s) {
      if (g.others[s - 1]) {
        Tagged& other = *g.others[s - 1];
        // Without a read-back of its own, a partner frame takes the setting its master's
        // instant had (see Resolve).
        if (!other.frame.applied) {
          Resolve(*d, other.frame, rec.device_timestamp_us, &other.setting, &other.known);
          if (other.log_index >= 0) {
            FrameLogEntry& e = d->log[s][static_cast<size_t>(other.log_index)];
            e.setting = other.setting;
            e.known = other.known;
          }
        }
        place(std::move(other));
      } else {
        complete = false;
      }
    }
    const double nominal = options_.nominal_exposure_ms;
    const double nd = d->setup.nd_transmission;
    // A device that reports a zero exposure or gain does not know it.
    auto usable = [](const ExposureSetting& e) { return e.exposure_ms > 0 && e.gain > 0; };
    set.colour_known = set.colour_known && usable(set.colour_setting);
    set.ir_known = set.ir_known && usable(set.ir_setting);
    set.colour_k = set.colour_known ? ExposureK(set.colour_setting, nominal, nd) : nd;
    set.ir_k = set.ir_known ? ExposureK(set.ir_setting, nominal, nd) : nd;
    rec.colour_setting = set.colour_setting;
    rec.ir_setting = set.ir_setting;
    rec.colour_known = set.colour_known;
    rec.ir_known = set.ir_known;
    rec.colour_k = set.colour_k;
    rec.ir_k = set.ir_k;
    rec.max_skew_us = set.max_skew_us;
    rec.complete = complete;
    if (!complete) {
      ++d->stats.incomplete;
      rec.submitted = false;
      if (sink_) sink_->Skip(rec.device, rec.index);
    } else {
      const bool has_colour = set.colour.has_value();
      const bool has_ir = set.depth.has_value() || set.ir.has_value();
      const auto colour_key =
          std::make_pair(set.colour_setting.exposure_ms, set.colour_setting.gain);
      const auto ir_key = std::make_pair(set.ir_setting.exposure_ms, set.ir_setting.gain);
      rec.submitted = sink_ == nullptr || sink_->Submit(std::move(set));
      if (rec.submitted) {
        ++d->stats.submitted;
        if (has_colour) ++d->stats.colour_settings[colour_key];
        if (has_ir) ++d->stats.ir_settings[ir_key];
      } else {
        ++d->stats.dropped;
      }
    }
    steps_.push_back(rec);
  }
  for (int s = 1; s < n; ++s) {
    d->stats.stream[s].unpaired = d->pairer->unpaired(s);
    d->stats.stream[s].skew = d->pairer->skew(s);
  }
}

void CaptureController::Close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
}

void CaptureController::Flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (Device& d : devices_) Emit(&d, d.pairer->Poll(true));
}

bool CaptureController::Done() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (options_.frames <= 0) return false;
  for (const Device& d : devices_) {
    if (d.step < options_.frames) return false;
  }
  return true;
}

size_t CaptureController::Pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  size_t n = 0;
  for (const Device& d : devices_) n += d.pairer->pending();
  return n;
}

std::vector<DeviceStats> CaptureController::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<DeviceStats> out;
  for (const Device& d : devices_) out.push_back(d.stats);
  return out;
}

std::vector<StepRecord> CaptureController::steps() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return steps_;
}

std::vector<FrameLogEntry> CaptureController::log(int device, StreamKind stream) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const Device& d = devices_.at(device);
  const int slot = StreamSlot(d, stream);
  return slot < 0 ? std::vector<FrameLogEntry>{} : d.log[slot];
}

}  // namespace hdr3d::capture
