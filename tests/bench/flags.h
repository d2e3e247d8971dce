// Flags: a small "--name value" / "--name=value" / "--switch" parser for symscan-bench.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "engine/core/status.h"

namespace symscan::bench {

class Flags {
 public:
  // `switches` take no value; every other --flag takes one. Unknown flags are errors.
  static StatusOr<Flags> Parse(const std::vector<std::string>& args, const std::set<std::string>& valued,
                               const std::set<std::string>& switches);
  const std::vector<std::string>& positional() const { return positional_; }
  bool Has(const std::string& name) const { return values_.count(name) > 0 || switches_.count(name) > 0; }
  std::optional<std::string> Get(const std::string& name) const;
  StatusOr<std::optional<double>> GetDouble(const std::string& name) const;
  StatusOr<std::optional<long long>> GetInt(const std::string& name, long long min, long long max) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
  std::set<std::string> switches_;
};

}  // namespace symscan::bench
