// TestCertificates: a throwaway PKI made with the openssl command at test time (a CA, a server
// certificate for 127.0.0.1 and localhost, and a client certificate, all signed by the CA;
// P-256 keys, valid for one day), for the TLS and mTLS tests.
#pragma once

#include <string>

namespace symscan::testing {

struct TestCertificates {
  std::string ca, server_cert, server_key, client_cert, client_key;  // PEM file paths
};

// Writes them into `dir`; false (with openssl's output on stderr) if openssl failed.
bool MakeTestCertificates(const std::string& dir, TestCertificates& out);

}  // namespace symscan::testing
