#pragma once
// The index of a recording, OUT/recording.yaml (format hdr3d-recording, docs/capture.md): which
// frames of which camera are complete on disk, which were dropped, and whether the recording
// ended cleanly. hdr3d-capture rewrites it atomically while it records and once at the end, so
// after any stop (a signal, a full disk, a crash) it describes only frames whose files are all
// in place.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hdr3d/capture/exposure_sequence.h"

namespace hdr3d::capture {

struct RecordingCameraIndex {
  std::string name;                  // folder
  std::string uri, serial;           // the device
  std::vector<std::string> streams;  // "colour", "depth", "ir"
  // Every frame index below `settled` is final: written (all its files and its NNNNNN.yaml are
  // in place) or dropped. Frames at or above it may be in flight.
  int64_t settled = 0;
  int64_t written = 0;                                // frames written below `settled`
  int64_t dropped_queue = 0, dropped_incomplete = 0;  // dropped below `settled`, by cause
  std::vector<std::pair<int64_t, int64_t>> dropped;   // [first, last] ranges, sorted

  // True when frame `index` is below `settled` and not dropped.
  bool IsWritten(int64_t index) const;
};

struct RecordingIndex {
  bool complete = false;                  // the recording ended cleanly and this is its final state
  std::string stop_reason = "recording";  // while recording; then frames, duration, SIGINT,
                                          // SIGTERM, end of playback, disk full, error
  std::string source = "live";            // live or playback
  std::string oni;                        // the .oni file written or played ("" = none)
  double nominal_exposure_ms = 16;
  std::vector<ExposureSetting> sequence;
  int hold = 1;
  std::vector<RecordingCameraIndex> cameras;

  // Throws InputError naming `source_name` (empty camera names, ranges out of order or beyond
  // `settled`, counts that do not add up).
  void Validate(const std::string& source_name) const;
};

std::string FormatRecordingIndex(const RecordingIndex& index);
RecordingIndex ParseRecordingIndex(const std::string& text, const std::string& source);
RecordingIndex ReadRecordingIndex(const std::string& path);
void WriteRecordingIndex(const std::string& path, const RecordingIndex& index);

}  // namespace hdr3d::capture
