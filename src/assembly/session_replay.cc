#include "assembly/session_replay.h"

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/error.h"
#include "core/json_reader.h"

namespace loupe::assembly {
namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open the session log");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(file.string() + ": read failed");
  return text.str();
}

SessionRecord record_from_json(const JsonNode& node) {
  SessionRecord r;
  const JsonNode seq = node.at("seq");
  if (!seq.raw().is_number_unsigned()) seq.fail("expected a non-negative integer");
  r.seq = seq.raw().get<std::uint64_t>();
  const JsonNode bench_time = node.at("bench_time_s");
  if (!bench_time.raw().is_null()) r.bench_time_s = bench_time.as_double();
  r.wall_time_s = node.at("wall_time_s").as_double();
  r.kind = node.at("kind").as_string();
  if (r.kind.empty()) node.at("kind").fail("empty kind");
  r.context.procedure = node.at("procedure").as_string();
  r.context.stage = node.at("stage").as_string();
  r.context.step = node.at("step").as_int();
  const JsonNode payload = node.at("payload");
  if (!payload.raw().is_object()) payload.fail("expected an object");
  r.payload = payload.raw();
  if (auto truth = node.find("truth")) r.truth = truth->raw();
  return r;
}

}  // namespace

std::vector<SessionRecord> parse_session_log(const std::string& text, const std::string& file, bool* truncated,
                                             const SessionReadOptions& options) {
  if (truncated) *truncated = false;
  std::vector<SessionRecord> records;
  std::size_t begin = 0;
  int line_number = 0;
  while (begin < text.size()) {
    ++line_number;
    const std::size_t end = text.find('\n', begin);
    const bool terminated = end != std::string::npos;
    const std::string line = text.substr(begin, terminated ? end - begin : std::string::npos);
    begin = terminated ? end + 1 : text.size();
    const std::string where = file + ":" + std::to_string(line_number);
    if (line.empty()) {
      if (!terminated) break;
      throw Error(where + ": empty line in the session log");
    }
    nlohmann::json value;
    try {
      value = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      // Not JSON, or a number no double holds (out_of_range). Each record is one write() ending
      // in '\n': an unterminated last line is a write a crash cut short. Anything else is damage,
      // and is reported where it is.
      if (!terminated) {
        if (truncated) *truncated = true;
        break;
      }
      throw Error(where + ": malformed record (not JSON): " + e.what());
    }
    if (!value.is_object()) throw Error(where + ": malformed record: expected a JSON object");
    SessionRecord record = record_from_json(JsonNode(value, where, ""));
    if (options.check_sequence && record.seq != records.size()) {
      throw Error(where + ": seq " + std::to_string(record.seq) + " where " + std::to_string(records.size()) +
                  " was expected (records lost or out of order)");
    }
    records.push_back(std::move(record));
  }
  return records;
}

SessionLog read_session(const fs::path& folder, const SessionReadOptions& options) {
  SessionLog log;
  log.folder = folder;
  const fs::path manifest_file = folder / Session::kManifestFile;
  if (!fs::exists(manifest_file)) throw Error(folder.string() + ": not a session folder (no session.json)");
  log.manifest = JsonNode::parse_file(manifest_file);
  const JsonNode manifest(log.manifest, manifest_file.string(), "");
  if (manifest.at("format").as_string() != "loupe-session") manifest.at("format").fail("not \"loupe-session\"");
  const int version = manifest.at("version").as_int();
  if (version != 1) manifest.at("version").fail("unsupported session version " + std::to_string(version));
  const std::string log_name = manifest.get_string("log", Session::kLogFile);
  const fs::path log_file = folder / log_name;
  log.records = parse_session_log(read_text(log_file), log_file.string(), &log.truncated_last_line, options);
  log.ended_cleanly = !log.records.empty() && log.records.back().kind == record_kind::kSessionEnd;
  return log;
}

fs::path SessionLog::bench_file() const {
  if (!manifest.contains("bench") || !manifest["bench"].is_string()) return {};
  return folder / manifest["bench"].get<std::string>();
}

std::vector<fs::path> SessionLog::calibration_files() const {
  std::vector<fs::path> out;
  if (!manifest.contains("calibration")) return out;
  for (const auto& entry : manifest["calibration"]) {
    if (entry.contains("file") && entry["file"].is_string()) out.push_back(folder / entry["file"].get<std::string>());
  }
  return out;
}

std::vector<const SessionRecord*> SessionLog::of_kind(const std::string& kind, const std::string& procedure) const {
  std::vector<const SessionRecord*> out;
  for (const auto& r : records) {
    if (r.kind == kind && (procedure.empty() || r.context.procedure == procedure)) out.push_back(&r);
  }
  return out;
}

SessionReplay::SessionReplay(SessionLog log) : log_(std::move(log)) {}

void SessionReplay::set_kinds(std::set<std::string> kinds) {
  kinds_ = std::move(kinds);
  skip_unwanted();
}

bool SessionReplay::wanted(const SessionRecord& record) const {
  return kinds_.empty() || kinds_.count(record.kind) > 0;
}

void SessionReplay::skip_unwanted() {
  while (position_ < log_.records.size() && !wanted(log_.records[position_])) ++position_;
}

bool SessionReplay::done() const {
  std::size_t p = position_;
  while (p < log_.records.size() && !wanted(log_.records[p])) ++p;
  return p >= log_.records.size();
}

const SessionRecord* SessionReplay::peek() const {
  std::size_t p = position_;
  while (p < log_.records.size() && !wanted(log_.records[p])) ++p;
  return p < log_.records.size() ? &log_.records[p] : nullptr;
}

const SessionRecord* SessionReplay::next() {
  skip_unwanted();
  if (position_ >= log_.records.size()) return nullptr;
  return &log_.records[position_++];
}

int SessionReplay::advance_to_bench_time(double t_s, const std::function<void(const SessionRecord&)>& sink) {
  int fed = 0;
  while (const SessionRecord* r = peek()) {
    if (r->bench_time_s && *r->bench_time_s > t_s) break;
    next();
    sink(*r);
    ++fed;
  }
  return fed;
}

int SessionReplay::feed_all(const std::function<void(const SessionRecord&)>& sink) {
  int fed = 0;
  while (const SessionRecord* r = next()) {
    sink(*r);
    ++fed;
  }
  return fed;
}

cv::Mat SessionReplay::load_frame(const SessionRecord& record) const {
  if (record.kind != record_kind::kFrame || !record.payload.contains("file") ||
      !record.payload["file"].is_string()) {
    throw Error(log_.folder.string() + ": record " + std::to_string(record.seq) + " (" + record.kind +
                ") is not a frame record");
  }
  const fs::path file = log_.folder / record.payload["file"].get<std::string>();
  cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    throw Error(file.string() + ": cannot read the frame of record " + std::to_string(record.seq));
  }
  return image;
}

}  // namespace loupe::assembly
