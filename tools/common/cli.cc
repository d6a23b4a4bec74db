#include "common/cli.h"

#include <CLI/CLI.hpp>
#include <cmath>

namespace hdr3d::cli {

namespace {
Check OfKind(Check::Kind kind) {
  Check c;
  c.kind = kind;
  return c;
}
}  // namespace

Check Range(int min, int max) {
  Check c = OfKind(Check::Kind::kRangeInt);
  c.min_i = min;
  c.max_i = max;
  return c;
}

Check Range(int64_t min, int64_t max) {
  Check c = OfKind(Check::Kind::kRangeInt64);
  c.min_i = min;
  c.max_i = max;
  return c;
}

Check Range(double min, double max) {
  Check c = OfKind(Check::Kind::kRangeDouble);
  c.min = min;
  c.max = max;
  return c;
}

Check IsMember(std::vector<std::string> members) {
  Check c = OfKind(Check::Kind::kIsMember);
  c.members = std::move(members);
  return c;
}

namespace {
// CLI11's PositiveNumber and NonNegativeNumber are Ranges up to DBL_MAX: they let NaN through
// and name DBL_MAX's 309 digits in their message. These refuse NaN and infinities too and say
// why in a few words; the help text is the same (FLOAT:POSITIVE, FLOAT:NONNEGATIVE).
CLI::Validator SignCheck(bool positive) {
  const std::string desc = positive ? "POSITIVE" : "NONNEGATIVE";
  return CLI::Validator(
      [positive](std::string& input) {
        double value = 0;
        if (!CLI::detail::lexical_cast(input, value)) return "Value " + input + " is not a number";
        if (!std::isfinite(value)) return "Value " + input + " is not finite";
        if (positive ? !(value > 0) : !(value >= 0))
          return "Value " + input + (positive ? " is not positive" : " is negative");
        return std::string{};
      },
      desc);
}
}  // namespace

const Check PositiveNumber = OfKind(Check::Kind::kPositive);
const Check NonNegativeNumber = OfKind(Check::Kind::kNonNegative);

Option* Option::capture_default_str() {
  option_->capture_default_str();
  return this;
}

Option* Option::check(const Check& c) {
  switch (c.kind) {
    case Check::Kind::kRangeInt:
      option_->check(CLI::Range(static_cast<int>(c.min_i), static_cast<int>(c.max_i)));
      break;
    case Check::Kind::kRangeInt64:
      option_->check(CLI::Range(c.min_i, c.max_i));
      break;
    case Check::Kind::kRangeDouble:
      option_->check(CLI::Range(c.min, c.max));
      break;
    case Check::Kind::kIsMember:
      option_->check(CLI::IsMember(c.members));
      break;
    case Check::Kind::kPositive:
      option_->check(SignCheck(true));
      break;
    case Check::Kind::kNonNegative:
      option_->check(SignCheck(false));
      break;
  }
  return this;
}

Option* Option::required(bool value) {
  option_->required(value);
  return this;
}

Option* Option::excludes(Option* other) {
  option_->excludes(other->option_);
  return this;
}

Option* Option::needs(Option* other) {
  option_->needs(other->option_);
  return this;
}

Option* Option::delimiter(char separator) {
  option_->delimiter(separator);
  return this;
}

App::App(std::string description, std::string name)
    : app_(std::make_unique<CLI::App>(std::move(description), std::move(name))) {}

App::~App() = default;

Option* App::Keep(CLI::Option* option) {
  options_.emplace_back(option);
  return &options_.back();
}

template <typename T>
Option* App::add_option(std::string name, T& variable, std::string description) {
  return Keep(app_->add_option(std::move(name), variable, std::move(description)));
}

Option* App::add_flag(std::string name, bool& variable, std::string description) {
  return Keep(app_->add_flag(std::move(name), variable, std::move(description)));
}

size_t App::count(const std::string& name) const { return app_->count(name); }

void App::set_version_flag(std::string name, std::string version_text) {
  app_->set_version_flag(std::move(name), std::move(version_text));
}

void App::column_width(int width) { app_->get_formatter()->column_width(width); }

bool App::Parse(int argc, char** argv, int* exit_code, std::string* error) {
  try {
    app_->parse(argc, argv);
    return true;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {  // --help, --version
      *exit_code = app_->exit(e);
    } else {
      *exit_code = 2;
      *error = e.what();
    }
    return false;
  }
}

template Option* App::add_option(std::string, bool&, std::string);
template Option* App::add_option(std::string, int&, std::string);
template Option* App::add_option(std::string, unsigned&, std::string);
template Option* App::add_option(std::string, long&, std::string);
template Option* App::add_option(std::string, unsigned long&, std::string);
template Option* App::add_option(std::string, long long&, std::string);
template Option* App::add_option(std::string, unsigned long long&, std::string);
template Option* App::add_option(std::string, float&, std::string);
template Option* App::add_option(std::string, double&, std::string);
template Option* App::add_option(std::string, std::string&, std::string);
template Option* App::add_option(std::string, std::vector<int>&, std::string);
template Option* App::add_option(std::string, std::vector<double>&, std::string);
template Option* App::add_option(std::string, std::vector<std::string>&, std::string);

}  // namespace hdr3d::cli
