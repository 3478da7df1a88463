#include "glocal/submaps/persistence.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <string_view>
#include <system_error>

#include "glocal/common/config.h"

namespace glocal::submaps {

namespace {

namespace fs = std::filesystem;

using Magic = std::array<uint8_t, 8>;
constexpr Magic kSubmapMagic = {'G', 'L', 'S', 'U', 'B', 'M', 'A', 'P'};
constexpr Magic kPoseGraphMagic = {'G', 'L', 'P', 'G', 'R', 'A', 'P', 'H'};
constexpr size_t kHeaderCrcOffset = 20;
constexpr size_t kCrcBytes = 4;
constexpr const char* kTemporarySuffix = ".tmp";
constexpr const char* kLockFileName = ".lock";
constexpr double kRotationTolerance = 1e-9;

std::string Hex32(uint32_t value) {
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "0x%08x", value);
  return buffer;
}

std::string Printable(std::span<const uint8_t> bytes) {
  std::string out = "\"";
  for (uint8_t c : bytes) {
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\x%02x", c);
      out += buffer;
    }
  }
  return out + "\"";
}

std::string Number(double value) { return ConfigErrors::Describe(value); }

std::string IndexText(const Eigen::Vector3i& i) {
  return "(" + std::to_string(i.x()) + ", " + std::to_string(i.y()) + ", " + std::to_string(i.z()) +
         ")";
}

uint32_t LoadU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}

uint64_t LoadU64(const uint8_t* p) {
  return static_cast<uint64_t>(LoadU32(p)) | static_cast<uint64_t>(LoadU32(p + 4)) << 32;
}

void StoreU32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

void StoreU64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

// Appends little-endian fields; Finish() fills in the header's size and CRC and appends the
// trailing CRC.
class ByteWriter {
 public:
  ByteWriter(const Magic& magic, uint32_t version, size_t expected_bytes) {
    bytes_.reserve(expected_bytes);
    bytes_.insert(bytes_.end(), magic.begin(), magic.end());
    U32(version);
    U64(0);  // file size, patched by Finish()
    U32(0);  // header CRC, patched by Finish()
  }

  void U8(uint8_t v) { bytes_.push_back(v); }
  void U32(uint32_t v) {
    const size_t at = Grow(4);
    StoreU32(&bytes_[at], v);
  }
  void U64(uint64_t v) {
    const size_t at = Grow(8);
    StoreU64(&bytes_[at], v);
  }
  void I32(int32_t v) { U32(static_cast<uint32_t>(v)); }
  void I64(int64_t v) { U64(static_cast<uint64_t>(v)); }
  void F64(double v) { U64(std::bit_cast<uint64_t>(v)); }
  void Pose(const Pose4Dof& pose) {
    for (int k = 0; k < 3; ++k) F64(pose.position()[k]);
    F64(pose.yaw());
  }
  // Translation, then the rotation matrix row-major.
  void Rigid(const Transform& t) {
    for (int k = 0; k < 3; ++k) F64(t.translation()[k]);
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) F64(t.matrix()(row, col));
    }
  }
  void Information(const Eigen::Matrix4d& information) {
    for (int row = 0; row < 4; ++row) {
      for (int col = 0; col < 4; ++col) F64(information(row, col));
    }
  }

  std::vector<uint8_t> Finish() && {
    StoreU64(&bytes_[12], bytes_.size() + kCrcBytes);
    StoreU32(&bytes_[kHeaderCrcOffset],
             Crc32(std::span<const uint8_t>(bytes_.data(), kHeaderCrcOffset)));
    U32(Crc32(bytes_));
    return std::move(bytes_);
  }

 private:
  size_t Grow(size_t n) {
    const size_t at = bytes_.size();
    bytes_.resize(at + n);
    return at;
  }

  std::vector<uint8_t> bytes_;
};

// Reads little-endian fields of a body; the first read past the end records what was being read,
// later reads return zeros, and the caller checks ok() before using what it read.
class ByteReader {
 public:
  explicit ByteReader(std::span<const uint8_t> body) : body_(body) {}

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  size_t remaining() const { return body_.size() - at_; }
  size_t offset() const { return at_; }

  // False (and an error) unless n more bytes are left for `what`.
  bool Need(size_t n, const std::string& what) {
    if (!ok()) return false;
    if (remaining() >= n) return true;
    error_ = "the body ends inside " + what + " (" + std::to_string(n) + " bytes needed, " +
             std::to_string(remaining()) + " left)";
    return false;
  }
  const uint8_t* Take(size_t n, const char* what) {
    if (!Need(n, what)) return nullptr;
    const uint8_t* p = body_.data() + at_;
    at_ += n;
    return p;
  }
  uint32_t U32(const char* what) {
    const uint8_t* p = Take(4, what);
    return p ? LoadU32(p) : 0;
  }
  uint64_t U64(const char* what) {
    const uint8_t* p = Take(8, what);
    return p ? LoadU64(p) : 0;
  }
  int32_t I32(const char* what) { return static_cast<int32_t>(U32(what)); }
  int64_t I64(const char* what) { return static_cast<int64_t>(U64(what)); }
  double F64(const char* what) { return std::bit_cast<double>(U64(what)); }
  Transform Rigid(const char* what) {
    Transform t = Transform::Identity();
    for (int k = 0; k < 3; ++k) t.translation()[k] = F64(what);
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) t.matrix()(row, col) = F64(what);
    }
    return t;
  }
  Eigen::Matrix4d Information(const char* what) {
    Eigen::Matrix4d m;
    for (int row = 0; row < 4; ++row) {
      for (int col = 0; col < 4; ++col) m(row, col) = F64(what);
    }
    return m;
  }

  // A count followed by records of at least record_bytes each; fails beyond `limit` or beyond
  // what the body can hold.
  std::optional<uint32_t> Count(const char* what, uint32_t limit, size_t record_bytes) {
    const uint32_t n = U32(what);
    if (!ok()) return std::nullopt;
    if (n > limit) {
      error_ = std::string(what) + " " + std::to_string(n) + " exceeds the limit " +
               std::to_string(limit);
      return std::nullopt;
    }
    if (!Need(static_cast<size_t>(n) * record_bytes, std::to_string(n) + " records of " + what)) {
      return std::nullopt;
    }
    return n;
  }

 private:
  std::span<const uint8_t> body_;
  size_t at_ = 0;
  std::string error_;
};

