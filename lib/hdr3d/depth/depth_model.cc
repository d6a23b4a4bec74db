#include "hdr3d/depth/depth_model.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "hdr3d/core/error.h"

namespace hdr3d {

DepthModel DepthModel::KinectDisparity() { return DepthModel{}; }

DepthModel DepthModel::MetricMillimetres() {
  DepthModel m;
  m.encoding = Encoding::kMetric;
  m.certainty_model = CertaintyModel::kInverseVariance;
  m.units_per_metre = 1000;
  m.invalid_code = 0;
  m.r_min_m = 0.3;
  m.r_max_m = 10.0;
  return m;
}

DepthModel DepthModel::MetricTum() {
  DepthModel m = MetricMillimetres();
  m.units_per_metre = 5000;
  return m;
}

DepthModel DepthModel::NyuDisparity() {
  DepthModel m;  // disparity, certainty eq. 7, invalid 2047
  m.alpha = -1.0 / 351.3;
  m.beta = 1092.5 / 351.3;
  m.r_min_m = 0.3;
  m.r_max_m = 10.0;
  return m;
}

DepthModel DepthModel::Preset(const std::string& name, const std::string& option) {
  if (name == "kinect") return KinectDisparity();
  if (name == "mm") return MetricMillimetres();
  if (name == "tum") return MetricTum();
  if (name == "nyu") return NyuDisparity();
  throw InputError(option, "unknown depth preset '" + name + "' (expected kinect, mm, tum, nyu)");
}

float DepthModel::DistanceM(uint32_t raw) const {
  if (raw == invalid_code) return 0.0f;
  double r;
  if (encoding == Encoding::kDisparity) {
    const double denominator = alpha * raw + beta;
    if (!(denominator > 0)) return 0.0f;  // at or past the pole d = -beta / alpha
    r = 1.0 / denominator;
  } else {
    r = raw / units_per_metre;
  }
  if (r < r_min_m || r > r_max_m) return 0.0f;
  return static_cast<float>(r);
}

double DepthModel::SigmaAt1mM(double disparity_sigma_codes) const {
  return encoding == Encoding::kDisparity ? disparity_sigma_codes * std::abs(alpha) : sigma_at_1m_m;
}

double DepthModel::SigmaFromCertaintyM(double certainty, double disparity_sigma_codes) const {
  if (!(certainty > 0)) return std::numeric_limits<double>::infinity();
  if (certainty_model == CertaintyModel::kPaper) return disparity_sigma_codes / certainty;
  return 1 / std::sqrt(certainty);
}

double DepthModel::CertaintyFromSigma(double sigma_m, double disparity_sigma_codes) const {
  return certainty_model == CertaintyModel::kPaper ? disparity_sigma_codes / sigma_m
                                                   : 1 / (sigma_m * sigma_m);
}

float DepthModel::Certainty(float r_m) const {
  if (!(r_m >= r_min_m && r_m <= r_max_m)) return 0.0f;
  const double r2 = static_cast<double>(r_m) * r_m;
  if (certainty_model == CertaintyModel::kPaper) return static_cast<float>(-1.0 / (alpha * r2));
  const double sigma = sigma_at_1m_m * r2;
  return static_cast<float>(1.0 / (sigma * sigma));
}

std::string DepthModel::Describe() const {
  std::ostringstream s;
  s.precision(12);
  s << ToString(encoding);
  if (encoding == Encoding::kDisparity) {
    s << " alpha=" << alpha << " beta=" << beta;
  } else {
    s << " units_per_metre=" << units_per_metre;
  }
  s << " invalid=" << invalid_code << " r=[" << r_min_m << "," << r_max_m << "]m"
    << " certainty=" << ToString(certainty_model);
  if (certainty_model == CertaintyModel::kInverseVariance) s << " sigma_at_1m=" << sigma_at_1m_m;
  return s.str();
}

void DepthModel::Validate(const std::string& source) const {
  auto finite = [&](double v, const char* field) {
    if (!std::isfinite(v)) throw InputError(source, field, "must be a finite number");
  };
  finite(r_min_m, "r_min_m");
  finite(r_max_m, "r_max_m");
  if (r_min_m < 0) throw InputError(source, "r_min_m", "must be >= 0");
  if (invalid_code > 65535) throw InputError(source, "invalid_code", "must be 0..65535");
  if (!(r_min_m < r_max_m)) throw InputError(source, "r_max_m", "must be greater than r_min_m");
  if (encoding == Encoding::kDisparity) {
    finite(alpha, "alpha");
    finite(beta, "beta");
    if (alpha == 0) throw InputError(source, "alpha", "must not be 0");
  } else {
    finite(units_per_metre, "units_per_metre");
    if (!(units_per_metre > 0)) throw InputError(source, "units_per_metre", "must be > 0");
  }
  if (certainty_model == CertaintyModel::kPaper) {
    if (encoding != Encoding::kDisparity) {
      throw InputError(source, "certainty",
                       "the paper's certainty (eq. 7) needs a disparity model; use "
                       "inverse_variance for metric depth");
    }
    if (!(alpha < 0)) {
      throw InputError(source, "alpha", "must be < 0 for the paper's certainty -1/(alpha r^2)");
    }
  } else {
    finite(sigma_at_1m_m, "sigma_at_1m_m");
    if (!(sigma_at_1m_m > 0)) throw InputError(source, "sigma_at_1m_m", "must be > 0");
  }
}

const char* ToString(DepthModel::Encoding encoding) {
  return encoding == DepthModel::Encoding::kDisparity ? "disparity" : "metric";
}

const char* ToString(DepthModel::CertaintyModel model) {
  return model == DepthModel::CertaintyModel::kPaper ? "paper" : "inverse_variance";
}

}  // namespace hdr3d
