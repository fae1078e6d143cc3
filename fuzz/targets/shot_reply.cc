// A SHOT stage controller's replies, one per line, each read as every kind of reply there is.
#include "fuzz/fuzz_target.h"
#include "hw/shot_protocol.h"

LOUPE_FUZZ_TARGET(shot_reply) {
  namespace shot = loupe::hw::shot;
  std::string_view rest = loupe::fuzz::as_text(data, size);
  while (!rest.empty()) {
    const std::size_t end = rest.find("\r\n");
    const std::string_view reply = rest.substr(0, end);
    rest = end == std::string_view::npos ? std::string_view() : rest.substr(end + 2);
    loupe::fuzz::read_or_refuse([&] { shot::parse_ack(reply); });
    loupe::fuzz::read_or_refuse([&] { shot::parse_status(reply); });
    loupe::fuzz::read_or_refuse([&] { shot::parse_busy(reply); });
    loupe::fuzz::read_or_refuse([&] { shot::parse_identification(reply); });
  }
}
