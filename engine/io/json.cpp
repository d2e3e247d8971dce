#include "engine/io/json.h"

#include <nlohmann/json.hpp>

namespace symscan {

std::string DumpJson(const Json& value, int indent) {
  // nlohmann's serializer already writes NaN and infinities as null; the replace handler is
  // what keeps it from throwing on invalid UTF-8.
  std::string out = value.dump(indent > 0 ? indent : -1, ' ', false, Json::error_handler_t::replace);
  out += '\n';
  return out;
}

}  // namespace symscan
