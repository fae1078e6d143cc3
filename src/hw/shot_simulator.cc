#include "hw/shot_simulator.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <thread>

#include "core/error.h"
#include "core/log.h"

namespace loupe::hw {
namespace {

using Clock = std::chrono::steady_clock;

struct AxisMotion {
  double position = 0;      // pulses from the mechanical origin
  double target = 0;
  bool moving = false;
  bool homing = false;      // on arrival the logical origin becomes the mechanical one
  std::int64_t origin = 0;  // mechanical position of the logical origin
  shot::Speed speed;
};

// What M:, A: or J: prepared for the next G:.
struct PendingMotion {
  enum class Type { kRelative, kAbsolute, kJog } type = Type::kRelative;
  std::array<bool, 2> axes{false, false};
  std::array<std::int64_t, 2> pulses{0, 0};  // amount, target, or jog direction (+1/-1)
};

// A small cursor over a command's argument ("W+P1000-P500", "1S100F1000R200").
class ArgReader {
 public:
  explicit ArgReader(std::string_view text) : text_(text) {}
  bool done() const { return i_ == text_.size(); }
  bool take(char c) {
    if (i_ < text_.size() && text_[i_] == c) return ++i_, true;
    return false;
  }
  // The axes named by the first character: 1, 2 or W.
  std::optional<std::array<bool, 2>> axes() {
    if (take('1')) return std::array<bool, 2>{true, false};
    if (take('2')) return std::array<bool, 2>{false, true};
    if (take('W')) return std::array<bool, 2>{true, true};
    return std::nullopt;
  }
  std::optional<int> sign() {
    if (take('+')) return 1;
    if (take('-')) return -1;
    return std::nullopt;
  }
  std::optional<std::int64_t> number(std::size_t max_digits) {
    std::size_t n = 0;
    std::int64_t v = 0;
    while (i_ < text_.size() && text_[i_] >= '0' && text_[i_] <= '9' && n < max_digits) {
      v = v * 10 + (text_[i_++] - '0');
      ++n;
    }
    if (n == 0) return std::nullopt;
    return v;
  }

 private:
  std::string_view text_;
  std::size_t i_ = 0;
};

// Line noise: every byte changed, but never into a line end (the framing survives).
std::string garbled(const std::string& reply) {
  std::string out = reply;
  for (char& c : out) {
    c = static_cast<char>(c ^ 0x55);
    if (c == '\r' || c == '\n') c = '#';
  }
  return out;
}

}  // namespace

struct ShotSimulator::State {
  ShotSimulatorOptions options;
  int master = -1;
  int slave = -1;  // held open so that the master never sees a hang-up between clients
  int wake_pipe[2] = {-1, -1};
  std::string path;
  std::thread server;

  mutable std::mutex mutex;
  std::array<AxisMotion, 2> axes;
  std::optional<PendingMotion> pending;
  bool last_command_ok = true;
  ShotFault fault = ShotFault::kNone;
  bool fault_always = false;
  std::string fault_prefix;  // only commands starting with it are hit
  std::vector<std::string> received;
  bool cut_line_after_command = false;  // kHangUp struck: cut the line once the command is done
  Clock::time_point last_update = Clock::now();

  ~State() {
    for (int fd : {master, slave, wake_pipe[0], wake_pipe[1]}) {
      if (fd >= 0) ::close(fd);
    }
  }

  const std::shared_ptr<ShotChannelDrive>& drive(int i) const { return options.drives[static_cast<std::size_t>(i)]; }

  // Brings the motion up to now (wall clock; the manual clock moves only in advance_time()), and
  // the channels with a drive to where their drive is.
  void catch_up() {
    for (int i = 0; i < 2; ++i) {
      if (!drive(i)) continue;
      AxisMotion& a = axes[i];
      a.position = static_cast<double>(drive(i)->position());
      a.moving = drive(i)->moving();
      if (a.homing && !a.moving) a.origin = 0;
      if (!a.moving) a.homing = false;
    }
    if (options.manual_clock) return;
    const auto now = Clock::now();
    advance(std::chrono::duration<double>(now - last_update).count());
    last_update = now;
  }

  // The simulator's own motion (channels without a drive).
  void advance(double seconds) {
    for (int i = 0; i < 2; ++i) {
      AxisMotion& a = axes[i];
      if (!a.moving || drive(i)) continue;
      const double step = a.speed.fast_pps * seconds;
      const double to_go = a.target - a.position;
      if (std::abs(to_go) <= step) {
        a.position = a.target;
        a.moving = false;
        if (a.homing) a.origin = 0;
        a.homing = false;
      } else {
        a.position += to_go > 0 ? step : -step;
      }
      // A hard limit switch stops the axis where it sits, unless it is moving off the switch.
      const double lo = static_cast<double>(options.negative_limit_pulses[i]);
      const double hi = static_cast<double>(options.positive_limit_pulses[i]);
      if ((a.position <= lo && a.target <= a.position) || (a.position >= hi && a.target >= a.position)) {
        a.position = std::clamp(a.position, lo, hi);
        a.moving = a.homing = false;
      }
    }
  }

