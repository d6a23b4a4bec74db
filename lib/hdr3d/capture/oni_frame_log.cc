#include "hdr3d/capture/oni_frame_log.h"

#include <cmath>
#include <cstring>

#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/yaml_detail.h"

namespace hdr3d::capture {
using namespace yaml_detail;  // NOLINT: this file implements a format

namespace {

constexpr uint64_t kHashMask = (uint64_t{1} << 52) - 1;

uint64_t Mix(uint64_t h, uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  h *= 0xbf58476d1ce4e5b9ULL;
  return h ^ (h >> 31);
}

constexpr int kColumns = 6;  // timestamp_us, frame_index, hash, exposure_ms, gain, known

}  // namespace

uint64_t FrameHash(const cv::Mat& image) {
  uint64_t h = Mix(Mix(0x243f6a8885a308d3ULL, static_cast<uint64_t>(image.rows)),
                   static_cast<uint64_t>(image.cols) * 64 + static_cast<uint64_t>(image.type()));
  const size_t row_bytes = image.cols * image.elemSize();
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* p = image.ptr<uint8_t>(y);
    size_t i = 0;
    for (; i + 8 <= row_bytes; i += 8) {
      uint64_t v;
      std::memcpy(&v, p + i, 8);
      h = Mix(h, v);
    }
    uint64_t tail = 0;
    if (i < row_bytes) {
      std::memcpy(&tail, p + i, row_bytes - i);
      h = Mix(h, tail);
    }
  }
  return h & kHashMask;
}

const OniFrameLog::Stream* OniFrameLog::Find(StreamKind kind) const {
  for (const Stream& s : streams) {
    if (s.kind == kind) return &s;
  }
  return nullptr;
}

std::string OniFrameLogPath(const std::string& oni_path) { return oni_path + ".yaml"; }

std::string FormatOniFrameLog(const OniFrameLog& log) {
  cv::FileStorage fs = OpenForWriting("hdr3d-oni-frames");
  fs << "camera" << SafeString(log.camera, "camera");
  fs << "uri" << (log.uri.empty() ? std::string("unknown") : SafeString(log.uri, "uri"));
  fs << "serial"
     << (log.serial.empty() ? std::string("unknown") : SafeString(log.serial, "serial"));
  fs << "nominal_exposure_ms" << log.nominal_exposure_ms;
  fs << "nd_transmission" << log.nd_transmission;
  fs << "columns"
     << "timestamp_us frame_index hash exposure_ms gain known";
  fs << "streams"
     << "[";
  for (const OniFrameLog::Stream& s : log.streams) {
    fs << "{";
    fs << "sensor" << ToString(s.kind);
    fs << "count" << static_cast<int>(s.frames.size());
    cv::Mat1d m(static_cast<int>(s.frames.size()), kColumns);
    for (size_t i = 0; i < s.frames.size(); ++i) {
      const FrameLogEntry& e = s.frames[i];
      double* row = m[static_cast<int>(i)];
      row[0] = static_cast<double>(e.timestamp_us);
      row[1] = static_cast<double>(e.frame_index);
      row[2] = static_cast<double>(e.hash & kHashMask);
      row[3] = e.setting.exposure_ms;
      row[4] = e.setting.gain;
      row[5] = e.known ? 1 : 0;
    }
    if (!s.frames.empty()) fs << "frames" << m;
    fs << "}";
  }
  fs << "]";
  return Release(fs);
}

