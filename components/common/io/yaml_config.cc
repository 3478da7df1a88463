#include "glocal/common/yaml_config.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <system_error>

namespace glocal {

namespace {

// yaml-cpp tags quoted scalars "!" and plain ones "?"; nodes built in code have no tag.
bool IsQuoted(const YAML::Node& node) { return node.IsScalar() && node.Tag() == "!"; }

struct ParsedInteger {
  bool negative = false;
  uint64_t magnitude = 0;
  bool overflow = false;  // magnitude does not fit in 64 bits
};

// YAML 1.2 core schema integers: [-+]?[0-9]+, 0x[0-9a-fA-F]+, 0o[0-7]+.
std::optional<ParsedInteger> ParseIntegerText(std::string_view text) {
  ParsedInteger out;
  if (!text.empty() && (text.front() == '-' || text.front() == '+')) {
    out.negative = text.front() == '-';
    text.remove_prefix(1);
  }
  int base = 10;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'o')) {
    base = text[1] == 'x' ? 16 : 8;
    text.remove_prefix(2);
  }
  if (text.empty()) return std::nullopt;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out.magnitude, base);
  if (ptr != end) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    out.overflow = true;
  } else if (ec != std::errc()) {
    return std::nullopt;
  }
  return out;
}

// YAML 1.2 core schema floats, plus integers in any of the forms above.
std::optional<double> ParseFloatingText(std::string_view text, bool* out_of_range) {
  *out_of_range = false;
  // Hex and octal integers only come this way; long decimal ones fall through to from_chars.
  std::optional<ParsedInteger> integer = ParseIntegerText(text);
  if (integer && !integer->overflow) {
    const double magnitude = static_cast<double>(integer->magnitude);
    return integer->negative ? -magnitude : magnitude;
  }
  bool negative = false;
  std::string_view body = text;
  if (!body.empty() && (body.front() == '-' || body.front() == '+')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  }
  if (text == ".nan" || text == ".NaN" || text == ".NAN") {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // from_chars would also take "inf", "nan" and "infinity", which YAML spells differently.
  if (body.empty() ||
      !(std::isdigit(static_cast<unsigned char>(body.front())) || body.front() == '.')) {
    return std::nullopt;
  }
  double value = 0.0;
  const char* end = body.data() + body.size();
  const auto [ptr, ec] = std::from_chars(body.data(), end, value, std::chars_format::general);
  if (ptr != end) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    *out_of_range = true;
    return std::nullopt;
  }
  if (ec != std::errc()) return std::nullopt;
  return negative ? -value : value;
}

std::string Quote(std::string_view text) { return "'" + std::string(text) + "'"; }

// Common checks of every number field; returns the scalar text or the reason it is not one.
Result<std::string> NumberText(const YAML::Node& node) {
  if (!node.IsScalar() || IsQuoted(node)) {
    return Error{"expected a number, got " + yaml_detail::DescribeNode(node)};
  }
  return node.Scalar();
}

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string UnknownKeyMessage(std::string_view key, const std::vector<std::string>& valid) {
  if (valid.empty()) return "unknown key; this section takes no keys";
  std::string message = "unknown key";
  // A typo is the usual cause, so name the closest key when it is close enough.
  const std::string* closest = nullptr;
  size_t best = std::max<size_t>(2, key.size() / 4) + 1;
  for (const std::string& candidate : valid) {
    const bool extends =
        key.size() >= 3 && (candidate.starts_with(key) || key.starts_with(candidate));
    const size_t distance = extends ? 1 : EditDistance(key, candidate);
    if (distance < best) {
      best = distance;
      closest = &candidate;
    }
  }
  if (closest != nullptr) message += " (did you mean " + Quote(*closest) + "?)";
  message += "; valid keys: ";
  for (size_t i = 0; i < valid.size(); ++i) message += (i == 0 ? "" : ", ") + valid[i];
  return message;
}

struct PathStep {
  std::string key;  // when !is_index
  bool is_index = false;
  size_t index = 0;
};

