#include "hdr3d/photometric/response_estimation.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <set>

#include "hdr3d/core/error.h"
#include "hdr3d/core/text_fields.h"

namespace hdr3d {
namespace {

// One channel of every image as a plane of codes, masked pixels dropped.
struct Planes {
  int channels = 0;
  size_t pixels = 0;
  // codes[c][j * images + i]: code of kept pixel j in image i, channel c (R G B order); the
  // codes of one pixel are contiguous, as the Robertson step reads them together.
  std::vector<std::vector<uint16_t>> codes;
};

Planes Split(const WyckoffSet& set, int stride) {
  Planes p;
  const cv::Mat& first = set.images[0];
  p.channels = first.channels();
  std::vector<int> keep;
  for (int y = 0; y < first.rows; y += stride) {
    for (int x = 0; x < first.cols; x += stride) {
      if (set.mask.empty() || set.mask(y, x)) keep.push_back(y * first.cols + x);
    }
  }
  p.pixels = keep.size();
  p.codes.assign(p.channels, std::vector<uint16_t>(set.images.size() * p.pixels));
  for (size_t i = 0; i < set.images.size(); ++i) {
    const cv::Mat& im = set.images[i];
    const int n = p.channels;
    for (size_t j = 0; j < keep.size(); ++j) {
      const int idx = keep[j];
      for (int c = 0; c < n; ++c) {
        const int bgr = n == 3 ? 2 - c : 0;
        const uint16_t v = im.depth() == CV_8U ? im.ptr<uint8_t>()[idx * n + bgr]
                                               : im.ptr<uint16_t>()[idx * n + bgr];
        p.codes[c][j * set.images.size() + i] = v;
      }
    }
  }
  return p;
}

}  // namespace

int WyckoffSet::Bits() const {
  if (bits > 0) return bits;
  return images.empty() || images[0].depth() == CV_8U ? 8 : 16;
}

void WyckoffSet::Validate() const {
  if (images.size() < 2) throw InputError("images", "a Wyckoff set needs at least 2 images");
  if (exposures.size() != images.size()) {
    throw InputError("exposures", "need one exposure per image (" + std::to_string(images.size()) +
                                      "), got " + std::to_string(exposures.size()));
  }
  const cv::Mat& first = images[0];
  if (first.empty() || (first.depth() != CV_8U && first.depth() != CV_16U) ||
      (first.channels() != 1 && first.channels() != 3)) {
    throw InputError("images", "must be 8- or 16-bit with 1 or 3 channels");
  }
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].size() != first.size() || images[i].type() != first.type()) {
      throw InputError("images",
                       "image " + std::to_string(i) + " differs in size or type from the first");
    }
    if (!images[i].isContinuous()) throw InputError("images", "must be continuous");
    if (!std::isfinite(exposures[i]) || !(exposures[i] > 0)) {
      throw InputError("exposures", "exposure " + std::to_string(i) + " must be finite and > 0");
    }
  }
  std::set<double> distinct(exposures.begin(), exposures.end());
  if (distinct.size() != exposures.size()) {
    throw InputError("exposures", "two images have the same exposure");
  }
  if (!mask.empty() && mask.size() != first.size()) {
    throw InputError("mask", "size differs from the images");
  }
  const int b = Bits();
  if (b < 1 || b > 16 || (first.depth() == CV_8U && b > 8)) {
    throw InputError("bits", "must be 1..8 for 8-bit images, 1..16 for 16-bit images");
  }
  for (size_t i = 0; i < images.size(); ++i) {
    double hi;
    cv::minMaxLoc(images[i].reshape(1), nullptr, &hi);
    if (hi >= (1 << b)) {
      throw InputError("images", "image " + std::to_string(i) + " has code " +
                                     std::to_string(int(hi)) + " >= 2^bits (" +
                                     std::to_string(1 << b) + ")");
    }
  }
}

