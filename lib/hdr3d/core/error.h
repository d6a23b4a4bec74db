#pragma once
// Typed errors carried from the library to the tools.
//
// Every error names the thing it is about (a file path, or a parameter name when no file is
// involved), optionally a field inside it, and a reason a user can act on. A tool's main turns an
// InputError into one stderr line and exit code 2, a RuntimeError into exit code 1.

#include <stdexcept>
#include <string>

namespace hdr3d {

class Error : public std::runtime_error {
 public:
  enum class Kind { kInput, kRuntime };

  Error(Kind kind, std::string source, std::string field, std::string reason);

  Kind kind() const { return kind_; }
  // The file path (or parameter) the error is about; may be empty for in-memory data.
  const std::string& source() const { return source_; }
  // The field inside the source (YAML key, PLY property, EXR channel); may be empty.
  const std::string& field() const { return field_; }
  const std::string& reason() const { return reason_; }

  // Returns a copy of this error that names `source` (used when in-memory decoding code that
  // knows no file name is called by a reader that does).
  Error WithSource(const std::string& source) const;

 private:
  Kind kind_;
  std::string source_;
  std::string field_;
  std::string reason_;
};

// Bad input: a malformed or inconsistent file, an invalid parameter. Exit code 2.
class InputError : public Error {
 public:
  InputError(std::string source, std::string reason)
      : Error(Kind::kInput, std::move(source), "", std::move(reason)) {}
  InputError(std::string source, std::string field, std::string reason)
      : Error(Kind::kInput, std::move(source), std::move(field), std::move(reason)) {}
};

// A failure while doing valid work: cannot write an output, out of disk space. Exit code 1.
class RuntimeError : public Error {
 public:
  RuntimeError(std::string source, std::string reason)
      : Error(Kind::kRuntime, std::move(source), "", std::move(reason)) {}
};

}  // namespace hdr3d