  bool at_limit(int i) const {
    if (drive(i)) return drive(i)->at_limit();
    return axes[i].position <= static_cast<double>(options.negative_limit_pulses[i]) ||
           axes[i].position >= static_cast<double>(options.positive_limit_pulses[i]);
  }

  std::int64_t logical_position(int i) const {
    return static_cast<std::int64_t>(std::llround(axes[i].position)) - axes[i].origin;
  }

  bool any_moving(const std::array<bool, 2>& which) const {
    return (which[0] && axes[0].moving) || (which[1] && axes[1].moving);
  }

  bool within_soft_limits(int i, double mechanical_target) const {
    const auto& lo = options.soft_negative_limit_pulses[i];
    const auto& hi = options.soft_positive_limit_pulses[i];
    return !(lo && mechanical_target < static_cast<double>(*lo)) && !(hi && mechanical_target > static_cast<double>(*hi));
  }

  std::string status_reply() const {
    shot::Status s;
    s.positions_pulses = {logical_position(0), logical_position(1)};
    s.ack1_ok = last_command_ok;
    const bool l1 = at_limit(0), l2 = at_limit(1);
    s.limits = l1 && l2 ? shot::Limits::kBoth : l1 ? shot::Limits::kAxis1 : l2 ? shot::Limits::kAxis2 : shot::Limits::kNone;
    s.busy = axes[0].moving || axes[1].moving;
    return shot::format_status(s);
  }

  // Carries out one command and returns its reply: OK/NG or data.
  std::string execute(const std::string& line) {
    const auto colon = line.find(':');
    if (colon != 1) return refuse();
    const char letter = line[0];
    ArgReader arg(std::string_view(line).substr(2));
    switch (letter) {
      case 'Q': return arg.done() ? status_reply() : refuse();
      case '!': return arg.done() ? (axes[0].moving || axes[1].moving ? "B" : "R") : refuse();
      case '?':
        if (arg.take('V') && arg.done()) return options.version;
        if (arg.take('N') && arg.done()) return options.name;
        return refuse();
      case 'H': return home(arg);
      case 'M':
      case 'A': return prepare_move(arg, letter == 'M' ? PendingMotion::Type::kRelative : PendingMotion::Type::kAbsolute);
      case 'J': return prepare_jog(arg);
      case 'G': return arg.done() ? go() : refuse();
      case 'L': return stop(arg);
      case 'R': return set_origin(arg);
      case 'D': return set_speed(arg);
      default: return refuse();
    }
  }

  std::string accept() {
    last_command_ok = true;
    return "OK";
  }
  std::string refuse() {
    last_command_ok = false;
    return "NG";
  }

  std::string home(ArgReader& arg) {
    const auto which = arg.axes();
    if (!which || !arg.done() || any_moving(*which)) return refuse();
    for (int i = 0; i < 2; ++i) {
      if (!(*which)[i]) continue;
      axes[i].target = 0;
      axes[i].moving = axes[i].homing = true;
      if (drive(i)) drive(i)->move_to(0);
    }
    return accept();
  }

  std::string prepare_move(ArgReader& arg, PendingMotion::Type type) {
    const auto which = arg.axes();
    if (!which || any_moving(*which)) return refuse();
    PendingMotion m;
    m.type = type;
    m.axes = *which;
    for (int i = 0; i < 2; ++i) {
      if (!m.axes[i]) continue;
      const auto sign = arg.sign();
      if (!sign || !arg.take('P')) return refuse();
      const auto amount = arg.number(9);
      if (!amount) return refuse();
      m.pulses[i] = *sign * *amount;
      const double target = type == PendingMotion::Type::kRelative
                                ? axes[i].position + static_cast<double>(m.pulses[i])
                                : static_cast<double>(m.pulses[i] + axes[i].origin);
      if (!within_soft_limits(i, target)) return refuse();
    }
    if (!arg.done()) return refuse();
    pending = m;
    return accept();
  }

  std::string prepare_jog(ArgReader& arg) {
    const auto which = arg.axes();
    if (!which || any_moving(*which)) return refuse();
    PendingMotion m;
    m.type = PendingMotion::Type::kJog;
    m.axes = *which;
    for (int i = 0; i < 2; ++i) {
      if (!m.axes[i]) continue;
      const auto sign = arg.sign();
      if (!sign) return refuse();
      m.pulses[i] = *sign;
    }
    if (!arg.done()) return refuse();
    pending = m;
    return accept();
  }

