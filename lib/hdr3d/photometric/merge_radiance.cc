#include "hdr3d/photometric/merge_radiance.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <sstream>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

// The exposure range the merge computes in (32-bit float tables of x / k and k^2 weights);
// only the exposures' ratios matter, so a set outside it can always be scaled into it.
constexpr double kMinExposure = 1e-12, kMaxExposure = 1e12;

void CheckExposure(const std::vector<double>& exposures, size_t i) {
  const double k = exposures[i];
  if (!std::isfinite(k) || !(k > 0)) {
    throw InputError("exposures", "exposure " + std::to_string(i) + " must be finite and > 0");
  }
  if (k < kMinExposure || k > kMaxExposure) {
    std::ostringstream s;
    s << "exposure " << i << " (" << k
      << ") is outside [1e-12, 1e12]: the light f^-1(p) / k and the weights k^2 would leave "
         "32-bit float (only the exposures' ratios matter: scale them nearer 1)";
    throw InputError("exposures", s.str());
  }
}

void CheckInputs(const std::vector<cv::Mat>& images, const std::vector<double>& exposures,
                 const Response& response) {
  if (images.empty() || images.size() != exposures.size()) {
    throw InputError("images", "need one exposure per image, at least one image");
  }
  const cv::Mat& first = images[0];
  const int channels = first.channels();
  if ((first.depth() != CV_8U && first.depth() != CV_16U) || (channels != 1 && channels != 3)) {
    throw InputError("images", "must be 8- or 16-bit with 1 or 3 channels");
  }
  if (response.channels() != channels) {
    throw InputError("--response", "has " + std::to_string(response.channels()) +
                                       " channel(s), the images " + std::to_string(channels));
  }
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].size() != first.size() || images[i].type() != first.type()) {
      throw InputError("images", "image " + std::to_string(i) + " differs in size or type");
    }
    CheckExposure(exposures, i);
  }
}

// Per image, OpenCV channel and code, everything the merge of one sample needs. Both merge
// methods read these same floats and add them in the same order, which is what makes them
// bit-identical.
struct CodeTables {
  using Weighting = MergeRadianceOptions::Weighting;
  Weighting weighting;
  size_t n = 0;
  int channels = 0, levels = 0;
  // [image * channels + channel][code]:
  //   kCertainty, kHat: w the sample's weight, wq = w q, cert its output certainty share;
  //   kNoiseOptimal: w the first pass's weight k^2 / var(x(p)) (0 when clipped), q = f^-1(p) / k,
  //   rq the variance of x(p) but for shot noise (read + quantisation).
  std::vector<std::vector<float>> w, wq, cert, q, rq;
  std::vector<float> k2, shot_k, rel_k2;  // kNoiseOptimal, per image: k^2, shot k, relative k^2
  size_t darkest = 0, brightest = 0;      // fallback order for fully clipped samples

