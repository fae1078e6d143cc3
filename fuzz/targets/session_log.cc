// A session's log.jsonl as a replay and a report read it: the records fed in order, then the
// report of every procedure the log names (what `loupe run` on a hardware bench writes from it).
#include <set>

#include "assembly/report_data.h"
#include "assembly/session_replay.h"
#include "fuzz/fuzz_target.h"

LOUPE_FUZZ_TARGET(session_log) {
  const auto log_file = loupe::fuzz::input_file(loupe::fuzz::as_text(data, size), "session/log.jsonl");
  loupe::fuzz::input_file(R"({"format": "loupe-session", "version": 1})", "session/session.json");
  loupe::fuzz::read_or_refuse([&] {
    loupe::assembly::SessionReplay replay(loupe::assembly::read_session(log_file.parent_path()));
    std::set<std::string> procedures;
    replay.feed_all([&](const loupe::assembly::SessionRecord& record) {
      if (!record.context.procedure.empty()) procedures.insert(record.context.procedure);
    });
    for (const std::string& procedure : procedures) {
      const auto report =
          loupe::assembly::run_report_from_session(replay.log(), procedure, true, "", "fuzz");
      loupe::assembly::run_report_html(report).html();
    }
  });
}
