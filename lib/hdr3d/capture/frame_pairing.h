#pragma once
// Pairs the frames of several streams of one device by timestamp (a colour frame with the depth
// and IR frames nearest in time), and summarises timestamp skews. Streams of an OpenNI device
// run free: their frames carry the device clock, but a colour and a depth frame of "the same"
// instant differ by up to half a frame period, and either stream may lose a frame.

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

namespace hdr3d::capture {

// Running statistics of |skew| in microseconds.
struct SkewStats {
  int64_t count = 0;
  double sum_abs_us = 0, sum_sq_us = 0;
  int64_t max_abs_us = 0;

  void Add(int64_t skew_us);
  double mean_abs_us() const { return count ? sum_abs_us / count : 0; }
  double rms_us() const;
};

// Pairs items of stream 0 (the master) with at most one item of every other stream whose
// timestamp is nearest and within `tolerance_us`. Each stream's items must arrive in increasing
// timestamp order; different streams may interleave arbitrarily. An item is resolved once every
// other stream has shown an item later than its timestamp + tolerance, when more than
// `max_pending` master items wait (a stalled stream must not hold the others), or at a flush. A
// master
// item that misses a partner in some stream comes out with that slot empty; items of other
// streams that pair with no master item are counted as unpaired and discarded.
template <typename Item>
class StreamPairer {
 public:
  struct Group {
    Item master;
    std::vector<std::optional<Item>> others;  // one slot per non-master stream
  };

  StreamPairer(int streams, int64_t tolerance_us, size_t max_pending = 8)
      : tolerance_us_(tolerance_us),
        max_pending_(max_pending),
        buffers_(streams),
        unpaired_(streams, 0),
        skew_(streams) {}

  int streams() const { return static_cast<int>(buffers_.size()); }

  void Add(int stream, int64_t timestamp_us, Item item) {
    buffers_[stream].push_back({timestamp_us, std::move(item)});
  }

  // Returns the groups that can be resolved now; with `flush`, every buffered master item.
  std::vector<Group> Poll(bool flush) {
    std::vector<Group> out;
    auto& masters = buffers_[0];
    while (!masters.empty()) {
      const int64_t t = masters.front().timestamp_us;
      bool ready = true;
      if (!flush && masters.size() <= max_pending_) {
        for (size_t s = 1; s < buffers_.size() && ready; ++s) {
          ready = !buffers_[s].empty() && buffers_[s].back().timestamp_us > t + tolerance_us_;
        }
      }
      if (!ready) break;
      Group g{std::move(masters.front().item), {}};
      masters.pop_front();
      for (size_t s = 1; s < buffers_.size(); ++s) {
        auto& b = buffers_[s];
        // Items too old to pair with this or any later master item.
        while (!b.empty() && b.front().timestamp_us < t - tolerance_us_) {
          b.pop_front();
          ++unpaired_[s];
        }
        // The nearest item within the tolerance (stop once they only get farther).
        size_t best = b.size();
        int64_t best_abs = tolerance_us_ + 1;
        for (size_t i = 0; i < b.size(); ++i) {
          const int64_t d = b[i].timestamp_us - t;
          const int64_t a = d < 0 ? -d : d;
          if (d > tolerance_us_) break;
          if (a < best_abs) {
            best_abs = a;
            best = i;
          }
        }
        if (best < b.size()) {
          // Items before the chosen one can no longer pair (later masters are later still).
          for (size_t i = 0; i < best; ++i) {
            b.pop_front();
            ++unpaired_[s];
          }
          skew_[s].Add(b.front().timestamp_us - t);
          g.others.push_back(std::move(b.front().item));
          b.pop_front();
        } else {
          g.others.push_back(std::nullopt);
        }
      }
      out.push_back(std::move(g));
    }
    if (flush) {
      for (size_t s = 1; s < buffers_.size(); ++s) {
        unpaired_[s] += static_cast<int64_t>(buffers_[s].size());
        buffers_[s].clear();
      }
    }
    return out;
  }

  // Master items waiting for their partners.
  size_t pending() const { return buffers_[0].size(); }
  // Items of stream s discarded without a master partner.
  int64_t unpaired(int stream) const { return unpaired_[stream]; }
  // Skew (other - master) of the pairs made with stream s.
  const SkewStats& skew(int stream) const { return skew_[stream]; }

 private:
  struct Entry {
    int64_t timestamp_us;
    Item item;
  };
  int64_t tolerance_us_;
  size_t max_pending_;
  std::vector<std::deque<Entry>> buffers_;
  std::vector<int64_t> unpaired_;
  std::vector<SkewStats> skew_;
};

// Pairs two sorted timestamp lists (e.g. the recorded frames of two devices on a common clock):
// for every element of `a`, the index of the nearest element of `b`, or -1 when none lies within
// `tolerance_us`. Fills `stats` with the skews (b - a) of the pairs.
std::vector<int64_t> NearestPairs(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                  int64_t tolerance_us, SkewStats* stats);

}  // namespace hdr3d::capture
