#pragma once
// The side-car of an .oni recording (format hdr3d-oni-frames, docs/capture.md). OpenNI's recorder
// keeps the pixels and the timestamps of every frame but not the exposure it was taken at (it
// only records PS1080-specific properties), and it renumbers the frames and shifts every stream's
// timestamps to start at 0. hdr3d-capture therefore writes `<file>.oni.yaml` beside the file: for
// every frame of every stream, its original timestamp and frame counter, a hash of its pixels and
// the exposure in force. Playback matches each frame to its entry by the hash (timestamps break
// ties between identical images) and so recovers the exposures and the original timing.

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "hdr3d/capture/capture_types.h"

namespace hdr3d::capture {

// A 52-bit hash of an image's pixels (row by row, ignoring row padding). 52 bits so that it is
// stored exactly as a YAML real.
uint64_t FrameHash(const cv::Mat& image);

struct OniFrameLog {
  std::string camera, uri, serial;
  double nominal_exposure_ms = 16;
  double nd_transmission = 1;
  struct Stream {
    StreamKind kind = StreamKind::kColour;
    std::vector<FrameLogEntry> frames;
  };
  std::vector<Stream> streams;

  const Stream* Find(StreamKind kind) const;
};

// `oni_path` + ".yaml".
std::string OniFrameLogPath(const std::string& oni_path);

std::string FormatOniFrameLog(const OniFrameLog& log);
OniFrameLog ParseOniFrameLog(const std::string& text, const std::string& source);
OniFrameLog ReadOniFrameLog(const std::string& path);
void WriteOniFrameLog(const std::string& path, const OniFrameLog& log);

// Finds the log entry of each frame played back from the file, in playback order.
class OniFrameMatcher {
 public:
  explicit OniFrameMatcher(std::vector<FrameLogEntry> entries);
  // The entry whose hash is `hash`; when several share it, the one whose timestamp equals
  // `rebased_timestamp_us` + the offset fixed by the first unique match (else the first unused).
  // nullptr when no entry has this hash (the file and the side-car disagree).
  const FrameLogEntry* Match(uint64_t hash, int64_t rebased_timestamp_us);

 private:
  std::vector<FrameLogEntry> entries_;
  std::unordered_multimap<uint64_t, size_t> by_hash_;
  std::vector<bool> used_;
  bool have_offset_ = false;
  int64_t offset_us_ = 0;
};

}  // namespace hdr3d::capture