void FinishResponse(const std::vector<std::vector<double>>& counts, Response* response,
                    std::vector<std::vector<int>>* unobserved) {
  const int levels = response->levels();
  unobserved->assign(response->channels(), {});
  response->certainty.assign(response->channels(), std::vector<float>(levels, 0.0f));
  for (int c = 0; c < response->channels(); ++c) {
    std::vector<double> f(response->inverse[c].begin(), response->inverse[c].end());
    std::vector<double> w(levels);
    std::vector<int> seen;
    for (int p = 0; p < levels; ++p) {
      w[p] = counts[c][p];
      const bool observed = w[p] > 0 && std::isfinite(f[p]);
      if (!observed) (*unobserved)[c].push_back(p);
      // The clipped end codes carry no value of their own: never interpolate from them.
      if (observed && p > 0 && p < levels - 1) seen.push_back(p);
    }
    if (seen.empty()) {
      throw InputError("images", "channel " + std::to_string(c) + " shows only clipped codes");
    }
    // Interpolate the gaps, hold the ends.
    for (int p = 1; p < levels - 1; ++p) {
      if (w[p] > 0 && std::isfinite(f[p])) continue;
      auto hi = std::lower_bound(seen.begin(), seen.end(), p);
      if (hi == seen.begin()) {
        f[p] = f[*hi];
      } else if (hi == seen.end()) {
        f[p] = f[seen.back()];
      } else {
        const int a = *(hi - 1), b = *hi;
        f[p] = f[a] + (f[b] - f[a]) * (p - a) / double(b - a);
      }
      w[p] = 1e-6;  // barely counts in the monotonic fit
    }
    // Codes 0 and top are clipped: their "value" is the mean light of everything at or beyond
    // the clip, which must not pull the curve. Fit without them, then clamp them to it.
    const double raw_bottom = std::isfinite(f[0]) && counts[c][0] > 0 ? f[0] : 0.0;
    const double raw_top =
        std::isfinite(f[levels - 1]) && counts[c][levels - 1] > 0 ? f[levels - 1] : 0.0;
    f[0] = f[1];
    f[levels - 1] = f[levels - 2];
    w[0] = w[levels - 1] = 1e-9;
    // Pool adjacent violators: the weighted least-squares non-decreasing fit.
    MakeNonDecreasing(&f, w);
    for (double& v : f) v = std::max(0.0, v);
    if (levels > 2) {
      f[0] = std::clamp(raw_bottom, 0.0, f[1]);
      f[levels - 1] = std::max(raw_top, f[levels - 2]);
    }
    for (int q = 0; q < levels; ++q) response->inverse[c][q] = static_cast<float>(f[q]);
    // Certainty: dp / d(ln f^-1), from a central difference over a few codes.
    response->certainty[c] = LogSlopeCertainty(f);
  }
}

