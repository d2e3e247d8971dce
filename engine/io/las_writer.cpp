#include "engine/io/las_writer.h"

#include <algorithm>
#include <array>
#include <cstring>

#include "engine/io/atomic_file.h"
#include "engine/io/byte_cursor.h"

namespace symscan {
namespace {

constexpr std::array<int, 11> kStandardRecord = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
constexpr std::size_t kHeader14 = 375;
constexpr std::size_t kVlrHeader = 54;
constexpr std::size_t kDescriptor = 192;
constexpr std::uint8_t kInt32Type = 6;         // "long" in the Extra Bytes data types
constexpr std::uint8_t kUndocumentedType = 0;  // undocumented extra bytes; options = their count

template <typename T>
void Put(std::string& s, std::size_t at, T v) {
  std::memcpy(s.data() + at, &v, sizeof(T));
}

void PutText(std::string& s, std::size_t at, const std::string& text, std::size_t width) {
  std::memcpy(s.data() + at, text.data(), std::min(text.size(), width));
}

std::string Descriptor(std::uint8_t type, std::uint8_t options, const std::string& name, const std::string& description,
                       std::int64_t no_data) {
  std::string d(kDescriptor, '\0');
  d[2] = static_cast<char>(type);
  d[3] = static_cast<char>(options);
  PutText(d, 4, name, 32);
  Put(d, 40, no_data);
  PutText(d, 160, description, 32);
  return d;
}

}  // namespace

Status WriteLasWithLabels(const std::string& path, std::string_view src, const std::vector<LasLabel>& labels) {
  using io_internal::LoadLe;
  const std::string W = "WriteLasWithLabels";
  if (src.size() < 227 || src.substr(0, 4) != "LASF") return InvalidArgumentError(W + ": the source is not a LAS file");
  const char* h = src.data();
  const int minor = static_cast<unsigned char>(h[25]);
  if (h[24] != 1 || minor > 4) return InvalidArgumentError(W + ": the source's LAS version is not 1.0-1.4");
  const std::uint16_t header_size = LoadLe<std::uint16_t>(h + 94);
  const std::uint32_t point_offset = LoadLe<std::uint32_t>(h + 96);
  const std::uint32_t vlr_count = LoadLe<std::uint32_t>(h + 100);
  const auto raw_format = static_cast<unsigned char>(h[104]);
  if (raw_format & 0xC0) return InvalidArgumentError(W + ": the source is LAZ-compressed");
  const int format = raw_format;
  if (format > 10) return InvalidArgumentError(W + ": the source's point format " + std::to_string(format) + " is not 0-10");
  const std::uint16_t record_length = LoadLe<std::uint16_t>(h + 105);
  if (header_size < 227 || header_size > point_offset || point_offset > src.size() || record_length < kStandardRecord[format])
    return InvalidArgumentError(W + ": the source's header is inconsistent");
  const bool v14 = minor == 4 && header_size >= kHeader14;
  std::uint64_t count = LoadLe<std::uint32_t>(h + 107);
  if (v14 && LoadLe<std::uint64_t>(h + 247) > 0) count = LoadLe<std::uint64_t>(h + 247);
  if (count > (src.size() - point_offset) / record_length) return InvalidArgumentError(W + ": the source's point records are truncated");
  for (const LasLabel& l : labels) {
    if (l.name.empty() || l.name.size() > 32 || l.description.size() > 32)
      return InvalidArgumentError(W + ": label name '" + l.name + "' must be 1-32 characters (description up to 32)");
    if (l.values.size() != count)
      return InvalidArgumentError(W + ": label '" + l.name + "' has " + std::to_string(l.values.size()) + " values for " +
                                  std::to_string(count) + " point records");
  }
  const std::size_t added = 4 * labels.size();
  if (record_length + added > 65535) return InvalidArgumentError(W + ": the point records would exceed 65535 bytes");

  // The VLRs: every one is copied except an Extra Bytes record, whose descriptors are merged.
  std::string vlrs, descriptors;
  std::size_t at = header_size, copied_vlrs = 0;
  for (std::uint32_t k = 0; k < vlr_count; ++k) {
    if (at + kVlrHeader > point_offset) return InvalidArgumentError(W + ": the source's VLRs run into its point data");
    const std::string user(h + at + 2, strnlen(h + at + 2, 16));
    const std::uint16_t id = LoadLe<std::uint16_t>(h + at + 18), length = LoadLe<std::uint16_t>(h + at + 20);
    if (at + kVlrHeader + length > point_offset) return InvalidArgumentError(W + ": the source's VLRs run into its point data");
    if (user == "LASF_Spec" && id == 4) {
      descriptors.append(h + at + kVlrHeader, length);
    } else {
      vlrs.append(h + at, kVlrHeader + length);
      ++copied_vlrs;
    }
    at += kVlrHeader + length;
  }
  const std::string padding(h + at, point_offset - at);  // bytes some writers leave before the points
  const std::size_t extra = record_length - static_cast<std::size_t>(kStandardRecord[format]);
  if (descriptors.size() % kDescriptor != 0) return InvalidArgumentError(W + ": the source's Extra Bytes record is malformed");
  if (descriptors.empty() && extra > 0) descriptors = Descriptor(kUndocumentedType, static_cast<std::uint8_t>(std::min<std::size_t>(extra, 255)), "", "", 0);
  for (const LasLabel& l : labels) descriptors += Descriptor(kInt32Type, 1, l.name, l.description, l.no_data);
  if (descriptors.size() > 65535) return InvalidArgumentError(W + ": too many extra bytes descriptors");
  std::string eb(kVlrHeader, '\0');
  PutText(eb, 2, "LASF_Spec", 16);
  Put(eb, 18, std::uint16_t{4});
  Put(eb, 20, static_cast<std::uint16_t>(descriptors.size()));
  PutText(eb, 22, "Extra Bytes", 32);
  vlrs += eb + descriptors;

  // The header: the source's fields, then the 1.4 ones.
  std::string out(h, std::min<std::size_t>(header_size, kHeader14));
  out.resize(kHeader14, '\0');
  const std::uint64_t new_offset = kHeader14 + vlrs.size() + padding.size();
  if (new_offset > UINT32_MAX) return InvalidArgumentError(W + ": the VLRs are too large");
  out[25] = 4;
  Put(out, 94, static_cast<std::uint16_t>(kHeader14));
  Put(out, 96, static_cast<std::uint32_t>(new_offset));
  Put(out, 100, static_cast<std::uint32_t>(copied_vlrs + 1));
  Put(out, 105, static_cast<std::uint16_t>(record_length + added));
  std::array<std::uint64_t, 15> returns{};
  if (v14) {
    for (int k = 0; k < 15; ++k) returns[static_cast<std::size_t>(k)] = LoadLe<std::uint64_t>(h + 255 + 8 * k);
  } else {
    for (int k = 0; k < 5; ++k) returns[static_cast<std::size_t>(k)] = LoadLe<std::uint32_t>(h + 111 + 4 * k);
  }
  // Formats 6-10 must leave the legacy counts 0; 0-5 keep them while they fit.
  const bool legacy = format <= 5 && count <= UINT32_MAX;
  Put(out, 107, static_cast<std::uint32_t>(legacy ? count : 0));
  for (int k = 0; k < 5; ++k) Put(out, 111 + 4 * k, static_cast<std::uint32_t>(legacy ? returns[static_cast<std::size_t>(k)] : 0));
  Put(out, 247, count);
  for (int k = 0; k < 15; ++k) Put(out, 255 + 8 * k, returns[static_cast<std::size_t>(k)]);
  // Waveform data and EVLRs after the points move with them.
  const std::uint64_t old_end = point_offset + count * record_length;
  const std::uint64_t new_end = new_offset + count * (record_length + added);
  const auto moved = [&](std::uint64_t where) { return where >= old_end ? where - old_end + new_end : where; };
  Put(out, 227, v14 ? moved(LoadLe<std::uint64_t>(h + 227)) : std::uint64_t{0});
  Put(out, 235, v14 && LoadLe<std::uint32_t>(h + 243) > 0 ? moved(LoadLe<std::uint64_t>(h + 235)) : std::uint64_t{0});
  Put(out, 243, v14 ? LoadLe<std::uint32_t>(h + 243) : std::uint32_t{0});
  out += vlrs;
  out += padding;

  AtomicFile f(path, W);
  SYMSCAN_RETURN_IF_ERROR(f.Open());
  SYMSCAN_RETURN_IF_ERROR(f.Write(out));
  constexpr std::uint64_t kBatch = 65536;
  std::string buf;
  for (std::uint64_t s = 0; s < count; s += kBatch) {
    const std::uint64_t e = std::min(count, s + kBatch);
    buf.clear();
    for (std::uint64_t i = s; i < e; ++i) {
      buf.append(h + point_offset + i * record_length, record_length);
      for (const LasLabel& l : labels) buf.append(reinterpret_cast<const char*>(&l.values[i]), 4);
    }
    SYMSCAN_RETURN_IF_ERROR(f.Write(buf));
  }
  if (old_end < src.size()) SYMSCAN_RETURN_IF_ERROR(f.Write(src.substr(old_end)));
  return f.Commit();
}

}  // namespace symscan
