#include "glocal/evaluation/run_record.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <span>
#include <string_view>
#include <system_error>

#include <nlohmann/json.hpp>

namespace glocal::evaluation {

namespace {

// std::to_chars: locale-independent, shortest form that reads back to the same value.
void AppendNumber(std::string& line, double value) {
  std::array<char, 64> buffer;
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  line.append(buffer.data(), result.ptr);
}

void AppendNumber(std::string& line, uint64_t value) {
  std::array<char, 32> buffer;
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  line.append(buffer.data(), result.ptr);
}

// Exact seconds of a SimTime: "12.3", "-0.000000001", "7".
void AppendSeconds(std::string& line, SimTime t) {
  const int64_t ns = t.nanoseconds();
  const uint64_t magnitude = ns < 0 ? 0 - static_cast<uint64_t>(ns) : static_cast<uint64_t>(ns);
  if (ns < 0) line += '-';
  AppendNumber(line, magnitude / 1'000'000'000u);
  uint64_t fraction = magnitude % 1'000'000'000u;
  if (fraction == 0) return;
  std::string digits(9, '0');
  for (int i = 8; i >= 0; --i, fraction /= 10) digits[static_cast<size_t>(i)] = '0' + fraction % 10;
  digits.erase(digits.find_last_not_of('0') + 1);
  line += '.';
  line += digits;
}

Result<std::ofstream> OpenForWriting(const std::filesystem::path& path, const char* what,
                                     std::ios::openmode mode = std::ios::out) {
  std::ofstream out(path, mode | std::ios::trunc);
  if (!out) {
    return Error{std::string("cannot create ") + what + " " + path.string() + ": " +
                 std::strerror(errno)};
  }
  return out;
}

Status WriteLine(std::ofstream& out, const std::string& line, const std::filesystem::path& path) {
  out << line << '\n';
  out.flush();
  if (!out) return Error{"cannot write to " + path.string() + ": " + std::strerror(errno)};
  return Status::Ok();
}

std::string TrajectoryLine(const TrajectorySample& s) {
  std::string line;
  AppendSeconds(line, s.t);
  for (const Pose4Dof* pose : {&s.true_W, &s.estimate_O}) {
    for (int k = 0; k < 3; ++k) {
      line += ',';
      AppendNumber(line, pose->position()[k]);
    }
    line += ',';
    AppendNumber(line, pose->yaw());
  }
  return line;
}

std::vector<std::string_view> SplitCommas(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t begin = 0;
  while (true) {
    const size_t comma = line.find(',', begin);
    fields.push_back(line.substr(begin, comma - begin));
    if (comma == std::string_view::npos) return fields;
    begin = comma + 1;
  }
}

template <class T>
bool ParseNumber(std::string_view text, T& value) {
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  return result.ec == std::errc() && result.ptr == text.data() + text.size();
}

}  // namespace

Result<TimeSeriesWriter> TimeSeriesWriter::Open(const std::filesystem::path& path) {
  Result<std::ofstream> out = OpenForWriting(path, "time series");
  if (!out) return out.error();
  TimeSeriesWriter writer(path, std::move(*out));
  if (Status status = WriteLine(writer.out_, kTimeSeriesHeader, path); !status) {
    return Error{status.reason()};
  }
  return writer;
}

Status TimeSeriesWriter::Append(const TimeSeriesRow& row) {
  std::string line;
  for (double value :
       {row.t_s, row.coverage_percent, row.coverage_reachable_percent, row.observed_volume_m3,
        row.distance_m, row.position_error_m, row.yaw_error_deg}) {
    AppendNumber(line, value);
    line += ',';
  }
  AppendNumber(line, row.collisions);
  line += ',';
  AppendNumber(line, row.scans);
  return WriteLine(out_, line, path_);
}

namespace {

// Reads a CSV file of `fields` comma-separated fields a line under `header` (skipping empty
// lines), handing each row's fields to `row` with "<path> line <n>" for its errors.
template <class RowFn>
Status ReadCsv(const std::filesystem::path& path, std::string_view header, size_t fields,
               RowFn&& row) {
  std::ifstream in(path);
  if (!in) return Error{"cannot open " + path.string() + ": " + std::strerror(errno)};
  std::string line;
  if (!std::getline(in, line) || line != header) {
    return Error{path.string() + ": the first line is not the header '" + std::string(header) +
                 "'"};
  }
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string_view> f = SplitCommas(line);
    const std::string where = path.string() + " line " + std::to_string(number);
    if (f.size() != fields) {
      return Error{where + ": " + std::to_string(f.size()) + " fields, expected " +
                   std::to_string(fields)};
    }
    if (Status s = row(f, where); !s.ok()) return s;
  }
  return Status::Ok();
}

// Parses the first out.size() fields into *out[i].
Status ParseDoubles(const std::vector<std::string_view>& f, std::span<double* const> out,
                    const std::string& where) {
  for (size_t i = 0; i < out.size(); ++i) {
    if (!ParseNumber(f[i], *out[i])) {
      return Error{where + ": field " + std::to_string(i + 1) + " '" + std::string(f[i]) +
                   "' is not a number"};
    }
  }
  return Status::Ok();
}

}  // namespace

Result<std::vector<TimeSeriesRow>> ReadTimeSeries(const std::filesystem::path& path) {
  std::vector<TimeSeriesRow> rows;
  const Status read =
      ReadCsv(path, kTimeSeriesHeader, 9,
              [&rows](const std::vector<std::string_view>& f, const std::string& where) -> Status {
                TimeSeriesRow row;
                double* const doubles[] = {&row.t_s,
                                           &row.coverage_percent,
                                           &row.coverage_reachable_percent,
                                           &row.observed_volume_m3,
                                           &row.distance_m,
                                           &row.position_error_m,
                                           &row.yaw_error_deg};
                if (Status s = ParseDoubles(f, doubles, where); !s.ok()) return s;
                if (!ParseNumber(f[7], row.collisions) || !ParseNumber(f[8], row.scans)) {
                  return Error{where + ": collisions and scans must be non-negative integers"};
                }
                rows.push_back(row);
                return Status::Ok();
              });
  if (!read.ok()) return Error{read.reason()};
  return rows;
}

Result<std::vector<TrajectorySample>> ReadTrajectory(const std::filesystem::path& path) {
  std::vector<TrajectorySample> samples;
  const Status read = ReadCsv(
      path, kTrajectoryHeader, 9,
      [&samples](const std::vector<std::string_view>& f, const std::string& where) -> Status {
        std::array<double, 9> v{};
        std::array<double*, 9> doubles{};
        for (size_t i = 0; i < v.size(); ++i) doubles[i] = &v[i];
        if (Status s = ParseDoubles(f, doubles, where); !s.ok()) return s;
        TrajectorySample sample{SimTime::FromSeconds(v[0]), Pose4Dof({v[1], v[2], v[3]}, v[4]),
                                Pose4Dof({v[5], v[6], v[7]}, v[8]), 0.0};
        if (!samples.empty()) {
          sample.distance_m = samples.back().distance_m +
                              (sample.true_W.position() - samples.back().true_W.position()).norm();
        }
        samples.push_back(sample);
        return Status::Ok();
      });
  if (!read.ok()) return Error{read.reason()};
  return samples;
}

Result<TrajectoryWriter> TrajectoryWriter::Open(const std::filesystem::path& path) {
  Result<std::ofstream> out = OpenForWriting(path, "trajectory");
  if (!out) return out.error();
  TrajectoryWriter writer(path, std::move(*out));
  if (Status status = WriteLine(writer.out_, kTrajectoryHeader, path); !status) {
    return Error{status.reason()};
  }
  return writer;
}

Status TrajectoryWriter::Append(const TrajectorySample& sample) {
  return WriteLine(out_, TrajectoryLine(sample), path_);
}

Status WriteTrajectoryCsv(const std::filesystem::path& path,
                          std::span<const TrajectorySample> samples) {
  Result<std::ofstream> out = OpenForWriting(path, "trajectory");
  if (!out) return out.error();
  std::string text = std::string(kTrajectoryHeader) + "\n";
  for (const TrajectorySample& sample : samples) text += TrajectoryLine(sample) + "\n";
  *out << text;
  out->close();
  if (!*out) return Error{"cannot write to " + path.string() + ": " + std::strerror(errno)};
  return Status::Ok();
}

TopdownImage MakeTopdown(const ReachableSpace& space, double z_m, double half_height_m) {
  const GridIndex& index = space.index();
  const Eigen::Vector3i dims = index.dims();
  const double s = index.voxel_size_m();
  const double z0 = index.origin().z();
  TopdownImage image;
  image.width = dims.x();
  image.height = dims.y();
  image.origin_x_m = index.origin().x();
  image.origin_y_m = index.origin().y();
  image.resolution_m = s;
  // Centres z0 + (k + 1/2) s within [z_m - h, z_m + h].
  int first = static_cast<int>(std::ceil((z_m - half_height_m - z0) / s - 0.5));
  int last = static_cast<int>(std::floor((z_m + half_height_m - z0) / s - 0.5));
  const int holding = static_cast<int>(
      std::clamp(std::floor((z_m - z0) / s), 0.0, static_cast<double>(dims.z() - 1)));
  first = std::clamp(std::min(first, holding), 0, dims.z() - 1);
  last = std::clamp(std::max(last, holding), 0, dims.z() - 1);
  image.layer_first = first;
  image.layer_last = last;
  image.z_min_m = z0 + first * s;
  image.z_max_m = z0 + (last + 1) * s;
  image.pixels.assign(static_cast<size_t>(image.width) * static_cast<size_t>(image.height),
                      kTopdownOther);
  for (int y = 0; y < dims.y(); ++y) {
    const size_t row = static_cast<size_t>(dims.y() - 1 - y) * static_cast<size_t>(dims.x());
    for (int x = 0; x < dims.x(); ++x) {
      bool wall = false;
      bool free = false;
      for (int z = first; z <= last; ++z) {
        const uint64_t linear = index.LinearUnchecked({x, y, z});
        wall = wall || space.Occupied(linear);
        free = free || space.Reachable(linear);
      }
      image.pixels[row + static_cast<size_t>(x)] =
          wall ? kTopdownWall : (free ? kTopdownFree : kTopdownOther);
    }
  }
  return image;
}

Status WriteTopdown(const TopdownImage& image, const std::filesystem::path& pgm_path,
                    const std::filesystem::path& json_path) {
  {
    Result<std::ofstream> pgm = OpenForWriting(pgm_path, "image", std::ios::binary);
    if (!pgm) return pgm.error();
    *pgm << "P5\n" << image.width << " " << image.height << "\n255\n";
    pgm->write(reinterpret_cast<const char*>(image.pixels.data()),
               static_cast<std::streamsize>(image.pixels.size()));
    pgm->close();
    if (!*pgm) return Error{"cannot write to " + pgm_path.string() + ": " + std::strerror(errno)};
  }
  const nlohmann::ordered_json json = {
      {"origin_xy", {image.origin_x_m, image.origin_y_m}},
      {"resolution_m", image.resolution_m},
      {"width", image.width},
      {"height", image.height},
      {"z_range_m", {image.z_min_m, image.z_max_m}},
      {"layers", {image.layer_first, image.layer_last}},
      {"row_order", "row 0 is the largest y"},
      {"pixel_values", {{"wall", kTopdownWall}, {"free", kTopdownFree}, {"other", kTopdownOther}}},
  };
  Result<std::ofstream> out = OpenForWriting(json_path, "image description");
  if (!out) return out.error();
  *out << json.dump(2) << "\n";
  out->close();
  if (!*out) return Error{"cannot write to " + json_path.string() + ": " + std::strerror(errno)};
  return Status::Ok();
}

std::optional<double> TimeToReach(std::span<const TimeSeriesRow> rows, double percent,
                                  bool reachable_metric) {
  auto value = [&](const TimeSeriesRow& row) {
    return reachable_metric ? row.coverage_reachable_percent : row.coverage_percent;
  };
  for (size_t i = 0; i < rows.size(); ++i) {
    const double v1 = value(rows[i]);
    if (!(v1 >= percent)) continue;
    if (i == 0) return rows[0].t_s;
    const double v0 = value(rows[i - 1]);  // < percent, so v1 - v0 > 0
    const double w = (percent - v0) / (v1 - v0);
    return rows[i - 1].t_s + w * (rows[i].t_s - rows[i - 1].t_s);
  }
  return std::nullopt;
}

}  // namespace glocal::evaluation
