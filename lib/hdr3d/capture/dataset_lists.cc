#include "hdr3d/capture/dataset_lists.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "hdr3d/core/error.h"
#include "hdr3d/core/text_fields.h"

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
  // Candidates by a two-pointer sweep over b sorted by time (both lists are short enough for
  // the window to stay small: 30 Hz streams, a window of a few frames).
  std::vector<size_t> order_b(b.size());
  for (size_t i = 0; i < b.size(); ++i) order_b[i] = i;
  std::stable_sort(order_b.begin(), order_b.end(),
                   [&](size_t x, size_t y) { return b[x].timestamp_s < b[y].timestamp_s; });
  std::vector<Association> candidates;
  for (size_t i = 0; i < a.size(); ++i) {
    const double t = a[i].timestamp_s;
    auto lo = std::lower_bound(order_b.begin(), order_b.end(), t - max_difference_s,
                               [&](size_t j, double v) { return b[j].timestamp_s < v; });
    for (auto it = lo; it != order_b.end() && b[*it].timestamp_s <= t + max_difference_s; ++it) {
      const double difference = std::abs(b[*it].timestamp_s - t);
      if (difference < max_difference_s) candidates.push_back({i, *it, difference});
    }
  }
  std::stable_sort(
      candidates.begin(), candidates.end(),
      [](const Association& x, const Association& y) { return x.difference_s < y.difference_s; });
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<Association> out;
  for (const Association& c : candidates) {
    if (used_a[c.a] || used_b[c.b]) continue;
    used_a[c.a] = used_b[c.b] = true;
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [&](const Association& x, const Association& y) {
    return a[x.a].timestamp_s < a[y.a].timestamp_s ||
           (a[x.a].timestamp_s == a[y.a].timestamp_s && x.a < y.a);
  });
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