  std::string go() {
    if (!pending || any_moving(pending->axes)) return refuse();
    for (int i = 0; i < 2; ++i) {
      if (!pending->axes[i]) continue;
      AxisMotion& a = axes[i];
      switch (pending->type) {
        case PendingMotion::Type::kRelative: a.target = a.position + static_cast<double>(pending->pulses[i]); break;
        case PendingMotion::Type::kAbsolute: a.target = static_cast<double>(pending->pulses[i] + a.origin); break;
        case PendingMotion::Type::kJog:  // until a switch or L:
          a.target = static_cast<double>(pending->pulses[i]) * 4.0 * static_cast<double>(shot::kMaxPulses);
          break;
      }
      a.moving = a.target != a.position;
      a.homing = false;
      if (drive(i)) drive(i)->move_to(static_cast<std::int64_t>(std::llround(a.target)));
    }
    pending.reset();
    // A move that starts on the switch it is heading for ends at once.
    advance(0.0);
    return accept();
  }

  std::string stop(ArgReader& arg) {
    std::array<bool, 2> which{true, true};
    const bool emergency = arg.take('E');
    if (!emergency) {
      const auto named = arg.axes();
      if (!named) return refuse();
      which = *named;
    }
    if (!arg.done()) return refuse();
    for (int i = 0; i < 2; ++i) {
      if (!which[i]) continue;
      axes[i].moving = axes[i].homing = false;
      if (drive(i)) emergency ? drive(i)->emergency_stop() : drive(i)->stop();
    }
    return accept();
  }

  std::string set_origin(ArgReader& arg) {
    const auto which = arg.axes();
    if (!which || !arg.done() || any_moving(*which)) return refuse();
    for (int i = 0; i < 2; ++i) {
      if ((*which)[i]) axes[i].origin = static_cast<std::int64_t>(std::llround(axes[i].position));
    }
    return accept();
  }

  std::string set_speed(ArgReader& arg) {
    const auto which = arg.axes();
    if (!which || any_moving(*which)) return refuse();
    std::array<shot::Speed, 2> speeds{axes[0].speed, axes[1].speed};
    for (int i = 0; i < 2; ++i) {
      if (!(*which)[i]) continue;
      std::optional<std::int64_t> s, f, r;
      if (!arg.take('S') || !(s = arg.number(6)) || !arg.take('F') || !(f = arg.number(6)) || !arg.take('R') ||
          !(r = arg.number(4))) {
        return refuse();
      }
      if (*s < 1 || *s > 500000 || *f < 1 || *f > 500000 || *s > *f || *r < 1 || *r > 1000) return refuse();
      speeds[i] = {static_cast<int>(*s), static_cast<int>(*f), static_cast<int>(*r)};
    }
    if (!arg.done()) return refuse();
    axes[0].speed = speeds[0];
    axes[1].speed = speeds[1];
    return accept();
  }

  // The reply as it goes on the line, after fault injection; nullopt: nothing is sent.
  std::optional<std::string> respond(const std::string& line) {
    std::lock_guard lock(mutex);
    received.push_back(line);
    catch_up();
    ShotFault f = ShotFault::kNone;
    if (line.starts_with(fault_prefix)) {
      f = fault;
      if (!fault_always) fault = ShotFault::kNone;
    }
    if (f == ShotFault::kAnswerNg) return refuse();
    std::string reply;
    try {
      reply = execute(line);
    } catch (const std::exception& e) {  // e.g. a position beyond the status field: never kill the thread
      LOUPE_LOG(kWarn, "SHOT simulator " << path << ": `" << line << "`: " << e.what());
      reply = refuse();
    }
    switch (f) {
      case ShotFault::kHangUp: cut_line_after_command = true; return std::nullopt;
      case ShotFault::kGarble: return garbled(reply);
      case ShotFault::kTruncate: return reply.substr(0, reply.size() / 2);
      case ShotFault::kSilent: return std::nullopt;
      default: return reply;
    }
  }

  // The line cut: both ends of the pty closed, so the client's port reports a hang-up. The
  // controller itself carries on (a move under way runs to its end), as one whose cable is pulled.
  void hang_up() {
    std::lock_guard lock(mutex);
    for (int* fd : {&master, &slave}) {
      if (*fd >= 0) ::close(*fd);
      *fd = -1;
    }
    LOUPE_LOG(kInfo, "SHOT simulator " << path << ": line cut (injected fault)");
  }

  void send(const std::string& reply) {
    const std::string framed = reply + "\r\n";
    // Non-blocking: a client that stopped reading must not stall the simulator.
    if (::write(master, framed.data(), framed.size()) < 0) {
      LOUPE_LOG(kDebug, "SHOT simulator " << path << ": reply dropped: " << std::strerror(errno));
    }
  }

