#include "tests/bench/flags.h"

#include <charconv>
#include <cmath>

namespace symscan::bench {

StatusOr<Flags> Flags::Parse(const std::vector<std::string>& args, const std::set<std::string>& valued,
                             const std::set<std::string>& switches) {
  Flags f;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0 || a == "--") {
      f.positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    if (switches.count(name)) {
      if (has_value) return InvalidArgumentError("--" + name + " takes no value");
      f.switches_.insert(name);
    } else if (valued.count(name)) {
      if (!has_value) {
        if (i + 1 >= args.size()) return InvalidArgumentError("--" + name + " needs a value");
        value = args[++i];
      }
      f.values_[name] = value;
    } else {
      return InvalidArgumentError("unknown option --" + name);
    }
  }
  return f;
}

std::optional<std::string> Flags::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

StatusOr<std::optional<double>> Flags::GetDouble(const std::string& name) const {
  auto v = Get(name);
  if (!v) return std::optional<double>();
  double d = 0;
  const auto r = std::from_chars(v->data(), v->data() + v->size(), d);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size() || !std::isfinite(d)) {
    return InvalidArgumentError("--" + name + " expects a number, got '" + *v + "'");
  }
  return std::optional<double>(d);
}

StatusOr<std::optional<long long>> Flags::GetInt(const std::string& name, long long min, long long max) const {
  auto v = Get(name);
  if (!v) return std::optional<long long>();
  long long d = 0;
  const auto r = std::from_chars(v->data(), v->data() + v->size(), d);
  if (r.ec != std::errc() || r.ptr != v->data() + v->size()) {
    return InvalidArgumentError("--" + name + " expects an integer, got '" + *v + "'");
  }
  if (d < min || d > max) {
    return InvalidArgumentError("--" + name + " must be in [" + std::to_string(min) + ", " + std::to_string(max) +
                                "], got " + *v);
  }
  return std::optional<long long>(d);
}

}  // namespace symscan::bench
