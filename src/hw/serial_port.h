#pragma once
// A serial line (RS-232 through termios): raw 8N1, optional RTS/CTS hardware flow control, lines
// framed by CR LF. Every read and write has a timeout (poll()), so a silent device never hangs the
// caller. Errors are loupe::Error naming the port ("serial port /dev/ttyUSB0: ...").
#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace loupe::hw {

struct SerialPortOptions {
  int baud = 9600;     // one of 1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400
  bool rtscts = true;  // RTS/CTS hardware handshake
};

class SerialPort {
 public:
  // Opens and configures the line. Throws loupe::Error naming the port when it cannot be opened
  // or configured, or when the baud rate is not one termios offers.
  static SerialPort open(const std::string& path, const SerialPortOptions& options = {});

  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  const std::string& path() const { return path_; }

  // Sends `line` followed by CR LF. Throws loupe::Error when the line cannot be written within
  // `timeout` (e.g. CTS held low by a device that is switched off).
  void write_line(std::string_view line, std::chrono::milliseconds timeout);

  // The next line received, without its line end (CR LF; a bare LF is accepted too), or nullopt
  // when no complete line arrives within `timeout`. Throws loupe::Error on an I/O error or a line
  // longer than kMaxLineLength (line noise, wrong baud rate).
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);

  // Bytes received after the last complete line (what a truncated reply left behind).
  const std::string& partial_line() const { return pending_; }

  // Drops everything received and not yet read (late replies to earlier commands).
  void discard_input();

  static constexpr std::size_t kMaxLineLength = 1024;

 private:
  SerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  [[noreturn]] void fail(const std::string& what) const;

  int fd_ = -1;
  std::string path_;
  std::string pending_;  // received bytes not yet returned as a line
};

}  // namespace loupe::hw
