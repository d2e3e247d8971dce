// AtomicFile: writes a file so readers see either the old content or the complete new one:
// data goes to "<path>.tmp", is flushed and fsynced, then renamed over `path`. A file that is
// never committed is removed. Used by every writer (results are never half-written). A path
// that exists and is neither a regular file nor a directory (/dev/null, a FIFO) is written in
// place, since renaming over it would replace the device or pipe with a regular file.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

#include "engine/core/status.h"

namespace symscan {

class AtomicFile {
 public:
  // `writer` names the caller in error messages ("WritePly").
  AtomicFile(std::string path, std::string writer);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  Status Open();
  Status Write(std::string_view bytes);
  // Flush, fsync, rename. The object is finished afterwards.
  Status Commit();

 private:
  std::string path_, tmp_, writer_;
  std::FILE* file_ = nullptr;
  bool direct_ = false;  // writing `path_` itself (a device or a pipe)
};

// One-shot helper: the whole content at once.
Status WriteFileAtomically(const std::string& path, std::string_view bytes, const std::string& writer);

// WriteFileAtomically for the engine's text outputs (result.json, stats.json, bases.json);
// errors name WriteTextFile.
Status WriteTextFile(const std::string& path, std::string_view text);

}  // namespace symscan