ResponseEstimate EstimateResponseRobertson(const WyckoffSet& set, const RobertsonOptions& options) {
  set.Validate();
  const int bits = set.Bits();
  const int levels = 1 << bits;
  if (options.sample_stride < 1) throw InputError("--sample-stride", "must be >= 1");
  const Planes planes = Split(set, options.sample_stride);
  const size_t n_images = set.images.size();
  const size_t n = planes.pixels;
  if (n == 0) throw InputError("mask", "masks every pixel");

  // OpenCV's RobertsonWeights, generalised to `levels` codes.
  std::vector<float> weight(levels);
  {
    const float q = (levels - 1) / 4.0f;
    const float e4 = std::exp(4.f);
    const float scale = e4 / (e4 - 1.f), shift = 1 / (1.f - e4);
    for (int i = 0; i < levels; ++i) {
      const float v = i / q - 2.0f;
      weight[i] = scale * std::exp(-v * v) + shift;
    }
  }
  std::vector<float> t(n_images);
  for (size_t i = 0; i < n_images; ++i) t[i] = static_cast<float>(set.exposures[i]);

  ResponseEstimate estimate;
  Response& response = estimate.response;
  response.bits = bits;
  response.method = "robertson";
  response.inverse.assign(planes.channels, std::vector<float>(levels));
  std::vector<std::vector<double>> counts(planes.channels, std::vector<double>(levels, 0.0));

  // Four partial sums (by image index) so that repeated codes do not serialise the scatter.
  std::vector<float> sum(4 * static_cast<size_t>(levels));
  std::vector<float> twf(n_images * levels), tw2(n_images * levels);
  for (int c = 0; c < planes.channels; ++c) {
    const std::vector<uint16_t>& codes = planes.codes[c];
    for (uint16_t z : codes) counts[c][z] += 1;
    std::vector<float> f(levels);
    for (int i = 0; i < levels; ++i) f[i] = i / (levels / 2.0f);  // OpenCV's linear start
    int iteration = 0;
    double change = 0;
    for (; iteration < options.max_iterations; ++iteration) {
      // Per image and code: t_i w(z) f(z) and t_i^2 w(z), so that one pixel's radiance
      // (OpenCV's MergeRobertson: sum_i t_i w f / sum_i t_i^2 w) is two lookups per image.
      for (size_t i = 0; i < n_images; ++i) {
        for (int z = 0; z < levels; ++z) {
          twf[i * levels + z] = t[i] * weight[z] * f[z];
          tw2[i * levels + z] = t[i] * t[i] * weight[z];
        }
      }
      std::fill(sum.begin(), sum.end(), 0.0f);
      for (size_t j = 0; j < n; ++j) {
        const uint16_t* z = &codes[j * n_images];
        float num = 0, den = 0;
        for (size_t i = 0; i < n_images; ++i) {
          num += twf[i * levels + z[i]];
          den += tw2[i * levels + z[i]];
        }
        const float radiance = num / (den + static_cast<float>(DBL_EPSILON));
        for (size_t i = 0; i < n_images; ++i) sum[(i & 3) * levels + z[i]] += t[i] * radiance;
      }
      std::vector<float> next(levels, 0.0f);
      for (int p = 0; p < levels; ++p) {
        const double total =
            double(sum[p]) + sum[levels + p] + sum[2 * levels + p] + sum[3 * levels + p];
        next[p] = counts[c][p] > 0 ? static_cast<float>(total / counts[c][p]) : 0.0f;
      }
      const float middle = next[levels / 2];
      if (!(middle > 0)) {
        throw InputError("images", "the middle code is never observed in channel " +
                                       std::to_string(c) + ": cannot normalise the response");
      }
      change = 0;
      for (int p = 0; p < levels; ++p) {
        next[p] /= middle;
        change += std::abs(next[p] - f[p]);
      }
      f.swap(next);
      if (change < options.threshold) {
        ++iteration;
        break;
      }
    }
    response.inverse[c] = f;
    estimate.iterations = std::max(estimate.iterations, iteration);
    estimate.final_change = std::max(estimate.final_change, change);
    if (!(change < options.threshold)) estimate.converged = false;
  }
  estimate.raw_inverse = response.inverse;
  FinishResponse(counts, &response, &estimate.unobserved);
  estimate.clip_measured = NormaliseAtClip(&response, &set);
  RecordObservedCodes(counts, &estimate);
  return estimate;
}

}  // namespace hdr3d

#include <opencv2/imgproc.hpp>
#include <sstream>

#include "hdr3d/photometric/plot_axes.h"