std::string StepsToString(const std::vector<PathStep>& steps, size_t count) {
  std::string out;
  for (size_t i = 0; i < count; ++i) {
    if (steps[i].is_index) {
      out += "[" + std::to_string(steps[i].index) + "]";
    } else {
      out += (out.empty() ? "" : ".") + steps[i].key;
    }
  }
  return out;
}

// "a.list[2].b" -> a, list, [2], b.
Result<std::vector<PathStep>> ParseKeyPath(std::string_view path) {
  std::vector<PathStep> steps;
  size_t pos = 0;
  while (true) {
    const size_t segment_end = std::min(path.find('.', pos), path.size());
    std::string_view segment = path.substr(pos, segment_end - pos);
    if (segment.empty()) return Error{"empty key segment in " + Quote(path)};
    const size_t bracket = std::min(segment.find('['), segment.size());
    if (bracket == 0) return Error{"empty key before '[' in " + Quote(path)};
    const std::string_view name = segment.substr(0, bracket);
    if (name.find(']') != std::string_view::npos) return Error{"stray ']' in " + Quote(path)};
    steps.push_back({std::string(name), false, 0});
    segment.remove_prefix(bracket);
    while (!segment.empty()) {
      const size_t close = segment.find(']');
      if (segment.front() != '[' || close == std::string_view::npos) {
        return Error{"malformed index in " + Quote(path) + " (expected name[N])"};
      }
      const std::string_view digits = segment.substr(1, close - 1);
      size_t index = 0;
      const char* end = digits.data() + digits.size();
      const auto [ptr, ec] = std::from_chars(digits.data(), end, index);
      if (digits.empty() || ptr != end || ec != std::errc()) {
        return Error{"index " + Quote(digits) + " in " + Quote(path) +
                     " is not a non-negative integer"};
      }
      steps.push_back({{}, true, index});
      segment.remove_prefix(close + 1);
    }
    if (segment_end == path.size()) break;
    pos = segment_end + 1;
  }
  return steps;
}

// Sets `value` at steps[i..] below `node`. Fresh intermediate nodes are attached only once the
// rest of the path succeeded, so a failed override leaves `root` unchanged. `node` is a
// reference: a default-constructed YAML::Node has no storage yet, so a copy of it would get
// its own on first write and the caller would never see the change.
Status SetAt(YAML::Node& node, const std::vector<PathStep>& steps, size_t i,
             const YAML::Node& value) {
  const PathStep& step = steps[i];
  const bool last = i + 1 == steps.size();
  const std::string here = i == 0 ? std::string("the root") : Quote(StepsToString(steps, i));
  const YAML::Node& read_only = node;  // const lookups never insert keys
  if (!step.is_index) {
    if (!node.IsMap() && !node.IsNull()) {
      return Error{here + " is " + yaml_detail::DescribeNode(node) + ", not a map"};
    }
    if (last) {
      node[step.key] = value;
      return Status::Ok();
    }
    YAML::Node existing = read_only[step.key];
    if (existing.IsDefined()) return SetAt(existing, steps, i + 1, value);
    YAML::Node fresh(YAML::NodeType::Null);
    Status status = SetAt(fresh, steps, i + 1, value);
    if (status.ok()) node[step.key] = fresh;
    return status;
  }
  if (!node.IsSequence() && !node.IsNull()) {
    return Error{here + " is " + yaml_detail::DescribeNode(node) + ", not a list"};
  }
  const size_t size = node.IsNull() ? 0 : node.size();
  if (step.index > size) {
    return Error{"index " + std::to_string(step.index) + " is out of range: " + here + " has " +
                 std::to_string(size) + " element(s) (index " + std::to_string(size) + " appends)"};
  }
  if (last) {
    if (step.index < size) {
      node[step.index] = value;
    } else {
      node.push_back(value);
    }
    return Status::Ok();
  }
  if (step.index < size) {
    YAML::Node existing = read_only[step.index];
    return SetAt(existing, steps, i + 1, value);
  }
  YAML::Node fresh(YAML::NodeType::Null);
  Status status = SetAt(fresh, steps, i + 1, value);
  if (status.ok()) node.push_back(fresh);
  return status;
}

