#pragma once
// An enum's values by name, for option values given as text: one table {value, "name"} per enum.

#include <cstddef>
#include <string>
#include <utility>

#include "hdr3d/core/error.h"

namespace hdr3d {

// The value named `name` in `table`. Throws InputError(source, "unknown <what> '<name>' (known:
// <every name>)") for any other name.
template <typename Enum, size_t N>
Enum EnumFromName(const std::pair<Enum, const char*> (&table)[N], const std::string& name,
                  const std::string& what, const std::string& source) {
  std::string known;
  for (const auto& [value, text] : table) {
    if (name == text) return value;
    known += std::string(known.empty() ? "" : ", ") + text;
  }
  throw InputError(source, "unknown " + what + " '" + name + "' (known: " + known + ")");
}

}  // namespace hdr3d