// --- value checks shared by the encoders and the decoders, so whatever is written reads back.

std::optional<std::string> CheckPose(const Pose4Dof& pose, const std::string& what) {
  if (!pose.position().allFinite() || !std::isfinite(pose.yaw())) {
    return what + " is not finite: " + Number(pose.position().x()) + ", " +
           Number(pose.position().y()) + ", " + Number(pose.position().z()) + ", yaw " +
           Number(pose.yaw());
  }
  return std::nullopt;
}

// Reads x, y, z, yaw; the yaw must come back from Pose4Dof unchanged (a wrapped angle), or the
// round trip would not be exact.
std::optional<Pose4Dof> ReadPose(ByteReader& r, const std::string& what, std::string& error) {
  double v[4];
  for (double& x : v) x = r.F64("a pose");
  if (!r.ok()) return std::nullopt;
  const Pose4Dof pose(Vector3(v[0], v[1], v[2]), v[3]);
  if (auto e = CheckPose(pose, what)) {
    error = *e;
    return std::nullopt;
  }
  if (std::bit_cast<uint64_t>(pose.yaw()) != std::bit_cast<uint64_t>(v[3])) {
    error = what + " yaw " + Number(v[3]) + " is not a wrapped angle in [-pi, pi)";
    return std::nullopt;
  }
  return pose;
}

std::optional<std::string> CheckTransform(const Transform& t, const std::string& what) {
  const Eigen::Matrix4d& m = t.matrix();
  if (!m.allFinite()) return what + " is not finite";
  if (m(3, 0) != 0.0 || m(3, 1) != 0.0 || m(3, 2) != 0.0 || m(3, 3) != 1.0) {
    return what + " is not rigid: its last row is not (0, 0, 0, 1)";
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orthogonality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > kRotationTolerance || r.determinant() <= 0.0) {
    return what + " has no rotation matrix: |R^T R - I| = " + Number(orthogonality) +
           ", det R = " + Number(r.determinant()) + " (a rotation has 0 within " +
           Number(kRotationTolerance) + " and +1)";
  }
  return std::nullopt;
}

std::optional<std::string> CheckLayerConfig(const voxel::LayerConfig& config) {
  const ConfigErrors errors = ValidateConfig(config, "layer");
  if (errors.ok()) return std::nullopt;
  std::string text;
  for (const ConfigError& e : errors.errors()) {
    text += (text.empty() ? "" : "; ") + e.path + ": " + e.message;
  }
  return "impossible layer config: " + text;
}

std::optional<std::string> CheckBlockIndex(const voxel::BlockIndex& b, int32_t vps) {
  // A block's voxel indices b * vps .. b * vps + vps - 1 must be int32 (vps is a power of two).
  const int32_t lo = std::numeric_limits<int32_t>::min() / vps;
  const int32_t hi = (std::numeric_limits<int32_t>::max() - (vps - 1)) / vps;
  for (int k = 0; k < 3; ++k) {
    if (b[k] < lo || b[k] > hi) {
      return "block index " + IndexText(b) + " is outside [" + std::to_string(lo) + ", " +
             std::to_string(hi) + "], the range whose voxel indices fit in int32";
    }
  }
  return std::nullopt;
}

std::optional<std::string> CheckVoxel(const voxel::TsdfVoxel& v, int32_t linear) {
  if (v.weight < 0 || v.observations < 0) {
    return "voxel " + std::to_string(linear) + " has weight " + std::to_string(v.weight) +
           " and observations " + std::to_string(v.observations) + " (both must be >= 0)";
  }
  return std::nullopt;
}

std::optional<std::string> CheckUsed(const voxel::TsdfBlock& block) {
  int32_t observed = 0;
  for (const voxel::TsdfVoxel& v : block.voxels()) observed += v.observed() ? 1 : 0;
  if (block.used != observed) {
    return "block " + IndexText(block.index()) + " has used = " + std::to_string(block.used) +
           " but " + std::to_string(observed) + " observed voxels";
  }
  return std::nullopt;
}

std::optional<std::string> CheckScanStamps(SimTime start, SimTime end,
                                           const std::vector<SimTime>& stamps) {
  if (start > end) {
    return "start " + start.ToString() + " is after end " + end.ToString();
  }
  for (size_t i = 0; i < stamps.size(); ++i) {
    if (stamps[i] < start || stamps[i] > end || (i > 0 && stamps[i] < stamps[i - 1])) {
      return "scan " + std::to_string(i) + " stamp " + stamps[i].ToString() +
             " is not in [start, end] = [" + start.ToString() + ", " + end.ToString() +
             "] or is before the previous scan";
    }
  }
  return std::nullopt;
}

