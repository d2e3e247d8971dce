// ServerConfig: every setting of symscan-server, with its default. Sources, later ones
// winning: the defaults below, a config file (--config FILE or SYMSCAN_CONFIG; lines
// "name = value", '#' comments), the environment (SYMSCAN_<NAME>, e.g. SYMSCAN_DATA_DIR),
// then command-line flags (--data-dir). The names are the same in all three, with '-' in
// flags and files and '_' in the environment.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/status.h"

namespace symscan::server {

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";        // --listen ADDR:PORT; port 0 picks a free port
  std::string data_dir = "symscan-data";        // --data-dir: jobs.db, uploads/, results/ (shared by replicas)
  std::string store = "";                       // --store: sqlite:PATH | postgresql://...; empty = sqlite:DATA/jobs.db
  int store_pool = 8;                           // --store-pool: PostgreSQL connections; [1, 256]
  std::string replica_id = "";                  // --replica-id: lease owner name; empty = HOSTNAME:PORT
  double lease_seconds = 30;                    // --lease-seconds: a claimed job's lease without renewal; [0.1, 3600]
  std::string object_store = "";                // --object-store: s3://BUCKET[/PREFIX]; empty = uploads and results in data-dir only
  std::string s3_endpoint = "";                 // --s3-endpoint: http(s)://HOST[:PORT]; empty = https://s3.REGION.amazonaws.com
  std::string s3_region = "us-east-1";          // --s3-region
  std::string s3_access_key_id = "";            // --s3-access-key-id; empty = AWS_ACCESS_KEY_ID
  std::string s3_secret_access_key = "";        // --s3-secret-access-key; empty = AWS_SECRET_ACCESS_KEY
  int s3_part_mib = 16;                         // --s3-part-mib: multipart part size; [5, 5120]
  std::string data_root = "";                   // --data-root: SubmitJob.server_path root; empty = refused
  std::size_t queue_bound = 1000;               // --queue-bound: queued jobs before RESOURCE_EXHAUSTED; >= 1
  std::uint64_t max_upload_bytes = 16ull << 30; // --max-upload-bytes (16 GiB)
  std::uint64_t max_points = 2'000'000'000;     // --max-points: per scan
  double retention_hours = 168;                 // --retention-hours: finished jobs, results, unused uploads kept (7 days); > 0
  std::string token = "";                       // --token: bearer token required from clients; empty = none
  std::string tls_cert = "";                    // --tls-cert: PEM certificate chain; with tls-key, serve TLS
  std::string tls_key = "";                     // --tls-key: PEM private key of tls-cert
  std::string tls_client_ca = "";               // --tls-client-ca: PEM CA; clients must present a certificate it signed (mTLS)
  bool insecure = false;                        // --insecure: accept a token over plaintext (it travels in the clear)
  std::string health_listen = "";               // --health-listen ADDR:PORT: plaintext grpc.health.v1 only, for probes
  int workers = 1;                              // --workers: jobs run at once; [0, 256]; 0 = queue only (another replica runs them)
  int threads_per_job = 0;                      // --threads-per-job: engine threads per job; 0 = cores / workers
  double grace_seconds = 30;                    // --grace-seconds: SIGTERM waits this long for running jobs
  int handler_threads = 4;                      // --handler-threads: pool for store and file work of RPCs; [1, 64]
  std::string port_file = "";                   // --port-file: write the bound port here once serving
  std::string log_level = "info";               // --log-level: trace|debug|info|warn|error
  std::string config = "";                      // --config FILE

  Status Validate() const;
  // The store URL in effect: `store`, or sqlite:DATA/jobs.db.
  std::string StoreUrl() const;
};

// `args` are argv[1..]; `env` is the environment (name -> value).
StatusOr<ServerConfig> LoadServerConfig(const std::vector<std::string>& args, const std::map<std::string, std::string>& env);
// Applies config-file text ("name = value" lines, '#' comments) to `config`; errors name
// `source` and the line.
Status ApplyServerConfigText(std::string_view text, const std::string& source, ServerConfig& config);
// The help text: every option, its default and meaning.
std::string ServerConfigHelp();

}  // namespace symscan::server