  CodeTables(const std::vector<double>& exposures, const Response& response, int image_channels,
             const MergeRadianceOptions& options)
      : weighting(options.weighting),
        n(exposures.size()),
        channels(image_channels),
        levels(response.levels()) {
    if (!std::isfinite(options.clip_sigmas) || options.clip_sigmas < 0) {
      throw InputError("merge options", "clip_sigmas", "must be finite and >= 0");
    }
    const double k_max = *std::max_element(exposures.begin(), exposures.end());
    const ResponseNoise noise = response.EffectiveNoise();
    const size_t tables = n * channels;
    w.assign(tables, std::vector<float>(levels));
    if (weighting == Weighting::kNoiseOptimal) {
      q.assign(tables, std::vector<float>(levels));
      rq.assign(tables, std::vector<float>(levels));
      for (double k : exposures) {
        k2.push_back(static_cast<float>(k * k));
        shot_k.push_back(static_cast<float>(noise.shot * k));
        rel_k2.push_back(static_cast<float>(noise.relative * k * k));
      }
    } else {
      wq.assign(tables, std::vector<float>(levels));
      cert.assign(tables, std::vector<float>(levels));
    }
    const int top = levels - 1;
    for (int c = 0; c < channels; ++c) {
      const int rc = response.ChannelForBgrIndex(c);
      const std::vector<float>& inverse = response.inverse[rc];
      const double clip = response.ClipLevel(rc);
      // Read and quantisation variance per code, floored so that no weight is infinite.
      std::vector<double> rest(levels), usable(levels);
      for (int p = 0; p < levels; ++p) {
        const double width = response.CodeWidth(rc, p);
        rest[p] = std::max(noise.read + width * width / 12, 1e-14 * (clip * clip + 1e-30));
        const double x = inverse[p];
        const double sigma = std::sqrt(noise.shot * x + noise.relative * x * x + rest[p]);
        usable[p] = p > 0 && p < top && x + options.clip_sigmas * sigma < clip;
      }
      for (size_t i = 0; i < n; ++i) {
        const size_t t = i * channels + c;
        const double k = exposures[i];
        for (int p = 0; p < levels; ++p) {
          const double x = inverse[p];
          switch (weighting) {
            case Weighting::kNoiseOptimal:
              q[t][p] = static_cast<float>(x / k);
              rq[t][p] = static_cast<float>(rest[p]);
              w[t][p] = usable[p] ? static_cast<float>(
                                        k * k / (noise.shot * x + noise.relative * x * x + rest[p]))
                                  : 0.0f;
              break;
            case Weighting::kCertainty: {
              const double ct = response.certainty[rc][p];
              w[t][p] = static_cast<float>(ct * k * k);
              wq[t][p] = static_cast<float>(ct * k * k * x / k);
              cert[t][p] = static_cast<float>(ct * (k / k_max) * (k / k_max));
              break;
            }
            case Weighting::kHat: {
              const double hat = x > 0 ? std::min(p, top - p) / (0.5 * top) : 0.0;
              w[t][p] = static_cast<float>(hat);
              wq[t][p] = hat > 0 ? static_cast<float>(hat * std::log(x / k)) : 0.0f;
              cert[t][p] = static_cast<float>(hat);
              break;
            }
          }
        }
      }
    }
    darkest = std::min_element(exposures.begin(), exposures.end()) - exposures.begin();
    brightest = std::max_element(exposures.begin(), exposures.end()) - exposures.begin();
  }

  // The light of one channel of one pixel whose sample codes are code(i), i < n; adds its
  // certainty to *certainty. The single definition of the merge (both methods call it).
  // present(i) false: sample i takes no part (MergeRadianceMasked).
  template <typename CodeOf, typename Present = bool (*)(size_t)>
  float Light(
      int c, const CodeOf& code, const std::vector<double>& exposures, const Response& response,
      float* certainty, const Present& present = [](size_t) { return true; },
      bool all_present = true) const {
    float sw = 0, swq = 0;
    if (weighting == Weighting::kNoiseOptimal) {
      for (size_t i = 0; i < n; ++i) {
        if (!all_present && !present(i)) continue;
        const size_t t = i * channels + c;
        const int p = code(i);
        sw += w[t][p];
        swq += w[t][p] * q[t][p];
      }
      if (sw > 0) {
        // Second pass: each usable sample's variance at the pooled light q0 (x_i = k_i q0):
        // shot k_i q0 + relative k_i^2 q0^2 + the read and quantisation part of its code.
        const float q0 = swq / sw;
        float sw2 = 0, swq2 = 0;
        for (size_t i = 0; i < n; ++i) {
          if (!all_present && !present(i)) continue;
          const size_t t = i * channels + c;
          const int p = code(i);
          const float wi =
              w[t][p] > 0 ? k2[i] / ((shot_k[i] + rel_k2[i] * q0) * q0 + rq[t][p]) : 0.0f;
          sw2 += wi;
          swq2 += wi * q[t][p];
        }
        *certainty += sw2;
        return swq2 / sw2;
      }
    } else {
      float sc = 0;
      for (size_t i = 0; i < n; ++i) {
        if (!all_present && !present(i)) continue;
        const size_t t = i * channels + c;
        const int p = code(i);
        sw += w[t][p];
        swq += wq[t][p];
        sc += cert[t][p];
      }
      *certainty += sc;
      if (sw > 0) return weighting == Weighting::kHat ? std::exp(swq / sw) : swq / sw;
    }
    // Clipped everywhere: a bound from the exposure nearest to unclipped.
    size_t i = code(darkest) >= levels / 2 ? darkest : brightest;
    if (!all_present) {
      // Of the samples present; none at all: no light, no certainty.
      size_t dark = n, bright = n;
      for (size_t j = 0; j < n; ++j) {
        if (!present(j)) continue;
        if (dark == n || exposures[j] < exposures[dark]) dark = j;
        if (bright == n || exposures[j] > exposures[bright]) bright = j;
      }
      if (dark == n) return 0.0f;
      i = code(dark) >= levels / 2 ? dark : bright;
    }
    return static_cast<float>(response.inverse[response.ChannelForBgrIndex(c)][code(i)] /
                              exposures[i]);
  }
};

