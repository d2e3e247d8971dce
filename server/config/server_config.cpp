#include "server/config/server_config.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace symscan::server {
namespace {

struct Option {
  const char* name;  // flag / file spelling
  const char* help;
  std::function<Status(ServerConfig&, const std::string&)> set;
  bool boolean = false;  // a flag that may stand alone (--insecure = --insecure true)
};

Status ParseBool(const std::string& name, const std::string& value, bool& out) {
  std::string v = value;
  for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (v == "true" || v == "1" || v == "yes" || v == "on") return out = true, Status::Ok();
  if (v == "false" || v == "0" || v == "no" || v == "off") return out = false, Status::Ok();
  return InvalidArgumentError(name + ": '" + value + "' is not true or false");
}

template <typename T>
Status ParseNumber(const std::string& name, const std::string& v, T& out) {
  T x{};
  const char* end = v.data() + v.size();
  auto [p, ec] = std::from_chars(v.data(), end, x);
  if (ec != std::errc() || p != end) return InvalidArgumentError(name + ": '" + v + "' is not a number");
  out = x;
  return Status::Ok();
}

Status ParseDouble(const std::string& name, const std::string& v, double& out) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(x)) return InvalidArgumentError(name + ": '" + v + "' is not a number");
  out = x;
  return Status::Ok();
}

