#include "server/objects/s3_object_store.h"

#include <curl/curl.h>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <atomic>
#include <unistd.h>

#include "server/uploads/sha256.h"

namespace symscan::server {
namespace fs = std::filesystem;
namespace {

constexpr std::uint64_t kMinPart = 5ull << 20;
constexpr std::uint64_t kMaxPart = 5ull << 30;

void GlobalInit() {
  static std::once_flag once;
  std::call_once(once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
}

// RFC 3986 unreserved characters stay, everything else is %XX ('/' too unless `keep_slash`).
std::string Escape(const std::string& s, bool keep_slash) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || (keep_slash && c == '/')) {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

// The text of the first <tag>...</tag> in `xml` (S3's responses are flat enough for this).
std::string XmlValue(const std::string& xml, const std::string& tag, std::size_t from = 0, std::size_t* end = nullptr) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const auto b = xml.find(open, from);
  if (b == std::string::npos) return "";
  const auto e = xml.find(close, b + open.size());
  if (e == std::string::npos) return "";
  if (end) *end = e + close.size();
  std::string v = xml.substr(b + open.size(), e - b - open.size());
  // The five XML entities.
  for (const auto& [ent, ch] : std::vector<std::pair<std::string, std::string>>{
           {"&quot;", "\""}, {"&apos;", "'"}, {"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}}) {
    for (auto p = v.find(ent); p != std::string::npos; p = v.find(ent, p + ch.size())) v.replace(p, ent.size(), ch);
  }
  return v;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

struct S3ObjectStore::Request {
  std::string method = "GET";
  std::string path;                    // escaped, starting with /BUCKET
  std::string query;                   // escaped, without '?'
  const std::string* body = nullptr;   // payload (PUT/POST)
  std::vector<std::string> headers;    // "Name: value"
  std::FILE* sink = nullptr;           // the response body goes here instead of Response::body
  std::string what;                    // for errors: "PUT uploads/x.ply"
};

struct S3ObjectStore::Response {
  long http = 0;
  std::string body;
  std::map<std::string, std::string> headers;  // lower-case names
};

Status S3Options::Validate() const {
  if (bucket.empty()) return InvalidArgumentError("object-store: the bucket is empty (s3://BUCKET[/PREFIX])");
  if (part_bytes < kMinPart || part_bytes > kMaxPart) return InvalidArgumentError("s3-part-mib must be in [5, 5120]");
  if (!endpoint.empty() && endpoint.rfind("http://", 0) != 0 && endpoint.rfind("https://", 0) != 0)
    return InvalidArgumentError("s3-endpoint: '" + endpoint + "' is not an http:// or https:// URL");
  if (access_key_id.empty() != secret_access_key.empty())
    return InvalidArgumentError("s3-access-key-id and s3-secret-access-key go together");
  if (access_key_id.empty())
    return InvalidArgumentError("object-store: no credentials (s3-access-key-id and s3-secret-access-key, or AWS_ACCESS_KEY_ID "
                                "and AWS_SECRET_ACCESS_KEY in the environment)");
  return Status::Ok();
}

Status ParseS3Url(const std::string& url, S3Options& o) {
  if (url.rfind("s3://", 0) != 0) return InvalidArgumentError("object-store: '" + url + "' is not s3://BUCKET[/PREFIX]");
  const std::string rest = url.substr(5);
  const auto slash = rest.find('/');
  o.bucket = rest.substr(0, slash);
  o.prefix = slash == std::string::npos ? "" : rest.substr(slash + 1);
  while (!o.prefix.empty() && o.prefix.back() == '/') o.prefix.pop_back();
  if (o.bucket.empty() || o.bucket.size() > 63) return InvalidArgumentError("object-store: '" + url + "' has no valid bucket name");
  for (char c : o.bucket)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.'))
      return InvalidArgumentError("object-store: bucket '" + o.bucket + "' may only contain a-z 0-9 - .");
  return Status::Ok();
}

StatusOr<std::unique_ptr<S3ObjectStore>> S3ObjectStore::Open(const S3Options& options) {
  SYMSCAN_RETURN_IF_ERROR(options.Validate());
  GlobalInit();
  S3Options o = options;
  if (o.endpoint.empty()) o.endpoint = "https://s3." + o.region + ".amazonaws.com";
  while (!o.endpoint.empty() && o.endpoint.back() == '/') o.endpoint.pop_back();
  return std::unique_ptr<S3ObjectStore>(new S3ObjectStore(std::move(o)));
}

std::string S3ObjectStore::Describe() const {
  return "s3://" + o_.bucket + (o_.prefix.empty() ? "" : "/" + o_.prefix) + " at " + o_.endpoint;
}

std::string S3ObjectStore::ObjectPath(const std::string& key) const {
  return "/" + Escape(o_.bucket, false) + "/" + Escape(o_.prefix.empty() ? key : o_.prefix + "/" + key, true);
}

StatusOr<S3ObjectStore::Response> S3ObjectStore::Send(const Request& rq) const {
  std::unique_ptr<CURL, void (*)(CURL*)> h(curl_easy_init(), curl_easy_cleanup);
  if (!h) return ResourceExhaustedError("S3: cannot create a curl handle");
  Response rs;
  const std::string url = o_.endpoint + rq.path + (rq.query.empty() ? "" : "?" + rq.query);
  CURL* c = h.get();
  curl_easy_setopt(c, CURLOPT_URL, url.c_str());
  curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT, static_cast<long>(o_.connect_timeout_s));
  // No cap on a whole transfer (a 16 GiB scan takes minutes); a stalled one is ended instead:
  // below 1 KB/s for `timeout_s` seconds.
  curl_easy_setopt(c, CURLOPT_LOW_SPEED_LIMIT, 1024L);
  curl_easy_setopt(c, CURLOPT_LOW_SPEED_TIME, static_cast<long>(o_.timeout_s));
  const std::string sigv4 = "aws:amz:" + o_.region + ":s3";
  curl_easy_setopt(c, CURLOPT_AWS_SIGV4, sigv4.c_str());
  curl_easy_setopt(c, CURLOPT_USERNAME, o_.access_key_id.c_str());
  curl_easy_setopt(c, CURLOPT_PASSWORD, o_.secret_access_key.c_str());
  const std::string empty;
  const std::string& payload = rq.body ? *rq.body : empty;
  auto payload_hash = Sha256Hex(payload);
  if (!payload_hash.ok()) return payload_hash.status();
  curl_slist* headers = nullptr;
  std::vector<std::string> all = rq.headers;
  all.push_back("x-amz-content-sha256: " + *payload_hash);
  if (rq.method == "PUT" || rq.method == "POST") all.push_back("Content-Type: application/octet-stream");
  all.push_back("Expect:");  // no 100-continue round trip
  for (const std::string& s : all) headers = curl_slist_append(headers, s.c_str());
  std::unique_ptr<curl_slist, void (*)(curl_slist*)> header_guard(headers, curl_slist_free_all);
  curl_easy_setopt(c, CURLOPT_HTTPHEADER, headers);
  if (rq.method == "HEAD") {
    curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
  } else if (rq.method != "GET") {
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, rq.method.c_str());
  }
  if (rq.method == "PUT" || rq.method == "POST") {
    curl_easy_setopt(c, CURLOPT_POSTFIELDS, payload.data());
    curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(payload.size()));
  }
  struct Sink {
    Response* rs;
    std::FILE* file;
  } sink{&rs, rq.sink};
  curl_easy_setopt(c, CURLOPT_WRITEDATA, &sink);
  curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, +[](char* p, std::size_t, std::size_t n, void* u) -> std::size_t {
    auto* s = static_cast<Sink*>(u);
    if (s->file) return std::fwrite(p, 1, n, s->file);
    s->rs->body.append(p, n);
    return n;
  });
  curl_easy_setopt(c, CURLOPT_HEADERDATA, &rs);
  curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, +[](char* p, std::size_t, std::size_t n, void* u) -> std::size_t {
    std::string line(p, n);
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
      std::string v = line.substr(colon + 1);
      while (!v.empty() && (v.front() == ' ')) v.erase(v.begin());
      while (!v.empty() && (v.back() == '\r' || v.back() == '\n' || v.back() == ' ')) v.pop_back();
      static_cast<Response*>(u)->headers[Lower(line.substr(0, colon))] = v;
    }
    return n;
  });
  char error[CURL_ERROR_SIZE] = {};
  curl_easy_setopt(c, CURLOPT_ERRORBUFFER, error);
  const CURLcode cc = curl_easy_perform(c);
  if (cc != CURLE_OK)
    return UnavailableError("S3 " + rq.what + " at " + o_.endpoint + ": " + (error[0] ? error : curl_easy_strerror(cc)));
  curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &rs.http);
  if (rs.http >= 200 && rs.http < 300) return rs;
  if (rq.sink) {
    // An error's XML went to the sink: read it back (it is short) for the message.
    std::fflush(rq.sink);
    std::rewind(rq.sink);
    char buf[4096];
    const std::size_t n = std::fread(buf, 1, sizeof buf, rq.sink);
    rs.body.assign(buf, n);
  }
  const std::string code = XmlValue(rs.body, "Code"), message = XmlValue(rs.body, "Message");
  const std::string m = "S3 " + rq.what + " (" + Describe() + "): HTTP " + std::to_string(rs.http) +
                        (code.empty() ? "" : " " + code) + (message.empty() ? "" : ": " + message);
  if (rs.http == 404) return NotFoundError(m);
  if (rs.http == 403 || rs.http == 401) return FailedPreconditionError(m + " (check the credentials and the bucket policy)");
  if (rs.http == 409 || rs.http == 412) return AbortedError(m);
  if (rs.http >= 500 || rs.http == 429) return UnavailableError(m);
  return InternalError(m);
}

