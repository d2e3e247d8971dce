#include "client/cli/remote_commands.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <set>

#include "client/cli/exit_codes.h"
#include "client/cli/flags.h"
#include "client/cli/progress_printer.h"
#include "client/sdk/symscan_client.h"

namespace symscan::cli {
namespace {

const std::set<std::string> kCommands = {"submit", "watch", "results", "cancel", "delete", "list", "status", "health"};

int ExitCodeForRpc(const absl::Status& s) {
  switch (s.code()) {
    case absl::StatusCode::kOk: return kExitOk;
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kOutOfRange: return kExitUsage;
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kDataLoss: return kExitBadInput;
    case absl::StatusCode::kResourceExhausted: return kExitResources;
    case absl::StatusCode::kCancelled: return kExitCancelled;
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded: return kExitUnavailable;
    case absl::StatusCode::kUnauthenticated:
    case absl::StatusCode::kPermissionDenied: return kExitUnauthenticated;
    default: return kExitFailure;
  }
}

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "symscan: %s: %s\n", absl::StatusCodeToString(s.code()).c_str(), std::string(s.message()).c_str());
  return ExitCodeForRpc(s);
}

int FailLocal(const Status& s) {
  std::fprintf(stderr, "symscan: %s\n", s.ToString().c_str());
  return kExitUsage;
}

std::string StateWord(v1::JobState s) {
  switch (s) {
    case v1::JOB_STATE_QUEUED: return "queued";
    case v1::JOB_STATE_RUNNING: return "running";
    case v1::JOB_STATE_SUCCEEDED: return "succeeded";
    case v1::JOB_STATE_FAILED: return "failed";
    case v1::JOB_STATE_CANCELLED: return "cancelled";
    default: return "unknown";
  }
}

StatusOr<v1::JobState> ParseState(const std::string& s) {
  for (v1::JobState st : {v1::JOB_STATE_QUEUED, v1::JOB_STATE_RUNNING, v1::JOB_STATE_SUCCEEDED, v1::JOB_STATE_FAILED,
                          v1::JOB_STATE_CANCELLED})
    if (StateWord(st) == s) return st;
  return InvalidArgumentError("--state must be queued, running, succeeded, failed or cancelled");
}

// A finished job's exit code: 0 exactly when it succeeded.
int ExitCodeForJob(const v1::Job& job) {
  if (job.state() == v1::JOB_STATE_SUCCEEDED) return kExitOk;
  if (job.state() == v1::JOB_STATE_CANCELLED) return kExitCancelled;
  const absl::Status s(static_cast<absl::StatusCode>(job.error().code()), job.error().message());
  if (s.code() == absl::StatusCode::kInvalidArgument) return kExitBadInput;  // the job's input, not our flags
  const int code = ExitCodeForRpc(s);
  return code == kExitOk ? kExitFailure : code;
}

const std::set<std::string> kConnectionFlags = {"server", "token"};

std::set<std::string> With(std::set<std::string> a, const std::set<std::string>& b) {
  a.insert(b.begin(), b.end());
  return a;
}

absl::StatusOr<std::unique_ptr<client::Client>> ConnectFromFlags(const Flags& f) {
  client::ClientOptions o;
  if (const char* e = std::getenv("SYMSCAN_SERVER"); e && *e) o.server = e;
  if (const char* e = std::getenv("SYMSCAN_TOKEN"); e && *e) o.token = e;
  if (auto v = f.Get("server")) o.server = *v;
  if (auto v = f.Get("token")) o.token = *v;
  return client::Client::Connect(o);
}

// Engine options as Parameters (the server validates them and names a bad field).
const std::set<std::string> kParameterFlags = {"epsilon-res", "seed", "threads", "max-outer", "min-points", "trials",
                                               "candidates", "min-match-score", "non-finite", "max-points", "normals",
                                               "spacing", "mesh-lines", "max-failed-rounds", "lattice-rounds"};