  void serve() {
    std::string input;
    while (true) {
      pollfd fds[2] = {{master, POLLIN, 0}, {wake_pipe[0], POLLIN, 0}};
      if (::poll(fds, 2, -1) < 0) {
        if (errno == EINTR) continue;
        return;
      }
      if ((fds[1].revents & POLLIN) != 0) {
        char why = 'q';
        if (::read(wake_pipe[0], &why, 1) == 1 && why == 'd') hang_up();
        return;
      }
      if ((fds[0].revents & POLLIN) == 0) {
        // Hang-up without data cannot happen while we hold the slave; do not spin if it does.
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      char buffer[256];
      const ssize_t n = ::read(master, buffer, sizeof buffer);
      if (n <= 0) continue;
      input.append(buffer, static_cast<std::size_t>(n));
      for (auto lf = input.find('\n'); lf != std::string::npos; lf = input.find('\n')) {
        std::string line = input.substr(0, lf);
        input.erase(0, lf + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (const auto reply = respond(line)) send(*reply);
        if (cut_line_after_command) {
          hang_up();
          return;
        }
      }
      if (input.size() > 4096) input.clear();  // noise without line ends
    }
  }
};

ShotSimulator::ShotSimulator(ShotSimulatorOptions options) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.options = std::move(options);
  for (int i = 0; i < 2; ++i) {
    s.axes[i].position = static_cast<double>(s.options.initial_positions_pulses[i]);
    s.axes[i].speed = s.options.speed;
  }
  s.catch_up();  // channels with a drive start where it is
  termios raw{};
  ::cfmakeraw(&raw);
  raw.c_cflag |= CLOCAL | CREAD;
  if (::openpty(&s.master, &s.slave, nullptr, &raw, nullptr) != 0) {
    throw Error(std::string("SHOT simulator: cannot open a pseudo-terminal: ") + std::strerror(errno));
  }
  char name[128];
  if (::ttyname_r(s.slave, name, sizeof name) != 0) {
    throw Error(std::string("SHOT simulator: cannot name its pseudo-terminal: ") + std::strerror(errno));
  }
  s.path = name;
  ::fcntl(s.master, F_SETFL, ::fcntl(s.master, F_GETFL) | O_NONBLOCK);
  ::fcntl(s.master, F_SETFD, FD_CLOEXEC);
  ::fcntl(s.slave, F_SETFD, FD_CLOEXEC);
  if (::pipe2(s.wake_pipe, O_CLOEXEC) != 0) {
    throw Error(std::string("SHOT simulator: cannot create its wake-up pipe: ") + std::strerror(errno));
  }
  s.server = std::thread([&s] { s.serve(); });
}

ShotSimulator::~ShotSimulator() {
  const char stop = 'q';
  if (::write(state_->wake_pipe[1], &stop, 1) < 0) {
    LOUPE_LOG(kWarn, "SHOT simulator: cannot wake its server thread: " << std::strerror(errno));
  }
  if (state_->server.joinable()) state_->server.join();
}

const std::string& ShotSimulator::device_path() const { return state_->path; }

void ShotSimulator::inject_fault(ShotFault fault, bool always, const std::string& command_prefix) {
  std::lock_guard lock(state_->mutex);
  state_->fault = fault;
  state_->fault_always = always;
  state_->fault_prefix = command_prefix;
}

void ShotSimulator::clear_faults() { inject_fault(ShotFault::kNone, false); }

void ShotSimulator::disconnect() {
  const char cut = 'd';
  if (::write(state_->wake_pipe[1], &cut, 1) < 0) {
    throw Error(std::string("SHOT simulator: cannot reach its server thread: ") + std::strerror(errno));
  }
  if (state_->server.joinable()) state_->server.join();
}

void ShotSimulator::advance_time(std::chrono::milliseconds dt) {
  std::lock_guard lock(state_->mutex);
  LOUPE_CHECK(state_->options.manual_clock, "advance_time() needs ShotSimulatorOptions::manual_clock");
  state_->advance(std::chrono::duration<double>(dt).count());
}

std::array<std::int64_t, 2> ShotSimulator::positions_pulses() const {
  std::lock_guard lock(state_->mutex);
  state_->catch_up();
  return {state_->logical_position(0), state_->logical_position(1)};
}

bool ShotSimulator::busy() const {
  std::lock_guard lock(state_->mutex);
  state_->catch_up();
  return state_->axes[0].moving || state_->axes[1].moving;
}

shot::Speed ShotSimulator::speed(int axis) const {
  std::lock_guard lock(state_->mutex);
  return state_->axes[shot::check_axis(axis) - 1].speed;
}

std::vector<std::string> ShotSimulator::received_commands() const {
  std::lock_guard lock(state_->mutex);
  return state_->received;
}

}  // namespace loupe::hw