Status S3ObjectStore::CreateBucket() {
  Request rq;
  rq.method = "PUT";
  rq.path = "/" + Escape(o_.bucket, false);
  rq.what = "create bucket " + o_.bucket;
  auto r = Send(rq);
  if (r.ok()) return Status::Ok();
  if (r.status().message().find("BucketAlreadyOwnedByYou") != std::string::npos) return Status::Ok();
  return r.status();
}

Status S3ObjectStore::PutFile(const std::string& key, const std::string& path, const std::string& sha256) {
  std::error_code ec;
  const std::uint64_t size = fs::file_size(path, ec);
  if (ec) return NotFoundError("S3 put " + key + ": cannot read " + path + ": " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("S3 put " + key + ": cannot open " + path);
  const std::string meta = "x-amz-meta-sha256: " + sha256;
  auto read = [&](std::uint64_t n) {
    std::string buf(n, '\0');
    in.read(buf.data(), static_cast<std::streamsize>(n));
    buf.resize(static_cast<std::size_t>(in.gcount()));
    return buf;
  };
  if (size <= o_.part_bytes) {
    const std::string body = read(size);
    if (body.size() != size) return DataLossError("S3 put " + key + ": " + path + " changed while it was read");
    Request rq;
    rq.method = "PUT";
    rq.path = ObjectPath(key);
    rq.body = &body;
    rq.headers = {meta};
    rq.what = "PUT " + key;
    return Send(rq).status();
  }
  // Multipart: create, parts, complete; abort on any failure.
  Request create;
  create.method = "POST";
  create.path = ObjectPath(key);
  create.query = "uploads=";
  create.headers = {meta};
  create.what = "create multipart upload " + key;
  const std::string nothing;
  create.body = &nothing;
  SYMSCAN_ASSIGN_OR_RETURN(Response created, Send(create));
  const std::string upload_id = XmlValue(created.body, "UploadId");
  if (upload_id.empty()) return InternalError("S3 create multipart upload " + key + ": no UploadId in the response");
  auto abort = [&] {
    Request a;
    a.method = "DELETE";
    a.path = ObjectPath(key);
    a.query = "uploadId=" + Escape(upload_id, false);
    a.what = "abort multipart upload " + key;
    (void)Send(a);
  };
  std::string complete = "<CompleteMultipartUpload>";
  std::uint64_t sent = 0;
  for (int part = 1; sent < size; ++part) {
    const std::string body = read(std::min(o_.part_bytes, size - sent));
    if (body.empty()) {
      abort();
      return DataLossError("S3 put " + key + ": " + path + " changed while it was read");
    }
    Request p;
    p.method = "PUT";
    p.path = ObjectPath(key);
    p.query = "partNumber=" + std::to_string(part) + "&uploadId=" + Escape(upload_id, false);
    p.body = &body;
    p.what = "upload part " + std::to_string(part) + " of " + key;
    auto r = Send(p);
    if (!r.ok()) {
      abort();
      return r.status();
    }
    const std::string etag = r->headers["etag"];
    if (etag.empty()) {
      abort();
      return InternalError("S3 upload part " + std::to_string(part) + " of " + key + ": no ETag in the response");
    }
    complete += "<Part><PartNumber>" + std::to_string(part) + "</PartNumber><ETag>" + etag + "</ETag></Part>";
    sent += body.size();
  }
  complete += "</CompleteMultipartUpload>";
  Request done;
  done.method = "POST";
  done.path = ObjectPath(key);
  done.query = "uploadId=" + Escape(upload_id, false);
  done.body = &complete;
  done.what = "complete multipart upload " + key;
  auto r = Send(done);
  // S3 may answer 200 with an <Error> body to a completion that failed.
  if (r.ok() && r->body.find("<Error>") != std::string::npos) {
    abort();
    return UnavailableError("S3 complete multipart upload " + key + ": " + XmlValue(r->body, "Code") + " " + XmlValue(r->body, "Message"));
  }
  if (!r.ok()) abort();
  return r.status();
}

Status S3ObjectStore::GetFile(const std::string& key, const std::string& path) {
  // A name of its own per call: two fetches of one key never write one file.
  static std::atomic<std::uint64_t> counter{0};
  const std::string part = path + ".part-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  std::FILE* f = std::fopen(part.c_str(), "w+b");
  if (!f) return InternalError("S3 get " + key + ": cannot write " + part);
  Request rq;
  rq.path = ObjectPath(key);
  rq.sink = f;
  rq.what = "GET " + key;
  auto r = Send(rq);
  const bool closed = std::fclose(f) == 0;
  std::error_code ec;
  if (!r.ok() || !closed) {
    fs::remove(part, ec);
    return r.ok() ? InternalError("S3 get " + key + ": cannot write " + part) : r.status();
  }
  const std::string expected = r->headers["x-amz-meta-sha256"];
  if (!expected.empty()) {
    auto actual = Sha256File(part);
    if (!actual.ok() || *actual != expected) {
      fs::remove(part, ec);
      if (!actual.ok()) return actual.status();
      return DataLossError("S3 get " + key + ": the bytes received have sha256 " + *actual + ", the object records " + expected);
    }
  }
  fs::rename(part, path, ec);
  if (ec) {
    fs::remove(part, ec);
    return InternalError("S3 get " + key + ": cannot rename " + part + " to " + path);
  }
  return Status::Ok();
}

StatusOr<ObjectInfo> S3ObjectStore::Head(const std::string& key) {
  Request rq;
  rq.method = "HEAD";
  rq.path = ObjectPath(key);
  rq.what = "HEAD " + key;
  SYMSCAN_ASSIGN_OR_RETURN(Response r, Send(rq));
  ObjectInfo info;
  info.size = std::strtoull(r.headers["content-length"].c_str(), nullptr, 10);
  info.sha256 = r.headers["x-amz-meta-sha256"];
  return info;
}

StatusOr<std::vector<std::string>> S3ObjectStore::List(const std::string& prefix) {
  const std::string full = o_.prefix.empty() ? prefix : o_.prefix + "/" + prefix;
  std::vector<std::string> keys;
  std::string token;
  for (;;) {
    Request rq;
    rq.path = "/" + Escape(o_.bucket, false);
    // Parameters in canonical (sorted) order.
    rq.query = (token.empty() ? "" : "continuation-token=" + Escape(token, false) + "&") + "list-type=2&prefix=" + Escape(full, false);
    rq.what = "list " + prefix;
    SYMSCAN_ASSIGN_OR_RETURN(Response r, Send(rq));
    std::size_t at = 0;
    for (;;) {
      std::size_t end = 0;
      const auto contents = r.body.find("<Contents>", at);
      if (contents == std::string::npos) break;
      std::string key = XmlValue(r.body, "Key", contents, &end);
      if (end == 0) break;
      at = end;
      if (!o_.prefix.empty()) key = key.substr(o_.prefix.size() + 1);
      keys.push_back(std::move(key));
    }
    if (XmlValue(r.body, "IsTruncated") != "true") break;
    token = XmlValue(r.body, "NextContinuationToken");
    if (token.empty()) break;
  }
  return keys;
}

Status S3ObjectStore::DeletePrefix(const std::string& prefix) {
  SYMSCAN_ASSIGN_OR_RETURN(std::vector<std::string> keys, List(prefix));
  for (const std::string& key : keys) {
    Request rq;
    rq.method = "DELETE";
    rq.path = ObjectPath(key);
    rq.what = "DELETE " + key;
    if (auto r = Send(rq); !r.ok() && r.status().code() != StatusCode::kNotFound) return r.status();
  }
  return Status::Ok();
}

}  // namespace symscan::server
