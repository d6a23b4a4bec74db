#include "common/cli.h"

#include <CLI/CLI.hpp>
#include <algorithm>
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

Check IsMember(std::vector<std::string> members,
               std::vector<std::pair<std::string, std::string>> value_aliases) {
  Check c = OfKind(Check::Kind::kIsMember);
  c.members = std::move(members);
  c.value_aliases = std::move(value_aliases);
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
// CLI::IsMember's message and help text ({a,b,c}), with hidden spellings read as their member.
CLI::Validator MemberCheck(const std::vector<std::string>& members,
                           const std::vector<std::pair<std::string, std::string>>& aliases) {
  std::string desc = "{";
  for (const std::string& m : members) desc += (desc.size() > 1 ? "," : "") + m;
  desc += "}";
  return CLI::Validator(
      [members, aliases, desc](std::string& input) {
        for (const auto& [old, member] : aliases) {
          if (input == old) input = member;
        }
        for (const std::string& m : members) {
          if (input == m) return std::string{};
        }
        return input + " not in " + desc;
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
      option_->check(MemberCheck(c.members, c.value_aliases));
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

void App::alias(std::string old_name, std::string name) {
  aliases_.emplace_back(std::move(old_name), std::move(name));
}

bool App::Parse(int argc, char** argv, int* exit_code, std::string* error,
                std::vector<std::string>* renamed) {
  // The long names CLI11 knows, to recognise "--...color..." spellings of them.
  std::vector<std::string> names;
  for (const CLI::Option* o : app_->get_options()) {
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
  }
  const auto known = [&](const std::string& n) {
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  // CLI11 parses argv[argc - 1] first (it takes a reversed copy): rewrite a copy in order.
  std::vector<std::string> args;
  bool options_ended = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (!options_ended && a == "--") options_ended = true;
    if (!options_ended && a.rfind("--", 0) == 0 && a.size() > 2) {
      const size_t eq = a.find('=');
      std::string name = a.substr(0, eq);
      const std::string rest = eq == std::string::npos ? "" : a.substr(eq);
      for (const auto& [old, now] : aliases_) {
        if (name == old) {
          if (renamed != nullptr) renamed->push_back(old + " is now " + now);
          name = now;
          break;
        }
      }
      for (size_t at = name.find("color"); at != std::string::npos && !known(name);
           at = name.find("color", at + 1)) {
        const std::string british = name.substr(0, at) + "colour" + name.substr(at + 5);
        if (known(british)) name = british;
      }
      a = name + rest;
    }
    args.push_back(std::move(a));
  }
  std::reverse(args.begin(), args.end());
  try {
    app_->parse(args);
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
