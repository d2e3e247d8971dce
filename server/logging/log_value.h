// LogValue: a value from a request (a file name, a path, a key, an error message that quotes
// one) made safe for the key=value log lines: control characters, quotes, backslashes and every
// byte above 0x7e (so no UTF-8 line or paragraph separator, NEL or bidi control) are escaped, and anything but a plain token is double-quoted, so no value can end its line or
// start a field of its own ("a\njob=j-FORGED event=succeeded", "x event=succeeded").
#pragma once

#include <string>
#include <string_view>

namespace symscan::server {

std::string LogValue(std::string_view value);

}  // namespace symscan::server
