#pragma once
// hdr3d-calibrate's report (docs/calibrate.md): a calibration's results as JSON, each sensor
// with its intrinsics, uncertainties and per-view errors, each extrinsic with its uncertainty.

#include <nlohmann/json.hpp>
#include <vector>

#include "hdr3d/calib/calibration_input.h"
#include "hdr3d/calib/calibration_run.h"

namespace hdr3d::tool {

// A sensor's fit; its views name their frame (frame_of_view) and image (`input`).
nlohmann::json SensorFitJson(const calib::SensorFit& fit, const calib::SensorImages& input,
                             const std::vector<int>& frame_of_view);

// An extrinsic: translation, distance, axis-angle rotation in degrees, sigma, common views (and
// with kPairwise the pair's RMS).
nlohmann::json ExtrinsicFitJson(const calib::ExtrinsicFit& fit, calib::Method method);

// The report's "results": method, mode, RMS, extrinsics, gauge, solver, sensors, outlier views
// and skipped images.
nlohmann::json CalibrationResultsJson(const calib::Calibration& calibration,
                                      const calib::CalibrationInput& input,
                                      const std::vector<calib::SkippedImage>& skipped);

// results.pairwise, the pairwise method beside the joint one: RMS, extrinsics and (capture) the
// sensors without their views or (stereo) the baseline.
nlohmann::json PairwiseComparisonJson(const calib::Calibration& pairwise,
                                      const calib::CalibrationInput& input);

}  // namespace hdr3d::tool
