#include "hdr3d/capture/recording_index.h"

#include "hdr3d/io/atomic_file.h"
#include "hdr3d/io/yaml_detail.h"

namespace hdr3d::capture {
using namespace yaml_detail;  // NOLINT: this file implements a format

bool RecordingCameraIndex::IsWritten(int64_t index) const {
  if (index < 0 || index >= settled) return false;
  for (const auto& [first, last] : dropped) {
    if (index >= first && index <= last) return false;
  }
  return true;
}

void RecordingIndex::Validate(const std::string& src) const {
  if (!(nominal_exposure_ms > 0)) throw InputError(src, "nominal_exposure_ms", "must be > 0");
  if (hold < 1) throw InputError(src, "hold", "must be >= 1");
  for (size_t c = 0; c < cameras.size(); ++c) {
    const RecordingCameraIndex& cam = cameras[c];
    const std::string f = "cameras[" + std::to_string(c) + "]";
    if (cam.name.empty()) throw InputError(src, f + ".name", "must not be empty");
    if (cam.settled < 0 || cam.written < 0 || cam.dropped_queue < 0 || cam.dropped_incomplete < 0) {
      throw InputError(src, f, "counts must be >= 0");
    }
    int64_t dropped_total = 0, previous_last = -1;
    for (const auto& [first, last] : cam.dropped) {
      if (first > last || first <= previous_last || last >= cam.settled) {
        throw InputError(src, f + ".dropped",
                         "ranges must be sorted, disjoint and below 'settled'");
      }
      dropped_total += last - first + 1;
      previous_last = last;
    }
    if (dropped_total != cam.dropped_queue + cam.dropped_incomplete ||
        cam.written + dropped_total != cam.settled) {
      throw InputError(src, f,
                       "written + dropped must equal settled, and the dropped ranges must hold "
                       "dropped_queue + dropped_incomplete frames");
    }
  }
}

std::string FormatRecordingIndex(const RecordingIndex& index) {
  index.Validate("recording index");
  cv::FileStorage fs = OpenForWriting("hdr3d-recording");
  fs << "complete" << (index.complete ? 1 : 0);
  fs << "stop_reason" << SafeString(index.stop_reason, "stop_reason");
  fs << "source" << SafeString(index.source, "source");
  if (!index.oni.empty()) fs << "oni" << SafeString(index.oni, "oni");
  fs << "nominal_exposure_ms" << index.nominal_exposure_ms;
  fs << "hold" << index.hold;
  fs << "sequence"
     << "[";
  for (const ExposureSetting& e : index.sequence) {
    fs << "{:"
       << "exposure_ms" << e.exposure_ms << "gain" << e.gain << "}";
  }
  fs << "]";
  fs << "cameras"
     << "[";
  for (const RecordingCameraIndex& c : index.cameras) {
    fs << "{";
    fs << "name" << SafeString(c.name, "name");
    fs << "uri" << (c.uri.empty() ? std::string("unknown") : SafeString(c.uri, "uri"));
    fs << "serial" << (c.serial.empty() ? std::string("unknown") : SafeString(c.serial, "serial"));
    fs << "streams"
       << "[:";
    for (const std::string& s : c.streams) fs << s;
    fs << "]";
    fs << "settled" << static_cast<int>(c.settled) << "written" << static_cast<int>(c.written);
    fs << "dropped_queue" << static_cast<int>(c.dropped_queue) << "dropped_incomplete"
       << static_cast<int>(c.dropped_incomplete);
    fs << "dropped"
       << "[";
    for (const auto& [first, last] : c.dropped) {
      fs << "[:" << static_cast<int>(first) << static_cast<int>(last) << "]";
    }
    fs << "]";
    fs << "}";
  }
  fs << "]";
  return Release(fs);
}

RecordingIndex ParseRecordingIndex(const std::string& text, const std::string& source) {
  cv::FileStorage fs = OpenForReading(text, source);
  NodeReader r(source);
  cv::FileNode root = CheckHeader(fs, r, "hdr3d-recording");
  RecordingIndex index;
  index.complete = r.Int(root, "complete", "") != 0;
  index.stop_reason = r.String(root, "stop_reason", "");
  index.source = r.String(root, "source", "");
  if (!root["oni"].empty()) index.oni = r.String(root, "oni", "");
  index.nominal_exposure_ms = r.Real(root, "nominal_exposure_ms", "");
  index.hold = r.Int(root, "hold", "");
  cv::FileNode seq = r.Child(root, "sequence", "");
  if (!seq.isSeq()) throw InputError(source, "sequence", "expected a list");
  int i = 0;
  for (const cv::FileNode& n : seq) {
    const std::string p = "sequence[" + std::to_string(i++) + "]";
    index.sequence.push_back({r.Real(n, "exposure_ms", p), r.Real(n, "gain", p)});
  }
  cv::FileNode cams = r.Child(root, "cameras", "");
  if (!cams.isSeq()) throw InputError(source, "cameras", "expected a list");
  i = 0;
  for (const cv::FileNode& n : cams) {
    const std::string p = "cameras[" + std::to_string(i++) + "]";
    RecordingCameraIndex c;
    c.name = r.String(n, "name", p);
    c.uri = r.String(n, "uri", p);
    c.serial = r.String(n, "serial", p);
    cv::FileNode streams = r.Child(n, "streams", p);
    if (!streams.isSeq()) throw InputError(source, p + ".streams", "expected a list");
    for (const cv::FileNode& s : streams) {
      const std::string name = s.isString() ? static_cast<std::string>(s) : "";
      if (name != "colour" && name != "depth" && name != "ir") {
        throw InputError(source, p + ".streams", "expected names among colour, depth, ir");
      }
      c.streams.push_back(name);
    }
    c.settled = r.Int(n, "settled", p);
    c.written = r.Int(n, "written", p);
    c.dropped_queue = r.Int(n, "dropped_queue", p);
    c.dropped_incomplete = r.Int(n, "dropped_incomplete", p);
    cv::FileNode dropped = r.Child(n, "dropped", p);
    if (!dropped.isSeq()) throw InputError(source, p + ".dropped", "expected a list");
    for (const cv::FileNode& d : dropped) {
      if (!d.isSeq() || d.size() != 2 || !d[0].isInt() || !d[1].isInt()) {
        throw InputError(source, p + ".dropped", "expected [first, last] pairs of integers");
      }
      c.dropped.emplace_back(static_cast<int>(d[0]), static_cast<int>(d[1]));
    }
    index.cameras.push_back(std::move(c));
  }
  index.Validate(source);
  return index;
}

RecordingIndex ReadRecordingIndex(const std::string& path) {
  return ReadYamlFile<RecordingIndex>(path, ParseRecordingIndex);
}

void WriteRecordingIndex(const std::string& path, const RecordingIndex& index) {
  WriteFileAtomically(path, FormatRecordingIndex(index));
}

}  // namespace hdr3d::capture