RadianceImage MergeGeneral(const std::vector<cv::Mat>& images, const std::vector<double>& exposures,
                           const Response& response, const MergeRadianceOptions& options,
                           const std::vector<cv::Mat1b>* masks = nullptr,
                           size_t* inconsistent = nullptr) {
  const cv::Mat& first = images[0];
  const int channels = first.channels();
  const CodeTables tables(exposures, response, channels, options);
  const size_t n = images.size();
  const int levels = response.levels();
  RadianceImage out;
  out.light.create(first.size(), channels == 3 ? CV_32FC3 : CV_32FC1);
  out.certainty.create(first.size());
  const bool wide = first.depth() == CV_16U;
  if (n == 1 && size_t(levels) <= first.total() && masks == nullptr) {
    // One exposure: Light of every code once, then one lookup per sample (the same floats).
    std::vector<float> light(size_t(channels) * levels), cert(size_t(channels) * levels);
    for (int c = 0; c < channels; ++c) {
      for (int p = 0; p < levels; ++p) {
        float share = 0;
        light[size_t(c) * levels + p] = tables.Light(
            c, [p](size_t) { return p; }, exposures, response, &share);
        cert[size_t(c) * levels + p] = share;
      }
    }
    const int row_values = first.cols * channels;
    for (int y = 0; y < first.rows; ++y) {
      const uint8_t* r8 = first.ptr<uint8_t>(y);
      const uint16_t* r16 = first.ptr<uint16_t>(y);
      float* q = out.light.ptr<float>(y);
      float* oc = out.certainty[y];
      int largest = 0;
      for (int idx = 0; idx < row_values; ++idx) {
        largest = std::max<int>(largest, wide ? r16[idx] : r8[idx]);
      }
      if (largest >= levels) throw InputError("images", "code exceeds the response's bits");
      for (int x = 0; x < first.cols; ++x) {
        float pixel_cert = 0;
        for (int c = 0; c < channels; ++c) {
          const int idx = x * channels + c;
          const size_t at = size_t(c) * levels + (wide ? r16[idx] : r8[idx]);
          q[idx] = light[at];
          pixel_cert += cert[at];
        }
        oc[x] = pixel_cert / channels;
      }
    }
    return out;
  }
  const bool check = masks != nullptr && options.reference_consistency_sigmas > 0 &&
                     options.weighting == MergeRadianceOptions::Weighting::kNoiseOptimal && n <= 64;
  const float s2 = static_cast<float>(options.reference_consistency_sigmas *
                                      options.reference_consistency_sigmas);
  size_t dropped = 0;
  std::vector<const uint8_t*> rows8(n), mask_rows(n, nullptr);
  std::vector<const uint16_t*> rows16(n);
  for (int y = 0; y < first.rows; ++y) {
    for (size_t i = 0; i < n; ++i) {
      rows8[i] = images[i].ptr<uint8_t>(y);
      rows16[i] = images[i].ptr<uint16_t>(y);
      if (masks != nullptr && !(*masks)[i].empty()) mask_rows[i] = (*masks)[i][y];
    }
    float* q = out.light.ptr<float>(y);
    float* oc = out.certainty[y];
    for (int x = 0; x < first.cols; ++x) {
      float pixel_cert = 0;
      bool all_present = true;
      for (size_t i = 0; i < n; ++i) all_present &= mask_rows[i] == nullptr || mask_rows[i][x] != 0;
      const auto present = [&](size_t i) {
        return mask_rows[i] == nullptr || mask_rows[i][x] != 0;
      };
      for (int c = 0; c < channels; ++c) {
        const int idx = x * channels + c;
        const auto code = [&](size_t i) -> int { return wide ? rows16[i][idx] : rows8[i][idx]; };
        for (size_t i = 0; i < n; ++i) {
          if (code(i) >= levels) throw InputError("images", "code exceeds the response's bits");
        }
        // The reference test (options.reference_consistency_sigmas): samples that contradict
        // image 0's are dropped.
        uint64_t drop = 0;
        if (check && present(0)) {
          const int p0 = code(0);
          const float w0 = tables.w[c][p0], q0 = tables.q[c][p0];
          const bool bright = w0 == 0 && p0 >= levels / 2;  // image 0 clipped: q0 a lower bound
          for (size_t i = 1; i < n; ++i) {
            if (!present(i)) continue;
            const size_t t = i * channels + c;
            const float wi = tables.w[t][code(i)];
            if (wi == 0) continue;
            const float d = tables.q[t][code(i)] - q0;
            const bool bad =
                w0 > 0 ? d * d > s2 * (1 / wi + 1 / w0) : bright && d * d * wi > s2 && d < 0;
            if (bad) {
              drop |= uint64_t{1} << i;
              ++dropped;
            }
          }
        }
        const auto kept = [&](size_t i) { return present(i) && ((drop >> i) & 1) == 0; };
        q[idx] =
            tables.Light(c, code, exposures, response, &pixel_cert, kept, all_present && drop == 0);
      }
      oc[x] = pixel_cert / channels;
    }
  }
  if (inconsistent != nullptr) *inconsistent = dropped;
  return out;
}

}  // namespace