template <class T>
YAML::Node FloatingNodeOf(T value) {
  if (std::isnan(value)) return YAML::Node(".nan");
  if (std::isinf(value)) return YAML::Node(value > 0 ? ".inf" : "-.inf");
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (ec != std::errc()) return YAML::Node(std::to_string(value));
  return YAML::Node(std::string(buffer, end));
}

std::string_view Trim(std::string_view text) {
  constexpr std::string_view kSpace = " \t\r\n";
  const size_t begin = text.find_first_not_of(kSpace);
  if (begin == std::string_view::npos) return {};
  return text.substr(begin, text.find_last_not_of(kSpace) - begin + 1);
}

}  // namespace

Result<YAML::Node> LoadYamlFile(const std::filesystem::path& path) {
  const std::string name = Quote(path.string());
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error{"config file " + name + " does not exist"};
  if (std::filesystem::is_directory(path, ec)) {
    return Error{"config file " + name + " is a directory"};
  }
  std::ifstream in(path);
  if (!in) return Error{"cannot open config file " + name};
  try {
    std::vector<YAML::Node> documents = YAML::LoadAll(in);
    if (documents.empty()) return YAML::Node(YAML::NodeType::Null);
    if (documents.size() > 1) {
      return Error{"config file " + name + " holds " + std::to_string(documents.size()) +
                   " YAML documents; expected one"};
    }
    return documents.front();
  } catch (const YAML::ParserException& e) {
    std::string where = path.string();
    if (!e.mark.is_null()) {
      where += ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1);
    }
    return Error{where + ": YAML parse error: " + e.msg};
  } catch (const YAML::Exception& e) {
    return Error{path.string() + ": cannot read YAML: " + e.what()};
  }
}

Status ApplyOverride(YAML::Node& root, std::string_view assignment) {
  const std::string what = "override " + Quote(assignment);
  const size_t equals = assignment.find('=');
  if (equals == std::string_view::npos) return Error{what + ": expected key=value"};
  const std::string_view key = Trim(assignment.substr(0, equals));
  if (key.empty()) return Error{what + ": empty key (expected key=value)"};
  Result<std::vector<PathStep>> steps = ParseKeyPath(key);
  if (!steps.ok()) return Error{what + ": " + steps.reason()};
  const std::string value_text(assignment.substr(equals + 1));
  try {
    YAML::Node value = YAML::Load(value_text);
    Status status = SetAt(root, *steps, 0, value);
    if (!status.ok()) return Error{what + ": " + status.reason()};
    return Status::Ok();
  } catch (const YAML::ParserException& e) {
    return Error{what + ": value " + Quote(value_text) + " is not valid YAML: " + e.msg};
  } catch (const YAML::Exception& e) {
    return Error{what + ": " + e.what()};
  }
}

std::string FormatConfigErrors(std::string_view what, const ConfigErrors& errors) {
  const size_t count = errors.errors().size();
  std::string out =
      std::string(what) + ": " + std::to_string(count) + (count == 1 ? " error" : " errors");
  for (const ConfigError& error : errors.errors()) {
    out += "\n  ";
    if (!error.path.empty()) out += error.path + ": ";
    out += error.message;
  }
  return out;
}

