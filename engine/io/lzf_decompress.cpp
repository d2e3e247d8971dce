#include "engine/io/lzf_decompress.h"

#include <string>

namespace symscan {

StatusOr<std::vector<char>> LzfDecompress(std::string_view in, std::size_t expected_size) {
  std::vector<char> out(expected_size);
  const auto* ip = reinterpret_cast<const unsigned char*>(in.data());
  const auto* const in_end = ip + in.size();
  std::size_t op = 0;
  auto corrupt = [&](const char* why) {
    return DataLossError(std::string("LzfDecompress: corrupt data (") + why + ") at output byte " + std::to_string(op));
  };
  while (ip < in_end) {
    const unsigned ctrl = *ip++;
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (static_cast<std::size_t>(in_end - ip) < len) return corrupt("literal run past input end");
      if (op + len > expected_size) return corrupt("literal run past output end");
      std::copy(ip, ip + len, out.begin() + static_cast<std::ptrdiff_t>(op));
      ip += len;
      op += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) return corrupt("missing length byte");
        len += *ip++;
      }
      if (ip >= in_end) return corrupt("missing offset byte");
      const std::size_t back = ((ctrl & 0x1fu) << 8) + *ip++ + 1;
      len += 2;
      if (back > op) return corrupt("back reference before output start");
      if (op + len > expected_size) return corrupt("back reference past output end");
      std::size_t ref = op - back;
      for (std::size_t k = 0; k < len; ++k) out[op++] = out[ref++];
    }
  }
  if (op != expected_size) {
    return DataLossError("LzfDecompress: produced " + std::to_string(op) + " bytes, header promised " +
                         std::to_string(expected_size));
  }
  return out;
}

}  // namespace symscan