OniFrameLog ParseOniFrameLog(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-oni-frames");
  OniFrameLog log;
  log.camera = r.String(root, "camera", "");
  log.uri = r.String(root, "uri", "");
  log.serial = r.String(root, "serial", "");
  log.nominal_exposure_ms = r.Real(root, "nominal_exposure_ms", "");
  log.nd_transmission = r.Real(root, "nd_transmission", "");
  if (!(log.nominal_exposure_ms > 0)) {
    throw InputError(source, "nominal_exposure_ms", "must be > 0");
  }
  if (!(log.nd_transmission > 0) || log.nd_transmission > 1) {
    throw InputError(source, "nd_transmission", "must be in (0, 1]");
  }
  cv::FileNode streams = r.Child(root, "streams", "");
  if (!streams.isSeq()) throw InputError(source, "streams", "expected a list");
  int i = 0;
  for (const cv::FileNode& node : streams) {
    const std::string path = "streams[" + std::to_string(i++) + "]";
    OniFrameLog::Stream s;
    s.kind = ParseStreamKind(r.String(node, "sensor", path), source + ": " + path + ".sensor");
    const int count = r.Int(node, "count", path);
    if (count < 0) throw InputError(source, path + ".count", "must be >= 0");
    if (count > 0) {
      cv::Mat1d m = r.Matrix(node, "frames", path, count, kColumns);
      for (int k = 0; k < count; ++k) {
        // The integer columns must hold integers a double represents exactly (|v| <= 2^53; the
        // hash is 52-bit and not negative): converting anything else is undefined (found by
        // fuzzing: a hash of 2.25e51).
        const auto integer = [&](int column, double lo, const char* what) {
          const double v = m(k, column);
          if (!(v >= lo && v <= 9007199254740992.0) || v != std::floor(v)) {
            throw InputError(source, path + ".frames",
                             "row " + std::to_string(k) + ": " + what + " must be an integer in [" +
                                 (lo < 0 ? "-2^53" : "0") + ", 2^53]");
          }
          return v;
        };
        FrameLogEntry e;
        e.timestamp_us = static_cast<int64_t>(integer(0, -9007199254740992.0, "timestamp_us"));
        e.frame_index = static_cast<int64_t>(integer(1, -9007199254740992.0, "frame_index"));
        e.hash = static_cast<uint64_t>(integer(2, 0, "hash"));
        e.setting.exposure_ms = m(k, 3);
        e.setting.gain = m(k, 4);
        e.known = m(k, 5) != 0;
        if (e.known && (!(e.setting.exposure_ms > 0) || !(e.setting.gain > 0))) {
          throw InputError(source, path + ".frames",
                           "row " + std::to_string(k) + ": a known exposure must be > 0");
        }
        s.frames.push_back(e);
      }
    }
    log.streams.push_back(std::move(s));
  }
  return log;
}

OniFrameLog ReadOniFrameLog(const std::string& path) {
  return ReadYamlFile<OniFrameLog>(path, ParseOniFrameLog);
}

void WriteOniFrameLog(const std::string& path, const OniFrameLog& log) {
  WriteFileAtomically(path, FormatOniFrameLog(log));
}

OniFrameMatcher::OniFrameMatcher(std::vector<FrameLogEntry> entries)
    : entries_(std::move(entries)), used_(entries_.size(), false) {
  for (size_t i = 0; i < entries_.size(); ++i) by_hash_.emplace(entries_[i].hash & kHashMask, i);
}

const FrameLogEntry* OniFrameMatcher::Match(uint64_t hash, int64_t rebased_timestamp_us) {
  auto [begin, end] = by_hash_.equal_range(hash & kHashMask);
  if (begin == end) return nullptr;
  size_t chosen = entries_.size();
  size_t candidates = 0;
  for (auto it = begin; it != end; ++it) ++candidates;
  if (candidates == 1) {
    chosen = begin->second;
  } else {
    for (auto it = begin; it != end && have_offset_; ++it) {
      if (!used_[it->second] &&
          entries_[it->second].timestamp_us == rebased_timestamp_us + offset_us_) {
        chosen = it->second;
      }
    }
    if (chosen == entries_.size()) {
      // No timing reference yet: the earliest unused candidate.
      for (auto it = begin; it != end; ++it) {
        if (!used_[it->second] && (chosen == entries_.size() || it->second < chosen)) {
          chosen = it->second;
        }
      }
    }
    if (chosen == entries_.size()) chosen = begin->second;
  }
  if (candidates == 1 && !have_offset_) {
    have_offset_ = true;
    offset_us_ = entries_[chosen].timestamp_us - rebased_timestamp_us;
  }
  used_[chosen] = true;
  return &entries_[chosen];
}

}  // namespace hdr3d::capture
