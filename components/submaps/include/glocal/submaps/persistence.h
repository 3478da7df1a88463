#pragma once

// Persistence of the global map: every finished submap and the pose graph are written to the run
// folder as they arrive, so a restarted process reloads them and continues, and a crash (SIGKILL
// at any instant) loses no submap whose WriteSubmap() returned.
//
// ## Files
//
// A SubmapStore owns one directory (e.g. <run_dir>/submaps/):
//   submap_<id>.bin       one per submap; <id> in decimal, zero-padded to at least 6 digits
//                         (submap_000012.bin, submap_1234567.bin)
//   pose_graph.bin        the latest pose graph state, replaced as a whole on every write
//   <file>.tmp            a write in progress (see crash safety); never data
//   .lock                 empty; holds the writer's flock(2)
// Other files in the directory are ignored.
//
// Crash safety. A file is written to <file>.tmp, fsync'd, renamed over <file> and the directory
// is fsync'd before the write returns, so after a crash (or power loss, if the file system
// honours fsync) every file is either absent, its previous version, or complete. A leftover
// .tmp is the remains of a write that never returned; Open() deletes such files (names listed by
// removed_temporaries()) and the loaders never read them. Open() takes an exclusive, non-blocking
// flock on .lock, which the kernel releases when the owner dies, so a second live writer is
// refused instead of deleting the first one's temporaries or interleaving its files.
//
// ## Encoding (both file kinds)
//
// Little-endian throughout; integers are written and read byte by byte with shifts, so the code
// does not depend on the host's byte order. f64 is the IEEE-754 binary64 bit pattern
// (std::bit_cast to u64, then as a u64), so values, including -0.0, round-trip bit for bit.
// i32/i64 are two's complement. No padding, no alignment.
//
// Header, 24 bytes, the same layout in every format version and both kinds:
//   offset  type    field
//   0       u8[8]   magic: "GLSUBMAP" (submap file) or "GLPGRAPH" (pose graph file)
//   8       u32     format version; this code writes version 1 of submap files and
//                   version 2 of pose graph files, and reads those and pose graph version 1
//   12      u64     file size in bytes, header and trailing checksum included
//   20      u32     CRC-32 of bytes [0, 20)
// Body (per kind, below), then:
//   size-4  u32     CRC-32 of bytes [0, size - 4)
// CRC-32 is zlib's crc32() (ISO-HDLC/IEEE 802.3: reflected polynomial 0xEDB88320, initial and
// final xor 0xFFFFFFFF; crc32("123456789") = 0xCBF43926).
//
// Reading checks, in this order: at least 24 bytes; the header CRC (a corrupt magic, version or
// size is reported as a header checksum mismatch, a sound header with a foreign magic as "bad
// magic"); the magic; the version; the file's length against the header's size (truncated:
// how many bytes are missing; or trailing bytes); the trailing CRC; then the body, whose values
// must be possible (the same checks WriteSubmap/WritePoseGraph apply before writing, so whatever
// was written reads back) and must end exactly at the trailing CRC.
//
// Submap body, version 1 (voxel::Submap):
//   u32     id (must equal the id in the file name)
//   i64     start stamp, ns
//   i64     end stamp, ns (start <= end)
//   f64[4]  T_O_M: x, y, z (m), yaw (rad, in [-pi, pi))
//   u32     scan count S (<= kMaxScansPerSubmap)
//   S x     i64 stamp ns (non-decreasing, within [start, end]);
//           f64[3] T_O_S translation x, y, z (m);
//           f64[9] T_O_S rotation matrix, row-major (orthonormal to 1e-9, determinant +1)
//   f64     layer voxel_size_m
//   i32     layer voxels_per_side V (a power of two in [2, 64], voxel::LayerConfig)
//   u32     block count B (<= kMaxBlocksPerSubmap)
//   B x     blocks in strictly increasing voxel::IndexLess order (no duplicates):
//           i32[3]  block index x, y, z (its voxels' indices b * V .. b * V + V - 1 fit in i32)
//           i32     used: the block's observed voxels (observations > 0), must match the voxels
//           u8[V^3/8] presence mask: bit (i % 8) of byte i / 8 set <=> voxel i (Grid::Linear
//                   order) is stored below; unset voxels are all zero (TsdfVoxel{}); a set bit
//                   on an all-zero voxel is invalid, so the encoding of a submap is unique
//           P x     the present voxels in linear order (P = set bits): i64 weighted_distance,
//                   i32 weight (>= 0), i32 observations (>= 0)
// The rotation is stored as a matrix rather than a quaternion because Transform holds a matrix:
// a quaternion round trip changes the last bits of most poses. The presence mask is the whole
// compression: about 70 % of a maze submap's allocated voxels were never observed, and a mask
// costs 1 bit per voxel where a stored voxel costs 128.
//
// Pose graph body, version 2 (PoseGraphState; version 1 ends after the optimized loop-closure
// count: it reads as every node optimized and no waiting closures):
//   u64     version
//   u32     node count N (<= kMaxPoseGraphNodes)
//   N x     u32 id (strictly increasing); f64[4] T_O_M_odometry x, y, z, yaw;
//           f64[4] T_I_M x, y, z, yaw
//   u32     loop closure count L (<= kMaxLoopClosures)
//   L x     u32 id_a; u32 id_b (both node ids, different); f64[4] T_a_b x, y, z, yaw;
//           f64[16] information, row-major
//   u32     loop closures already optimized (<= L)
//   u32     nodes already optimized (<= N; later nodes' estimates are chained by odometry)
//   u32     waiting loop closure count W (<= kMaxLoopClosures)
//   W x     i64 stamp_a ns; i64 stamp_b ns; f64[4] T_Ba_Bb x, y, z, yaw; f64[16] information,
//           row-major; f64[3] T_B_S translation; f64[9] T_B_S rotation, row-major (a rotation
//           as for T_O_S); i64 receive stamp ns
// Every f64 of a pose or an information matrix must be finite.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "glocal/common/result.h"
#include "glocal/submaps/pose_graph_state.h"
#include "glocal/voxel/submap.h"

