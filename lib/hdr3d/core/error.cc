#include "hdr3d/core/error.h"

namespace hdr3d {
namespace {

std::string Format(const std::string& source, const std::string& field, const std::string& reason) {
  std::string out;
  if (!source.empty()) out += source + ": ";
  if (!field.empty()) out += "field '" + field + "': ";
  out += reason;
  return out;
}

}  // namespace

Error::Error(Kind kind, std::string source, std::string field, std::string reason)
    : std::runtime_error(Format(source, field, reason)),
      kind_(kind),
      source_(std::move(source)),
      field_(std::move(field)),
      reason_(std::move(reason)) {}

Error Error::WithSource(const std::string& source) const {
  return Error(kind_, source, field_, reason_);
}

}  // namespace hdr3d