// Nodes are in strictly increasing id order (checked before this is used).
bool HasNode(const std::vector<PoseGraphState::Node>& nodes, uint32_t id) {
  const auto it = std::lower_bound(
      nodes.begin(), nodes.end(), id,
      [](const PoseGraphState::Node& node, uint32_t value) { return node.id < value; });
  return it != nodes.end() && it->id == id;
}

// --- the envelope: header, size, checksums.

// Format versions [oldest, newest] are readable.
Status CheckEnvelope(std::span<const uint8_t> bytes, const Magic& magic, uint32_t oldest,
                     uint32_t newest, const char* kind) {
  if (bytes.size() < kPersistenceHeaderBytes) {
    return Error{"truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                 std::to_string(kPersistenceHeaderBytes) + "-byte header (expected " +
                 std::to_string(kPersistenceHeaderBytes - bytes.size()) + " more bytes at least)"};
  }
  const std::span<const uint8_t> stored_magic = bytes.first(magic.size());
  const bool magic_ok = std::equal(magic.begin(), magic.end(), stored_magic.begin());
  const std::string expected_magic = Printable(magic);
  const uint32_t header_crc = Crc32(bytes.first(kHeaderCrcOffset));
  const uint32_t stored_header_crc = LoadU32(&bytes[kHeaderCrcOffset]);
  if (header_crc != stored_header_crc) {
    std::string reason = "header checksum mismatch (stored " + Hex32(stored_header_crc) +
                         ", computed " + Hex32(header_crc) + ")";
    if (!magic_ok) {
      reason += " and bad magic " + Printable(stored_magic) + " (expected " + expected_magic +
                "): not a " + kind + " file, or a corrupt one";
    } else {
      reason += ": the header is corrupt";
    }
    return Error{reason};
  }
  if (!magic_ok) {
    return Error{"bad magic " + Printable(stored_magic) + " (expected " + expected_magic +
                 "): not a " + kind + " file"};
  }
  const uint32_t stored_version = LoadU32(&bytes[8]);
  if (stored_version < oldest || stored_version > newest) {
    return Error{"unsupported format version " + std::to_string(stored_version) + " (supported: " +
                 (oldest == newest ? std::to_string(oldest)
                                   : std::to_string(oldest) + " to " + std::to_string(newest)) +
                 ")"};
  }
  const uint64_t size = LoadU64(&bytes[12]);
  if (size < kPersistenceHeaderBytes + kCrcBytes) {
    return Error{"impossible file size " + std::to_string(size) + " in the header (at least " +
                 std::to_string(kPersistenceHeaderBytes + kCrcBytes) + ")"};
  }
  if (bytes.size() < size) {
    return Error{"truncated: " + std::to_string(bytes.size()) + " of " + std::to_string(size) +
                 " bytes (expected " + std::to_string(size - bytes.size()) + " more bytes)"};
  }
  if (bytes.size() > size) {
    return Error{std::to_string(bytes.size() - size) + " trailing bytes after the " +
                 std::to_string(size) + "-byte file the header declares"};
  }
  const uint32_t crc = Crc32(bytes.first(size - kCrcBytes));
  const uint32_t stored_crc = LoadU32(&bytes[size - kCrcBytes]);
  if (crc != stored_crc) {
    return Error{"checksum mismatch (stored " + Hex32(stored_crc) + ", computed " + Hex32(crc) +
                 "): the file is corrupt"};
  }
  return Status::Ok();
}

std::span<const uint8_t> Body(std::span<const uint8_t> bytes) {
  return bytes.subspan(kPersistenceHeaderBytes, bytes.size() - kPersistenceHeaderBytes - kCrcBytes);
}

Error Failed(const std::string& source, const std::string& reason) {
  return Error{source + ": " + reason};
}

// A body must be consumed exactly; anything left is a writer this code does not know.
std::optional<std::string> CheckBodyEnd(const ByteReader& r) {
  if (r.remaining() == 0) return std::nullopt;
  return std::to_string(r.remaining()) + " unread bytes at the end of the body (offset " +
         std::to_string(kPersistenceHeaderBytes + r.offset()) + ")";
}

// --- files.

std::string Errno(const std::string& what, const fs::path& path) {
  return what + " " + path.string() + ": " + std::strerror(errno);
}

Result<std::vector<uint8_t>> ReadFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error{Errno("cannot open", path)};
  std::vector<uint8_t> bytes;
  struct stat info;
  if (::fstat(fd, &info) == 0 && info.st_size > 0) bytes.reserve(static_cast<size_t>(info.st_size));
  std::array<uint8_t, 1 << 16> chunk;
  while (true) {
    const ssize_t n = ::read(fd, chunk.data(), chunk.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string reason = Errno("cannot read", path);
      ::close(fd);
      return Error{reason};
    }
    if (n == 0) break;
    bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + n);
  }
  ::close(fd);
  return bytes;
}

Status SyncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Error{Errno("cannot open directory", dir)};
  const int result = ::fsync(fd);
  const std::string reason = result != 0 ? Errno("cannot fsync directory", dir) : "";
  ::close(fd);
  if (result != 0) return Error{reason};
  return Status::Ok();
}

