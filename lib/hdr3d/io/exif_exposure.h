#pragma once
// A photo's exposure from its EXIF metadata (JPEG APP1, read with libexif; no file I/O):
// ExposureTime, FNumber and ISOSpeedRatings, and the relative exposures of a Wyckoff set made
// from them (docs/formats.md, "Exposure lists").

#include <optional>
#include <string>
#include <vector>

namespace hdr3d {

struct ExifExposure {
  double exposure_time_s = 0;  // ExposureTime
  double f_number = 0;         // FNumber; 0 = absent
  double iso = 0;              // ISOSpeedRatings; 0 = absent
};

// The EXIF exposure of an image file's bytes, or nullopt when it has no EXIF or no
// ExposureTime. Throws InputError naming `source` for an ExposureTime, FNumber or ISO that is not
// a positive number.
std::optional<ExifExposure> ParseExifExposure(const std::string& bytes, const std::string& source);

// Relative exposures k_i = t_i x (ISO_i / ISO_0) x (N_0 / N_i)^2 (image 0 the reference; the
// time in seconds when ISO and aperture stay fixed). An ISO or FNumber present in some images but
// not in others is an InputError naming that image (`sources`, one per exposure).
std::vector<double> RelativeExposures(const std::vector<ExifExposure>& exif,
                                      const std::vector<std::string>& sources);

}  // namespace hdr3d