namespace hdr3d {

cv::Mat DrawResponse(const Response& response) {
  const int w = 720, h = 440;
  const cv::Rect area(84, 34, w - 84 - 84, h - 34 - 60);  // room for the axes on every side
  cv::Mat picture(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[3] = {{40, 40, 220}, {40, 160, 40}, {220, 60, 40}};  // R G B in BGR
  double lo = 1e30, hi = 0;
  for (const auto& ch : response.inverse) {
    for (float v : ch) {
      if (v > 0) {
        lo = std::min<double>(lo, v);
        hi = std::max<double>(hi, v);
      }
    }
  }
  if (!(hi > lo)) hi = lo * 10 + 1e-9;
  const double llo = std::log10(lo), lhi = std::log10(hi);
  const int levels = response.levels();
  const int right = area.x + area.width - 1, bottom = area.y + area.height - 1;
  auto x_of = [&](int p) { return area.x + (right - area.x) * p / double(levels - 1); };
  for (int c = 0; c < response.channels(); ++c) {
    const cv::Scalar colour = response.channels() == 3 ? colours[c] : cv::Scalar(0, 0, 0);
    cv::Point prev(-1, -1), prev_c(-1, -1);
    for (int p = 0; p < levels; p += std::max(1, levels / 512)) {
      const double v = response.inverse[c][p];
      const int x = static_cast<int>(x_of(p));
      if (v > 0) {
        const int y =
            static_cast<int>(bottom - (bottom - area.y) * (std::log10(v) - llo) / (lhi - llo));
        if (prev.x >= 0) cv::line(picture, prev, {x, y}, colour, 2, cv::LINE_AA);
        prev = {x, y};
      }
      const int yc = static_cast<int>(bottom - (bottom - area.y) * response.certainty[c][p]);
      if (prev_c.x >= 0 && (p / 8) % 2 == 0) cv::line(picture, prev_c, {x, yc}, colour, 1);
      prev_c = {x, yc};
    }
  }
  DrawPlotAxes(picture, area, {0, double(levels - 1), false, "code (pixel value)"},
               {lo, hi, true, "f^-1: light q = f^-1(p), log scale (solid)"},
               {0, 1, false, "certainty (dashed)"});
  std::ostringstream title;
  title << "camera response: inverse f^-1 per channel"
        << (response.channels() == 3 ? " (R G B)" : "") << ", " << levels << " codes";
  cv::putText(picture, title.str(), {area.x, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1,
              cv::LINE_AA);
  return picture;
}

namespace {

// A decimal number or a fraction "1/32"; NAN when the token is neither.
double ParseNumberOrFraction(const std::string& token) {
  const size_t slash = token.find('/');
  char* end = nullptr;
  if (slash == std::string::npos) {
    const double value = std::strtod(token.c_str(), &end);
    return end == token.c_str() + token.size() && !token.empty() ? value : NAN;
  }
  const std::string a = token.substr(0, slash), b = token.substr(slash + 1);
  char* ea = nullptr;
  char* eb = nullptr;
  const double num = std::strtod(a.c_str(), &ea), den = std::strtod(b.c_str(), &eb);
  return (!a.empty() && !b.empty() && ea == a.c_str() + a.size() && eb == b.c_str() + b.size() &&
          den != 0)
             ? num / den
             : NAN;
}

}  // namespace

std::vector<ExposureEntry> ParseExposureEntries(const std::string& text,
                                                const std::string& source) {
  std::vector<ExposureEntry> out;
  int number = 0;
  double first_f_number = 0;
  auto fail = [&](const std::string& what) {
    throw InputError(source, "line " + std::to_string(number) + ": " + what);
  };
  for (const FieldLine& line : SplitFieldLines(text)) {
    number = line.number;
    const std::vector<std::string>& tokens = line.fields;
    ExposureEntry entry;
    size_t value_at = 0;
    if (tokens.size() == 1) {
      value_at = 0;
    } else if (tokens.size() == 2 || tokens.size() == 6) {
      entry.image = tokens[0];
      value_at = 1;
    } else {
      fail(
          "expected EXPOSURE, IMAGE EXPOSURE or Debevec's IMAGE exposure 1/shutter f/stop "
          "gain(db) ND_filters; found " +
          std::to_string(tokens.size()) + " fields");
    }
    const std::string& token = tokens[value_at];
    double value = ParseNumberOrFraction(token);
    if (!std::isfinite(value) || !(value > 0)) fail("'" + token + "' is not an exposure > 0");
    if (tokens.size() == 6) {
      const double f_number = ParseNumberOrFraction(tokens[3]);
      const double gain_db = ParseNumberOrFraction(tokens[4]);
      const double nd = ParseNumberOrFraction(tokens[5]);
      if (!std::isfinite(f_number) || !(f_number > 0))
        fail("f/stop '" + tokens[3] + "' is not > 0");
      if (!std::isfinite(gain_db) || std::abs(gain_db) > 60) {
        fail("gain '" + tokens[4] + "' is not a gain in dB (|gain| <= 60)");
      }
      if (nd != 0) {
        fail("ND_filters '" + tokens[5] +
             "': the layout does not say what a filter passes; give the exposures k instead");
      }
      if (first_f_number == 0) first_f_number = f_number;
      value *=
          (first_f_number / f_number) * (first_f_number / f_number) * std::pow(10.0, gain_db / 20);
    }
    if (!out.empty() && out.front().image.empty() != entry.image.empty()) {
      fail("every line names its image or none does");
    }
    entry.exposure = value;
    out.push_back(entry);
  }
  if (out.empty()) throw InputError(source, "lists no exposures");
  return out;
}

std::vector<double> ParseExposureList(const std::string& text, const std::string& source) {
  std::vector<double> out;
  for (const ExposureEntry& e : ParseExposureEntries(text, source)) {
    if (!e.image.empty()) {
      throw InputError(source, "names images ('" + e.image + "'): give a value per line");
    }
    out.push_back(e.exposure);
  }
  return out;
}

}  // namespace hdr3d

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

namespace hdr3d {

ResponseEstimate EstimateResponseDebevec(const WyckoffSet& set, const DebevecOptions& options) {
  set.Validate();
  const int bits = set.Bits();
  const int levels = 1 << bits;
  const int n_images = static_cast<int>(set.images.size());
  const cv::Mat& first = set.images[0];
  // Sample pixels on a regular grid, skipping masked ones.
  const int wanted = std::max(options.samples, 2 * levels / std::max(1, n_images - 1));
  const double step = std::sqrt(double(first.rows) * first.cols / wanted);
  std::vector<int> samples;
  for (double y = step / 2; y < first.rows; y += step) {
    for (double x = step / 2; x < first.cols; x += step) {
      const int yi = static_cast<int>(y), xi = static_cast<int>(x);
      if (set.mask.empty() || set.mask(yi, xi)) samples.push_back(yi * first.cols + xi);
    }
  }
  if (samples.size() < 2) throw InputError("mask", "too few unmasked pixels to sample");
  const int n = static_cast<int>(samples.size());
  auto weight = [&](int z) { return z < levels / 2 ? z + 1.0 : double(levels - z); };

  ResponseEstimate estimate;
  Response& response = estimate.response;
  response.bits = bits;
  response.method = "debevec";
  const int channels = first.channels();
  response.inverse.assign(channels, std::vector<float>(levels));
  std::vector<std::vector<double>> counts(channels, std::vector<double>(levels, 0.0));
  for (int c = 0; c < channels; ++c) {
    const int bgr = channels == 3 ? 2 - c : 0;
    // Unknowns: g(0..levels-1), then ln E of each sample.
    std::vector<Eigen::Triplet<double>> triplets;
    std::vector<double> rhs;
    int row = 0;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n_images; ++i) {
        const cv::Mat& im = set.images[i];
        const int z = im.depth() == CV_8U ? im.ptr<uint8_t>()[samples[j] * channels + bgr]
                                          : im.ptr<uint16_t>()[samples[j] * channels + bgr];
        counts[c][z] += 1;
        const double w = weight(z);
        triplets.emplace_back(row, z, w);
        triplets.emplace_back(row, levels + j, -w);
        rhs.push_back(w * std::log(set.exposures[i]));
        ++row;
      }
    }
    triplets.emplace_back(row, levels / 2, 1.0);  // g(middle) = 0
    rhs.push_back(0);
    ++row;
    for (int z = 1; z < levels - 1; ++z) {
      const double w = options.lambda * weight(z);
      triplets.emplace_back(row, z - 1, w);
      triplets.emplace_back(row, z, -2 * w);
      triplets.emplace_back(row, z + 1, w);
      rhs.push_back(0);
      ++row;
    }
    Eigen::SparseMatrix<double> a(row, levels + n);
    a.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::Map<const Eigen::VectorXd> b(rhs.data(), row);
    const Eigen::SparseMatrix<double> ata = a.transpose() * a;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(ata);
    if (solver.info() != Eigen::Success) {
      throw RuntimeError("debevec",
                         "the least-squares system is singular for channel " + std::to_string(c));
    }
    const Eigen::VectorXd x = solver.solve(a.transpose() * b);
    for (int z = 0; z < levels; ++z) response.inverse[c][z] = static_cast<float>(std::exp(x[z]));
  }
  estimate.raw_inverse = response.inverse;
  // Codes no sample showed get their value by interpolation in FinishResponse (and are
  // listed), not from the smoothness term alone.
  FinishResponse(counts, &response, &estimate.unobserved);
  estimate.clip_measured = NormaliseAtClip(&response, &set);
  RecordObservedCodes(counts, &estimate);
  return estimate;
}

ResponseEstimate RefineExposuresRobertson(const WyckoffSet& set, const RobertsonOptions& options,
                                          int rounds, std::vector<double>* exposures) {
  set.Validate();
  WyckoffSet current = set;
  const double span = std::log(*std::max_element(set.exposures.begin(), set.exposures.end()) /
                               *std::min_element(set.exposures.begin(), set.exposures.end()));
  ResponseEstimate estimate;
  for (int round = 0; round < rounds; ++round) {
    estimate = EstimateResponseRobertson(current, options);
    const Response& r = estimate.response;
    // Radiance per pixel with the current exposures, then each image's exposure.
    const cv::Mat& first = current.images[0];
    const int channels = first.channels();
    const int stride = options.sample_stride;
    std::vector<double> num(current.images.size(), 0.0), den(current.images.size(), 0.0);
    const int levels = r.levels();
    const float q = (levels - 1) / 4.0f, e4 = std::exp(4.f);
    auto w_of = [&](int z) {
      const float v = z / q - 2.0f;
      return (e4 / (e4 - 1.f)) * std::exp(-v * v) + 1 / (1.f - e4);
    };
    for (int y = 0; y < first.rows; y += stride) {
      for (int x = 0; x < first.cols; x += stride) {
        if (!current.mask.empty() && !current.mask(y, x)) continue;
        for (int c = 0; c < channels; ++c) {
          const int bgr = channels == 3 ? 2 - c : 0;
          double en = 0, ed = 0;
          std::vector<int> z(current.images.size());
          for (size_t i = 0; i < current.images.size(); ++i) {
            const cv::Mat& im = current.images[i];
            const int idx = (y * first.cols + x) * channels + bgr;
            z[i] = im.depth() == CV_8U ? im.ptr<uint8_t>()[idx] : im.ptr<uint16_t>()[idx];
            const double w = w_of(z[i]), t = current.exposures[i];
            en += t * w * r.inverse[c][z[i]];
            ed += t * t * w;
          }
          if (!(ed > 0)) continue;
          const double e = en / ed;
          for (size_t i = 0; i < current.images.size(); ++i) {
            const double w = w_of(z[i]);
            num[i] += w * r.inverse[c][z[i]] * e;
            den[i] += w * e * e;
          }
        }
      }
    }
    std::vector<double> next(current.images.size());
    for (size_t i = 0; i < next.size(); ++i) {
      next[i] = den[i] > 0 ? num[i] / den[i] : current.exposures[i];
    }
    // Hold the first image's exposure and the span (the exponent ambiguity).
    const double lo = *std::min_element(next.begin(), next.end());
    const double hi = *std::max_element(next.begin(), next.end());
    const double s = std::log(hi / lo) > 0 ? span / std::log(hi / lo) : 1.0;
    const double anchor = std::log(next[0]);
    for (size_t i = 0; i < next.size(); ++i) {
      next[i] = set.exposures[0] * std::exp(s * (std::log(next[i]) - anchor));
    }
    current.exposures = next;
  }
  // The response that goes with the final exposures.
  estimate = EstimateResponseRobertson(current, options);
  *exposures = current.exposures;
  return estimate;
}

}  // namespace hdr3d
