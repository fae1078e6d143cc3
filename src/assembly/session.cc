#include "assembly/session.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "assembly/procedure.h"
#include "core/build_info.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/json_reader.h"

namespace loupe::assembly {
namespace fs = std::filesystem;

namespace {

double wall_time_now_s() {
  const auto since_epoch = std::chrono::system_clock::now().time_since_epoch();
  return std::chrono::duration<double>(since_epoch).count();
}

std::string read_whole_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(file.string() + ": read failed");
  return text.str();
}

std::string safe_camera_name(const std::string& camera) {
  std::string out = camera;
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    if (!ok) c = '_';
  }
  return out;
}

// The session's own entries: what overwrite removes.
bool is_session_entry(const fs::path& name) {
  return name == Session::kManifestFile || name == Session::kLogFile || name == Session::kBenchFile ||
         name == Session::kCalibrationFolder || name == Session::kFramesFolder;
}

}  // namespace

nlohmann::json to_json(const SessionRecord& record) {
  nlohmann::json j;
  j["seq"] = record.seq;
  j["bench_time_s"] = record.bench_time_s ? nlohmann::json(*record.bench_time_s) : nlohmann::json();
  j["wall_time_s"] = record.wall_time_s;
  j["kind"] = record.kind;
  j["procedure"] = record.context.procedure;
  j["stage"] = record.context.stage;
  j["step"] = record.context.step;
  j["payload"] = record.payload;
  if (record.truth) j["truth"] = *record.truth;
  return j;
}

Session::Session(const fs::path& folder, const SessionOptions& options)
    : folder_(folder), options_(options) {
  if (folder.empty()) throw Error("session: no folder given");
  std::error_code ec;
  if (fs::exists(folder, ec)) {
    if (!fs::is_directory(folder, ec)) throw Error(folder.string() + ": exists and is not a folder");
    std::vector<fs::path> entries;
    for (const auto& entry : fs::directory_iterator(folder, ec)) entries.push_back(entry.path());
    if (ec) throw Error(folder.string() + ": cannot list the folder: " + ec.message());
    if (!entries.empty() && !options.overwrite) {
      throw Error(folder.string() + ": the session folder is not empty (" + std::to_string(entries.size()) +
                  " entries); choose an empty folder or allow overwriting");
    }
    for (const auto& entry : entries) {
      if (!is_session_entry(entry.filename())) continue;
      fs::remove_all(entry, ec);
      if (ec) throw Error(entry.string() + ": cannot remove the previous session's file: " + ec.message());
    }
  }
  fs::create_directories(folder, ec);
  if (ec) throw Error(folder.string() + ": cannot create the session folder: " + ec.message());

  manifest_ = {{"format", "loupe-session"},
               {"version", 1},
               {"loupe", loupe_build_json()},
               {"created_wall_time_s", wall_time_now_s()},
               {"log", kLogFile},
               {"frames", kFramesFolder},
               {"bench", nullptr},
               {"bench_source", nullptr},
               {"calibration", nlohmann::json::array()}};
  write_manifest();

  const fs::path log_path = log_file();
  fd_ = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw Error(log_path.string() + ": cannot create the session log: " + std::strerror(errno));
  }
  try {
    log(record_kind::kSessionStart, {{"format", "loupe-session"}, {"version", 1}, {"loupe", loupe_build_json()}});
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

Session::~Session() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor must not throw; the records written so far are on disk already.
  }
}

void Session::close() {
  if (fd_ < 0) return;
  // The log is closed even when the last record cannot be written; the error still reaches the
  // caller (the destructor swallows it).
  struct CloseLog {
    Session* s;
    ~CloseLog() {
      std::lock_guard lock(s->mutex_);
      ::fsync(s->fd_);
      ::close(s->fd_);
      s->fd_ = -1;
    }
  } closer{this};
  log(record_kind::kSessionEnd, {{"records", next_seq_ + 1}, {"frames", frame_count_}});
}

void Session::set_bench_clock(std::function<double()> clock) {
  std::lock_guard lock(mutex_);
  bench_clock_ = std::move(clock);
}

void Session::write_manifest() { write_file_atomically(folder_ / kManifestFile, manifest_.dump(2) + "\n"); }

void Session::copy_bench_file(const fs::path& bench_file) {
  std::lock_guard lock(mutex_);
  if (!manifest_["bench"].is_null()) {
    throw Error(folder_.string() + ": a bench file was copied already (" +
                manifest_["bench_source"].get<std::string>() + ")");
  }
  // Parsing it first refuses a file that is not JSON before it lands in the session.
  JsonNode::parse_file(bench_file);
  write_file_atomically(folder_ / kBenchFile, read_whole_file(bench_file));
  std::error_code ec;
  const fs::path source = fs::absolute(bench_file, ec);
  manifest_["bench"] = kBenchFile;
  manifest_["bench_source"] = (ec ? bench_file : source).string();
  write_manifest();
}

