#pragma once
// The file lists of public RGB-D data sets, as text (no file I/O): TUM RGB-D's rgb.txt and
// depth.txt ("timestamp filename" per line, '#' comments) and their association by timestamp,
// and Redwood / Open3D's rgbd.match ("depth/00000.png color/00000.jpg" per line).

#include <string>
#include <vector>

namespace hdr3d::capture {

struct StampedFile {
  double timestamp_s = 0;
  std::string file;  // as written in the list (relative to the list's folder)
};

// Throws InputError naming `source` and the line.
std::vector<StampedFile> ParseTumFileList(const std::string& text, const std::string& source);

// TUM's associate.py: every (a, b) pair with |t_a - t_b| < max_difference_s, taken greedily in
// order of increasing difference, each entry used once; the result sorted by a's timestamp.
// Returns indices into `a` and `b`.
struct Association {
  size_t a = 0, b = 0;
  double difference_s = 0;
};
std::vector<Association> AssociateByTimestamp(const std::vector<StampedFile>& a,
                                              const std::vector<StampedFile>& b,
                                              double max_difference_s);

// NYU Depth v2's raw scene folders: d-<t>-<n>.pgm (raw depth), r-<t>-<n>.ppm (colour) and
// a-<t>-<n>.dump (accelerometer, ignored), t the capture time in seconds. Paired as the
// toolbox's get_synched_frames.m pairs them: both lists in name order, each depth frame with
// the colour frame nearest in time, found by a pointer that only moves forward (so a colour frame
// may serve several depth frames). `names` are file names; others are ignored. Throws
// InputError naming `source` for a d-/r- name without a time.
struct NyuFrame {
  std::string depth, colour;
  double depth_time_s = 0, colour_time_s = 0;
};
std::vector<NyuFrame> SyncNyuFrames(std::vector<std::string> names, const std::string& source);

// rgbd.match: per line a depth file then a colour file. Throws InputError naming `source`.
struct FilePair {
  std::string depth, colour;
};
std::vector<FilePair> ParseRgbdMatch(const std::string& text, const std::string& source);

}  // namespace hdr3d::capture