// Write to <path>.tmp, fsync, rename over <path>, fsync the directory: after a crash the file is
// either its old version or complete.
Status WriteFileAtomically(const fs::path& path, std::span<const uint8_t> bytes) {
  const fs::path temporary = fs::path(path.string() + kTemporarySuffix);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Error{Errno("cannot create", temporary)};
  auto fail = [&](const std::string& reason, bool close_fd) -> Status {
    if (close_fd) ::close(fd);
    ::unlink(temporary.c_str());
    return Error{reason};
  };
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail(Errno("cannot write", temporary), true);
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) return fail(Errno("cannot fsync", temporary), true);
  if (::close(fd) != 0) return fail(Errno("cannot close", temporary), false);
  if (::rename(temporary.c_str(), path.c_str()) != 0) {
    return fail("cannot rename " + temporary.string() + " to " + path.string() + ": " +
                    std::strerror(errno),
                false);
  }
  return SyncDirectory(path.parent_path());
}

bool IsTemporaryName(const std::string& name) {
  const std::string_view suffix(kTemporarySuffix);
  if (name.size() <= suffix.size() || !name.ends_with(suffix)) return false;
  const std::string target = name.substr(0, name.size() - suffix.size());
  if (target == SubmapStore::kPoseGraphFileName) return true;
  return target.starts_with("submap_") && target.ends_with(".bin");
}

// The id of a submap file name; nullopt for names that are not submap files at all, an error
// for names that look like one but are not canonical.
Result<std::optional<uint32_t>> ParseSubmapFileName(const std::string& name) {
  constexpr std::string_view kPrefix = "submap_";
  constexpr std::string_view kSuffix = ".bin";
  if (name.size() <= kPrefix.size() + kSuffix.size() || !name.starts_with(kPrefix) ||
      !name.ends_with(kSuffix)) {
    return std::optional<uint32_t>();
  }
  const std::string_view digits =
      std::string_view(name).substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  uint64_t id = 0;
  bool ok = digits.size() <= 10;
  for (char c : digits) {
    ok = ok && c >= '0' && c <= '9';
    if (ok) id = id * 10 + static_cast<uint64_t>(c - '0');
  }
  if (!ok || id > std::numeric_limits<uint32_t>::max() ||
      SubmapStore::SubmapFileName(static_cast<uint32_t>(id)) != name) {
    return Error{
        "not a canonical submap file name (expected submap_<id, uint32, zero-padded to "
        "at least 6 digits>.bin)"};
  }
  return std::optional<uint32_t>(static_cast<uint32_t>(id));
}

}  // namespace

uint32_t Crc32(std::span<const uint8_t> bytes) {
  return static_cast<uint32_t>(crc32_z(crc32_z(0L, Z_NULL, 0), bytes.data(), bytes.size()));
}

// --- submaps.

Result<std::vector<uint8_t>> EncodeSubmap(const voxel::Submap& submap) {
  const std::string what = "submap " + std::to_string(submap.id);
  auto fail = [&](const std::string& reason) { return Error{what + ": " + reason}; };
  if (auto e = CheckPose(submap.T_O_M, "T_O_M")) return fail(*e);
  if (submap.scan_stamps.size() != submap.T_O_S.size()) {
    return fail(std::to_string(submap.scan_stamps.size()) + " scan stamps but " +
                std::to_string(submap.T_O_S.size()) + " scan poses");
  }
  if (submap.scan_stamps.size() > kMaxScansPerSubmap) {
    return fail(std::to_string(submap.scan_stamps.size()) + " scans exceed the limit " +
                std::to_string(kMaxScansPerSubmap));
  }
  if (auto e = CheckScanStamps(submap.start, submap.end, submap.scan_stamps)) return fail(*e);
  const voxel::TsdfLayer& tsdf = submap.tsdf;
  if (auto e = CheckLayerConfig(tsdf.config())) return fail(*e);
  if (tsdf.num_blocks() > kMaxBlocksPerSubmap) {
    return fail(std::to_string(tsdf.num_blocks()) + " blocks exceed the limit " +
                std::to_string(kMaxBlocksPerSubmap));
  }
  const int32_t vps = tsdf.config().voxels_per_side;
  const int32_t voxels = tsdf.grid().voxels_per_block();
  const size_t mask_bytes = static_cast<size_t>(voxels) / 8;

  // Everything is checked before anything is encoded; the count of stored voxels sizes the
  // buffer once.
  for (size_t i = 0; i < submap.T_O_S.size(); ++i) {
    if (auto e = CheckTransform(submap.T_O_S[i], "T_O_S of scan " + std::to_string(i))) {
      return fail(*e);
    }
  }
  size_t present_total = 0;
  const std::vector<voxel::BlockIndex> order = tsdf.SortedBlocks();
  for (const voxel::BlockIndex& b : order) {
    const voxel::TsdfBlock& block = *tsdf.Find(b);
    if (auto e = CheckBlockIndex(b, vps)) return fail(*e);
    if (auto e = CheckUsed(block)) return fail(*e);
    for (int32_t i = 0; i < voxels; ++i) {
      if (auto e = CheckVoxel(block.at(i), i)) return fail("block " + IndexText(b) + ": " + *e);
      present_total += block.at(i) == voxel::TsdfVoxel{} ? 0 : 1;
    }
  }
  const size_t expected = kPersistenceHeaderBytes + 64 + submap.scan_stamps.size() * 104 + 16 +
                          order.size() * (16 + mask_bytes) + present_total * 16 + kCrcBytes;

  ByteWriter w(kSubmapMagic, kSubmapFormatVersion, expected);
  w.U32(submap.id);
  w.I64(submap.start.nanoseconds());
  w.I64(submap.end.nanoseconds());
  w.Pose(submap.T_O_M);
  w.U32(static_cast<uint32_t>(submap.scan_stamps.size()));
  for (size_t i = 0; i < submap.scan_stamps.size(); ++i) {
    const Transform& t = submap.T_O_S[i];
    w.I64(submap.scan_stamps[i].nanoseconds());
    w.Rigid(t);
  }
  w.F64(tsdf.config().voxel_size_m);
  w.I32(vps);
  w.U32(static_cast<uint32_t>(order.size()));
  std::vector<uint8_t> mask(mask_bytes);
  for (const voxel::BlockIndex& b : order) {
    const voxel::TsdfBlock& block = *tsdf.Find(b);
    for (int k = 0; k < 3; ++k) w.I32(b[k]);
    w.I32(block.used);
    std::fill(mask.begin(), mask.end(), uint8_t{0});
    for (int32_t i = 0; i < voxels; ++i) {
      if (!(block.at(i) == voxel::TsdfVoxel{})) mask[i / 8] |= static_cast<uint8_t>(1u << (i % 8));
    }
    for (uint8_t byte : mask) w.U8(byte);
    for (int32_t i = 0; i < voxels; ++i) {
      const voxel::TsdfVoxel& v = block.at(i);
      if (v == voxel::TsdfVoxel{}) continue;
      w.I64(v.weighted_distance);
      w.I32(v.weight);
      w.I32(v.observations);
    }
  }
  return std::move(w).Finish();
}

