#include "hdr3d/core/error.h"

#include <cstdint>

namespace hdr3d {
namespace {

// The length of the valid UTF-8 sequence of a printable character at s[at] (1 for printable
// ASCII), or 0 when the byte there must be escaped: a C0 control, DEL, a C1 control (U+0080 to
// U+009F, which some terminals take as escape introducers), or a byte that does not begin a
// valid, shortest-form UTF-8 sequence of a scalar value.
size_t PrintableLength(const std::string& s, size_t at) {
  const auto c = static_cast<unsigned char>(s[at]);
  if (c < 0x20 || c == 0x7F) return 0;
  if (c < 0x80) return 1;
  size_t n = 0;
  uint32_t cp = 0, min = 0;
  if ((c & 0xE0) == 0xC0) {
    n = 2, cp = c & 0x1F, min = 0x80;
  } else if ((c & 0xF0) == 0xE0) {
    n = 3, cp = c & 0x0F, min = 0x800;
  } else if ((c & 0xF8) == 0xF0) {
    n = 4, cp = c & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (s.size() - at < n) return 0;
  for (size_t i = 1; i < n; ++i) {
    const auto b = static_cast<unsigned char>(s[at + i]);
    if ((b & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  if (cp >= 0x80 && cp <= 0x9F) return 0;
  return n;
}

void AppendEscape(unsigned char c, std::string* out) {
  switch (c) {
    case '\a':
      *out += "\\a";
      return;
    case '\b':
      *out += "\\b";
      return;
    case '\t':
      *out += "\\t";
      return;
    case '\n':
      *out += "\\n";
      return;
    case '\v':
      *out += "\\v";
      return;
    case '\f':
      *out += "\\f";
      return;
    case '\r':
      *out += "\\r";
      return;
    default:
      *out += '\\';
      *out += static_cast<char>('0' + ((c >> 6) & 7));
      *out += static_cast<char>('0' + ((c >> 3) & 7));
      *out += static_cast<char>('0' + (c & 7));
  }
}

// Escapes what PrintableLength refuses; `quote`: also '"' and '\\' (inside QuoteName's quotes).
std::string Escape(const std::string& s, bool quote) {
  std::string out;
  out.reserve(s.size());
  for (size_t at = 0; at < s.size();) {
    const size_t n = PrintableLength(s, at);
    if (n == 0) {
      AppendEscape(static_cast<unsigned char>(s[at]), &out);
      ++at;
    } else {
      if (quote && (s[at] == '"' || s[at] == '\\')) out += '\\';
      out.append(s, at, n);
      at += n;
    }
  }
  return out;
}

std::string Format(const std::string& source, const std::string& field, const std::string& reason) {
  std::string out;
  if (!source.empty()) out += QuoteName(source) + ": ";
  if (!field.empty()) out += "field '" + EscapeControls(field) + "': ";
  out += EscapeControls(reason);
  return out;
}

}  // namespace

std::string QuoteName(const std::string& name) {
  bool plain = true;
  for (size_t at = 0; at < name.size() && plain;) {
    const size_t n = PrintableLength(name, at);
    plain = n > 0 && name[at] != '"' && name[at] != '\\';
    at += n;
  }
  return plain ? name : "\"" + Escape(name, true) + "\"";
}

std::string EscapeControls(const std::string& text) { return Escape(text, false); }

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
