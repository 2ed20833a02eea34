#pragma once
// One command's options, declared as a table: each option name bound to what it sets. parse()
// walks the arguments once, so every command reports a missing value, an unknown option and a
// bad number the same way ("run: --threads needs a value", "run: unknown option --x",
// "run: --threads: \"0\" is not a whole number from 1 to 4096"): std::invalid_argument, exit 1.
// The help text stays hand-written (help_text.cpp); tests/package/cli_help.sh checks that every
// option name declared here appears in it.
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "values.hpp"

namespace gravifix::cli {

/// "--out" or {"--out", "-o"}: the names of one option.
struct OptionNames {
  OptionNames(const char* name) : names{name} {}
  OptionNames(std::initializer_list<const char*> list) : names(list.begin(), list.end()) {}
  std::vector<std::string> names;
};

class Args {
 public:
  /// What an option with a value does with it: `text` as given, `option` the command and the name
  /// as typed ("batch: -j"), for the error messages of the value parsers (values.hpp).
  using Take = std::function<void(const std::string& text, const std::string& option)>;

  explicit Args(std::string command) : command_(std::move(command)) {}

  /// An option without a value.
  Args& flag(OptionNames names, std::function<void()> act);
  Args& flag(OptionNames names, bool& target, bool value = true) {
    return flag(std::move(names), [&target, value] { target = value; });
  }
  /// An option with a value (the next argument, whatever it is).
  Args& value(OptionNames names, Take take);
  Args& text(OptionNames names, std::string& target) {
    return value(std::move(names), [&target](const std::string& t, const std::string&) { target = t; });
  }
  Args& size(OptionNames names, uint64_t& target) {
    return value(std::move(names),
                 [&target](const std::string& t, const std::string& o) { target = parse_byte_size(t, o); });
  }
  /// A whole number in [min, max] (parse_count), stored in an unsigned of any width.
  template <class T>
  Args& count(OptionNames names, T& target, uint64_t min = 0, uint64_t max = std::numeric_limits<T>::max()) {
    return value(std::move(names), [&target, min, max](const std::string& t, const std::string& o) {
      target = T(parse_count(t, o, min, max));
    });
  }

  /// Level targets, "1000000,100000,50000" (parse_level_targets).
  Args& targets(OptionNames names, std::vector<uint64_t>& target) {
    return value(std::move(names), [&target](const std::string& t, const std::string& o) {
      target = parse_level_targets(t, o);
    });
  }
  /// A picture size, "1024x768" (parse_report_size).
  Args& picture_size(OptionNames names, int& width, int& height) {
    return value(std::move(names), [&width, &height](const std::string& t, const std::string& o) {
      parse_report_size(t, o, width, height);
    });
  }

  /// Applies the options of `args` in order and returns the operands (every argument that is
  /// neither an option nor an option's value), in order. An argument that starts with '-' is an
  /// option: a file named so is given as ./-name. Throws std::invalid_argument.
  std::vector<std::string> parse(const std::vector<std::string>& args) const;
  /// parse() for a command of one operand: returns it, "" when there is none; throws
  /// std::invalid_argument(`too_many`) for a second one.
  std::string parse_one(const std::vector<std::string>& args, const std::string& too_many) const;

 private:
  struct Option {
    std::vector<std::string> names;
    std::function<void()> act;  // a flag
    Take take;                  // an option with a value
  };
  const Option* find(const std::string& name) const;

  std::string command_;
  std::vector<Option> options_;
};

}  // namespace gravifix::cli