bool MergeRadianceUsesTable(const std::vector<cv::Mat>& images, const Response& response) {
  if (images.size() != 2 || response.bits > 8) return false;
  const double entries = double(response.levels()) * response.levels();
  return entries <= double(images[0].total());
}

RadianceImage MergeRadiance(const std::vector<cv::Mat>& images,
                            const std::vector<double>& exposures, const Response& response,
                            const MergeRadianceOptions& options) {
  CheckInputs(images, exposures, response);
  const bool table = options.method == MergeRadianceOptions::Method::kComparametricTable ||
                     (options.method == MergeRadianceOptions::Method::kAuto &&
                      MergeRadianceUsesTable(images, response));
  if (!table) return MergeGeneral(images, exposures, response, options);
  if (images.size() != 2) {
    throw InputError("images", "the comparametric table merges exactly two exposures");
  }
  return ComparametricMergeTable(exposures[0], exposures[1], response, options)
      .Merge(images[0], images[1]);
}

RadianceImage MergeRadianceMasked(const std::vector<cv::Mat>& images,
                                  const std::vector<cv::Mat1b>& present,
                                  const std::vector<double>& exposures, const Response& response,
                                  const MergeRadianceOptions& options, size_t* inconsistent) {
  CheckInputs(images, exposures, response);
  if (!(options.reference_consistency_sigmas >= 0) ||
      !std::isfinite(options.reference_consistency_sigmas)) {
    throw InputError("merge options", "reference_consistency_sigmas", "must be finite and >= 0");
  }
  if (images.size() > 64 && options.reference_consistency_sigmas > 0) {
    throw InputError("images", "the reference test takes at most 64 images");
  }
  if (present.size() != images.size()) {
    throw InputError("images", "need one mask per image (an empty one: every pixel present)");
  }
  for (size_t i = 0; i < present.size(); ++i) {
    if (!present[i].empty() && present[i].size() != images[i].size()) {
      throw InputError("images", "mask " + std::to_string(i) + " differs in size from its image");
    }
  }
  if (options.method == MergeRadianceOptions::Method::kComparametricTable) {
    throw InputError("merge options", "method",
                     "the comparametric table merges every sample: no masks");
  }
  return MergeGeneral(images, exposures, response, options, &present, inconsistent);
}

