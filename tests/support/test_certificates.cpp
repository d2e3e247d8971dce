#include "tests/support/test_certificates.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace symscan::testing {

bool MakeTestCertificates(const std::string& dir, TestCertificates& out) {
  std::ofstream(dir + "/server.ext") << "subjectAltName=IP:127.0.0.1,DNS:localhost\n";
  const std::string key = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
  const std::string d = dir + "/";
  const std::string cmd =
      "cd '" + dir + "' && (openssl req -x509" + key + " -keyout ca.key -out ca.pem -days 1 -subj /CN=symscan-test-ca" +
      " && openssl req" + key + " -keyout server.key -out server.csr -subj /CN=localhost" +
      " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 1 -extfile server.ext" +
      " && openssl req" + key + " -keyout client.key -out client.csr -subj /CN=symscan-test-client" +
      " && openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 1" +
      ") > openssl.log 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    std::ifstream log(d + "openssl.log");
    std::fprintf(stderr, "openssl failed:\n%s\n", std::string(std::istreambuf_iterator<char>(log), {}).c_str());
    return false;
  }
  out = {d + "ca.pem", d + "server.pem", d + "server.key", d + "client.pem", d + "client.key"};
  return true;
}

}  // namespace symscan::testing
