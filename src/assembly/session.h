#pragma once
// A session: one folder that keeps everything a procedure run needs to be understood and replayed
// later (issue 6 §2): the bench file, the calibration set, a JSONL log of every command,
// measurement and estimate (with the truth, on the simulated bench) and the frames asked for.
// The log is written one whole line per write() and, by default, fsync'ed after each line, so a
// crash (or a power cut) loses nothing that log() returned from. The folder layout and the record
// schema are in docs/session-format.md; session_replay.h reads a session back.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace loupe::assembly {

class Procedure;

// The kinds of record the project writes. Any other non-empty kind is allowed too.
namespace record_kind {
inline constexpr const char* kSessionStart = "session_start";
inline constexpr const char* kSessionEnd = "session_end";
inline constexpr const char* kCommand = "command";          // a motion or device command sent
inline constexpr const char* kMeasurement = "measurement";  // what an image or sensor gave
inline constexpr const char* kEstimate = "estimate";        // what was computed from measurements
inline constexpr const char* kStage = "stage";              // a procedure entered a stage
inline constexpr const char* kResult = "result";            // a procedure succeeded
inline constexpr const char* kFault = "fault";              // a procedure failed or was aborted
inline constexpr const char* kFrame = "frame";              // a frame saved under frames/
inline constexpr const char* kNote = "note";                // free text for the reader
}  // namespace record_kind

// Who wrote a record: the procedure, its stage and its control step (-1: none).
struct RecordContext {
  std::string procedure;
  std::string stage;
  int step = -1;
};

// One line of the log, as written and as read back.
struct SessionRecord {
  std::uint64_t seq = 0;           // 0, 1, 2, ... in the order written
  std::optional<double> bench_time_s;  // the bench's clock (simulated or device), if it has one
  double wall_time_s = 0.0;        // seconds since the Unix epoch (UTC)
  std::string kind;
  RecordContext context;
  nlohmann::json payload = nlohmann::json::object();
  std::optional<nlohmann::json> truth;  // only on the simulated bench
};

// The JSON object of one log line (keys in docs/session-format.md).
nlohmann::json to_json(const SessionRecord& record);

struct SessionOptions {
  // A folder that already holds files is refused unless this is set; then the previous session's
  // own entries (session.json, log.jsonl, bench.json, calibration/, frames/) are removed first and
  // anything else in the folder is left alone.
  bool overwrite = false;
  // fsync() the log after every line (a crash of the machine, not only of the program, loses
  // nothing). Costs about a disk flush per record; turn off for very fast loops.
  bool sync_every_record = true;
};

class Session {
 public:
  static constexpr const char* kManifestFile = "session.json";
  static constexpr const char* kLogFile = "log.jsonl";
  static constexpr const char* kBenchFile = "bench.json";
  static constexpr const char* kCalibrationFolder = "calibration";
  static constexpr const char* kFramesFolder = "frames";

  // Creates the folder (and its parents), the manifest and the log, and writes the
  // session_start record. Throws loupe::Error naming the folder when it holds files and
  // overwrite is not set, or when anything cannot be created.
  explicit Session(const std::filesystem::path& folder, const SessionOptions& options = {});
  // Writes the session_end record (unless close() did) and closes the log.
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Where the bench time of each record comes from (e.g. the simulated clock). Without one,
  // records carry no bench time.
  void set_bench_clock(std::function<double()> clock);

  // Copies the bench file into the folder as bench.json (verbatim: paths inside it stay relative
  // to `bench_file`, which the manifest records as bench_source). Throws naming the file when it
  // cannot be read or copied, or when a bench file was already copied.
  void copy_bench_file(const std::filesystem::path& bench_file);
  // Copies a calibration file into calibration/ under its own name (several are allowed, names
  // must differ). Returns the path of the copy.
  std::filesystem::path copy_calibration_file(const std::filesystem::path& file);

  // Appends one record and returns its seq. The line is on disk (and fsync'ed, see options)
  // when this returns. Throws loupe::Error for an empty kind or a failed write.
  std::uint64_t log(const std::string& kind, const nlohmann::json& payload,
                    const RecordContext& context = {},
                    const std::optional<nlohmann::json>& truth = std::nullopt);

  // Saves a frame as frames/NNNNN_<camera>.png (NNNNN counting the frames of this session;
  // characters of the camera name other than letters, digits, '-' and '_' become '_'),
  // atomically, then logs a "frame" record naming the file, with `truth` beside it. The image is
  // on disk before its record, so a crash leaves at most an image without a record. Returns the
  // path of the image. `extra` is merged into the record's payload.
  std::filesystem::path save_frame(const std::string& camera, const cv::Mat& image,
                                   const RecordContext& context = {},
                                   const std::optional<nlohmann::json>& truth = std::nullopt,
                                   const nlohmann::json& extra = nlohmann::json::object());

  // Logs session_end and closes the log; later log() calls throw. Called by the destructor.
  void close();

  const std::filesystem::path& folder() const { return folder_; }
  std::filesystem::path log_file() const { return folder_ / kLogFile; }
  std::uint64_t records_written() const { return next_seq_; }
  int frames_saved() const { return frame_count_; }

 private:
  void write_manifest();
  std::uint64_t append(SessionRecord record);

  std::filesystem::path folder_;
  SessionOptions options_;
  nlohmann::json manifest_;
  std::function<double()> bench_clock_;
  std::mutex mutex_;
  int fd_ = -1;
  std::uint64_t next_seq_ = 0;
  int frame_count_ = 0;
};

// Connects a Procedure to a session, so that its stage changes, success and faults are logged.
// A procedure subclass holds one and forwards its hook:
//   void on_transition(const std::string& what) override { log_.transition(what); }
// and logs its own commands, measurements and estimates through log(), which tags them with the
// procedure's name, current stage and step. With a null session everything is a no-op, so the
// same procedure runs with or without a session.
class ProcedureLog {
 public:
  ProcedureLog(Session* session, const Procedure& procedure);

  // Logs a "stage" record for a stage change, "result" for success, "fault" for a failure or an
  // abort (payload: event text, state, reason, steps).
  void transition(const std::string& what);
  void log(const std::string& kind, const nlohmann::json& payload,
           const std::optional<nlohmann::json>& truth = std::nullopt);
  // Saves a frame through the session (nothing without one; returns an empty path then).
  std::filesystem::path save_frame(const std::string& camera, const cv::Mat& image,
                                   const std::optional<nlohmann::json>& truth = std::nullopt);
  RecordContext context() const;
  Session* session() const { return session_; }

 private:
  Session* session_;
  const Procedure& procedure_;
};

}  // namespace loupe::assembly