Result<voxel::Submap> DecodeSubmap(std::span<const uint8_t> bytes, const std::string& source) {
  if (Status s = CheckEnvelope(bytes, kSubmapMagic, kSubmapFormatVersion, kSubmapFormatVersion,
                               "glocal submap");
      !s.ok()) {
    return Failed(source, s.reason());
  }
  ByteReader r(Body(bytes));
  std::string error;
  auto fail = [&](const std::string& reason) { return Failed(source, reason); };

  const uint32_t id = r.U32("the id");
  const SimTime start = SimTime::FromNanoseconds(r.I64("the start stamp"));
  const SimTime end = SimTime::FromNanoseconds(r.I64("the end stamp"));
  if (!r.ok()) return fail(r.error());
  const std::optional<Pose4Dof> T_O_M = ReadPose(r, "T_O_M", error);
  if (!r.ok()) return fail(r.error());
  if (!T_O_M) return fail(error);

  const std::optional<uint32_t> scans = r.Count("scan count", kMaxScansPerSubmap, 8 + 12 * 8);
  if (!scans) return fail(r.error());
  std::vector<SimTime> stamps;
  std::vector<Transform> poses;
  stamps.reserve(*scans);
  poses.reserve(*scans);
  for (uint32_t i = 0; i < *scans; ++i) {
    stamps.push_back(SimTime::FromNanoseconds(r.I64("a scan stamp")));
    const Transform t = r.Rigid("a scan pose");
    if (auto e = CheckTransform(t, "T_O_S of scan " + std::to_string(i))) return fail(*e);
    poses.push_back(t);
  }
  if (!r.ok()) return fail(r.error());
  if (auto e = CheckScanStamps(start, end, stamps)) return fail(*e);

  voxel::LayerConfig config;
  config.voxel_size_m = r.F64("the voxel size");
  config.voxels_per_side = r.I32("voxels_per_side");
  if (!r.ok()) return fail(r.error());
  if (auto e = CheckLayerConfig(config)) return fail(*e);
  voxel::TsdfLayer tsdf(config);
  const int32_t voxels = tsdf.grid().voxels_per_block();
  const size_t mask_bytes = static_cast<size_t>(voxels) / 8;

  const std::optional<uint32_t> blocks =
      r.Count("block count", kMaxBlocksPerSubmap, 16 + mask_bytes);
  if (!blocks) return fail(r.error());
  std::optional<voxel::BlockIndex> previous;
  for (uint32_t n = 0; n < *blocks; ++n) {
    voxel::BlockIndex b;
    for (int k = 0; k < 3; ++k) b[k] = r.I32("a block index");
    const int32_t used = r.I32("a block's used count");
    const uint8_t* mask = r.Take(mask_bytes, "a block's presence mask");
    if (!r.ok()) return fail(r.error());
    if (auto e = CheckBlockIndex(b, config.voxels_per_side)) return fail(*e);
    if (previous && !voxel::IndexLess(*previous, b)) {
      return fail("block " + std::to_string(n) + " index " + IndexText(b) +
                  " does not follow block " + IndexText(*previous) +
                  " in IndexLess order (duplicate or unsorted)");
    }
    previous = b;
    voxel::TsdfBlock& block = tsdf.Allocate(b);
    block.used = used;
    for (int32_t i = 0; i < voxels; ++i) {
      if (!((mask[i / 8] >> (i % 8)) & 1u)) continue;
      voxel::TsdfVoxel& v = block.at(i);
      v.weighted_distance = r.I64("a voxel");
      v.weight = r.I32("a voxel");
      v.observations = r.I32("a voxel");
      if (!r.ok()) return fail(r.error());
      if (v == voxel::TsdfVoxel{}) {
        return fail("block " + IndexText(b) + ": voxel " + std::to_string(i) +
                    " is marked present but is all zero");
      }
      if (auto e = CheckVoxel(v, i)) return fail("block " + IndexText(b) + ": " + *e);
    }
    if (auto e = CheckUsed(block)) return fail(*e);
  }
  if (auto e = CheckBodyEnd(r)) return fail(*e);
  return voxel::Submap{
      id, start, end, *T_O_M, std::move(stamps), std::move(poses), std::move(tsdf)};
}

// --- the pose graph.