StatusOr<v1::Parameters> ParametersFromFlags(const Flags& f) {
  v1::Parameters p;
  SYMSCAN_ASSIGN_OR_RETURN(auto eps, f.GetDouble("epsilon-res"));
  if (eps) p.set_epsilon_res(*eps);
  SYMSCAN_ASSIGN_OR_RETURN(auto seed, f.GetInt("seed", 0, INT64_MAX));
  if (seed) p.set_seed(static_cast<std::uint64_t>(*seed));
  SYMSCAN_ASSIGN_OR_RETURN(auto th, f.GetInt("threads", 0, 1024));
  if (th) p.set_threads(static_cast<int>(*th));
  SYMSCAN_ASSIGN_OR_RETURN(auto outer, f.GetInt("max-outer", 1, 100000));
  if (outer) p.set_max_outer(static_cast<int>(*outer));
  SYMSCAN_ASSIGN_OR_RETURN(auto minp, f.GetInt("min-points", 1, INT64_MAX));
  if (minp) p.set_min_points(static_cast<std::uint64_t>(*minp));
  SYMSCAN_ASSIGN_OR_RETURN(auto trials, f.GetInt("trials", 1, 100000));
  if (trials) p.set_trials(static_cast<int>(*trials));
  SYMSCAN_ASSIGN_OR_RETURN(auto cands, f.GetInt("candidates", 1, 1000));
  if (cands) p.set_candidates(static_cast<int>(*cands));
  SYMSCAN_ASSIGN_OR_RETURN(auto score, f.GetDouble("min-match-score"));
  if (score) p.set_min_match_score(*score);
  SYMSCAN_ASSIGN_OR_RETURN(auto failed, f.GetInt("max-failed-rounds", 1, 1000));
  if (failed) p.set_max_failed_rounds(static_cast<int>(*failed));
  SYMSCAN_ASSIGN_OR_RETURN(auto lattice, f.GetInt("lattice-rounds", 0, 1000));
  if (lattice) p.set_lattice_rounds(static_cast<int>(*lattice));
  SYMSCAN_ASSIGN_OR_RETURN(auto maxp, f.GetInt("max-points", 1, 4'000'000'000LL));
  if (maxp) p.set_max_points(static_cast<std::uint64_t>(*maxp));
  if (auto v = f.Get("non-finite")) {
    if (*v == "drop") p.set_non_finite(v1::NON_FINITE_POLICY_DROP);
    else if (*v == "reject") p.set_non_finite(v1::NON_FINITE_POLICY_REJECT);
    else return InvalidArgumentError("--non-finite must be 'drop' or 'reject'");
  }
  if (auto v = f.Get("normals")) p.set_normals(*v);
  if (auto v = f.Get("spacing")) p.set_spacing(*v);
  if (auto v = f.Get("mesh-lines")) p.set_mesh_lines(*v);
  p.set_reconstruct(f.Has("reconstruct"));
  p.set_mls(f.Has("mls"));
  return p;
}

int Submit(const Flags& f, client::Client& c) {
  const bool by_path = f.Get("server-path").has_value();
  if (f.positional().size() != (by_path ? 0u : 1u)) {
    std::fprintf(stderr, "usage: symscan submit INPUT|--server-path PATH [--kind detect|features] [--priority N] "
                         "[--idempotency-key K] [engine options]\n");
    return kExitUsage;
  }
  auto params = ParametersFromFlags(f);
  if (!params.ok()) return FailLocal(params.status());
  v1::SubmitJobRequest req;
  *req.mutable_parameters() = *params;
  const std::string kind = f.Get("kind").value_or("detect");
  if (kind == "detect") req.set_kind(v1::JOB_KIND_DETECT);
  else if (kind == "features") req.set_kind(v1::JOB_KIND_FEATURES);
  else return FailLocal(InvalidArgumentError("--kind must be 'detect' or 'features'"));
  auto prio = f.GetInt("priority", INT32_MIN, INT32_MAX);
  if (!prio.ok()) return FailLocal(prio.status());
  if (*prio) req.set_priority(static_cast<int>(**prio));
  if (auto k = f.Get("idempotency-key")) req.set_idempotency_key(*k);
  if (by_path) {
    req.set_server_path(*f.Get("server-path"));
  } else {
    ProgressPrinter printer;
    const bool quiet = f.Has("quiet");
    auto up = c.Upload(f.positional()[0], [&](std::uint64_t done, std::uint64_t total) {
      if (!quiet) printer("upload", total == 0 ? 100 : static_cast<int>(done * 100 / total));
    });
    printer.Finish();
    if (!up.ok()) return Fail(up.status());
    req.set_upload_id(up->upload_id());
    std::fprintf(stderr, "symscan: uploaded %s as %s (%llu bytes, sha256 %s)\n", f.positional()[0].c_str(),
                 up->upload_id().c_str(), static_cast<unsigned long long>(up->committed_size()), up->sha256().c_str());
  }
  auto job = c.Submit(req);
  if (!job.ok()) return Fail(job.status());
  std::printf("%s\n", job->id().c_str());
  std::fflush(stdout);
  return kExitOk;
}

int Watch(const Flags& f, client::Client& c) {
  if (f.positional().size() != 1) {
    std::fprintf(stderr, "usage: symscan watch JOB\n");
    return kExitUsage;
  }
  ProgressPrinter printer;
  const bool quiet = f.Has("quiet");
  auto job = c.Watch(f.positional()[0], [&](const v1::JobEvent& e) {
    if (quiet) return;
    if (e.has_stage()) printer(e.stage().stage(), e.stage().percent());
    else if (e.has_queued()) std::fprintf(stderr, "symscan: queued\n");
    else if (e.has_started()) std::fprintf(stderr, "symscan: running\n");
    else if (!e.message().empty()) std::fprintf(stderr, "symscan: %s\n", e.message().c_str());
  });
  printer.Finish();
  if (!job.ok()) return Fail(job.status());
  std::fprintf(stderr, "symscan: job %s %s%s%s\n", job->id().c_str(), StateWord(job->state()).c_str(),
               job->error().message().empty() ? "" : ": ", job->error().message().c_str());
  return ExitCodeForJob(*job);
}

int Results(const Flags& f, client::Client& c) {
  if (f.positional().size() != 1 || !f.Get("out")) {
    std::fprintf(stderr, "usage: symscan results JOB --out DIR\n");
    return kExitUsage;
  }
  auto m = c.FetchResults(f.positional()[0], *f.Get("out"));
  if (!m.ok()) return Fail(m.status());
  std::uint64_t bytes = 0;
  for (const auto& file : m->files()) bytes += file.size();
  std::fprintf(stderr, "symscan: %d files (%llu bytes), %llu symmetries, %llu instances -> %s\n", m->files_size(),
               static_cast<unsigned long long>(bytes), static_cast<unsigned long long>(m->symmetries()),
               static_cast<unsigned long long>(m->instances()), f.Get("out")->c_str());
  return kExitOk;
}

void PrintJob(const v1::Job& j) {
  std::printf("%s\n", StateWord(j.state()).c_str());
  std::printf("id:        %s\n", j.id().c_str());
  std::printf("kind:      %s\n", j.kind() == v1::JOB_KIND_FEATURES ? "features" : "detect");
  std::printf("input:     %s\n", j.input().c_str());
  std::printf("priority:  %d\n", j.priority());
  if (j.state() == v1::JOB_STATE_RUNNING) std::printf("stage:     %s %d%%\n", j.stage().c_str(), j.percent());
  std::printf("attempts:  %d\n", j.attempts());
  if (j.has_error() && j.error().code() != 0)
    std::printf("error:     %s: %s\n", absl::StatusCodeToString(static_cast<absl::StatusCode>(j.error().code())).c_str(),
                j.error().message().c_str());
  if (!j.idempotency_key().empty()) std::printf("key:       %s\n", j.idempotency_key().c_str());
}

int StatusCmd(const Flags& f, client::Client& c) {
  if (f.positional().size() != 1) {
    std::fprintf(stderr, "usage: symscan status JOB\n");
    return kExitUsage;
  }
  auto job = c.GetJob(f.positional()[0]);
  if (!job.ok()) return Fail(job.status());
  PrintJob(*job);
  return kExitOk;
}

int CancelCmd(const Flags& f, client::Client& c) {
  if (f.positional().size() != 1) {
    std::fprintf(stderr, "usage: symscan cancel JOB\n");
    return kExitUsage;
  }
  auto job = c.Cancel(f.positional()[0]);
  if (!job.ok()) return Fail(job.status());
  std::printf("%s\n", job->state() == v1::JOB_STATE_RUNNING ? "cancelling" : StateWord(job->state()).c_str());
  return kExitOk;
}

int DeleteCmd(const Flags& f, client::Client& c) {
  if (f.positional().size() != 1) {
    std::fprintf(stderr, "usage: symscan delete JOB\n");
    return kExitUsage;
  }
  if (absl::Status s = c.Delete(f.positional()[0]); !s.ok()) return Fail(s);
  return kExitOk;
}

int List(const Flags& f, client::Client& c) {
  v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
  if (auto v = f.Get("state")) {
    auto s = ParseState(*v);
    if (!s.ok()) return FailLocal(s.status());
    state = *s;
  }
  auto size = f.GetInt("page-size", 1, 1000);
  if (!size.ok()) return FailLocal(size.status());
  std::string token = f.Get("page-token").value_or("");
  do {
    auto page = c.ListJobs(state, static_cast<int>(size->value_or(100)), token);
    if (!page.ok()) return Fail(page.status());
    for (const auto& j : page->jobs())
      std::printf("%s\t%s\t%s\t%d%%\t%s\n", j.id().c_str(), StateWord(j.state()).c_str(),
                  j.kind() == v1::JOB_KIND_FEATURES ? "features" : "detect", j.percent(), j.input().c_str());
    token = page->next_page_token();
  } while (!token.empty() && !f.Get("page-size"));
  if (!token.empty()) std::fprintf(stderr, "symscan: more jobs: --page-token %s\n", token.c_str());
  return kExitOk;
}

int Health(const Flags& f, client::Client& c) {
  auto s = c.Health(f.Get("service").value_or(""));
  if (!s.ok()) return Fail(s.status());
  std::printf("%s\n", s->c_str());
  return *s == "SERVING" ? kExitOk : kExitUnavailable;
}

}  // namespace

bool IsRemoteCommand(const std::string& command) { return kCommands.count(command) > 0; }

int RunRemoteCommand(const std::string& cmd, const std::vector<std::string>& args) {
  std::set<std::string> valued = kConnectionFlags, switches = {"quiet"};
  if (cmd == "submit") {
    valued = With(With(valued, kParameterFlags), {"kind", "priority", "idempotency-key", "server-path"});
    switches = {"quiet", "reconstruct", "mls"};
  } else if (cmd == "results") {
    valued = With(valued, {"out"});
  } else if (cmd == "list") {
    valued = With(valued, {"state", "page-size", "page-token"});
  } else if (cmd == "health") {
    valued = With(valued, {"service"});
  }
  auto flags = Flags::Parse(args, valued, switches);
  if (!flags.ok()) return FailLocal(flags.status());
  auto client = ConnectFromFlags(*flags);
  if (!client.ok()) return Fail(client.status());
  client::Client& c = **client;
  if (cmd == "submit") return Submit(*flags, c);
  if (cmd == "watch") return Watch(*flags, c);
  if (cmd == "results") return Results(*flags, c);
  if (cmd == "status") return StatusCmd(*flags, c);
  if (cmd == "cancel") return CancelCmd(*flags, c);
  if (cmd == "delete") return DeleteCmd(*flags, c);
  if (cmd == "list") return List(*flags, c);
  return Health(*flags, c);
}

}  // namespace symscan::cli