const std::vector<Option>& Options() {
  static const std::vector<Option> kOptions = {
      {"listen", "ADDR:PORT to serve on; port 0 picks a free one (default 127.0.0.1:50051)",
       [](ServerConfig& c, const std::string& v) { c.listen = v; return Status::Ok(); }},
      {"data-dir", "directory for jobs.db, uploads/ and results/ (default ./symscan-data)",
       [](ServerConfig& c, const std::string& v) { c.data_dir = v; return Status::Ok(); }},
      {"store", "job store: sqlite:PATH (one replica) or postgresql://USER:PASSWORD@HOST:PORT/DB (any number of replicas sharing "
                "one data-dir); default sqlite:DATA-DIR/jobs.db",
       [](ServerConfig& c, const std::string& v) { c.store = v; return Status::Ok(); }},
      {"store-pool", "PostgreSQL connections per replica (default 8)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("store-pool", v, c.store_pool); }},
      {"replica-id", "this replica's name in job leases, unique per replica; at start it requeues the jobs its previous run left; "
                     "empty = HOSTNAME:PORT, or HOSTNAME:pid-PID with port 0 (default empty)",
       [](ServerConfig& c, const std::string& v) { c.replica_id = v; return Status::Ok(); }},
      {"lease-seconds", "a claimed job is requeued when its replica has not renewed the claim for this long (default 30)",
       [](ServerConfig& c, const std::string& v) { return ParseDouble("lease-seconds", v, c.lease_seconds); }},
      {"object-store", "s3://BUCKET[/PREFIX]: uploads and results live in S3-compatible object storage, so replicas on a PostgreSQL "
                       "store need no shared data-dir (each keeps its own as a cache); empty = none (default empty)",
       [](ServerConfig& c, const std::string& v) { c.object_store = v; return Status::Ok(); }},
      {"s3-endpoint", "http(s)://HOST[:PORT] of the object storage (path-style requests); empty = https://s3.REGION.amazonaws.com (default empty)",
       [](ServerConfig& c, const std::string& v) { c.s3_endpoint = v; return Status::Ok(); }},
      {"s3-region", "region the requests are signed for (AWS Signature V4) (default us-east-1)",
       [](ServerConfig& c, const std::string& v) { c.s3_region = v; return Status::Ok(); }},
      {"s3-access-key-id", "object storage access key; empty = AWS_ACCESS_KEY_ID (default empty)",
       [](ServerConfig& c, const std::string& v) { c.s3_access_key_id = v; return Status::Ok(); }},
      {"s3-secret-access-key", "object storage secret key; empty = AWS_SECRET_ACCESS_KEY; give it in the environment or a config file (default empty)",
       [](ServerConfig& c, const std::string& v) { c.s3_secret_access_key = v; return Status::Ok(); }},
      {"s3-part-mib", "multipart upload part size in MiB (default 16)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("s3-part-mib", v, c.s3_part_mib); }},
      {"data-root", "directory SubmitJob.server_path is relative to; empty refuses server paths (default empty)",
       [](ServerConfig& c, const std::string& v) { c.data_root = v; return Status::Ok(); }},
      {"queue-bound", "queued jobs before SubmitJob answers RESOURCE_EXHAUSTED (default 1000)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("queue-bound", v, c.queue_bound); }},
      {"max-upload-bytes", "largest accepted upload in bytes (default 17179869184 = 16 GiB)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("max-upload-bytes", v, c.max_upload_bytes); }},
      {"max-points", "most points a scan may declare (default 2000000000)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("max-points", v, c.max_points); }},
      {"retention-hours", "finished jobs, their results and unused uploads are deleted after this long (default 168)",
       [](ServerConfig& c, const std::string& v) { return ParseDouble("retention-hours", v, c.retention_hours); }},
      {"token", "bearer token clients must send (authorization: Bearer TOKEN); empty = none (default empty)",
       [](ServerConfig& c, const std::string& v) { c.token = v; return Status::Ok(); }},
      {"tls-cert", "PEM certificate chain to serve TLS with (with tls-key); empty = plaintext (default empty)",
       [](ServerConfig& c, const std::string& v) { c.tls_cert = v; return Status::Ok(); }},
      {"tls-key", "PEM private key of tls-cert (default empty)",
       [](ServerConfig& c, const std::string& v) { c.tls_key = v; return Status::Ok(); }},
      {"tls-client-ca", "PEM CA certificate(s): clients must present a certificate they signed (mTLS); needs tls-cert (default empty)",
       [](ServerConfig& c, const std::string& v) { c.tls_client_ca = v; return Status::Ok(); }},
      {"insecure", "accept a token over plaintext, where it travels in the clear (TLS terminated in front of the server); true|false (default false)",
       [](ServerConfig& c, const std::string& v) { return ParseBool("insecure", v, c.insecure); }, true},
      {"health-listen", "ADDR:PORT of a plaintext port serving grpc.health.v1 only, for probes; empty = none (default empty)",
       [](ServerConfig& c, const std::string& v) { c.health_listen = v; return Status::Ok(); }},
      {"workers", "jobs run at once; 0 = accept and queue jobs but run none (default 1)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("workers", v, c.workers); }},
      {"threads-per-job", "engine threads per job; 0 = cores / workers (default 0)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("threads-per-job", v, c.threads_per_job); }},
      {"grace-seconds", "on SIGTERM, running jobs get this long to finish before they are requeued (default 30)",
       [](ServerConfig& c, const std::string& v) { return ParseDouble("grace-seconds", v, c.grace_seconds); }},
      {"handler-threads", "threads doing the store and file work of RPCs (default 4)",
       [](ServerConfig& c, const std::string& v) { return ParseNumber("handler-threads", v, c.handler_threads); }},
      {"port-file", "write the bound port to this file once serving (default none)",
       [](ServerConfig& c, const std::string& v) { c.port_file = v; return Status::Ok(); }},
      {"log-level", "trace, debug, info, warn or error (default info)",
       [](ServerConfig& c, const std::string& v) { c.log_level = v; return Status::Ok(); }},
      {"config", "config file with 'name = value' lines (default none; env SYMSCAN_CONFIG)",
       [](ServerConfig& c, const std::string& v) { c.config = v; return Status::Ok(); }},
  };
  return kOptions;
}

const Option* Find(const std::string& name) {
  for (const Option& o : Options())
    if (name == o.name) return &o;
  return nullptr;
}

std::string EnvName(const std::string& name) {
  std::string e = "SYMSCAN_";
  for (char ch : name) e += ch == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return e;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

Status ApplyFile(ServerConfig& c, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("--config: cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return ApplyServerConfigText(text.str(), path, c);
}

}  // namespace

Status ApplyServerConfigText(std::string_view text, const std::string& source, ServerConfig& c) {
  std::istringstream in{std::string(text)};
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = Trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) return InvalidArgumentError(source + ":" + std::to_string(n) + ": expected 'name = value'");
    std::string name = Trim(line.substr(0, eq));
    for (char& ch : name)
      if (ch == '_') ch = '-';
    const Option* o = Find(name);
    if (o == nullptr || name == "config")
      return InvalidArgumentError(source + ":" + std::to_string(n) + ": unknown setting '" + name + "'");
    if (Status s = o->set(c, Trim(line.substr(eq + 1))); !s.ok())
      return InvalidArgumentError(source + ":" + std::to_string(n) + ": " + s.message());
  }
  return Status::Ok();
}

Status ServerConfig::Validate() const {
  if (listen.find(':') == std::string::npos) return InvalidArgumentError("listen: '" + listen + "' is not ADDR:PORT");
  if (data_dir.empty()) return InvalidArgumentError("data-dir must not be empty");
  if (queue_bound < 1) return InvalidArgumentError("queue-bound must be >= 1");
  if (!store.empty() && !(store.rfind("sqlite:", 0) == 0 && store.size() > 7) && store.rfind("postgresql://", 0) != 0 &&
      store.rfind("postgres://", 0) != 0)
    return InvalidArgumentError("store: expected sqlite:PATH or postgresql://USER:PASSWORD@HOST:PORT/DB (the value is not repeated: it may hold a password)");
  if (store_pool < 1 || store_pool > 256) return InvalidArgumentError("store-pool must be in [1, 256]");
  if (!(lease_seconds >= 0.1 && lease_seconds <= 3600)) return InvalidArgumentError("lease-seconds must be in [0.1, 3600]");
  if (!object_store.empty() && object_store.rfind("s3://", 0) != 0)
    return InvalidArgumentError("object-store: '" + object_store + "' is not s3://BUCKET[/PREFIX]");
  if (s3_part_mib < 5 || s3_part_mib > 5120) return InvalidArgumentError("s3-part-mib must be in [5, 5120]");
  for (char ch : replica_id)
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) return InvalidArgumentError("replica-id contains a control character");
  if (max_points < 1) return InvalidArgumentError("max-points must be >= 1");
  if (!(retention_hours > 0)) return InvalidArgumentError("retention-hours must be > 0");
  if (workers < 0 || workers > 256) return InvalidArgumentError("workers must be in [0, 256] (0 = accept jobs, run none)");
  if (threads_per_job < 0 || threads_per_job > 1024) return InvalidArgumentError("threads-per-job must be in [0, 1024]");
  if (!(grace_seconds >= 0)) return InvalidArgumentError("grace-seconds must be >= 0");
  if (handler_threads < 1 || handler_threads > 64) return InvalidArgumentError("handler-threads must be in [1, 64]");
  if (tls_cert.empty() != tls_key.empty()) return InvalidArgumentError("tls-cert and tls-key go together: give both, or neither");
  if (!tls_client_ca.empty() && tls_cert.empty())
    return InvalidArgumentError("tls-client-ca (mTLS) needs tls-cert and tls-key: client certificates are checked over TLS only");
  if (!token.empty() && tls_cert.empty() && !insecure)
    return InvalidArgumentError("token: a bearer token over plaintext travels in the clear; give tls-cert and tls-key, or "
                                "--insecure where TLS ends in front of the server");
  if (!health_listen.empty() && health_listen.find(':') == std::string::npos)
    return InvalidArgumentError("health-listen: '" + health_listen + "' is not ADDR:PORT");
  for (const char* l : {"trace", "debug", "info", "warn", "error"})
    if (log_level == l) return Status::Ok();
  return InvalidArgumentError("log-level must be trace, debug, info, warn or error");
}

std::string ServerConfig::StoreUrl() const { return store.empty() ? "sqlite:" + data_dir + "/jobs.db" : store; }

StatusOr<ServerConfig> LoadServerConfig(const std::vector<std::string>& args, const std::map<std::string, std::string>& env) {
  // Flags are parsed first (to find --config) and applied last (to win).
  std::vector<std::pair<const Option*, std::string>> flags;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0)
      // A stray URL may hold a password (--store= postgresql://...): it is not repeated.
      return InvalidArgumentError(a.find("://") != std::string::npos ? "unexpected argument (a URL, not repeated here; see --help)"
                                                                       : "unexpected argument '" + a + "' (see --help)");
    std::string name = a.substr(2), value;
    const auto eq = name.find('=');
    if (eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const Option* o = Find(name);
    if (o == nullptr) return InvalidArgumentError("unknown flag --" + name + " (see --help)");
    if (eq == std::string::npos) {
      if (o->boolean && (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0)) {
        value = "true";
      } else {
        if (i + 1 >= args.size()) return InvalidArgumentError("--" + name + " needs a value");
        value = args[++i];
      }
    }
    flags.emplace_back(o, value);
  }
  ServerConfig c;
  std::string config_file;
  if (auto it = env.find("SYMSCAN_CONFIG"); it != env.end()) config_file = it->second;
  for (const auto& [o, v] : flags)
    if (std::string(o->name) == "config") config_file = v;
  if (!config_file.empty()) {
    SYMSCAN_RETURN_IF_ERROR(ApplyFile(c, config_file));
    c.config = config_file;
  }
  for (const Option& o : Options()) {
    if (std::string(o.name) == "config") continue;
    if (auto it = env.find(EnvName(o.name)); it != env.end())
      if (Status s = o.set(c, it->second); !s.ok()) return InvalidArgumentError(EnvName(o.name) + ": " + s.message());
  }
  for (const auto& [o, v] : flags)
    if (Status s = o->set(c, v); !s.ok()) return InvalidArgumentError("--" + s.message());
  SYMSCAN_RETURN_IF_ERROR(c.Validate());
  return c;
}

std::string ServerConfigHelp() {
  std::string h =
      "usage: symscan-server [--listen ADDR:PORT] [--data-dir DIR] [options]\n\n"
      "Every option can also be set as SYMSCAN_<NAME> in the environment or as 'name = value' in a\n"
      "config file; flags win over the environment, which wins over the file.\n\n";
  for (const Option& o : Options()) h += "  --" + std::string(o.name) + std::string(20 - std::min<std::size_t>(18, std::string(o.name).size()), ' ') + o.help + "\n";
  return h;
}

}  // namespace symscan::server
