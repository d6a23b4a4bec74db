#pragma once
// The colour response curves hdr3d-synth's cameras apply, so that tests see more than one kind of
// camera: a plain gamma, Mann's comparametric sigmoid and an EMoR-like film curve, each with its
// own shape per channel.

#include <Eigen/Core>
#include <string>

namespace hdr3d::synth {

// A response f from the linear sensor value x (fraction of the full well, 0..1; every channel
// saturates at x = 1) to the display value v in [0, 1]; the code is round(v (2^bits - 1)).
// Every model has f(0) = 0, f(1) = 1 and f strictly increasing on [0, 1]. Channels R, G, B.
struct ColourCurve {
  enum class Model {
    kGamma,    // f(x) = x^(1/gamma)
    kSigmoid,  // Mann's comparametric family: f(x) = g(x) / g(1), g(x) = (s / (1 + s))^c,
               // s = e^b x^a (near 0, f grows as x^(a c); b sets the shoulder)
    kEmor,     // EMoR-like (Grossberg & Nayar): a film-like mean curve plus three smooth basis
               // curves, f(x) = f0(x) + sum_k h_k H_k(x), f0(x) = ln(1 + 30 x) / ln 31,
               // H_k(x) = sin(k pi x) / (k pi)
  };
  Model model = Model::kGamma;
  Eigen::Vector3d gamma{2.2, 2.2, 2.2};
  Eigen::Vector3d a{0.9, 0.9, 0.9}, b{1.0, 1.0, 1.0}, c{0.5, 0.5, 0.5};
  Eigen::Vector3d h1{0, 0, 0}, h2{0, 0, 0}, h3{0, 0, 0};

  // f(x) of channel `rgb` (0 = R), x clamped to [0, 1].
  double Apply(int rgb, double x) const;
  // The x in [0, 1] with f(x) = v (v clamped to [0, 1]), to double rounding (bisection).
  double Invert(int rgb, double v) const;
  // x f'(x): how fast the display value grows with ln x (Mann & Picard's certainty shape).
  double LogSlope(int rgb, double x) const;

  // Throws InputError naming `source` and the field for non-finite or non-positive parameters,
  // or an EMoR-like curve that is not increasing everywhere on [0, 1].
  void Validate(const std::string& source, const std::string& field) const;
};

// Model names as scene files spell them: gamma, sigmoid, emor.
const char* ToString(ColourCurve::Model model);
ColourCurve::Model ParseColourCurveModel(const std::string& name, const std::string& source,
                                         const std::string& field);

}  // namespace hdr3d::synth
