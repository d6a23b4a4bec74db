#pragma once
// Tonemapping for display: a radiance image (MergeRadiance's, or any float light) to 8 bits.

#include <opencv2/core/mat.hpp>
#include <string>

#include "hdr3d/photometric/radiance_image.h"

namespace hdr3d {

// Display operators for an HDR radiance image; every one is deterministic (the same input gives
// the same bytes whatever the thread count).
struct TonemapOptions {
  enum class Operator {
    // Reinhard's global operator (the default): the log-average luminance maps to `key`,
    // L' = L s / (1 + L s), colour scaled by L'/L, then the sRGB curve.
    kReinhardGlobal,
    // A plain exposure: light scaled so that the log-average luminance maps to `key`, clipped
    // at 1, sRGB curve (what one well-exposed shot would show).
    kLinear,
    // Display value linear in log luminance between the 0.1th and 99.9th percentiles of the
    // positive luminances (0 below, 1 above), colour scaled by value/L; no sRGB curve.
    kLog,
    // OpenCV's photo module, each ending in OpenCV's min-max normalisation and gamma `gamma`:
    // cv::TonemapDrago (Drago et al. 2003, bias 0.85), cv::TonemapMantiuk (Mantiuk et al. 2006,
    // contrast scale 0.7) and cv::TonemapReinhard (Reinhard & Devlin 2005: intensity 0, light
    // adaptation 1, colour adaptation 0). On an image without contrast (a uniform luminance,
    // one pixel) Mantiuk's mapping is the identity: OpenCV's min-max normalisation and gamma
    // alone. A pixel whose every channel is the image's minimum (every pixel of a uniform grey
    // image) is black under all three. OpenCV 4 logs a one-time MatExpr notice through its
    // logger when they run (tools lower OpenCV's log level to errors).
    kDrago,
    kMantiuk,
    kReinhardDevlin,
  };
  Operator op = Operator::kReinhardGlobal;
  double key = 0.18;        // kReinhardGlobal, kLinear
  double gamma = 2.2;       // the OpenCV operators
  double saturation = 1.0;  // kDrago, kMantiuk
};

// Operator names as the tools spell them: reinhard (kReinhardGlobal), linear, log, drago,
// mantiuk, reinhard-devlin. Parse throws InputError naming `source` for any other name.
TonemapOptions::Operator ParseTonemapOperator(const std::string& name, const std::string& source);
const char* ToString(TonemapOptions::Operator op);

// A deterministic global tonemap to 8-bit sRGB for display (Reinhard's global operator): the
// log-average luminance maps to `key`, L' = L s / (1 + L s), colour scaled by L'/L, sRGB curve.
cv::Mat Tonemap(const RadianceImage& radiance, double key = 0.18);

// Any of the operators above, to 8 bits (CV_8UC3 B G R, or CV_8UC1 for grey light).
cv::Mat Tonemap(const RadianceImage& radiance, const TonemapOptions& options);

}  // namespace hdr3d