namespace glocal::submaps {

inline constexpr uint32_t kSubmapFormatVersion = 1;
inline constexpr uint32_t kPoseGraphFormatVersion = 2;
inline constexpr size_t kPersistenceHeaderBytes = 24;
// Bounds far above anything real (a maze submap holds ~100 scans and ~50 blocks) that keep a
// crafted file from asking for absurd allocations.
inline constexpr uint32_t kMaxScansPerSubmap = 1u << 20;
inline constexpr uint32_t kMaxBlocksPerSubmap = 1u << 20;
inline constexpr uint32_t kMaxPoseGraphNodes = 1u << 24;
inline constexpr uint32_t kMaxLoopClosures = 1u << 24;

// zlib's CRC-32 of bytes (the checksum of the format).
uint32_t Crc32(std::span<const uint8_t> bytes);

// The file contents of a submap / pose graph. Encoding fails (naming the field) on values the
// decoder would reject. Decoding reports failures prefixed with `source` (a file name).
Result<std::vector<uint8_t>> EncodeSubmap(const voxel::Submap& submap);
Result<voxel::Submap> DecodeSubmap(std::span<const uint8_t> bytes, const std::string& source);
Result<std::vector<uint8_t>> EncodePoseGraph(const PoseGraphState& state);
Result<PoseGraphState> DecodePoseGraph(std::span<const uint8_t> bytes, const std::string& source);

// The directory of a run's submaps and pose graph. One writer per directory (see .lock above);
// not thread-safe: one thread (the component's worker) uses it.
class SubmapStore {
 public:
  // Creates the directory if missing, takes its lock and deletes leftover temporaries. Fails if
  // the directory cannot be created or another live SubmapStore holds it.
  static Result<SubmapStore> Open(std::filesystem::path dir);

  SubmapStore(SubmapStore&& other) noexcept;
  SubmapStore& operator=(SubmapStore&& other) noexcept;
  SubmapStore(const SubmapStore&) = delete;
  SubmapStore& operator=(const SubmapStore&) = delete;
  ~SubmapStore();

  const std::filesystem::path& dir() const { return dir_; }
  // Temporaries of interrupted writes that Open() deleted, by file name (for the log).
  const std::vector<std::string>& removed_temporaries() const { return removed_temporaries_; }

  static std::string SubmapFileName(uint32_t id);  // "submap_000012.bin"
  static constexpr const char* kPoseGraphFileName = "pose_graph.bin";

  // Durable when it returns Ok. Submaps are frozen: writing an id again is Ok (and writes
  // nothing) if the stored file holds exactly this submap, and an error otherwise (the stored
  // file is left as it is).
  Status WriteSubmap(const voxel::Submap& submap);
  // Replaces the stored pose graph; durable when it returns Ok.
  Status WritePoseGraph(const PoseGraphState& state);

  // LoadStoredSubmaps(dir()), LoadStoredPoseGraph(dir()).
  Result<std::vector<voxel::Submap>> LoadSubmaps() const;
  Result<std::optional<PoseGraphState>> LoadPoseGraph() const;

 private:
  SubmapStore(std::filesystem::path dir, int lock_fd) : dir_(std::move(dir)), lock_fd_(lock_fd) {}

  std::filesystem::path dir_;
  int lock_fd_ = -1;
  std::vector<std::string> removed_temporaries_;
};

// Where a run keeps its store: <run>/submaps. The submaps process writes it; a restarted process
// of the run (submaps, frontiers) and the frontier replay read it; a new run clears it.
inline std::filesystem::path StoreDir(const std::filesystem::path& run_dir) {
  return run_dir / "submaps";
}

// Reading a store needs no SubmapStore: the loaders never read temporaries, so they can read the
// directory of a live writer (what was durable when each file was read), or of a finished run.
// Every stored submap, in id order. Fails if any submap file is unreadable or invalid; the
// reason lists every such file and what is wrong with it.
Result<std::vector<voxel::Submap>> LoadStoredSubmaps(const std::filesystem::path& dir);
// The stored pose graph; nullopt if none was written yet.
Result<std::optional<PoseGraphState>> LoadStoredPoseGraph(const std::filesystem::path& dir);

}  // namespace glocal::submaps
