#include "hdr3d/io/exif_exposure.h"

#include <libexif/exif-data.h>

#include <cmath>
#include <memory>

#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

// A rational or short tag of the EXIF IFD as a double; nullopt when absent.
std::optional<double> TagValue(ExifData* data, ExifTag tag, const std::string& source,
                               const char* name) {
  ExifEntry* e = exif_content_get_entry(data->ifd[EXIF_IFD_EXIF], tag);
  if (e == nullptr) e = exif_data_get_entry(data, tag);  // some cameras put it in IFD 0
  if (e == nullptr || e->components < 1 || e->data == nullptr) return std::nullopt;
  const ExifByteOrder order = exif_data_get_byte_order(data);
  double v = 0;
  switch (e->format) {
    case EXIF_FORMAT_RATIONAL: {
      if (e->size < 8) return std::nullopt;
      const ExifRational r = exif_get_rational(e->data, order);
      if (r.denominator == 0) throw InputError(source, name, "a rational with denominator 0");
      v = static_cast<double>(r.numerator) / r.denominator;
      break;
    }
    case EXIF_FORMAT_SRATIONAL: {
      if (e->size < 8) return std::nullopt;
      const ExifSRational r = exif_get_srational(e->data, order);
      if (r.denominator == 0) throw InputError(source, name, "a rational with denominator 0");
      v = static_cast<double>(r.numerator) / r.denominator;
      break;
    }
    case EXIF_FORMAT_SHORT:
      if (e->size < 2) return std::nullopt;
      v = exif_get_short(e->data, order);
      break;
    case EXIF_FORMAT_LONG:
      if (e->size < 4) return std::nullopt;
      v = exif_get_long(e->data, order);
      break;
    default:
      throw InputError(source, name, "an EXIF entry of an unexpected type");
  }
  if (!(v > 0) || !std::isfinite(v)) {
    throw InputError(source, name, "is " + std::to_string(v) + ", not a positive number");
  }
  return v;
}

}  // namespace

std::optional<ExifExposure> ParseExifExposure(const std::string& bytes, const std::string& source) {
  if (bytes.size() > (size_t{1} << 31)) return std::nullopt;
  std::unique_ptr<ExifData, decltype(&exif_data_unref)> data(
      exif_data_new_from_data(reinterpret_cast<const unsigned char*>(bytes.data()),
                              static_cast<unsigned int>(bytes.size())),
      &exif_data_unref);
  if (!data) return std::nullopt;
  const auto t = TagValue(data.get(), EXIF_TAG_EXPOSURE_TIME, source, "ExposureTime");
  if (!t) return std::nullopt;
  ExifExposure e;
  e.exposure_time_s = *t;
  e.f_number = TagValue(data.get(), EXIF_TAG_FNUMBER, source, "FNumber").value_or(0);
  e.iso = TagValue(data.get(), EXIF_TAG_ISO_SPEED_RATINGS, source, "ISOSpeedRatings").value_or(0);
  return e;
}

std::vector<double> RelativeExposures(const std::vector<ExifExposure>& exif,
                                      const std::vector<std::string>& sources) {
  std::vector<double> k;
  if (exif.empty()) return k;
  const ExifExposure& ref = exif.front();
  for (size_t i = 0; i < exif.size(); ++i) {
    const ExifExposure& e = exif[i];
    if ((e.iso > 0) != (ref.iso > 0)) {
      throw InputError(sources[i], "ISOSpeedRatings",
                       std::string(e.iso > 0 ? "present" : "absent") + " here but " +
                           (ref.iso > 0 ? "present" : "absent") + " in " + sources.front());
    }
    if ((e.f_number > 0) != (ref.f_number > 0)) {
      throw InputError(sources[i], "FNumber",
                       std::string(e.f_number > 0 ? "present" : "absent") + " here but " +
                           (ref.f_number > 0 ? "present" : "absent") + " in " + sources.front());
    }
    double v = e.exposure_time_s;
    if (e.iso > 0) v *= e.iso / ref.iso;
    if (e.f_number > 0) v *= (ref.f_number / e.f_number) * (ref.f_number / e.f_number);
    k.push_back(v);
  }
  return k;
}

}  // namespace hdr3d
