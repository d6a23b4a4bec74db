#pragma once
// Typed errors carried from the library to the tools.
//
// Every error names the thing it is about (a file path, or a parameter name when no file is
// involved), optionally a field inside it, and a reason a user can act on. A tool's main turns an
// InputError into one stderr line and exit code 2, a RuntimeError into exit code 1.
//
// One line always: what() quotes the source with QuoteName and writes any control character of
// the field and the reason (a value echoed from a file, a library's text) as a C escape, so that
// no newline splits the line and no terminal escape reaches the terminal (docs/tools.md).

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

// A file name as it can be printed on one line, quoted as git quotes path names (with
// core.quotePath=false): unchanged when it holds only printable characters (any valid UTF-8 but
// the C1 controls) and no '"' or '\\'; otherwise in double quotes, with \a \b \t \n \v \f \r
// \" \\ and three-digit octal escapes (\033) for the other bytes: "a\nb", "\033[31mred".
std::string QuoteName(const std::string& name);

// `text` with every control character (C0, DEL, C1) and every byte that is not part of valid
// UTF-8 written as a C escape (as QuoteName writes them), the rest unchanged: for text that is
// not a file name (a reason, a value echoed from a file, a library's message).
std::string EscapeControls(const std::string& text);

}  // namespace hdr3d