Result<std::vector<uint8_t>> EncodePoseGraph(const PoseGraphState& state) {
  auto fail = [&](const std::string& reason) { return Error{"pose graph: " + reason}; };
  if (state.nodes.size() > kMaxPoseGraphNodes) {
    return fail(std::to_string(state.nodes.size()) + " nodes exceed the limit " +
                std::to_string(kMaxPoseGraphNodes));
  }
  if (state.loop_closures.size() > kMaxLoopClosures) {
    return fail(std::to_string(state.loop_closures.size()) + " loop closures exceed the limit " +
                std::to_string(kMaxLoopClosures));
  }
  ByteWriter w(kPoseGraphMagic, kPoseGraphFormatVersion,
               kPersistenceHeaderBytes + 28 + state.nodes.size() * 68 +
                   state.loop_closures.size() * 168 + state.waiting_closures.size() * 280 +
                   kCrcBytes);
  w.U64(state.version);
  w.U32(static_cast<uint32_t>(state.nodes.size()));
  for (size_t i = 0; i < state.nodes.size(); ++i) {
    const PoseGraphState::Node& node = state.nodes[i];
    if (i > 0 && node.id <= state.nodes[i - 1].id) {
      return fail("node ids are not strictly increasing: " + std::to_string(node.id) + " after " +
                  std::to_string(state.nodes[i - 1].id));
    }
    const std::string what = "node " + std::to_string(node.id);
    if (auto e = CheckPose(node.T_O_M_odometry, what + " T_O_M_odometry")) return fail(*e);
    if (auto e = CheckPose(node.T_I_M, what + " T_I_M")) return fail(*e);
    w.U32(node.id);
    w.Pose(node.T_O_M_odometry);
    w.Pose(node.T_I_M);
  }
  w.U32(static_cast<uint32_t>(state.loop_closures.size()));
  for (size_t i = 0; i < state.loop_closures.size(); ++i) {
    const RelativePoseEdge& edge = state.loop_closures[i];
    const std::string what = "loop closure " + std::to_string(i) + " (" +
                             std::to_string(edge.id_a) + " -> " + std::to_string(edge.id_b) + ")";
    if (edge.id_a == edge.id_b || !HasNode(state.nodes, edge.id_a) ||
        !HasNode(state.nodes, edge.id_b)) {
      return fail(what + " does not join two different nodes of the graph");
    }
    if (auto e = CheckPose(edge.T_a_b, what + " T_a_b")) return fail(*e);
    if (!edge.information.allFinite()) return fail(what + " information is not finite");
    w.U32(edge.id_a);
    w.U32(edge.id_b);
    w.Pose(edge.T_a_b);
    w.Information(edge.information);
  }
  if (state.loop_closures_optimized > state.loop_closures.size()) {
    return fail(std::to_string(state.loop_closures_optimized) +
                " optimized loop closures of only " + std::to_string(state.loop_closures.size()));
  }
  w.U32(state.loop_closures_optimized);
  if (state.nodes_optimized > state.nodes.size()) {
    return fail(std::to_string(state.nodes_optimized) + " optimized nodes of only " +
                std::to_string(state.nodes.size()));
  }
  w.U32(state.nodes_optimized);
  if (state.waiting_closures.size() > kMaxLoopClosures) {
    return fail(std::to_string(state.waiting_closures.size()) +
                " waiting loop closures exceed the limit " + std::to_string(kMaxLoopClosures));
  }
  w.U32(static_cast<uint32_t>(state.waiting_closures.size()));
  for (size_t i = 0; i < state.waiting_closures.size(); ++i) {
    const LoopClosureInput& c = state.waiting_closures[i];
    const std::string what = "waiting loop closure " + std::to_string(i);
    if (auto e = CheckPose(c.T_Ba_Bb, what + " T_Ba_Bb")) return fail(*e);
    if (!c.information.allFinite()) return fail(what + " information is not finite");
    if (auto e = CheckTransform(c.T_B_S, what + " T_B_S")) return fail(*e);
    w.I64(c.stamp_a.nanoseconds());
    w.I64(c.stamp_b.nanoseconds());
    w.Pose(c.T_Ba_Bb);
    w.Information(c.information);
    w.Rigid(c.T_B_S);
    w.I64(c.received.nanoseconds());
  }
  return std::move(w).Finish();
}