namespace yaml_detail {

std::string DescribeNode(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "an empty value (null)";
    case YAML::NodeType::Scalar:
      return IsQuoted(node) ? "the quoted string " + Quote(node.Scalar()) : Quote(node.Scalar());
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

Result<bool> ParseBool(const YAML::Node& node) {
  // Only the two YAML 1.2 spellings: yaml-cpp would also take yes/no/on/off.
  if (node.IsScalar() && !IsQuoted(node)) {
    if (node.Scalar() == "true") return true;
    if (node.Scalar() == "false") return false;
  }
  return Error{"expected true or false, got " + DescribeNode(node)};
}

Result<int64_t> ParseSigned(const YAML::Node& node, int64_t min, int64_t max) {
  Result<std::string> text = NumberText(node);
  if (!text.ok()) return text.error();
  std::optional<ParsedInteger> parsed = ParseIntegerText(*text);
  const std::string range = " [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!parsed) {
    bool out_of_range = false;
    if (ParseFloatingText(*text, &out_of_range) || out_of_range) {
      return Error{"expected an integer, got " + Quote(*text)};
    }
    return Error{"expected a number, got " + Quote(*text)};
  }
  const uint64_t limit =
      parsed->negative ? static_cast<uint64_t>(-(min + 1)) + 1 : static_cast<uint64_t>(max);
  if (parsed->overflow || parsed->magnitude > limit) {
    return Error{Quote(*text) + " is out of range" + range};
  }
  if (!parsed->negative) return static_cast<int64_t>(parsed->magnitude);
  // -magnitude computed in unsigned arithmetic, then mapped back; exact for INT64_MIN too.
  return parsed->magnitude == 0 ? 0 : -static_cast<int64_t>(parsed->magnitude - 1) - 1;
}

Result<uint64_t> ParseUnsigned(const YAML::Node& node, uint64_t max) {
  Result<std::string> text = NumberText(node);
  if (!text.ok()) return text.error();
  std::optional<ParsedInteger> parsed = ParseIntegerText(*text);
  if (!parsed) {
    bool out_of_range = false;
    const std::optional<double> floating = ParseFloatingText(*text, &out_of_range);
    if (floating && *floating < 0) {
      return Error{"expected a non-negative integer, got " + Quote(*text)};
    }
    if (floating || out_of_range) return Error{"expected an integer, got " + Quote(*text)};
    return Error{"expected a number, got " + Quote(*text)};
  }
  if (parsed->negative && (parsed->magnitude != 0 || parsed->overflow)) {
    return Error{"expected a non-negative integer, got " + Quote(*text)};
  }
  if (parsed->overflow || parsed->magnitude > max) {
    return Error{Quote(*text) + " is out of range [0, " + std::to_string(max) + "]"};
  }
  return parsed->magnitude;
}

Result<double> ParseFloating(const YAML::Node& node, double max_magnitude) {
  Result<std::string> text = NumberText(node);
  if (!text.ok()) return text.error();
  bool out_of_range = false;
  const std::optional<double> value = ParseFloatingText(*text, &out_of_range);
  if (out_of_range || (value && std::isfinite(*value) && std::abs(*value) > max_magnitude)) {
    return Error{Quote(*text) + " is out of range for this field"};
  }
  if (!value) return Error{"expected a number, got " + Quote(*text)};
  return *value;
}

Result<std::string> ParseString(const YAML::Node& node) {
  if (!node.IsScalar()) return Error{"expected a string, got " + DescribeNode(node)};
  return node.Scalar();
}

void CheckKeys(const YAML::Node& map, const std::vector<std::string>& valid_keys,
               ConfigErrors& errors) {
  std::vector<std::string> seen;
  for (const auto& entry : map) {
    if (!entry.first.IsScalar()) {
      errors.Add("", "keys must be names, got " + DescribeNode(entry.first));
      continue;
    }
    const std::string& key = entry.first.Scalar();
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      errors.Add(key, "duplicate key");
      continue;
    }
    seen.push_back(key);
    if (std::find(valid_keys.begin(), valid_keys.end(), key) == valid_keys.end()) {
      errors.Add(key, UnknownKeyMessage(key, valid_keys));
    }
  }
}

YAML::Node FloatingNode(double value) { return FloatingNodeOf(value); }
YAML::Node FloatingNode(float value) { return FloatingNodeOf(value); }

}  // namespace yaml_detail

}  // namespace glocal
