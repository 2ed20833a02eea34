#include "args.hpp"

#include <algorithm>
#include <stdexcept>

namespace gravifix::cli {

Args& Args::flag(OptionNames names, std::function<void()> act) {
  options_.push_back({std::move(names.names), std::move(act), nullptr});
  return *this;
}

Args& Args::value(OptionNames names, Take take) {
  options_.push_back({std::move(names.names), nullptr, std::move(take)});
  return *this;
}

const Args::Option* Args::find(const std::string& name) const {
  for (const Option& o : options_)
    if (std::find(o.names.begin(), o.names.end(), name) != o.names.end()) return &o;
  return nullptr;
}

std::vector<std::string> Args::parse(const std::vector<std::string>& args) const {
  std::vector<std::string> operands;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (!a.starts_with("-")) {
      operands.push_back(a);
      continue;
    }
    const Option* o = find(a);
    if (!o) throw std::invalid_argument(command_ + ": unknown option " + a);
    if (o->act) {
      o->act();
      continue;
    }
    if (i + 1 >= args.size()) throw std::invalid_argument(command_ + ": " + a + " needs a value");
    o->take(args[++i], command_ + ": " + a);
  }
  return operands;
}

std::string Args::parse_one(const std::vector<std::string>& args, const std::string& too_many) const {
  const std::vector<std::string> operands = parse(args);
  if (operands.size() > 1) throw std::invalid_argument(too_many);
  return operands.empty() ? std::string() : operands[0];
}

}  // namespace gravifix::cli
