#pragma once
// The part of CLI11 the tools use, behind a small front. CLI11 2.1 (Debian 12) is header-only and
// every file that includes it compiles its validators and parser again: 7 s at -O2, 18 s with the
// sanitizers, in each of the 17 tool files. Only cli.cc includes it now. The names and the
// chaining follow CLI11's (app.add_option(...)->check(...)->capture_default_str()), so the help
// text and the parse errors are CLI11's own, unchanged.

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace hdr3d::cli {

// A validator: the CLI11 one of the same name is built from it in cli.cc.
struct Check {
  enum class Kind { kRangeInt, kRangeInt64, kRangeDouble, kIsMember, kPositive, kNonNegative };
  Kind kind = Kind::kPositive;
  double min = 0, max = 0;
  int64_t min_i = 0, max_i = 0;
  std::vector<std::string> members;
  std::vector<std::pair<std::string, std::string>> value_aliases;  // {old, member}
};

// CLI::Range checks the text as the type of its bounds: Range(1, 64) refuses "1.5".
Check Range(int min, int max);
Check Range(int64_t min, int64_t max);
Check Range(double min, double max);
// One of `members` (shown in --help as {a,b,c}). `value_aliases` ({old, member}) are accepted and
// read as their member without being shown: other spellings ("color", "gray") and values kept
// for one release after a rename.
Check IsMember(std::vector<std::string> members,
               std::vector<std::pair<std::string, std::string>> value_aliases = {});
extern const Check PositiveNumber;
extern const Check NonNegativeNumber;

class Option {
 public:
  explicit Option(CLI::Option* option) : option_(option) {}
  Option* capture_default_str();
  Option* check(const Check& check);
  Option* required(bool value = true);
  Option* excludes(Option* other);
  Option* needs(Option* other);
  Option* delimiter(char separator);

 private:
  CLI::Option* option_;
};

class App {
 public:
  App(std::string description, std::string name);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  // T: bool, int, unsigned, int64_t, uint64_t, float, double, std::string and std::vector of
  // int, double and std::string (explicit instantiations in cli.cc).
  template <typename T>
  Option* add_option(std::string name, T& variable, std::string description = "");
  Option* add_flag(std::string name, bool& variable, std::string description = "");
  // How many times an option was given.
  size_t count(const std::string& name) const;

  // An old option name kept for one release (docs/tools.md, "Renamed options"): `old_name` is
  // read as `name` (argv is rewritten before CLI11 parses it, so every form works: "--old v",
  // "--old=v"), it is not shown in --help, and Parse reports its use so that the tool can warn.
  // Every option whose name holds "colour" is also accepted spelt "color", silently.
  void alias(std::string old_name, std::string name);

  void set_version_flag(std::string name, std::string version_text);
  void column_width(int width);  // of the option column in --help

  // Parses argv. Returns true to go on; false when the parse ended it: --help or --version was
  // printed (*exit_code 0), or a usage error (*exit_code 2, *error its message, nothing printed).
  // *renamed gets one "--old is now --new" line per old name used (see alias()).
  bool Parse(int argc, char** argv, int* exit_code, std::string* error,
             std::vector<std::string>* renamed = nullptr);

 private:
  Option* Keep(CLI::Option* option);
  std::unique_ptr<CLI::App> app_;
  std::deque<Option> options_;                                // stable addresses
  std::vector<std::pair<std::string, std::string>> aliases_;  // {old, new}
};

}  // namespace hdr3d::cli
