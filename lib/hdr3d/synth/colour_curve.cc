#include "hdr3d/synth/colour_curve.h"

#include <algorithm>
#include <cmath>

#include "hdr3d/core/error.h"

namespace hdr3d::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kEmorMu = 30;

double SigmoidG(double a, double b, double c, double x) {
  if (!(x > 0)) return 0;
  const double s = std::exp(b) * std::pow(x, a);
  return std::pow(s / (1 + s), c);
}

double EmorF0(double x) { return std::log1p(kEmorMu * x) / std::log1p(kEmorMu); }
double EmorF0Slope(double x) { return kEmorMu / ((1 + kEmorMu * x) * std::log1p(kEmorMu)); }

}  // namespace

double ColourCurve::Apply(int ch, double x) const {
  x = std::clamp(x, 0.0, 1.0);
  switch (model) {
    case Model::kGamma:
      return std::pow(x, 1 / gamma[ch]);
    case Model::kSigmoid:
      return SigmoidG(a[ch], b[ch], c[ch], x) / SigmoidG(a[ch], b[ch], c[ch], 1.0);
    case Model::kEmor: {
      double v = EmorF0(x);
      const double h[3] = {h1[ch], h2[ch], h3[ch]};
      for (int k = 1; k <= 3; ++k) v += h[k - 1] * std::sin(k * kPi * x) / (k * kPi);
      return std::clamp(v, 0.0, 1.0);
    }
  }
  return x;
}

double ColourCurve::Invert(int ch, double v) const {
  v = std::clamp(v, 0.0, 1.0);
  if (v <= 0) return 0;
  if (v >= 1) return 1;
  if (model == Model::kGamma) return std::pow(v, gamma[ch]);
  double lo = 0, hi = 1;
  for (int i = 0; i < 200 && hi - lo > 0; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (Apply(ch, mid) < v ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double ColourCurve::LogSlope(int ch, double x) const {
  if (!(x > 0)) return 0;
  x = std::min(x, 1.0);
  switch (model) {
    case Model::kGamma:
      return std::pow(x, 1 / gamma[ch]) / gamma[ch];
    case Model::kSigmoid: {
      // d ln g / d ln x = a c / (1 + s); f = g / g(1).
      const double s = std::exp(b[ch]) * std::pow(x, a[ch]);
      return Apply(ch, x) * a[ch] * c[ch] / (1 + s);
    }
    case Model::kEmor: {
      double slope = EmorF0Slope(x);
      const double h[3] = {h1[ch], h2[ch], h3[ch]};
      for (int k = 1; k <= 3; ++k) slope += h[k - 1] * std::cos(k * kPi * x);
      return x * slope;
    }
  }
  return x;
}

void ColourCurve::Validate(const std::string& source, const std::string& field) const {
  auto positive = [&](const Eigen::Vector3d& v, const char* name) {
    if (!v.allFinite() || !(v.minCoeff() > 0)) {
      throw InputError(source, field + "." + name, "must be finite and > 0 in every channel");
    }
  };
  switch (model) {
    case Model::kGamma:
      positive(gamma, "gamma");
      break;
    case Model::kSigmoid:
      positive(a, "a");
      positive(c, "c");
      if (!b.allFinite() || b.cwiseAbs().maxCoeff() > 20) {
        throw InputError(source, field + ".b", "must be finite, |b| <= 20");
      }
      break;
    case Model::kEmor:
      if (!h1.allFinite() || !h2.allFinite() || !h3.allFinite()) {
        throw InputError(source, field, "h1, h2, h3 must be finite");
      }
      for (int ch = 0; ch < 3; ++ch) {
        const double h[3] = {h1[ch], h2[ch], h3[ch]};
        for (int i = 0; i <= 1000; ++i) {
          const double x = i / 1000.0;
          double slope = EmorF0Slope(x);
          for (int k = 1; k <= 3; ++k) slope += h[k - 1] * std::cos(k * kPi * x);
          if (!(slope > 0)) {
            throw InputError(source, field,
                             "the EMoR-like curve of channel " + std::to_string(ch) +
                                 " is not increasing at x = " + std::to_string(x) +
                                 " (make |h1| + |h2| + |h3| smaller)");
          }
        }
      }
      break;
  }
}

const char* ToString(ColourCurve::Model model) {
  switch (model) {
    case ColourCurve::Model::kGamma:
      return "gamma";
    case ColourCurve::Model::kSigmoid:
      return "sigmoid";
    case ColourCurve::Model::kEmor:
      return "emor";
  }
  return "?";
}

ColourCurve::Model ParseColourCurveModel(const std::string& name, const std::string& source,
                                         const std::string& field) {
  if (name == "gamma") return ColourCurve::Model::kGamma;
  if (name == "sigmoid") return ColourCurve::Model::kSigmoid;
  if (name == "emor") return ColourCurve::Model::kEmor;
  throw InputError(source, field,
                   "unknown colour response model '" + name + "' (known: gamma, sigmoid, emor)");
}

}  // namespace hdr3d::synth
