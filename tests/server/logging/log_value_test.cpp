#include "server/logging/log_value.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace symscan::server {
namespace {

TEST(LogValueTest, PlainTokensStayAsTheyAre) {
  EXPECT_EQ(LogValue("scan.ply"), "scan.ply");
  EXPECT_EQ(LogValue("site/block-7/scan_2.las"), "site/block-7/scan_2.las");
  EXPECT_EQ(LogValue("j-0123abcd"), "j-0123abcd");
}

TEST(LogValueTest, NothingCanEndTheLineOrStartAField) {
  EXPECT_EQ(LogValue("a\njob=j-FORGED event=succeeded"), "\"a\\njob=j-FORGED event=succeeded\"");
  EXPECT_EQ(LogValue("x event=succeeded"), "\"x event=succeeded\"");
  EXPECT_EQ(LogValue(std::string("scan.ply\0x", 10)), "\"scan.ply\\x00x\"");
  EXPECT_EQ(LogValue("say \"hi\" \\ \r\t\x7f"), "\"say \\\"hi\\\" \\\\ \\r\\t\\x7f\"");
  EXPECT_EQ(LogValue(""), "\"\"");
  // Bytes above 0x7e are escaped: NEL (C2 85) and U+2028 (E2 80 A8) end lines in some readers.
  EXPECT_EQ(LogValue("a\xc2\x85" "b"), "\"a\\xc2\\x85b\"");
  EXPECT_EQ(LogValue("S\xc3\xbc" "d"), "\"S\\xc3\\xbcd\"");
  for (const std::string& v : std::vector<std::string>{"a\nb", "a\rb", "k=v", "q\"", std::string("\0", 1)}) {
    const std::string out = LogValue(v);
    EXPECT_EQ(out.find('\n'), std::string::npos) << out;
    EXPECT_EQ(out.find('\r'), std::string::npos) << out;
    EXPECT_EQ(out.find('\0'), std::string::npos) << out;
    EXPECT_EQ(out.front(), '"') << out;
  }
}

}  // namespace
}  // namespace symscan::server