fs::path Session::copy_calibration_file(const fs::path& file) {
  std::lock_guard lock(mutex_);
  const std::string name = file.filename().string();
  if (name.empty()) throw Error(file.string() + ": not a file name");
  for (const auto& entry : manifest_["calibration"]) {
    if (entry["file"] == std::string(kCalibrationFolder) + "/" + name) {
      throw Error(file.string() + ": a calibration file named " + name + " is in the session already");
    }
  }
  const std::string text = read_whole_file(file);
  std::error_code ec;
  fs::create_directories(folder_ / kCalibrationFolder, ec);
  if (ec) throw Error((folder_ / kCalibrationFolder).string() + ": cannot create: " + ec.message());
  const fs::path copy = folder_ / kCalibrationFolder / name;
  write_file_atomically(copy, text);
  const fs::path source = fs::absolute(file, ec);
  manifest_["calibration"].push_back(
      {{"file", std::string(kCalibrationFolder) + "/" + name}, {"source", (ec ? file : source).string()}});
  write_manifest();
  return copy;
}

std::uint64_t Session::log(const std::string& kind, const nlohmann::json& payload,
                           const RecordContext& context, const std::optional<nlohmann::json>& truth) {
  if (kind.empty()) throw Error(log_file().string() + ": a record needs a kind");
  SessionRecord record;
  record.kind = kind;
  record.context = context;
  record.payload = payload.is_null() ? nlohmann::json::object() : payload;
  record.truth = truth;
  return append(std::move(record));
}

std::uint64_t Session::append(SessionRecord record) {
  std::lock_guard lock(mutex_);
  if (fd_ < 0) throw Error(log_file().string() + ": the session is closed; cannot log \"" + record.kind + "\"");
  record.seq = next_seq_;
  record.wall_time_s = wall_time_now_s();
  if (bench_clock_) record.bench_time_s = bench_clock_();
  if (record.bench_time_s && !std::isfinite(*record.bench_time_s)) record.bench_time_s.reset();
  // Invalid UTF-8 in a string is replaced rather than thrown half-way through a session.
  std::string line = to_json(record).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  line += '\n';
  // One write() per line with O_APPEND: a line is in the file whole or, after a crash in the
  // middle of the call, cut at its end (which session_replay tolerates for the last line).
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(log_file().string() + ": cannot append record " + std::to_string(record.seq) + ": " +
                  std::strerror(errno));
    }
    if (n == 0) throw Error(log_file().string() + ": short write (disk full?)");
    written += static_cast<std::size_t>(n);
  }
  if (options_.sync_every_record && ::fsync(fd_) != 0) {
    throw Error(log_file().string() + ": fsync failed: " + std::strerror(errno));
  }
  return next_seq_++;
}

fs::path Session::save_frame(const std::string& camera, const cv::Mat& image, const RecordContext& context,
                             const std::optional<nlohmann::json>& truth, const nlohmann::json& extra) {
  if (camera.empty()) throw Error(folder_.string() + ": save_frame needs a camera name");
  if (image.empty()) throw Error(folder_.string() + ": cannot save an empty frame of " + camera);
  if (!extra.is_null() && !extra.is_object()) {
    throw Error(folder_.string() + ": the extra payload of a frame of " + camera + " must be an object");
  }
  int index = 0;
  {
    std::lock_guard lock(mutex_);
    if (fd_ < 0) throw Error(log_file().string() + ": the session is closed; cannot save a frame");
    index = frame_count_++;
  }
  char number[16];
  std::snprintf(number, sizeof number, "%05d", index);
  const std::string relative =
      std::string(kFramesFolder) + "/" + number + "_" + safe_camera_name(camera) + ".png";
  const fs::path file = folder_ / relative;
  write_image_atomically(file, image);
  nlohmann::json payload = extra.is_null() ? nlohmann::json::object() : extra;
  payload["file"] = relative;
  payload["camera"] = camera;
  payload["frame"] = index;
  payload["width"] = image.cols;
  payload["height"] = image.rows;
  payload["channels"] = image.channels();
  log(record_kind::kFrame, payload, context, truth);
  return file;
}

ProcedureLog::ProcedureLog(Session* session, const Procedure& procedure)
    : session_(session), procedure_(procedure) {}

RecordContext ProcedureLog::context() const {
  return {procedure_.name(), procedure_.stage(), procedure_.steps()};
}

void ProcedureLog::transition(const std::string& what) {
  if (!session_) return;
  const ProcedureState state = procedure_.state();
  nlohmann::json payload = {{"event", what}, {"state", to_string(state)}, {"steps", procedure_.steps()}};
  const char* kind = record_kind::kStage;
  if (state == ProcedureState::kSucceeded) {
    kind = record_kind::kResult;
  } else if (state == ProcedureState::kFailed || state == ProcedureState::kAborted) {
    kind = record_kind::kFault;
    payload["reason"] = procedure_.reason();
  } else {
    payload["stage"] = procedure_.stage();
  }
  session_->log(kind, payload, context());
}

void ProcedureLog::log(const std::string& kind, const nlohmann::json& payload,
                       const std::optional<nlohmann::json>& truth) {
  if (session_) session_->log(kind, payload, context(), truth);
}

fs::path ProcedureLog::save_frame(const std::string& camera, const cv::Mat& image,
                                  const std::optional<nlohmann::json>& truth) {
  if (!session_) return {};
  return session_->save_frame(camera, image, context(), truth);
}

}  // namespace loupe::assembly
