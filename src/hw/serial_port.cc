#include "hw/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "core/error.h"

namespace loupe::hw {
namespace {

using Clock = std::chrono::steady_clock;

speed_t termios_speed(int baud, const std::string& path) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default:
      throw Error("serial port " + path + ": unsupported baud rate " + std::to_string(baud) +
                  " (use 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200 or 230400)");
  }
}

// Milliseconds left until `deadline`, rounded up so that poll() never wakes just before it.
int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return left > 0 ? static_cast<int>(left) : 0;
}

}  // namespace

SerialPort SerialPort::open(const std::string& path, const SerialPortOptions& options) {
  const speed_t speed = termios_speed(options.baud, path);
  // Non-blocking: poll() decides when to read, and open() itself must not wait for carrier.
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw Error("serial port " + path + ": cannot open: " + std::strerror(errno));
  SerialPort port(fd, path);

  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) port.fail("not a terminal device (tcgetattr)");
  ::cfmakeraw(&tio);  // no echo, no line editing, no CR/LF translation: bytes as sent
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  if (options.rtscts) tio.c_cflag |= CRTSCTS;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) port.fail("cannot set the baud rate");
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) port.fail("cannot configure the line (tcsetattr)");
  port.discard_input();
  return port;
}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)), pending_(std::move(other.pending_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    pending_ = std::move(other.pending_);
  }
  return *this;
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

void SerialPort::fail(const std::string& what) const {
  throw Error("serial port " + path_ + ": " + what + ": " + std::strerror(errno));
}

void SerialPort::write_line(std::string_view line, std::chrono::milliseconds timeout) {
  LOUPE_CHECK(fd_ >= 0, "write on a closed serial port");
  const std::string framed = std::string(line) + "\r\n";
  const auto deadline = Clock::now() + timeout;
  std::size_t sent = 0;
  while (sent < framed.size()) {
    const ssize_t n = ::write(fd_, framed.data() + sent, framed.size() - sent);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) fail("write failed");
    pollfd p{fd_, POLLOUT, 0};
    const int ready = ::poll(&p, 1, remaining_ms(deadline));
    if (ready < 0 && errno != EINTR) fail("poll failed");
    if (ready == 0) {
      throw Error("serial port " + path_ + ": cannot send within " + std::to_string(timeout.count()) +
                  " ms (flow control holds the line?)");
    }
  }
  // No tcdrain(): with CTS held low it would wait forever. The bytes may still be leaving the UART
  // (about 1 ms per byte at 9600 baud), which the caller's reply timeout has to allow for.
}

std::optional<std::string> SerialPort::read_line(std::chrono::milliseconds timeout) {
  LOUPE_CHECK(fd_ >= 0, "read on a closed serial port");
  const auto deadline = Clock::now() + timeout;
  while (true) {
    if (const auto lf = pending_.find('\n'); lf != std::string::npos) {
      std::string line = pending_.substr(0, lf);
      pending_.erase(0, lf + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (pending_.size() > kMaxLineLength) {
      pending_.clear();
      throw Error("serial port " + path_ + ": received more than " + std::to_string(kMaxLineLength) +
                  " bytes without a line end (line noise or wrong baud rate?)");
    }
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, remaining_ms(deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      fail("poll failed");
    }
    if (ready == 0) return std::nullopt;
    if ((p.revents & (POLLERR | POLLNVAL)) != 0) throw Error("serial port " + path_ + ": the device reports an error");
    char buffer[256];
    const ssize_t n = ::read(fd_, buffer, sizeof buffer);
    if (n > 0) {
      pending_.append(buffer, static_cast<std::size_t>(n));
    } else if ((n == 0 && (p.revents & POLLHUP) != 0) || (n < 0 && errno == EIO)) {
      throw Error("serial port " + path_ + ": the device hung up");
    } else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      fail("read failed");
    }
  }
}

void SerialPort::discard_input() {
  LOUPE_CHECK(fd_ >= 0, "flush on a closed serial port");
  pending_.clear();
  ::tcflush(fd_, TCIFLUSH);
}

}  // namespace loupe::hw
