#include "client/cli/remote_commands.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <optional>

#include "client/cli/engine_options.h"
#include "client/cli/exit_codes.h"
#include "client/cli/progress_printer.h"
#include "client/sdk/symscan_client.h"
#include "engine/pipeline/features_option_names.h"

namespace symscan::cli {
namespace {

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

// A finished job's exit code: 0 exactly when it succeeded.
int ExitCodeForJob(const v1::Job& job) {
  if (job.state() == v1::JOB_STATE_SUCCEEDED) return kExitOk;
  if (job.state() == v1::JOB_STATE_CANCELLED) return kExitCancelled;
  const absl::Status s(static_cast<absl::StatusCode>(job.error().code()), job.error().message());
  if (s.code() == absl::StatusCode::kInvalidArgument) return kExitBadInput;  // the job's input, not our flags
  const int code = ExitCodeForRpc(s);
  return code == kExitOk ? kExitFailure : code;
}

// --server, --token, --tls-* (with their environment variables) and --quiet: every remote command.
struct Connection {
  client::ClientOptions options;
  bool quiet = false;
};

void AddConnectionOptions(CLI::App& c, Connection& conn) {
  c.add_option("--server", conn.options.server, "ADDR:PORT of symscan-server")->envname("SYMSCAN_SERVER")->capture_default_str();
  c.add_option("--token", conn.options.token, "bearer token; empty = none")->envname("SYMSCAN_TOKEN");
  c.add_option("--tls-ca", conn.options.tls_ca, "PEM CA of the server's certificate: connect over TLS")->envname("SYMSCAN_TLS_CA");
  c.add_option("--tls-cert", conn.options.tls_cert, "PEM client certificate, for servers that require one (mTLS)")
      ->envname("SYMSCAN_TLS_CERT");
  c.add_option("--tls-key", conn.options.tls_key, "PEM private key of --tls-cert")->envname("SYMSCAN_TLS_KEY");
  c.add_flag("--quiet", conn.quiet, "no progress output");
}

// Connects; a token about to travel without TLS is said so on stderr (unless --quiet).
absl::StatusOr<std::unique_ptr<client::Client>> ConnectTo(const Connection& conn) {
  const client::ClientOptions& o = conn.options;
  if (!o.token.empty() && o.tls_ca.empty() && o.tls_cert.empty() && !conn.quiet)
    std::fprintf(stderr, "symscan: warning: the token goes to %s without TLS (--tls-ca FILE encrypts it)\n", o.server.c_str());
  return client::Client::Connect(o);
}

// The settings given on the command line as Parameters; the others stay unset, so the server
// applies its own defaults and limits (threads, max_points).
v1::Parameters ParametersFromSpec(const CLI::App& c, const JobSpec& spec) {
  const auto given = [&c](const char* flag) { return c.count(flag) > 0; };
  const FeaturesOptions& f = spec.detect.features;
  const SymmetryDetectionOptions& s = spec.detect.symmetry;
  v1::Parameters p;
  if (f.epsilon_res) p.set_epsilon_res(*f.epsilon_res);
  if (given("--seed")) p.set_seed(f.seed);
  if (given("--threads")) p.set_threads(f.threads);
  if (given("--max-outer")) p.set_max_outer(s.max_outer);
  if (given("--min-points")) p.set_min_points(s.min_points);
  if (given("--inner-trials")) p.set_inner_trials(s.inner.trials);
  if (given("--candidates")) p.set_candidates(s.candidates.candidates);
  if (given("--min-match-score")) p.set_min_match_score(s.inner.min_match_score);
  if (given("--max-failed-rounds")) p.set_max_failed_rounds(s.max_failed_rounds);
  if (given("--lattice-rounds")) p.set_lattice_rounds(s.lattice.rounds);
  if (given("--max-points")) p.set_max_points(spec.read.max_points);
  if (given("--non-finite"))
    p.set_non_finite(spec.read.non_finite == NonFinitePolicy::kReject ? v1::NON_FINITE_POLICY_REJECT : v1::NON_FINITE_POLICY_DROP);
  if (given("--normals")) p.set_normals(NormalsModeName(f.normals));
  if (given("--spacing-statistic")) p.set_spacing_statistic(SpacingStatisticName(f.spacing_statistic));
  if (given("--mesh-lines")) p.set_mesh_lines(MeshLinesModeName(f.mesh_lines));
  p.set_mls_projection(f.mls_projection);
  p.set_border_lines(f.border_lines);
  p.set_reconstruct(spec.detect.reconstruct);
  if (given("--tile-size")) p.set_tile_size(spec.tiling.size);
  if (spec.tiling.overlap) p.set_tile_overlap(*spec.tiling.overlap);
  return p;
}

struct SubmitCommand {
  Connection conn;
  std::optional<std::string> input;
  std::optional<std::string> server_path;
  int priority = 0;
  std::string idempotency_key;
  JobSpec spec;
  const CLI::App* command = nullptr;  // which options were given
};

int Submit(const SubmitCommand& a) {
  if (a.input.has_value() == a.server_path.has_value()) {
    std::fprintf(stderr, "symscan: submit takes INPUT or --server-path PATH (see symscan submit --help)\n");
    return kExitUsage;
  }
  // The engine's own check, before anything is uploaded; the server runs the same one.
  if (Status s = a.spec.Validate(); !s.ok()) return FailLocal(s);
  auto connected = ConnectTo(a.conn);
  if (!connected.ok()) return Fail(connected.status());
  client::Client& c = **connected;
  v1::SubmitJobRequest req;
  *req.mutable_parameters() = ParametersFromSpec(*a.command, a.spec);
  req.set_kind(a.spec.kind == JobKind::kFeatures ? v1::JOB_KIND_FEATURES : v1::JOB_KIND_DETECT);
  req.set_priority(a.priority);
  req.set_idempotency_key(a.idempotency_key);
  if (a.server_path) {
    req.set_server_path(*a.server_path);
  } else {
    // With an idempotency key the upload id follows from the key and the file's content, so
    // a retried submit finds the bytes already on the server and returns the first job.
    std::string upload_id, sha256;
    if (!a.idempotency_key.empty()) {
      auto sha = client::FileSha256(*a.input);
      if (!sha.ok()) return Fail(sha.status());
      sha256 = *sha;
      upload_id = client::IdempotentUploadId(a.idempotency_key, sha256);
    }
    ProgressPrinter printer;
    auto up = c.Upload(*a.input, [&](std::uint64_t done, std::uint64_t total) {
      if (!a.conn.quiet) printer("upload", total == 0 ? 100 : static_cast<int>(done * 100 / total));
    }, upload_id, sha256);
    printer.Finish();
    if (!up.ok()) return Fail(up.status());
    req.set_upload_id(up->upload_id());
    std::fprintf(stderr, "symscan: uploaded %s as %s (%llu bytes, sha256 %s)\n", a.input->c_str(), up->upload_id().c_str(),
                 static_cast<unsigned long long>(up->committed_size()), up->sha256().c_str());
  }
  auto job = c.Submit(req);
  if (!job.ok()) return Fail(job.status());
  std::printf("%s\n", job->id().c_str());
  std::fflush(stdout);
  return kExitOk;
}

// watch, results, status, cancel, delete: one job.
struct JobCommand {
  Connection conn;
  std::string job;
  std::string out;  // results only
};

int Watch(const JobCommand& a, client::Client& c) {
  ProgressPrinter printer;
  auto job = c.Watch(a.job, [&](const v1::JobEvent& e) {
    if (a.conn.quiet) return;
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

int Results(const JobCommand& a, client::Client& c) {
  auto m = c.FetchResults(a.job, a.out);
  if (!m.ok()) return Fail(m.status());
  std::uint64_t bytes = 0;
  for (const auto& file : m->files()) bytes += file.size();
  std::fprintf(stderr, "symscan: %d files (%llu bytes), %llu symmetries, %llu instances -> %s\n", m->files_size(),
               static_cast<unsigned long long>(bytes), static_cast<unsigned long long>(m->symmetries()),
               static_cast<unsigned long long>(m->instances()), a.out.c_str());
  for (const std::string& w : m->warnings()) std::fprintf(stderr, "symscan: warning: %s\n", w.c_str());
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


int StatusCmd(const JobCommand& a, client::Client& c) {
  auto job = c.GetJob(a.job);
  if (!job.ok()) return Fail(job.status());
  PrintJob(*job);
  return kExitOk;
}

int CancelCmd(const JobCommand& a, client::Client& c) {
  auto job = c.Cancel(a.job);
  if (!job.ok()) return Fail(job.status());
  std::printf("%s\n", job->state() == v1::JOB_STATE_RUNNING ? "cancelling" : StateWord(job->state()).c_str());
  return kExitOk;
}

int DeleteCmd(const JobCommand& a, client::Client& c) {
  if (absl::Status s = c.Delete(a.job); !s.ok()) return Fail(s);
  return kExitOk;
}

struct ListCommand {
  Connection conn;
  v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
  std::optional<int> page_size;  // unset: every page, 100 jobs at a time
  std::string page_token;
};

int List(const ListCommand& a, client::Client& c) {
  std::string token = a.page_token;
  do {
    auto page = c.ListJobs(a.state, a.page_size.value_or(100), token);
    if (!page.ok()) return Fail(page.status());
    for (const auto& j : page->jobs())
      std::printf("%s\t%s\t%s\t%d%%\t%s\n", j.id().c_str(), StateWord(j.state()).c_str(),
                  j.kind() == v1::JOB_KIND_FEATURES ? "features" : "detect", j.percent(), j.input().c_str());
    token = page->next_page_token();
  } while (!token.empty() && !a.page_size);
  if (!token.empty()) std::fprintf(stderr, "symscan: more jobs: --page-token %s\n", token.c_str());
  return kExitOk;
}

struct HealthCommand {
  Connection conn;
  std::string service;
};

int Health(const HealthCommand& a, client::Client& c) {
  auto s = c.Health(a.service);
  if (!s.ok()) return Fail(s.status());
  std::printf("%s\n", s->c_str());
  return *s == "SERVING" ? kExitOk : kExitUnavailable;
}

// Connects, then runs `run`; the exit code of either.
template <typename Command, typename Run>
int Connected(const Command& a, Run run) {
  auto c = ConnectTo(a.conn);
  if (!c.ok()) return Fail(c.status());
  return run(a, **c);
}

// A subcommand on one job: JOB, the connection options (and --out DIR when `with_out`), then `run`.
template <typename Run>
void AddJobCommand(CLI::App& app, const char* name, const char* help, bool with_out, int& exit_code, Run run) {
  CLI::App* c = app.add_subcommand(name, help);
  auto a = std::make_shared<JobCommand>();
  c->add_option("job", a->job, "the job id (j-...)")->required();
  if (with_out) c->add_option("--out", a->out, "the directory to write the job's files to")->required();
  AddConnectionOptions(*c, a->conn);
  c->callback([a, run, &exit_code] { exit_code = Connected(*a, run); });
}

}  // namespace

void AddRemoteCommands(CLI::App& app, int& exit_code) {
  {
    CLI::App* c = app.add_subcommand("submit", "upload INPUT (resumable) and queue a job; prints the job id on stdout");
    auto a = std::make_shared<SubmitCommand>();
    a->command = c;
    c->add_option("input", a->input, "the scan or mesh to upload");
    c->add_option("--server-path", a->server_path, "instead of INPUT: a file under the server's data root");
    AddChoiceOption(*c, "--kind", {"detect", "features"}, 0,
                    [a](std::size_t i) { a->spec.kind = i == 1 ? JobKind::kFeatures : JobKind::kDetect; }, "the job's kind");
    c->add_option("--priority", a->priority, "higher runs first")->capture_default_str();
    c->add_option("--idempotency-key", a->idempotency_key, "resubmitting with the same key returns the same job");
    AddConnectionOptions(*c, a->conn);
    AddDetectOptions(*c, a->spec);
    c->callback([a, &exit_code] { exit_code = Submit(*a); });
  }
  AddJobCommand(app, "watch", "follow a job's progress; exits 0 exactly when it succeeded", false, exit_code, Watch);
  AddJobCommand(app, "results", "download a job's output directory (as `detect --out DIR`); resumable", true, exit_code, Results);
  AddJobCommand(app, "status", "first line: queued|running|succeeded|failed|cancelled, then details", false, exit_code, StatusCmd);
  AddJobCommand(app, "cancel", "cancel a queued or running job", false, exit_code, CancelCmd);
  AddJobCommand(app, "delete", "delete a finished job and its stored results", false, exit_code, DeleteCmd);
  {
    CLI::App* c = app.add_subcommand("list", "one job per line: id, state, kind, percent, input");
    auto a = std::make_shared<ListCommand>();
    const std::vector<v1::JobState> states = {v1::JOB_STATE_UNSPECIFIED, v1::JOB_STATE_QUEUED, v1::JOB_STATE_RUNNING,
                                              v1::JOB_STATE_SUCCEEDED, v1::JOB_STATE_FAILED, v1::JOB_STATE_CANCELLED};
    std::vector<std::string> names = {"any"};
    for (std::size_t i = 1; i < states.size(); ++i) names.push_back(StateWord(states[i]));
    AddChoiceOption(*c, "--state", names, 0, [a, states](std::size_t i) { a->state = states[i]; }, "only jobs in this state");
    c->add_option("--page-size", a->page_size, "one page of this many jobs (default: every page)")->check(CLI::Range(1, 1000));
    c->add_option("--page-token", a->page_token, "the page after the one that printed this token");
    AddConnectionOptions(*c, a->conn);
    c->callback([a, &exit_code] { exit_code = Connected(*a, List); });
  }
  {
    CLI::App* c = app.add_subcommand("health", "prints SERVING (exit 0) or NOT_SERVING (exit 5)");
    auto a = std::make_shared<HealthCommand>();
    c->add_option("--service", a->service, "a named service (empty = the server as a whole)");
    AddConnectionOptions(*c, a->conn);
    c->callback([a, &exit_code] { exit_code = Connected(*a, Health); });
  }
}

}  // namespace symscan::cli