Result<PoseGraphState> DecodePoseGraph(std::span<const uint8_t> bytes, const std::string& source) {
  if (Status s =
          CheckEnvelope(bytes, kPoseGraphMagic, 1, kPoseGraphFormatVersion, "glocal pose graph");
      !s.ok()) {
    return Failed(source, s.reason());
  }
  ByteReader r(Body(bytes));
  std::string error;
  auto fail = [&](const std::string& reason) { return Failed(source, reason); };
  PoseGraphState state;
  state.version = r.U64("the version");
  const std::optional<uint32_t> nodes = r.Count("node count", kMaxPoseGraphNodes, 4 + 8 * 8);
  if (!nodes) return fail(r.error());
  state.nodes.reserve(*nodes);
  for (uint32_t i = 0; i < *nodes; ++i) {
    PoseGraphState::Node node;
    node.id = r.U32("a node id");
    const std::string what = "node " + std::to_string(node.id);
    const std::optional<Pose4Dof> odometry = ReadPose(r, what + " T_O_M_odometry", error);
    if (!odometry) return fail(r.ok() ? error : r.error());
    const std::optional<Pose4Dof> estimate = ReadPose(r, what + " T_I_M", error);
    if (!estimate) return fail(r.ok() ? error : r.error());
    if (i > 0 && node.id <= state.nodes.back().id) {
      return fail("node ids are not strictly increasing: " + std::to_string(node.id) + " after " +
                  std::to_string(state.nodes.back().id));
    }
    node.T_O_M_odometry = *odometry;
    node.T_I_M = *estimate;
    state.nodes.push_back(node);
  }
  const std::optional<uint32_t> closures =
      r.Count("loop closure count", kMaxLoopClosures, 8 + 20 * 8);
  if (!closures) return fail(r.error());
  state.loop_closures.reserve(*closures);
  for (uint32_t i = 0; i < *closures; ++i) {
    RelativePoseEdge edge;
    edge.id_a = r.U32("a loop closure id");
    edge.id_b = r.U32("a loop closure id");
    const std::string what = "loop closure " + std::to_string(i) + " (" +
                             std::to_string(edge.id_a) + " -> " + std::to_string(edge.id_b) + ")";
    const std::optional<Pose4Dof> T_a_b = ReadPose(r, what + " T_a_b", error);
    if (!T_a_b) return fail(r.ok() ? error : r.error());
    edge.T_a_b = *T_a_b;
    edge.information = r.Information("an information matrix");
    if (!r.ok()) return fail(r.error());
    if (edge.id_a == edge.id_b || !HasNode(state.nodes, edge.id_a) ||
        !HasNode(state.nodes, edge.id_b)) {
      return fail(what + " does not join two different nodes of the graph");
    }
    if (!edge.information.allFinite()) return fail(what + " information is not finite");
    state.loop_closures.push_back(edge);
  }
  state.loop_closures_optimized = r.U32("the optimized loop-closure count");
  if (!r.ok()) return fail(r.error());
  if (state.loop_closures_optimized > state.loop_closures.size()) {
    return fail(std::to_string(state.loop_closures_optimized) +
                " optimized loop closures of only " + std::to_string(state.loop_closures.size()));
  }
  if (LoadU32(&bytes[8]) == 1) {
    // Version 1 ends here: its estimates are what the last solve left, chained for newer nodes
    // that version 1 did not tell apart, and it kept no waiting closures.
    state.nodes_optimized = static_cast<uint32_t>(state.nodes.size());
    if (auto e = CheckBodyEnd(r)) return fail(*e);
    return state;
  }
  state.nodes_optimized = r.U32("the optimized node count");
  if (!r.ok()) return fail(r.error());
  if (state.nodes_optimized > state.nodes.size()) {
    return fail(std::to_string(state.nodes_optimized) + " optimized nodes of only " +
                std::to_string(state.nodes.size()));
  }
  const std::optional<uint32_t> waiting =
      r.Count("waiting loop closure count", kMaxLoopClosures, 35 * 8);
  if (!waiting) return fail(r.error());
  state.waiting_closures.reserve(*waiting);
  for (uint32_t i = 0; i < *waiting; ++i) {
    const std::string what = "waiting loop closure " + std::to_string(i);
    LoopClosureInput c;
    c.stamp_a = SimTime::FromNanoseconds(r.I64("a closure stamp"));
    c.stamp_b = SimTime::FromNanoseconds(r.I64("a closure stamp"));
    const std::optional<Pose4Dof> T_Ba_Bb = ReadPose(r, what + " T_Ba_Bb", error);
    if (!T_Ba_Bb) return fail(r.ok() ? error : r.error());
    c.T_Ba_Bb = *T_Ba_Bb;
    c.information = r.Information("an information matrix");
    c.T_B_S = r.Rigid("a lidar mount");
    c.received = SimTime::FromNanoseconds(r.I64("a receive stamp"));
    if (!r.ok()) return fail(r.error());
    if (!c.information.allFinite()) return fail(what + " information is not finite");
    if (auto e = CheckTransform(c.T_B_S, what + " T_B_S")) return fail(*e);
    state.waiting_closures.push_back(c);
  }
  if (auto e = CheckBodyEnd(r)) return fail(*e);
  return state;
}

// --- the store.

std::string SubmapStore::SubmapFileName(uint32_t id) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "submap_%06u.bin", id);
  return buffer;
}

Result<SubmapStore> SubmapStore::Open(fs::path dir) {
  std::error_code ec;
  if (dir.empty()) return Error{"the submap store needs a directory, not an empty path"};
  // The directories about to be created, deepest first: their entries must be made durable too,
  // or a crash could lose the whole store.
  std::vector<fs::path> missing;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) return Error{"cannot create the submap store " + dir.string() + ": " + ec.message()};
  if (!fs::is_directory(dir, ec)) {
    return Error{"the submap store " + dir.string() + " is not a directory"};
  }
  for (const fs::path& created : missing) {
    const fs::path parent = created.has_parent_path() ? created.parent_path() : fs::path(".");
    if (Status s = SyncDirectory(parent); !s.ok()) return Error{s.reason()};
  }
  const fs::path lock_path = dir / kLockFileName;
  const int lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd < 0) return Error{Errno("cannot create the lock file", lock_path)};
  if (::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
    const bool busy = errno == EWOULDBLOCK;
    const std::string reason =
        busy ? "the submap store " + dir.string() +
                   " is in use: another SubmapStore (in this or another live process) holds " +
                   lock_path.string()
             : Errno("cannot lock", lock_path);
    ::close(lock_fd);
    return Error{reason};
  }
  SubmapStore store(std::move(dir), lock_fd);

  // Temporaries are writes that never returned (their process died): no data, and holding the
  // lock proves no one is still writing them.
  std::vector<std::string> temporaries;
  for (const fs::directory_entry& entry : fs::directory_iterator(store.dir_, ec)) {
    const std::string name = entry.path().filename().string();
    if (IsTemporaryName(name)) temporaries.push_back(name);
  }
  if (ec) return Error{"cannot list the submap store " + store.dir_.string() + ": " + ec.message()};
  std::sort(temporaries.begin(), temporaries.end());
  for (const std::string& name : temporaries) {
    if (!fs::remove(store.dir_ / name, ec) && ec) {
      return Error{"cannot remove the leftover temporary " + (store.dir_ / name).string() + ": " +
                   ec.message()};
    }
  }
  if (!temporaries.empty()) {
    if (Status s = SyncDirectory(store.dir_); !s.ok()) return Error{s.reason()};
  }
  store.removed_temporaries_ = std::move(temporaries);
  return store;
}