ComparametricMergeTable::ComparametricMergeTable(double exposure_1, double exposure_2,
                                                 const Response& response,
                                                 const MergeRadianceOptions& options) {
  if (response.bits > 10) {
    throw InputError("--response", "the comparametric table takes at most 10 bits, not " +
                                       std::to_string(response.bits));
  }
  const std::vector<double> exposures = {exposure_1, exposure_2};
  for (size_t i = 0; i < 2; ++i) CheckExposure(exposures, i);
  levels_ = response.levels();
  channels_ = response.channels();
  const CodeTables tables(exposures, response, channels_, options);
  entries_.resize(size_t(channels_) * levels_ * levels_);
  for (int c = 0; c < channels_; ++c) {
    for (int p1 = 0; p1 < levels_; ++p1) {
      Entry* row = &entries_[(size_t(c) * levels_ + p1) * levels_];
      for (int p2 = 0; p2 < levels_; ++p2) {
        const auto code = [&](size_t i) { return i == 0 ? p1 : p2; };
        float certainty = 0;
        row[p2].light = tables.Light(c, code, exposures, response, &certainty);
        row[p2].certainty = certainty;
      }
    }
  }
}

RadianceImage ComparametricMergeTable::Merge(const cv::Mat& image_1, const cv::Mat& image_2) const {
  const int channels = image_1.channels();
  if ((image_1.depth() != CV_8U && image_1.depth() != CV_16U) || channels != channels_) {
    throw InputError("images", "must be 8- or 16-bit with " + std::to_string(channels_) +
                                   " channel(s), as the response");
  }
  if (image_2.size() != image_1.size() || image_2.type() != image_1.type()) {
    throw InputError("images", "image 1 differs in size or type");
  }
  RadianceImage out;
  out.light.create(image_1.size(), channels == 3 ? CV_32FC3 : CV_32FC1);
  out.certainty.create(image_1.size());
  const bool wide = image_1.depth() == CV_16U;
  const int levels = levels_;
  const Entry* entries = entries_.data();
  for (int y = 0; y < image_1.rows; ++y) {
    float* q = out.light.ptr<float>(y);
    float* oc = out.certainty[y];
    if (!wide && levels == 256) {  // the common case: 8-bit codes index the table directly
      const uint8_t* a = image_1.ptr<uint8_t>(y);
      const uint8_t* b = image_2.ptr<uint8_t>(y);
      if (channels == 3) {
        const Entry* t0 = entries;
        const Entry* t1 = entries + 256 * 256;
        const Entry* t2 = entries + 2 * 256 * 256;
        for (int x = 0; x < image_1.cols; ++x) {
          const int i = 3 * x;
          const Entry e0 = t0[(a[i] << 8) | b[i]];
          const Entry e1 = t1[(a[i + 1] << 8) | b[i + 1]];
          const Entry e2 = t2[(a[i + 2] << 8) | b[i + 2]];
          q[i] = e0.light;
          q[i + 1] = e1.light;
          q[i + 2] = e2.light;
          float pixel_cert = 0;
          pixel_cert += e0.certainty;
          pixel_cert += e1.certainty;
          pixel_cert += e2.certainty;
          oc[x] = pixel_cert / 3;
        }
      } else {
        for (int x = 0; x < image_1.cols; ++x) {
          const Entry e = entries[(a[x] << 8) | b[x]];
          q[x] = e.light;
          float pixel_cert = 0;
          pixel_cert += e.certainty;
          oc[x] = pixel_cert / 1;
        }
      }
      continue;
    }
    const uint8_t* a8 = image_1.ptr<uint8_t>(y);
    const uint8_t* b8 = image_2.ptr<uint8_t>(y);
    const uint16_t* a16 = image_1.ptr<uint16_t>(y);
    const uint16_t* b16 = image_2.ptr<uint16_t>(y);
    for (int x = 0; x < image_1.cols; ++x) {
      float pixel_cert = 0;
      for (int c = 0; c < channels; ++c) {
        const int i = x * channels + c;
        const int p1 = wide ? a16[i] : a8[i], p2 = wide ? b16[i] : b8[i];
        if (p1 >= levels || p2 >= levels) {
          throw InputError("images", "code exceeds the response's bits");
        }
        const Entry& e = entries[(size_t(c) * levels + p1) * levels + p2];
        q[i] = e.light;
        pixel_cert += e.certainty;
      }
      oc[x] = pixel_cert / channels;
    }
  }
  return out;
}

}  // namespace hdr3d
