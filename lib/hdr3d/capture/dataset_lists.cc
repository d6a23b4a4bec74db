#include "hdr3d/capture/dataset_lists.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "hdr3d/core/error.h"
#include "hdr3d/core/text_fields.h"
#include "hdr3d/core/time_association.h"

namespace hdr3d::capture {

std::vector<StampedFile> ParseTumFileList(const std::string& text, const std::string& source) {
  std::vector<StampedFile> out;
  for (const auto& [n, f] : SplitFieldLines(text)) {
    char* end = nullptr;
    const double t = std::strtod(f[0].c_str(), &end);
    if (f.size() != 2 || end != f[0].c_str() + f[0].size() || !std::isfinite(t)) {
      throw InputError(source, "line " + std::to_string(n) + ": expected 'timestamp filename'");
    }
    out.push_back({t, f[1]});
  }
  if (out.empty()) throw InputError(source, "lists no files");
  return out;
}

std::vector<Association> AssociateByTimestamp(const std::vector<StampedFile>& a,
                                              const std::vector<StampedFile>& b,
                                              double max_difference_s) {
  std::vector<double> ta, tb;
  for (const StampedFile& f : a) ta.push_back(f.timestamp_s);
  for (const StampedFile& f : b) tb.push_back(f.timestamp_s);
  std::vector<Association> out;
  for (const TimePair& p : AssociateTimes(ta, tb, max_difference_s)) {
    out.push_back({p.a, p.b, p.difference_s});
  }
  return out;
}

std::vector<FilePair> ParseRgbdMatch(const std::string& text, const std::string& source) {
  std::vector<FilePair> out;
  for (const auto& [n, f] : SplitFieldLines(text)) {
    if (f.size() != 2) {
      throw InputError(source, "line " + std::to_string(n) + ": expected 'depth_file colour_file'");
    }
    out.push_back({f[0], f[1]});
  }
  if (out.empty()) throw InputError(source, "lists no frames");
  return out;
}

namespace {

// The time of "d-1315403270.612296-3850931981.pgm": 1315403270.612296.
double NyuTime(const std::string& name, const std::string& source) {
  const size_t dash = name.find('-', 2);
  const std::string t = name.substr(2, dash == std::string::npos ? 0 : dash - 2);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v)) {
    throw InputError(source, "'" + name + "' is not an NYU raw frame name (d-TIME-N.pgm)");
  }
  return v;
}

}  // namespace

std::vector<NyuFrame> SyncNyuFrames(std::vector<std::string> names, const std::string& source) {
  std::sort(names.begin(), names.end());
  std::vector<std::string> depth, rgb;
  auto ends_with = [](const std::string& s, const char* suffix) {
    const size_t n = std::strlen(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
  };
  for (const std::string& n : names) {
    if (n.rfind("d-", 0) == 0 && ends_with(n, ".pgm")) depth.push_back(n);
    if (n.rfind("r-", 0) == 0 && ends_with(n, ".ppm")) rgb.push_back(n);
  }
  std::vector<NyuFrame> frames;
  if (rgb.empty()) return frames;
  std::vector<double> rgb_t;
  for (const std::string& r : rgb) rgb_t.push_back(NyuTime(r, source));
  size_t j = 0;
  for (const std::string& d : depth) {
    const double t = NyuTime(d, source);
    double diff = std::abs(t - rgb_t[j]);
    while (j + 1 < rgb.size()) {  // forward while no worse (get_synched_frames.m)
      const double next = std::abs(t - rgb_t[j + 1]);
      if (next > diff) break;
      diff = next;
      ++j;
    }
    frames.push_back({d, rgb[j], t, rgb_t[j]});
  }
  return frames;
}

}  // namespace hdr3d::capture