SubmapStore::SubmapStore(SubmapStore&& other) noexcept
    : dir_(std::move(other.dir_)),
      lock_fd_(std::exchange(other.lock_fd_, -1)),
      removed_temporaries_(std::move(other.removed_temporaries_)) {}

SubmapStore& SubmapStore::operator=(SubmapStore&& other) noexcept {
  if (this != &other) {
    if (lock_fd_ >= 0) ::close(lock_fd_);
    dir_ = std::move(other.dir_);
    lock_fd_ = std::exchange(other.lock_fd_, -1);
    removed_temporaries_ = std::move(other.removed_temporaries_);
  }
  return *this;
}

SubmapStore::~SubmapStore() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

Status SubmapStore::WriteSubmap(const voxel::Submap& submap) {
  if (lock_fd_ < 0) Die("SubmapStore::WriteSubmap on a moved-from store");
  Result<std::vector<uint8_t>> bytes = EncodeSubmap(submap);
  if (!bytes.ok()) return bytes.error();
  const fs::path path = dir_ / SubmapFileName(submap.id);
  std::error_code ec;
  if (fs::exists(path, ec)) {
    Result<std::vector<uint8_t>> stored = ReadFile(path);
    if (!stored.ok()) return stored.error();
    if (*stored == *bytes) return Status::Ok();  // a repeated delivery of a frozen submap
    Result<voxel::Submap> decoded = DecodeSubmap(*stored, path.string());
    return Error{"submap " + std::to_string(submap.id) + ": " + path.string() + " already holds " +
                 (decoded.ok() ? std::string("a different submap with this id")
                               : "an unreadable file (" + decoded.reason() + ")") +
                 "; submaps are frozen, the stored file is left as it is"};
  }
  if (ec) return Error{"cannot check " + path.string() + ": " + ec.message()};
  return WriteFileAtomically(path, *bytes);
}

Status SubmapStore::WritePoseGraph(const PoseGraphState& state) {
  if (lock_fd_ < 0) Die("SubmapStore::WritePoseGraph on a moved-from store");
  Result<std::vector<uint8_t>> bytes = EncodePoseGraph(state);
  if (!bytes.ok()) return bytes.error();
  return WriteFileAtomically(dir_ / kPoseGraphFileName, *bytes);
}

Result<std::vector<voxel::Submap>> SubmapStore::LoadSubmaps() const {
  return LoadStoredSubmaps(dir_);
}

Result<std::optional<PoseGraphState>> SubmapStore::LoadPoseGraph() const {
  return LoadStoredPoseGraph(dir_);
}

Result<std::vector<voxel::Submap>> LoadStoredSubmaps(const std::filesystem::path& dir) {
  std::error_code ec;
  std::map<uint32_t, fs::path> files;
  std::vector<std::string> errors;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    Result<std::optional<uint32_t>> id = ParseSubmapFileName(name);
    if (!id.ok()) {
      errors.push_back(entry.path().string() + ": " + id.reason());
    } else if (id->has_value()) {
      files.emplace(**id, entry.path());
    }
  }
  if (ec) return Error{"cannot list the submap store " + dir.string() + ": " + ec.message()};
  std::sort(errors.begin(), errors.end());
  std::vector<voxel::Submap> submaps;
  submaps.reserve(files.size());
  for (const auto& [id, path] : files) {
    Result<std::vector<uint8_t>> bytes = ReadFile(path);
    if (!bytes.ok()) {
      errors.push_back(bytes.reason());
      continue;
    }
    Result<voxel::Submap> submap = DecodeSubmap(*bytes, path.string());
    if (!submap.ok()) {
      errors.push_back(submap.reason());
    } else if (submap->id != id) {
      errors.push_back(path.string() + ": holds submap " + std::to_string(submap->id) +
                       ", not the submap " + std::to_string(id) + " its name says");
    } else {
      submaps.push_back(std::move(submap).value());
    }
  }
  if (!errors.empty()) {
    std::string reason = "cannot load the submaps of " + dir.string() + ": " +
                         std::to_string(errors.size()) + " unusable file(s): ";
    for (size_t i = 0; i < errors.size(); ++i) reason += (i > 0 ? "; " : "") + errors[i];
    return Error{reason};
  }
  return submaps;
}

Result<std::optional<PoseGraphState>> LoadStoredPoseGraph(const std::filesystem::path& dir) {
  const fs::path path = dir / SubmapStore::kPoseGraphFileName;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    if (ec) return Error{"cannot check " + path.string() + ": " + ec.message()};
    return std::optional<PoseGraphState>();
  }
  Result<std::vector<uint8_t>> bytes = ReadFile(path);
  if (!bytes.ok()) return bytes.error();
  Result<PoseGraphState> state = DecodePoseGraph(*bytes, path.string());
  if (!state.ok()) return state.error();
  return std::optional<PoseGraphState>(std::move(state).value());
}

}  // namespace glocal::submaps
